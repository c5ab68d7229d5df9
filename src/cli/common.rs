//! What the command drivers share: errors as one line with the flags that
//! the library leaves out, the thread, checkpoint and picture-format
//! flags, and shell quoting for the commands a message suggests.

use super::CheckpointArgs;
use std::path::Path;
use voxpack::Error;
use voxpack::error::Setting;
use voxpack::scene::CheckpointSpec;

/// An error as one line: the chain of causes joined by `: `, leaving out a
/// cause whose text its parent already ends with (a file error says its
/// I/O cause itself, and `{:#}` would say it twice). A library error
/// given as it came gets the command line's words first ([`with_flags`]).
pub fn one_line(e: anyhow::Error) -> anyhow::Error {
    // One link only: a downcast through a context would drop the context.
    let e = if e.chain().count() == 1 {
        match e.downcast::<Error>() {
            Ok(e) => with_flags(e),
            Err(e) => e,
        }
    } else {
        e
    };
    let mut line = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if line.ends_with(&text) {
            continue;
        }
        if !line.is_empty() {
            line.push_str(": ");
        }
        line.push_str(&text);
    }
    anyhow::Error::msg(line)
}

/// A library error in the command line's words: its settings named by
/// their flags, and what to do next as commands.
pub fn with_flags(e: Error) -> anyhow::Error {
    let hint = match e {
        Error::Setting { setting, .. } => {
            let flag = match setting {
                Setting::Threads => "--threads",
                Setting::Slabs => "--slabs",
                Setting::Repeats => "--repeats",
                Setting::BulkRegion => "--bulk",
                Setting::MemoryBudget => "--memory-mib",
                Setting::ExportFormat => "--format",
                Setting::ExportRegion => "--region",
                Setting::ExportData => "--data",
            };
            return e.for_option(setting, flag).into();
        }
        Error::Checkpoint {
            step,
            last,
            dir,
            cause,
        } => {
            let resume = format!("`voxpack resume {}`", shell_word(&dir));
            return anyhow::Error::new(*cause)
                .context(Error::checkpoint_words(step, last, &resume));
        }
        Error::UsedFolder { ref path, .. } => format!(
            "; choose another --out or remove it (to go on with it: voxpack resume {})",
            shell_word(path)
        ),
        Error::NotAFolder { exists: false, .. } => {
            " (give the --out folder of a `voxpack run`)".to_string()
        }
        Error::CheckpointRoom { .. } => "; use --backing mmap or another --out".to_string(),
        other => return other.into(),
    };
    anyhow::Error::msg(format!("{e}{hint}"))
}

/// The formats of the results' pictures (`--figures`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FiguresArg {
    /// PNG only.
    Png,
    /// SVG only.
    Svg,
    /// PNG and SVG side by side.
    Both,
}

impl From<FiguresArg> for voxpack::output::chart::Formats {
    fn from(f: FiguresArg) -> Self {
        use voxpack::output::chart::Formats;
        match f {
            FiguresArg::Png => Formats::Png,
            FiguresArg::Svg => Formats::Svg,
            FiguresArg::Both => Formats::Both,
        }
    }
}

/// The scene's checkpoint intervals with the flags' overrides, checked.
pub fn checkpoint_spec(
    scene: &CheckpointSpec,
    flags: &CheckpointArgs,
) -> voxpack::Result<CheckpointSpec> {
    let spec = CheckpointSpec {
        every_steps: flags.checkpoint_steps.unwrap_or(scene.every_steps),
        every_seconds: flags.checkpoint_seconds.unwrap_or(scene.every_seconds),
    };
    if flags.checkpoint_seconds.is_some() {
        // The flag's value: an option error, not a scene key's.
        spec.check("--checkpoint-seconds").map_err(|e| match e {
            Error::SceneValue { key, message } => Error::option(key, message),
            other => other,
        })?;
    } else {
        spec.check("checkpoint.every_seconds")?;
    }
    Ok(spec)
}

/// `--threads` checked (0 is an error), or `None` when not given: then
/// the run picks its own ([`pick_threads`]).
pub fn threads_arg(threads: Option<usize>) -> voxpack::Result<Option<usize>> {
    let Some(threads) = threads else {
        return Ok(None);
    };
    if threads == 0 {
        return Err(Error::option("--threads", "0; at least 1"));
    }
    let max = voxpack::limits::MAX_THREADS;
    if threads > max {
        return Err(Error::option(
            "--threads",
            format!("{threads}; at most {max}"),
        ));
    }
    let cores = default_threads();
    if threads > cores {
        // The sweep's threads wait by spinning: more of them than cores
        // take turns on the cores instead of working side by side.
        eprintln!(
            "note: --threads {threads} is more than the {cores} core(s) here; \
             the sweep will be slower than with {cores}"
        );
    }
    Ok(Some(threads))
}

/// Without `--threads`, sets the threads the scene runs fastest on
/// ([`voxpack::run::threads::choose`]) and says why on stderr when `talk`;
/// returns the reason (for `--json`), or `None` when the flag was given.
pub fn pick_threads(
    session: &mut voxpack::run::Session,
    given: Option<usize>,
    talk: bool,
) -> voxpack::Result<Option<String>> {
    if given.is_some() {
        return Ok(None);
    }
    let choice = voxpack::run::threads::choose(session.engine(), default_threads());
    session.set_threads(choice.threads)?;
    if talk {
        eprintln!(
            "threads: {} (no --threads given: {})",
            choice.threads, choice.reason
        );
    }
    Ok(Some(choice.reason))
}

/// All cores the system reports, shared among the ranks of an MPI job on
/// this node (Open MPI's `OMPI_COMM_WORLD_LOCAL_SIZE`; docs/distributed.md).
pub fn default_threads() -> usize {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let ranks_here = std::env::var("OMPI_COMM_WORLD_LOCAL_SIZE")
        .ok()
        .and_then(|v| v.parse::<usize>().ok())
        .unwrap_or(1);
    (cores / ranks_here.max(1)).max(1)
}

/// `path` as one shell word (quoted when it needs to be), for a command to
/// copy.
pub fn shell_word(path: &Path) -> String {
    let s = path.display().to_string();
    let plain = !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "/._-+,:@%=".contains(c));
    if plain {
        s
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn line(e: Error) -> String {
        one_line(e.into()).to_string()
    }

    #[test]
    fn library_errors_get_the_flags_and_commands_of_the_command_line() {
        let dir = PathBuf::from("runs/a b");
        assert_eq!(
            line(Error::setting(
                Setting::Threads,
                "cannot start 4 threads: no"
            )),
            "option `--threads`: cannot start 4 threads: no"
        );
        assert_eq!(
            line(Error::UsedFolder {
                path: dir.clone(),
                file: "state.json"
            }),
            "output folder runs/a b: already holds a run (state.json); choose another --out or remove it \
             (to go on with it: voxpack resume 'runs/a b')"
        );
        assert_eq!(
            line(Error::NotAFolder {
                path: dir.clone(),
                exists: true
            }),
            "output folder runs/a b: exists and is not a folder"
        );
        assert_eq!(
            line(Error::CheckpointRoom {
                bytes: 2048,
                need: 4096,
                free: 1024,
                disk: dir.clone(),
            }),
            "box of 2048 bytes does not fit: the checkpoints of a box in memory need 4.0 KiB on the disk of \
             runs/a b (two copies of the box while one replaces the other), and only 1.0 KiB is free; use \
             --backing mmap or another --out"
        );
        let cause = || {
            Box::new(Error::io(
                dir.join("box.bits.tmp"),
                std::io::Error::other("disk full"),
            ))
        };
        assert_eq!(
            line(Error::Checkpoint {
                step: 40,
                last: Some(20),
                dir: dir.clone(),
                cause: cause(),
            }),
            "checkpoint at step 40 failed; the last complete checkpoint (step 20) is intact: fix the cause and \
             go on with `voxpack resume 'runs/a b'`: runs/a b/box.bits.tmp: disk full"
        );
        assert_eq!(
            line(Error::Checkpoint {
                step: 0,
                last: None,
                dir: dir.clone(),
                cause: cause(),
            }),
            "checkpoint at step 0 failed; no checkpoint was complete yet: runs/a b/box.bits.tmp: disk full"
        );
    }
}
