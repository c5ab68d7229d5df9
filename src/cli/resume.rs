//! `voxpack resume DIR`: go on with a run from the last complete checkpoint
//! in its folder, on any number of threads, to the same result bit for bit
//! as if it had never stopped; or, with `--steps N` / `--until N`, extend a
//! run (finished or not) to more steps.

use super::ResumeArgs;
use super::run::{
    Interrupt, Session, checkpoint_spec, drive, has_results, one_line, shell_word, threads_arg,
};
use anyhow::bail;
use voxpack::checkpoint::{self, RunMeta, Schedule};
use voxpack::fsio::lock::DirLock;
use voxpack::{Error, StopReason};

pub fn resume(args: ResumeArgs) -> anyhow::Result<()> {
    resume_run(args).map_err(one_line)
}

fn resume_run(args: ResumeArgs) -> anyhow::Result<()> {
    let interrupt = Interrupt::install()?;
    let threads = threads_arg(args.threads)?;
    if args.steps == Some(0) {
        bail!("--steps 0: give at least 1");
    }
    let dir = &args.dir;
    if !dir.is_dir() {
        return Err(Error::Output {
            path: dir.clone(),
            message: "is not a folder (give the --out folder of a `voxpack run`)".into(),
        }
        .into());
    }
    let lock = DirLock::exclusive(dir)?;
    let resumed = checkpoint::open_run(dir, &lock)?;
    for note in &resumed.notes {
        eprintln!("note: {note}");
    }
    let state = resumed.state;
    let mut engine = resumed.engine;
    engine.set_threads(threads)?;
    engine.set_slab_limit(state.slab_limit);
    let spec = checkpoint_spec(&engine.scene().checkpoint, &args.checkpoints)?;
    let step = engine.step();

    let target = match (args.steps, args.until) {
        (Some(n), _) => Some(step.saturating_add(n)),
        (None, Some(n)) => Some(n),
        (None, None) => None,
    };
    let mut settle_rule = state.settle_rule;
    let extended = target.is_some();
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
        engine.extend_to(target, true);
        settle_rule = false;
    } else if let Some(stop) = engine.stop_reason()
        && has_results(dir)
    {
        say!(
            "{}: the run finished at step {step} ({stop}); nothing to do, its results are in the folder. \
             To go on, add --steps N or --until N.",
            dir.display()
        );
        return Ok(());
    }
    // A finished run stopped before its results were written goes on to
    // write them (no step is done).

    let meta = RunMeta {
        settle_rule,
        slab_limit: state.slab_limit,
        scene_file: state.scene_file.clone(),
        shape_files: state.shape_files.clone(),
        wall_seconds: state.wall_seconds,
        checkpoints: state.checkpoints,
    };
    let limit = engine.max_steps();
    if engine.stop_reason().is_none() && !args.quiet {
        eprintln!(
            "resuming {} at step {step} ({} of {} particles in) on {threads} thread(s), to at most step {limit}{}",
            shell_word(dir),
            engine.particles().len(),
            engine.setup().total_particles(),
            if settle_rule { " or until settled" } else { "" }
        );
    }
    let schedule = Schedule::new(spec.every_steps, spec.every_seconds);
    let mut session = Session::new(
        dir.clone(),
        engine,
        meta,
        schedule,
        threads,
        args.quiet,
        Some(step),
    );
    if extended {
        // Record the new limit at once, so that a later resume goes on to it.
        session.checkpoint()?;
    }
    drive(session, &interrupt)
}
