//! `voxpack resume DIR`: go on with a run from the last complete checkpoint
//! in its folder, on any number of threads, to the same result bit for bit
//! as if it had never stopped; or, with `--steps N` / `--until N`, extend a
//! run (finished or not) to more steps.

use super::ResumeArgs;
use super::common::{checkpoint_spec, one_line, pick_threads, shell_word, threads_arg};
use super::drive::{Reporting, drive_and_report, install_interrupt};
use anyhow::bail;
use voxpack::StopReason;
use voxpack::run::{RunFolder, Session};

pub fn resume(args: ResumeArgs) -> anyhow::Result<()> {
    resume_run(args).map_err(one_line)
}

fn resume_run(args: ResumeArgs) -> anyhow::Result<()> {
    let how = Reporting::from_args(&args.report)?;
    let interrupt = install_interrupt()?;
    let given = threads_arg(args.threads)?;
    // Without --threads, one until the engine's slabs are known.
    let threads = given.unwrap_or(1);
    if args.steps == Some(0) {
        bail!("--steps 0: give at least 1");
    }
    let dir = &args.dir;
    let folder = RunFolder::open(dir)?;
    let resumed = folder.load()?;
    // Printed under --quiet too: they say what was done to the folder's
    // files, and what its result may differ by.
    for note in &resumed.notes {
        eprintln!("note: {note}");
    }
    for w in voxpack::fsio::reserve::take_notes() {
        eprintln!("warning: {w}");
    }
    if let Some(w) = voxpack::provenance::resume_warning(&resumed.state.builds) {
        eprintln!("warning: {}: {w}", dir.display());
    }
    let (state, mut engine) = (resumed.state, resumed.engine);
    engine.set_threads(threads)?;
    engine.set_slab_limit(state.slab_limit);
    let spec = checkpoint_spec(&engine.scene().checkpoint, &args.checkpoints)?;
    let step = engine.step();
    let target = match (args.steps, args.until) {
        (Some(n), _) => Some(step.saturating_add(n)),
        (None, Some(n)) => Some(n),
        (None, None) => None,
    };
    if let Some(target) = target {
        if target <= step {
            bail!("--until {target}: the run is already at step {step}; give a later step");
        }
        if let Some(StopReason::BoxFull { placed, total }) = engine.stop_reason() {
            bail!(
                "{}: the run stopped because the box was full ({placed} of {total} particles placed); \
                 more steps would place none, so it cannot be extended",
                dir.display()
            );
        }
    } else if let Some(stop) = engine.stop_reason()
        && folder.has_results()
    {
        if how.json {
            return super::json::print(&serde_json::json!({
                "command": "resume",
                "dir": dir.display().to_string(),
                "outcome": "already_finished",
                "stop": {"kind": stop.kind(), "reason": stop.to_string()},
                "step": step,
                "exit_code": 0,
            }));
        }
        if how.talks() {
            say!(
                "{}: the run finished at step {step} ({stop}); nothing to do, its results are in the folder. \
                 To go on, add --steps N or --until N.",
                dir.display()
            );
        }
        return Ok(());
    }
    // A finished run stopped before its results were written goes on to
    // write them (no step is done).
    let mut session = Session::resume(folder, engine, &state, threads, &spec, target);
    session.set_figures(args.report.figures.into());
    session.set_box_every(args.checkpoints.box_every);
    let talk = how.talks() && session.engine().stop_reason().is_none();
    let reason = pick_threads(&mut session, given, talk)?;
    let threads = session.threads();
    let e = session.engine();
    if e.stop_reason().is_none() && how.talks() {
        eprintln!(
            "resuming {} at step {step} ({} of {} particles in) on {threads} thread(s), to at most step {}{}",
            shell_word(dir),
            e.particles().len(),
            e.setup().total_particles(),
            e.max_steps(),
            if session.settle_rule() {
                " or until settled"
            } else {
                ""
            }
        );
    }
    if target.is_some() {
        // Record the new limit at once, so that a later resume goes on to
        // it (the table and state: the box is the checkpoint's).
        session.checkpoint_with(voxpack::checkpoint::BoxWrite::TableOnly)?;
    }
    drive_and_report(session, &interrupt, how, "resume", reason)
}
