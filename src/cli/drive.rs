//! The terminal side of a session that `voxpack run` and `voxpack resume`
//! share: the Ctrl-C handler, the progress bar fed by the session loop,
//! and the lines printed when the loop ends.

use super::common::shell_word;
use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};
use voxpack::human::human_bytes;
use voxpack::run::{Interrupt, Outcome, Progress, Session, drive};

/// Exit code of a run stopped by Ctrl-C (SIGINT) or SIGTERM after its
/// checkpoint: 128 + SIGINT, as shells report an interrupted command.
pub const EXIT_INTERRUPTED: i32 = 130;

/// Exit code of a run that stopped because the box was full, before all
/// its particles were in: its results are written, but it did not do what
/// the scene asked.
pub const EXIT_BOX_FULL: i32 = 3;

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

/// Drives `session` with a progress bar (none when `quiet`) and prints how
/// it ended; an interrupted run exits with [`EXIT_INTERRUPTED`], one that
/// stopped with a full box (its results written) with [`EXIT_BOX_FULL`].
pub fn drive_and_report(
    mut session: Session,
    interrupt: &Interrupt,
    quiet: bool,
) -> anyhow::Result<()> {
    let total = session.engine().setup().total_particles();
    let mut bar = Bar::new(quiet, total, &session);
    let outcome = drive(&mut session, interrupt, &mut bar)?;
    let s = &session;
    let (stop, wall) = match outcome {
        Outcome::Interrupted { step } => {
            eprintln!(
                "stopped at step {step}: checkpoint written in {:.3} s; go on with:\n  voxpack resume {}",
                s.checkpoint_seconds().last().copied().unwrap_or(0.0),
                shell_word(s.dir())
            );
            eprintln!("{}", cost_line(s));
            // The session, and with it the folder's lock, is held to the end.
            std::process::exit(EXIT_INTERRUPTED);
        }
        Outcome::Finished { stop, wall } => (stop, wall),
    };
    let e = s.engine();
    let moves = e.moves();
    say!(
        "packed {} of {} particles in {} steps ({}) in {:.1} s on {} thread(s), {:.0} trial moves/s ({:.2} % serialised), box {} ({}); results in {}",
        e.particles().len(),
        total,
        e.step(),
        stop,
        wall,
        s.threads(),
        moves.trials as f64 / wall.max(1e-9),
        100.0 * moves.serial as f64 / moves.trials.max(1) as f64,
        human_bytes(e.grid().dims().bytes()),
        s.backing_name(),
        s.dir().display()
    );
    say!("{}", cost_line(s));
    for line in voxpack::output::sizes::report_lines(e) {
        say!("{line}");
    }
    if let voxpack::StopReason::BoxFull { .. } = stop {
        eprintln!(
            "box full: not every particle is in (exit code {EXIT_BOX_FULL}); the results are written"
        );
        // The folder's lock goes with the session.
        drop(session);
        std::process::exit(EXIT_BOX_FULL);
    }
    Ok(())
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

/// The progress bar: particles in, the step, the packing fraction and the
/// last checkpoint.
struct Bar {
    bar: ProgressBar,
    last_draw: Instant,
    draw_every: Duration,
    footprint: f64,
}

impl Bar {
    fn new(quiet: bool, total: u64, session: &Session) -> Bar {
        let bar = if quiet {
            ProgressBar::hidden()
        } else {
            let bar = ProgressBar::new(total);
            let style = ProgressStyle::with_template(
                "{elapsed_precise} [{bar:30}] {pos}/{len} particles in  {msg}",
            )
            .expect("the template is valid")
            .progress_chars("=> ");
            bar.set_style(style);
            bar
        };
        let dims = session.engine().grid().dims();
        Bar {
            bar,
            last_draw: Instant::now(),
            draw_every: Duration::from_millis(200),
            footprint: dims.nx as f64 * dims.ny as f64,
        }
    }
}

impl Progress for Bar {
    fn stepped(&mut self, s: &Session) {
        // The bar's figures read the whole table: skipped when no one sees
        // them, and drawn at most once per 50 times what they cost, so that
        // a million particles do not hold up the step.
        if self.bar.is_hidden() || self.last_draw.elapsed() < self.draw_every {
            return;
        }
        let t = Instant::now();
        let e = s.engine();
        let inserted = e.particles().len() as u64;
        let solid: u64 = e.particles().iter().map(|p| e.sprite(p).voxels).sum();
        // A uniform bed of height H has its mean centroid at H / 2.
        let phi = solid as f64 / (self.footprint * 2.0 * e.mean_height()).max(1.0);
        self.bar.set_position(inserted);
        let saved = s.saved_step().map_or("-".to_string(), |k| k.to_string());
        self.bar.set_message(format!(
            "step {}  phi~{phi:.3}  checkpoint@{saved}",
            e.step()
        ));
        self.draw_every = (t.elapsed() * 50).max(Duration::from_millis(200));
        self.last_draw = Instant::now();
    }

    fn ended(&mut self) {
        self.bar.finish_and_clear();
    }
}
