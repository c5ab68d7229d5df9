//! A run being stepped in this process, and [`drive`], the loop that a new
//! run and a resumed one share: steps, checkpoints when due, a stop on
//! request ([`Interrupt`]), the final checkpoint and the results.
//!
//! The loop prints nothing: the caller sees it through a [`Progress`] and
//! the [`Outcome`] it returns.

use super::folder::RunFolder;
use crate::checkpoint::{self, BoxWrite, RunMeta, RunState, Schedule};
use crate::engine::{Engine, StopReason};
use crate::error::{Error, Result};
use crate::output::chart::Formats;
use crate::output::{Fractions, RunInfo, write_results};
use crate::scene::CheckpointSpec;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// A request to stop a session: set from anywhere (a signal handler, another
/// thread), seen by [`drive`] after the step it is in. Clones share the
/// flag.
#[derive(Debug, Clone, Default)]
pub struct Interrupt {
    flag: Arc<AtomicBool>,
}

impl Interrupt {
    /// A flag not yet set.
    pub fn new() -> Interrupt {
        Interrupt::default()
    }

    /// Asks the session to finish its step, write a checkpoint and stop.
    pub fn request(&self) {
        self.flag.store(true, Ordering::SeqCst);
    }

    /// Whether a stop was asked for.
    pub fn requested(&self) -> bool {
        self.flag.load(Ordering::SeqCst)
    }
}

/// What a caller of [`drive`] sees of the loop while it runs. Every method
/// does nothing by default.
pub trait Progress {
    /// After each step, once any checkpoint due at it is written.
    fn stepped(&mut self, _session: &Session) {}
    /// The stepping is over (the run stopped or was interrupted); called
    /// before the last checkpoint is written.
    fn ended(&mut self, _session: &Session) {}
}

/// A [`Progress`] that shows nothing.
impl Progress for () {}

/// How [`drive`] ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Outcome {
    /// The run reached its stop rule; the final checkpoint and the results
    /// are written. `wall` is the run's wall-clock seconds over all its
    /// sessions, up to the results; `fractions` those of its summary.
    Finished {
        stop: StopReason,
        wall: f64,
        fractions: Fractions,
    },
    /// An [`Interrupt`] stopped it after `step`, whose checkpoint is
    /// written.
    Interrupted { step: u64 },
}

/// A run being stepped in this process: the engine, its folder (locked)
/// and what its checkpoints need.
pub struct Session {
    folder: RunFolder,
    engine: Engine,
    meta: RunMeta,
    schedule: Schedule,
    threads: usize,
    /// Step of the last checkpoint written or read.
    saved_step: Option<u64>,
    /// Seconds each checkpoint of this session took.
    costs: Vec<f64>,
    start: Instant,
    /// Wall-clock seconds of earlier sessions.
    wall_before: f64,
    /// The formats of the results' pictures.
    figures: Formats,
    /// Every how many-th checkpoint due by the schedule writes the box
    /// (0: none; the box is written at the end, at an interrupt, and at
    /// the folder's first checkpoint whatever this says).
    box_every: u64,
    /// Checkpoints due by the schedule in this session so far.
    scheduled: u64,
}

/// The default of [`Session::set_box_every`]: checkpoints due by the
/// schedule hold the table and state only. Opening the folder re-draws the
/// box from the table in O(particle voxels), so a periodic box buys no
/// safety, and writing it costs what changed in it: half the box of a
/// settled bed that rattles (docs/design.md §5).
pub const DEFAULT_BOX_EVERY: u64 = 0;

impl Session {
    /// A session of `engine` in `folder` on `threads` threads;
    /// `saved_step` is the step of the checkpoint it was resumed from.
    pub fn new(
        folder: RunFolder,
        engine: Engine,
        meta: RunMeta,
        schedule: Schedule,
        threads: usize,
        saved_step: Option<u64>,
    ) -> Session {
        let wall_before = meta.wall_seconds;
        Session {
            folder,
            engine,
            meta,
            schedule,
            threads,
            saved_step,
            costs: Vec::new(),
            start: Instant::now(),
            wall_before,
            figures: Formats::default(),
            box_every: DEFAULT_BOX_EVERY,
            scheduled: 0,
        }
    }

    /// A session going on with the run in `folder`, opened as `engine` at
    /// the checkpoint `state`, on `threads` threads (already set on the
    /// engine), writing checkpoints at the intervals of `spec`. With
    /// `target`, the run is extended (or ended) at that step and the
    /// settled rule is off; the caller then writes a checkpoint at once,
    /// so that a later resume goes on to it.
    pub fn resume(
        folder: RunFolder,
        mut engine: Engine,
        state: &RunState,
        threads: usize,
        spec: &CheckpointSpec,
        target: Option<u64>,
    ) -> Session {
        let step = engine.step();
        let mut settle_rule = state.settle_rule;
        if let Some(target) = target {
            engine.extend_to(target, true);
            settle_rule = false;
        }
        let meta = RunMeta {
            settle_rule,
            slab_limit: state.slab_limit,
            scene_file: state.scene_file.clone(),
            shape_files: state.shape_files.clone(),
            wall_seconds: state.wall_seconds,
            checkpoints: state.checkpoints,
            builds: state.builds.clone(),
            last_box: Some((
                state.box_file.clone(),
                state.box_step.unwrap_or(state.engine.step),
            )),
            // Opening the folder re-drew the box (`checkpoint/load.rs`):
            // box.bits is not known to hold what the engine's sums saw.
            box_patchable: false,
        };
        let schedule = Schedule::new(spec.every_steps, spec.every_seconds);
        Session::new(folder, engine, meta, schedule, threads, Some(step))
    }

    /// The engine.
    pub fn engine(&self) -> &Engine {
        &self.engine
    }

    /// The engine, for a driver other than [`drive`] (the distributed one,
    /// `src/distributed/`).
    #[cfg(feature = "mpi")]
    pub(crate) fn engine_mut(&mut self) -> &mut Engine {
        &mut self.engine
    }

    /// Puts `engine` in the session's place and returns the one it held
    /// (the distributed driver writes checkpoints of a whole-box copy).
    #[cfg(feature = "mpi")]
    pub(crate) fn swap_engine(&mut self, engine: Engine) -> Engine {
        std::mem::replace(&mut self.engine, engine)
    }

    /// Whether a checkpoint is due after `step` (by steps or seconds).
    #[cfg(feature = "mpi")]
    pub(crate) fn checkpoint_due(&self, step: u64) -> bool {
        self.schedule.due(step)
    }

    /// The run folder, locked.
    #[cfg(feature = "mpi")]
    pub(crate) fn folder(&self) -> &RunFolder {
        &self.folder
    }

    /// The run folder.
    pub fn dir(&self) -> &Path {
        self.folder.path()
    }

    /// Threads the sweep runs on.
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// Runs the sweep on `threads` threads from the next step (the result
    /// does not depend on it).
    pub fn set_threads(&mut self, threads: usize) -> Result<()> {
        self.engine.set_threads(threads)?;
        self.threads = threads;
        Ok(())
    }

    /// Makes every `k`-th checkpoint due by the schedule write the box too
    /// (0: none of them); see [`DEFAULT_BOX_EVERY`].
    pub fn set_box_every(&mut self, k: u64) {
        self.box_every = k;
    }

    /// Writes the results' pictures in `figures`.
    pub fn set_figures(&mut self, figures: Formats) {
        self.figures = figures;
    }

    /// The formats the results' pictures are written in.
    pub fn figures(&self) -> Formats {
        self.figures
    }

    /// Whether the settled rule can stop the run.
    pub fn settle_rule(&self) -> bool {
        self.meta.settle_rule
    }

    /// Step of the last checkpoint written or read.
    pub fn saved_step(&self) -> Option<u64> {
        self.saved_step
    }

    /// Seconds each checkpoint of this session took, in order.
    pub fn checkpoint_seconds(&self) -> &[f64] {
        &self.costs
    }

    /// The run's wall-clock seconds so far, over all its sessions.
    pub fn wall(&self) -> f64 {
        self.wall_before + self.start.elapsed().as_secs_f64()
    }

    /// The builds of voxpack that wrote the run's checkpoints, oldest
    /// first.
    pub fn builds(&self) -> &[crate::provenance::Build] {
        &self.meta.builds
    }

    /// Where the box lives: `"mmap"` or `"memory"`.
    pub fn backing_name(&self) -> &'static str {
        if self.engine.grid().is_mapped() {
            "mmap"
        } else {
            "memory"
        }
    }

    /// The folder (its lock still held) and the engine, for a caller that
    /// keeps the packed box after the session (the Python package's
    /// `Packing`): a memory-mapped box is sound only while the lock is.
    pub fn into_parts(self) -> (RunFolder, Engine) {
        (self.folder, self.engine)
    }

    /// Writes a checkpoint now, the box included. On failure
    /// ([`Error::Checkpoint`]) the last complete checkpoint is intact.
    pub fn checkpoint(&mut self) -> Result<()> {
        self.checkpoint_with(BoxWrite::Full)
    }

    /// Writes the checkpoint due by the schedule: the table and the state,
    /// and the box at every `box_every`-th ([`Session::set_box_every`]).
    pub fn scheduled_checkpoint(&mut self) -> Result<()> {
        self.scheduled += 1;
        let with_box = self.box_every > 0 && self.scheduled.is_multiple_of(self.box_every);
        self.checkpoint_with(if with_box {
            BoxWrite::Full
        } else {
            BoxWrite::TableOnly
        })
    }

    /// Writes a checkpoint now, with the box or without it (`what`); the
    /// folder's first checkpoint always writes it.
    pub fn checkpoint_with(&mut self, what: BoxWrite) -> Result<()> {
        self.meta.wall_seconds = self.wall();
        let step = self.engine.step();
        match checkpoint::save(self.folder.path(), &mut self.engine, &self.meta, what) {
            Ok(saved) => {
                if saved.state.box_step.is_none() {
                    self.meta.last_box = Some((saved.state.box_file.clone(), step));
                    self.meta.box_patchable = true;
                }
                self.meta.checkpoints = saved.state.checkpoints;
                self.meta.builds = saved.state.builds;
                self.costs.push(saved.seconds);
                self.saved_step = Some(step);
                self.schedule.written();
                Ok(())
            }
            Err(e) => {
                // box.bits may not hold what the sums say: the next
                // checkpoint reads and writes the whole box.
                self.engine.forget_box_crc();
                self.meta.box_patchable = false;
                Err(Error::Checkpoint {
                    step,
                    last: self.saved_step,
                    dir: self.folder.path().to_path_buf(),
                    cause: Box::new(e),
                })
            }
        }
    }
}

/// Steps `s` to its stop rule, writing checkpoints when due and when
/// `interrupt` is set (then it stops), then the final checkpoint and the
/// results. The session stays with the caller, its folder locked, until
/// the caller drops it.
pub fn drive(
    s: &mut Session,
    interrupt: &Interrupt,
    progress: &mut dyn Progress,
) -> Result<Outcome> {
    while s.engine.stop_reason().is_none() {
        s.engine.step_once();
        let step = s.engine.step();
        if interrupt.requested() {
            progress.ended(s);
            s.checkpoint()?;
            return Ok(Outcome::Interrupted { step });
        }
        // The checkpoint of the step the run stops at is its last, below,
        // which writes the box.
        if s.schedule.due(step) && s.engine.stop_reason().is_none() {
            s.scheduled_checkpoint()?;
        }
        progress.stepped(s);
    }
    progress.ended(s);
    let stop = s
        .engine
        .stop_reason()
        .expect("the loop ends when the run stops");
    if s.saved_step != Some(s.engine.step()) {
        s.checkpoint()?;
    }
    let wall = s.wall();
    let info = RunInfo {
        wall_seconds: wall,
        stop,
        backing: s.backing_name().to_string(),
        threads: s.threads,
        builds: s.meta.builds.clone(),
    };
    let written = write_results(s.folder.path(), &s.engine, &info, s.figures)?;
    Ok(Outcome::Finished {
        stop,
        wall,
        fractions: written.fractions,
    })
}
