//! `voxpack run SCENE --out DIR`: pack a scene with a progress bar,
//! checkpointing into DIR, and write the results.

use super::common::{checkpoint_spec, default_threads, one_line, pick_threads, threads_arg};
use super::drive::{Reporting, drive_and_report, install_interrupt};
use super::{BackingArg, RunArgs};
use voxpack::plan::BackingChoice;
use voxpack::run::start::{self, Overrides, RunOptions};
use voxpack::{Error, Scene};

pub fn run(args: RunArgs) -> anyhow::Result<()> {
    run_scene(args).map_err(one_line)
}

fn run_scene(args: RunArgs) -> anyhow::Result<()> {
    let how = Reporting::from_args(&args.report)?;
    let interrupt = install_interrupt()?;
    let scene = Scene::load(&args.scene)?;
    let overrides = Overrides {
        seed: args.seed,
        max_steps: args.max_steps,
        checkpoint: checkpoint_spec(&scene.checkpoint, &args.checkpoints)?,
    };
    let setup = start::configure(scene, &overrides)?;
    let threads = threads_arg(args.threads)?;
    if args.slabs == Some(0) {
        return Err(Error::option("--slabs", "0; at least 1").into());
    }
    let opts = RunOptions {
        out: args.out,
        backing: match args.backing {
            BackingArg::Auto => BackingChoice::Auto,
            BackingArg::Memory => BackingChoice::Memory,
            BackingArg::Mmap => BackingChoice::Mmap,
        },
        mmap_above: args.mmap_above_mib.saturating_mul(1 << 20),
        // Without --threads, all cores until the engine's slabs are known.
        threads: threads.unwrap_or_else(default_threads),
        slab_limit: args.slabs,
        cache_bytes: args.sprite_cache_mib.saturating_mul(1 << 20),
    };
    #[cfg(feature = "mpi")]
    if voxpack::distributed::running() {
        voxpack::distributed::check(&setup)?;
    }
    // Under MPI, rank 0's whole box is the mapped box.bits, which every
    // rank writes its layers into (docs/distributed.md).
    #[cfg(feature = "mpi")]
    let opts = RunOptions {
        backing: if voxpack::distributed::running() {
            BackingChoice::Mmap
        } else {
            opts.backing
        },
        ..opts
    };
    let mut session = start::begin(setup, &opts, &mut |w| eprintln!("warning: {w}"))?;
    // A mapped box whose blocks the file system could not reserve.
    for w in voxpack::fsio::reserve::take_notes() {
        eprintln!("warning: {w}");
    }
    session.set_figures(args.report.figures.into());
    session.set_box_every(args.checkpoints.box_every);
    let reason = pick_threads(&mut session, threads, how.talks())?;
    drive_and_report(session, &interrupt, how, "run", reason)
}
