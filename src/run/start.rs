//! A new run from a loaded scene: the one place where the scene is
//! configured for a run and turned into its [`Setup`], its [`Plan`] made,
//! its base stored and its [`Engine`] built, in two steps so that a caller
//! can check its own settings between them:
//!
//! 1. [`configure`]: the overrides applied, the [`Setup`] built (every
//!    value checked);
//! 2. [`begin`]: the plan, the folder created and locked, the scene copy,
//!    the engine, and the first checkpoint: a [`Session`] ready to
//!    [`drive`](super::drive).
//!
//! The benchmark's scenes and engines are made here too
//! ([`configure_bench`], [`in_memory`]).

use super::folder::RunFolder;
use super::session::Session;
use crate::checkpoint::{self, RunMeta, Schedule};
use crate::engine::Engine;
use crate::error::{Error, Result, Setting};
use crate::grid::Grid;
use crate::plan::{BackingChoice, Plan};
use crate::scene::{CheckpointSpec, Scene, Setup};
use std::path::PathBuf;

/// What a run changes in its scene.
#[derive(Debug, Clone)]
pub struct Overrides {
    /// Replaces the scene's seed.
    pub seed: Option<u64>,
    /// Replaces the scene's `stop.max_steps`.
    pub max_steps: Option<u64>,
    /// The checkpoint intervals of the run (already checked).
    pub checkpoint: CheckpointSpec,
}

/// How a new run lives on this machine; none of it changes the packing
/// except `slab_limit`.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// The run folder: created if missing, refused if it holds a run.
    pub out: PathBuf,
    /// Where the box words live.
    pub backing: BackingChoice,
    /// Under [`BackingChoice::Auto`], boxes larger than this many bytes are
    /// mapped.
    pub mmap_above: u64,
    /// Worker threads of the sweep, at least 1.
    pub threads: usize,
    /// Most slabs per phase (at least 1; `None`: chosen from the state).
    pub slab_limit: Option<usize>,
    /// Memory budget of the cache of turned sprites, in bytes.
    pub cache_bytes: usize,
}

/// Applies `overrides` to `scene` and builds its setup.
pub fn configure(mut scene: Scene, overrides: &Overrides) -> Result<Setup> {
    if let Some(seed) = overrides.seed {
        scene.seed = seed;
    }
    if let Some(max) = overrides.max_steps {
        scene.stop.max_steps = max;
    }
    scene.checkpoint = overrides.checkpoint.clone();
    Setup::new(scene)
}

/// Applies the benchmark's `max_steps` to `scene` and builds its setup.
pub fn configure_bench(mut scene: Scene, max_steps: Option<u64>) -> Result<Setup> {
    if let Some(max) = max_steps {
        scene.stop.max_steps = max;
    }
    Setup::new(scene)
}

/// An engine of `setup` with its box in memory, not tied to a folder (the
/// benchmark's packings).
pub fn in_memory(setup: &Setup) -> Result<Engine> {
    Engine::in_memory(setup.clone())
}

/// Starts the run of `setup` in `opts.out`: plans it
/// (passing each of the scene's warnings to `warn`), creates and locks the
/// folder (refusing a used one, and one whose disk cannot hold the box and
/// its checkpoints, before anything is created), stores the base and the
/// scene copy, builds the engine and writes the first checkpoint, so that
/// a run killed at any later instant can be resumed.
pub fn begin(mut setup: Setup, opts: &RunOptions, warn: &mut dyn FnMut(&str)) -> Result<Session> {
    if opts.threads == 0 {
        return Err(Error::setting(Setting::Threads, "0; at least 1"));
    }
    if opts.slab_limit == Some(0) {
        return Err(Error::setting(Setting::Slabs, "0; at least 1"));
    }
    let plan = Plan::new(&setup);
    for w in setup.warnings() {
        warn(w);
    }
    RunFolder::refuse_used(&opts.out)?;
    let backing = plan.backing(opts.backing, opts.mmap_above, &opts.out);
    let folder = RunFolder::create(&opts.out, &plan, &backing)?;
    // The base surface goes into the folder too, so it resumes on its own.
    setup.store_base(folder.path())?;
    let scene_file = folder.write_scene(setup.scene())?;

    let shape_files = checkpoint::shape_sums(setup.scene())?;
    let grid = Grid::new(plan.dims, &backing, Some(folder.lock()))?;
    let checkpoints = &setup.scene().checkpoint;
    let schedule = Schedule::new(checkpoints.every_steps, checkpoints.every_seconds);
    let mut engine = Engine::new(setup, grid)?;
    engine.set_threads(opts.threads)?;
    engine.set_slab_limit(opts.slab_limit);
    engine.set_cache_budget(opts.cache_bytes)?;
    let meta = RunMeta {
        settle_rule: true,
        slab_limit: opts.slab_limit,
        scene_file,
        shape_files,
        wall_seconds: 0.0,
        checkpoints: 0,
        builds: Vec::new(),
        last_box: None,
        box_patchable: true,
    };
    let mut session = Session::new(folder, engine, meta, schedule, opts.threads, None);
    // The folder is a checkpoint from the start.
    session.checkpoint()?;
    Ok(session)
}
