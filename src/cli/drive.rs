//! The terminal side of a session that `voxpack run` and `voxpack resume`
//! share: the Ctrl-C handler, the progress ([`super::progress`]) fed by the
//! session loop, and how the loop's end is reported: lines, one JSON
//! document (`--json`), or nothing (`--quiet`), and the exit code.

use super::ReportArgs;
use super::common::shell_word;
use super::exit::{EXIT_BOX_FULL, EXIT_INTERRUPTED};
use super::progress::{Reporter, Show};
use anyhow::Context;
use serde::Serialize;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;
use voxpack::human::human_bytes;
use voxpack::output::Fractions;
use voxpack::run::{Interrupt, Outcome, Session, drive};

/// Installs the handler of Ctrl-C (SIGINT), SIGTERM and SIGHUP (once per
/// process). The first asks the session to finish its step, write a
/// checkpoint and stop; the second stops at once (the last complete
/// checkpoint still counts).
pub fn install_interrupt() -> anyhow::Result<Interrupt> {
    let interrupt = Interrupt::new();
    let flag = interrupt.clone();
    let count = AtomicUsize::new(0);
    ctrlc::set_handler(move || {
        if count.fetch_add(1, Ordering::SeqCst) == 0 {
            flag.request();
            eprintln!("\ninterrupted: finishing the step and writing a checkpoint (interrupt again to stop at once)");
        } else {
            eprintln!("\ninterrupted again: stopping now; the last complete checkpoint is kept");
            std::process::exit(EXIT_INTERRUPTED);
        }
    })
    .context("installing the Ctrl-C handler")?;
    Ok(interrupt)
}

/// How a run or resume reports, from its flags.
#[derive(Debug, Clone, Copy)]
pub struct Reporting {
    pub quiet: bool,
    pub json: bool,
    pub show: Show,
}

impl Reporting {
    /// The flags checked: `--log-every` a positive number of seconds.
    pub fn from_args(args: &ReportArgs) -> voxpack::Result<Reporting> {
        let every = args.log_every;
        if !(every > 0.0 && every <= 1e9) {
            return Err(voxpack::Error::option(
                "--log-every",
                format!("{every}; give seconds, more than 0 and at most 1e9"),
            ));
        }
        let show = if args.quiet || args.json {
            Show::Nothing
        } else {
            Show::for_stderr(Duration::from_secs_f64(every))
        };
        Ok(Reporting {
            quiet: args.quiet,
            json: args.json,
            show,
        })
    }

    /// Whether lines for a reader go out (neither `--quiet` nor `--json`).
    pub fn talks(&self) -> bool {
        !self.quiet && !self.json
    }
}

/// What `--json` prints when a run or resume ends.
#[derive(Serialize)]
struct RunReport<'a> {
    command: &'a str,
    dir: String,
    /// `finished`, `box_full` or `interrupted`.
    outcome: &'static str,
    /// The stop rule's kind and words; absent when interrupted.
    stop: Option<StopJson>,
    step: u64,
    particles_inserted: u64,
    particles_total: u64,
    wall_seconds: f64,
    threads: usize,
    threads_reason: Option<String>,
    trial_moves_per_second: f64,
    serialised_fraction: f64,
    /// The packing fractions of `summary.json`; absent when interrupted.
    fractions: Option<Fractions>,
    box_bytes: u64,
    backing: &'static str,
    checkpoints_this_session: usize,
    checkpoint_mean_seconds: Option<f64>,
    checkpoint_max_seconds: Option<f64>,
    /// Seconds of each checkpoint of this session, in order.
    checkpoint_seconds: Vec<f64>,
    exit_code: i32,
}

#[derive(Serialize)]
struct StopJson {
    kind: &'static str,
    reason: String,
}

/// Drives `session` with its progress shown as `how` says and reports how
/// it ended; an interrupted run exits with [`EXIT_INTERRUPTED`], one that
/// stopped with a full box (its results written) with [`EXIT_BOX_FULL`].
/// `command` names the command in the JSON report and `threads_reason`
/// says why the thread count was chosen, when it was.
pub fn drive_and_report(
    mut session: Session,
    interrupt: &Interrupt,
    how: Reporting,
    command: &str,
    threads_reason: Option<String>,
) -> anyhow::Result<()> {
    let mut reporter = Reporter::new(how.show, &session);
    let outcome = session_loop(&mut session, interrupt, &mut reporter)?;
    let s = &session;
    let e = s.engine();
    let moves = e.moves();
    let (stop, wall, fractions) = match outcome {
        Outcome::Interrupted { .. } => (None, s.wall(), None),
        Outcome::Finished {
            stop,
            wall,
            fractions,
        } => (Some(stop), wall, Some(fractions)),
    };
    let box_full = matches!(stop, Some(voxpack::StopReason::BoxFull { .. }));
    let code = match (stop, box_full) {
        (None, _) => EXIT_INTERRUPTED,
        (_, true) => EXIT_BOX_FULL,
        _ => 0,
    };
    let costs = s.checkpoint_seconds();
    let serialised = moves.serial as f64 / moves.trials.max(1) as f64;
    if how.json {
        let report = RunReport {
            command,
            dir: s.dir().display().to_string(),
            outcome: match (stop, box_full) {
                (None, _) => "interrupted",
                (_, true) => "box_full",
                _ => "finished",
            },
            stop: stop.map(|r| StopJson {
                kind: r.kind(),
                reason: r.to_string(),
            }),
            step: e.step(),
            particles_inserted: e.particles().len() as u64,
            particles_total: e.setup().total_particles(),
            wall_seconds: wall,
            threads: s.threads(),
            threads_reason,
            trial_moves_per_second: moves.trials as f64 / wall.max(1e-9),
            serialised_fraction: serialised,
            fractions,
            box_bytes: e.grid().dims().bytes(),
            backing: s.backing_name(),
            checkpoints_this_session: costs.len(),
            checkpoint_mean_seconds: (!costs.is_empty())
                .then(|| costs.iter().sum::<f64>() / costs.len() as f64),
            checkpoint_max_seconds: costs.iter().cloned().reduce(f64::max),
            checkpoint_seconds: costs.to_vec(),
            exit_code: code,
        };
        super::json::print(&report)?;
    } else if let (Some(stop), Some(f)) = (stop, fractions) {
        let d = e.grid().dims();
        if let Some(note) = voxpack::output::heightmap::skipped_note(d.nx, d.ny, d.nz) {
            eprintln!("note: {note}");
        }
        if how.talks() {
            say!("{}", cost_line(s));
            for line in voxpack::output::sizes::report_lines(e) {
                say!("{line}");
            }
            // Last, so that a log's last line has the result.
            say!(
                "packed {} of {} particles in {} steps ({}) in {:.1} s on {} thread(s), {:.0} trial moves/s ({:.2} % serialised), box {} ({}); {}; results in {}",
                e.particles().len(),
                e.setup().total_particles(),
                e.step(),
                stop,
                wall,
                s.threads(),
                moves.trials as f64 / wall.max(1e-9),
                100.0 * serialised,
                human_bytes(e.grid().dims().bytes()),
                s.backing_name(),
                fractions_text(&f),
                s.dir().display()
            );
        }
        if box_full {
            eprintln!(
                "box full: not every particle is in (exit code {EXIT_BOX_FULL}); the results are written"
            );
        }
    } else {
        eprintln!(
            "stopped at step {}: checkpoint written in {:.3} s; go on with:\n  voxpack resume {}",
            e.step(),
            costs.last().copied().unwrap_or(0.0),
            shell_word(s.dir())
        );
        if how.talks() {
            eprintln!("{}", cost_line(s));
        }
    }
    if code != 0 {
        // The folder's lock goes with the session.
        drop(session);
        #[cfg(feature = "mpi")]
        voxpack::distributed::finish();
        std::process::exit(code);
    }
    Ok(())
}

/// The session's loop: [`drive`], or the distributed one on the ranks of
/// an MPI job (`--features mpi`).
fn session_loop(
    session: &mut Session,
    interrupt: &Interrupt,
    progress: &mut dyn voxpack::run::Progress,
) -> voxpack::Result<Outcome> {
    #[cfg(feature = "mpi")]
    if voxpack::distributed::running() {
        return voxpack::distributed::drive(session, interrupt, progress);
    }
    drive(session, interrupt, progress)
}

/// The packing fractions in words, the bulk's first.
fn fractions_text(f: &Fractions) -> String {
    let bulk = match f.bulk_fraction {
        Some(b) => format!("bulk packing fraction {b:.4}"),
        None => "no bulk region (the bed is thinner than twice the margin)".to_string(),
    };
    format!(
        "{bulk} (bed {:.4}, box {:.4})",
        f.bed_fraction, f.box_fraction
    )
}

/// Mean and largest seconds per checkpoint, in words.
fn cost_line(s: &Session) -> String {
    let costs = s.checkpoint_seconds();
    if costs.is_empty() {
        return "no checkpoint written this session".into();
    }
    let mean = costs.iter().sum::<f64>() / costs.len() as f64;
    let max = costs.iter().cloned().fold(0.0, f64::max);
    format!(
        "{} checkpoint(s) this session, {:.3} s each on average (max {:.3} s; box {}, {} backing)",
        costs.len(),
        mean,
        max,
        human_bytes(s.engine().grid().dims().bytes()),
        s.backing_name()
    )
}
