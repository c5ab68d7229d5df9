//! A deterministic mutation fuzzer of voxpack's inputs (issue 17): mutants
//! of the seed scenes and shape files ([`seeds`]) made by the operators of
//! [`mutate`], each fed to the `voxpack` binary as a child process under a
//! time and a memory limit ([`child`]): `check SCENE` and, when check
//! accepts it, a short `run`; `shape FILE`. A panic, a signal, a hang,
//! memory past the limit or an error of more than one line is a failure; its input is written to
//! `tests/fuzz/regressions/`, which the suite replays on every `cargo test`.
#![allow(dead_code)]

pub mod child;
pub mod mutate;
pub mod seeds;

use child::{Limits, Outcome, Verdict};
use seeds::{Kind, SEEDS};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

/// One fuzzing session.
#[derive(Clone, Debug)]
pub struct Config {
    /// The `voxpack` binary fed (the one cargo built, unless a long
    /// session runs a copy so that rebuilding meanwhile changes nothing).
    pub bin: String,
    /// The fuzz seed: with the tree it fixes every mutant.
    pub seed: u64,
    /// The index of the first mutant (0, unless a session goes on from
    /// where another stopped).
    pub first: u64,
    /// Mutants tried; mutant i is made from seed i mod the number of seeds.
    pub mutants: u64,
    /// Most short runs of accepted scenes, in the order they are met (by
    /// index on one job).
    pub max_runs: u64,
    /// Steps of each short run.
    pub run_steps: u64,
    /// Children at once.
    pub jobs: usize,
    /// Limits of `check` and `shape`.
    pub quick: Limits,
    /// Limits of a short `run`.
    pub run: Limits,
}

impl Config {
    /// `mutants` mutants of fuzz seed `seed` on one job, with the limits
    /// of the suite: 2 GiB of address space, 20 s for check and shape, 60 s
    /// for a run.
    pub fn new(seed: u64, mutants: u64, max_runs: u64) -> Self {
        Config {
            bin: crate::common::bin().to_string(),
            seed,
            first: 0,
            mutants,
            max_runs,
            run_steps: 5,
            jobs: 1,
            quick: Limits {
                seconds: 20,
                address_space: 2 << 30,
            },
            run: Limits {
                seconds: 60,
                address_space: 2 << 30,
            },
        }
    }
}

/// The commands a fuzzer runs: `check`, `run` or `shape`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Command {
    Check,
    Run,
    Shape,
}

/// A failed child: what was fed to what, and how it ended.
#[derive(Clone, Debug)]
pub struct Failure {
    pub name: String,
    pub command: Command,
    pub verdict: Verdict,
    pub stderr: String,
    pub bytes: Vec<u8>,
    pub ext: String,
}

/// What a session saw.
#[derive(Debug, Default)]
pub struct Tally {
    pub mutants: u64,
    /// Ends by command and verdict.
    pub ends: BTreeMap<(Command, String), u64>,
    pub failures: Vec<Failure>,
    /// The largest peak resident memory of an accepted input (KiB), and
    /// which mutant and command it was.
    pub worst_accepted: Option<(u64, String, Command)>,
}

impl Tally {
    fn record(&mut self, name: &str, command: Command, o: &Outcome) {
        let key = match &o.verdict {
            Verdict::Exit(c) => format!("exit {c}"),
            v => format!("{v:?}"),
        };
        *self.ends.entry((command, key)).or_default() += 1;
        if o.verdict.accepted()
            && let Some(kib) = o.peak_kib
            && self.worst_accepted.as_ref().is_none_or(|w| kib > w.0)
        {
            self.worst_accepted = Some((kib, name.to_string(), command));
        }
    }

    /// Children of `command` that ended with `verdict` (e.g. "exit 0").
    pub fn count(&self, command: Command, verdict: &str) -> u64 {
        self.ends
            .get(&(command, verdict.to_string()))
            .copied()
            .unwrap_or(0)
    }

    /// A report of the session, one line per command and end.
    pub fn report(&self) -> String {
        let mut s = format!("mutants: {}\n", self.mutants);
        for ((command, verdict), n) in &self.ends {
            s += &format!("  {command:?} {verdict}: {n}\n");
        }
        if let Some((kib, name, command)) = &self.worst_accepted {
            s += &format!("peak memory of an accepted input: {kib} KiB ({command:?} of {name})\n");
        }
        s += &format!("failures: {}\n", self.failures.len());
        for f in &self.failures {
            s += &format!(
                "  {} {:?}: {:?}\n    {}\n",
                f.name,
                f.command,
                f.verdict,
                f.stderr.lines().take(6).collect::<Vec<_>>().join("\n    ")
            );
        }
        s
    }
}

/// The repository root.
fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The folder of failed inputs, replayed by the suite.
pub fn regressions() -> PathBuf {
    repo().join("tests/fuzz/regressions")
}

/// One input to feed: its name in reports, its kind and extension, its
/// bytes.
pub struct Input<'a> {
    pub name: &'a str,
    pub kind: Kind,
    pub ext: &'a str,
    pub bytes: &'a [u8],
}

/// Feeds `input` to voxpack in `dir` as the fuzzer does, recording every
/// child in `tally`; `may_run` says whether an accepted scene also gets
/// its short run. Returns the failures.
pub fn feed(
    config: &Config,
    input: &Input,
    dir: &Path,
    may_run: &dyn Fn() -> bool,
    tally: &Mutex<Tally>,
) -> Vec<Failure> {
    let Input {
        name,
        kind,
        ext,
        bytes,
    } = *input;
    let file = format!("mutant.{ext}");
    std::fs::write(dir.join(&file), bytes).expect("write the mutant");
    let bin = config.bin.as_str();
    let mut failures = Vec::new();
    let mut step = |command: Command, args: &[&str], limits: Limits| {
        let o = child::run(bin, args, dir, limits);
        tally.lock().unwrap().record(name, command, &o);
        if o.verdict.failed() {
            failures.push(Failure {
                name: name.to_string(),
                command,
                verdict: o.verdict.clone(),
                stderr: o.stderr.clone(),
                bytes: bytes.to_vec(),
                ext: ext.to_string(),
            });
        }
        o.verdict
    };
    match kind {
        Kind::Shape => {
            step(
                Command::Shape,
                &["shape", &file, "--png", "none"],
                config.quick,
            );
        }
        Kind::Scene => {
            let checked = step(Command::Check, &["check", &file], config.quick);
            if checked == Verdict::Exit(0) && may_run() {
                let steps = config.run_steps.to_string();
                let out = dir.join("out");
                let _ = std::fs::remove_dir_all(&out);
                #[rustfmt::skip]
                let args = [
                    "run", &file, "--out", "out", "--max-steps", &steps,
                    "--backing", "memory", "--threads", "2", "--quiet",
                ];
                step(Command::Run, &args, config.run);
                let _ = std::fs::remove_dir_all(&out);
            }
        }
    }
    failures
}

/// Runs a session: every mutant of `config`, on `config.jobs` children at
/// once, each job in its own work folder with the seeds' side files.
/// Failed inputs are written to [`regressions`].
pub fn fuzz(config: &Config) -> Tally {
    child::check_tools();
    let repo = repo();
    let seeds: Vec<Vec<u8>> = SEEDS
        .iter()
        .map(|s| std::fs::read(repo.join(s.path)).expect("a seed"))
        .collect();
    let tally = Mutex::new(Tally {
        mutants: config.mutants,
        ..Tally::default()
    });
    let next = AtomicU64::new(0);
    let runs = AtomicU64::new(0);
    let may_run = || runs.fetch_add(1, Ordering::Relaxed) < config.max_runs;
    std::thread::scope(|scope| {
        for _ in 0..config.jobs.max(1) {
            scope.spawn(|| {
                let work = tempfile::tempdir().expect("a work folder");
                seeds::lay_out_beside(&repo, work.path());
                loop {
                    let i = config.first + next.fetch_add(1, Ordering::Relaxed);
                    if i >= config.first + config.mutants {
                        break;
                    }
                    let k = (i % SEEDS.len() as u64) as usize;
                    let seed = &SEEDS[k];
                    let m = mutate::mutant(config.seed, i, &seeds[k], seed.binary);
                    let path = Path::new(seed.path);
                    let stem = path.file_stem().unwrap().to_string_lossy();
                    let ext = path.extension().unwrap().to_string_lossy();
                    let name = format!("{stem}-s{}-m{i}", config.seed);
                    let input = Input {
                        name: &name,
                        kind: seed.kind,
                        ext: &ext,
                        bytes: &m.bytes,
                    };
                    let failed = feed(config, &input, work.path(), &may_run, &tally);
                    for f in &failed {
                        keep(f);
                    }
                    tally.lock().unwrap().failures.extend(failed);
                }
            });
        }
    });
    let mut tally = tally.into_inner().unwrap();
    tally.failures.sort_by(|a, b| a.name.cmp(&b.name));
    tally
}

/// Writes a failed input to the regression folder (once per input).
fn keep(f: &Failure) {
    let dir = regressions();
    std::fs::create_dir_all(&dir).expect("the regression folder");
    let path = dir.join(format!("{}.{}", f.name, f.ext));
    if !path.exists() {
        std::fs::write(&path, &f.bytes).expect("write a regression input");
    }
}

/// Replays every input of the regression folder as the fuzzer fed it
/// (scenes get their short run whenever check accepts them); returns the
/// tally.
pub fn replay(config: &Config) -> Tally {
    child::check_tools();
    let mut inputs: Vec<PathBuf> = std::fs::read_dir(regressions())
        .map(|d| d.map(|e| e.unwrap().path()).collect())
        .unwrap_or_default();
    inputs.retain(|p| seeds::kind_of(p).is_some());
    inputs.sort();
    let tally = Mutex::new(Tally {
        mutants: inputs.len() as u64,
        ..Tally::default()
    });
    let work = tempfile::tempdir().expect("a work folder");
    seeds::lay_out_beside(&repo(), work.path());
    for p in &inputs {
        let bytes = std::fs::read(p).expect("a regression input");
        let name = p.file_name().unwrap().to_string_lossy();
        let ext = p.extension().unwrap().to_string_lossy();
        let input = Input {
            name: &name,
            kind: seeds::kind_of(p).unwrap(),
            ext: &ext,
            bytes: &bytes,
        };
        let failed = feed(config, &input, work.path(), &|| true, &tally);
        tally.lock().unwrap().failures.extend(failed);
    }
    tally.into_inner().unwrap()
}
