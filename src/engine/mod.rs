//! Time stepping: insertion at the top, the sweep in which every particle
//! tries one move, and the stop rule.
//!
//! The sweep's unit of work is a job: a cell of layers in z (a slab) and,
//! in a wide shallow bed, rows in y (a strip), with its own [`GridView`]
//! and the particles whose reach lies inside it, visited in a fixed order
//! by bricks of layers ([`visit`]). A step sweeps the jobs of its phases
//! (see `engine/cells.rs`) in parallel, then serially the particles that
//! fit no job. Every random number comes from a stream keyed by (seed,
//! particle id, step) and the cells from the state, so the result is the
//! same on any number of threads.

use crate::catalog::{Catalog, DEFAULT_CACHE_BYTES};
use crate::error::{Error, Result, Setting};
use crate::fixed::Fixed;
use crate::grid::{Dims, Grid, GridView};
use crate::limits::MAX_THREADS;
use crate::particle::Particle;
use crate::rng::{INSERTION_STREAM, SCHEDULE_STREAM, below, entry_stream, stream};
use crate::run::layout::TABLE_FILE;
use crate::scene::{Scene, Setup};
use crate::sprite::Sprite;
use motion::MoveRule;

pub mod available;
mod box_sums;
pub(crate) mod cells;
mod costs;
mod draw_table;
pub(crate) mod hints;
pub(crate) mod kernel;
pub(crate) mod motion;
mod pipeline;
#[cfg(feature = "mpi")]
mod rank_runs;
#[cfg(feature = "mpi")]
mod ranks;
pub mod saved;
mod slabs;
mod sleep;
mod sort;
mod state;
mod sweep;
mod team;
mod visit;

#[cfg(feature = "mpi")]
pub(crate) use box_sums::Places;
pub use cells::Room;
pub use draw_table::Overlap;
use kernel::Effects;
#[cfg(feature = "mpi")]
pub(crate) use ranks::Exchange;
#[cfg(feature = "mpi")]
pub use ranks::{Block, PhaseCensus};
pub use saved::EngineState;
pub use sleep::{Home, Stamps};
use team::Team;

/// Why a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopReason {
    /// All particles entered and the bed stopped sinking.
    Settled,
    /// `stop.max_steps` was reached.
    MaxSteps,
    /// No particle could enter for `insertion.give_up_after` events.
    BoxFull { placed: u64, total: u64 },
}

impl StopReason {
    /// A machine-readable name: `settled`, `max_steps` or `box_full`.
    pub fn kind(&self) -> &'static str {
        match self {
            StopReason::Settled => "settled",
            StopReason::MaxSteps => "max_steps",
            StopReason::BoxFull { .. } => "box_full",
        }
    }
}

impl std::fmt::Display for StopReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StopReason::Settled => write!(f, "settled"),
            StopReason::MaxSteps => write!(f, "max steps reached"),
            StopReason::BoxFull { placed, total } => {
                write!(f, "box full after {placed} of {total} particles")
            }
        }
    }
}

/// Counts of what a sweep did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct MoveCounts {
    pub trials: u64,
    pub accepted: u64,
    /// Trials made outside a parallel phase of two or more slabs.
    pub serial: u64,
    /// Particle-steps skipped asleep (no trial made).
    pub slept: u64,
}

impl std::ops::AddAssign for MoveCounts {
    fn add_assign(&mut self, o: MoveCounts) {
        self.trials += o.trials;
        self.accepted += o.accepted;
        self.serial += o.serial;
        self.slept += o.slept;
    }
}

/// A packing in progress.
pub struct Engine {
    setup: Setup,
    /// The step limit: the scene's, until [`Engine::extend_to`] moves it.
    max_steps: u64,
    rule: MoveRule,
    grid: Grid,
    catalog: Catalog,
    /// Species of each particle, in the order they enter.
    schedule: Vec<u16>,
    /// The particles in the box, in sweep order.
    particles: Vec<Particle>,
    step: u64,
    moves: MoveCounts,
    failed_events: u64,
    /// Mean centre height at the last settle sample, if all had entered.
    last_sample: Option<f64>,
    /// How far the mean height fell over the last settle window (the
    /// settled rule's test), for progress only: not saved, so `None` after
    /// a resume until the next two samples.
    last_creep: Option<f64>,
    stop: Option<StopReason>,
    /// Cap on the slab count (1 = the serial reference sweep).
    slab_limit: Option<usize>,
    /// The sweep's threads; `None` sweeps the slabs on the calling thread.
    team: Option<Team>,
    timing: Timing,
    /// Set by [`Engine::extend_to`]: the settled rule does not stop the run.
    ignore_settled: bool,
    sorter: sort::SweepSorter,
    /// The change stamps, when the scene asks for sleeping.
    stamps: Option<Stamps>,
    /// What the sweep remembers of each particle's last trials (see
    /// `engine/hints.rs`; not saved: it never changes a result).
    hints: hints::Hints,
    /// The seconds each slab job of phases A and B took in the last step:
    /// a scheduling hint only, never part of the result.
    job_costs: [costs::JobCosts; 2],
    /// The sweep's buffers, reused each step.
    step_buffers: sweep::StepBuffers,
    /// The parallelism the steps so far offered (a measure only).
    available: available::Available,
    /// The box's checksum per chunk of layers, for checkpoints.
    box_sums: box_sums::BoxSums,
    /// A checksum of the box known from elsewhere (a distributed run's
    /// ranks' sums), which the next [`Engine::box_crc`] gives instead.
    known_box_crc: Option<u32>,
}

/// Where a run's time went, for the scaling report.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Timing {
    /// Seconds inside `step_once`.
    pub total: f64,
    /// Seconds inside the parallel phases' slab sweeps.
    pub parallel: f64,
    /// Seconds the slab jobs of the parallel phases took, summed over jobs
    /// (on two or more threads): `jobs / (threads × parallel)` is how well
    /// the phases kept the threads busy.
    pub jobs: f64,
    /// Seconds of the serial parts of the steps: insertion, the sort into
    /// sweep order, the decomposition (sleepers, cells, the gather), and
    /// the rest after the phases (the remainder's sweep, the scatter back,
    /// the stop rule).
    pub insert: f64,
    pub sort: f64,
    pub decompose: f64,
    pub after: f64,
}

impl Engine {
    /// A new run of `setup` in the empty box `grid`; the fixed voxels of
    /// its container and base are set in it first.
    pub fn new(setup: Setup, grid: Grid) -> Result<Engine> {
        let mut engine = Engine::assemble(setup, grid)?;
        let mut top = 0;
        if let Some(fixed) = engine.setup.fixed() {
            fixed.draw(&mut engine.grid);
            top = fixed.tops().iter().copied().max().unwrap_or(0);
        }
        // The box is empty above its fixed voxels: the first checkpoint
        // need not read those layers for their checksum.
        engine.box_sums.know_zero_from(top);
        Ok(engine)
    }

    /// An engine of `setup` over `grid` as it is (a resumed box already
    /// holds the fixed voxels).
    fn assemble(setup: Setup, grid: Grid) -> Result<Engine> {
        let dims = grid.dims();
        if dims != setup.dims() {
            return Err(Error::value(
                "box",
                "the grid does not match the scene's box",
            ));
        }
        let catalog = Catalog::new(&setup, DEFAULT_CACHE_BYTES);
        let scene = setup.scene();
        // Species enter in a shuffled order drawn from the seed.
        let mut schedule: Vec<u16> = Vec::with_capacity(setup.total_particles() as usize);
        for (i, c) in setup.classes().iter().enumerate() {
            schedule.extend(std::iter::repeat_n(i as u16, c.count as usize));
        }
        let mut rng = stream(scene.seed, SCHEDULE_STREAM, 0);
        for i in (1..schedule.len()).rev() {
            schedule.swap(i, below(&mut rng, i as u64 + 1) as usize);
        }
        let stamps = scene.sleeping.as_ref().map(|s| Stamps::new(dims, s));
        Ok(Engine {
            rule: MoveRule {
                seed: scene.seed,
                rebound: scene.rebound,
                kick: 0.0,
            },
            max_steps: scene.stop.max_steps,
            setup,
            grid,
            catalog,
            schedule,
            particles: Vec::new(),
            step: 0,
            moves: MoveCounts::default(),
            failed_events: 0,
            last_sample: None,
            last_creep: None,
            stop: None,
            slab_limit: None,
            team: None,
            timing: Timing::default(),
            ignore_settled: false,
            sorter: sort::SweepSorter::default(),
            stamps,
            hints: hints::Hints::default(),
            job_costs: Default::default(),
            step_buffers: Default::default(),
            available: Default::default(),
            box_sums: box_sums::BoxSums::new(dims),
            known_box_crc: None,
        })
    }

    /// Sweeps the slabs on `threads` threads (1 = the calling thread). The
    /// result does not depend on it.
    pub fn set_threads(&mut self, threads: usize) -> Result<()> {
        if !(1..=MAX_THREADS).contains(&threads) {
            return Err(Error::setting(
                Setting::Threads,
                format!("{threads}; at least 1 and at most {MAX_THREADS}"),
            ));
        }
        // The old helpers stop first, so they never outnumber the cores.
        self.team = None;
        if threads > 1 {
            let team = Team::new(threads).map_err(|e| {
                Error::setting(
                    Setting::Threads,
                    format!("cannot start {threads} threads: {e}"),
                )
            })?;
            self.team = Some(team);
        }
        Ok(())
    }

    /// Threads the sweep runs on.
    pub fn threads(&self) -> usize {
        self.team.as_ref().map_or(1, Team::threads)
    }

    /// The cells a phase can have in a bed whose particles reach up to
    /// layer `height`: slabs (1: every move is serialised), strips beside
    /// them, and their least thickness and width (see `engine/cells.rs`).
    pub fn slab_room(&self, height: u32) -> cells::Room {
        let n = self.schedule.len();
        cells::room(&self.catalog, self.grid.dims(), height, n, self.slab_limit)
    }

    /// Caps the number of slabs per phase; `Some(1)` gives the serial
    /// reference sweep. This changes the result (the order of moves).
    pub fn set_slab_limit(&mut self, limit: Option<usize>) {
        self.slab_limit = limit;
    }

    /// A new run of `setup` in an in-memory box.
    pub fn in_memory(setup: Setup) -> Result<Engine> {
        let grid = Grid::in_memory(setup.dims());
        Engine::new(setup, grid)
    }

    /// What the run packs, validated.
    pub fn setup(&self) -> &Setup {
        &self.setup
    }
    /// The scene as given.
    pub fn scene(&self) -> &Scene {
        self.setup.scene()
    }
    /// The step limit (the scene's, or as [`Engine::extend_to`] moved it).
    pub fn max_steps(&self) -> u64 {
        self.max_steps
    }
    pub fn grid(&self) -> &Grid {
        &self.grid
    }
    /// The sprites of every species and orientation.
    pub fn catalog(&self) -> &Catalog {
        &self.catalog
    }
    /// The fixed voxels of the container and the base, if any.
    pub fn fixed(&self) -> Option<&Fixed> {
        self.setup.fixed()
    }
    /// The sprite of particle `p`.
    pub fn sprite(&self, p: &Particle) -> &Sprite {
        self.catalog.get(p.species, p.orient)
    }
    /// Sets the memory budget of the rotated-sprite cache (before the run).
    pub fn set_cache_budget(&mut self, bytes: usize) -> Result<()> {
        self.catalog = Catalog::new(&self.setup, bytes);
        Ok(())
    }
    /// The CRC-32 of the box as `box.bits` holds it. Only the layers that
    /// particles changed since the last call are read (all, the first
    /// time): see `engine/box_sums.rs`.
    pub fn box_crc(&mut self) -> u32 {
        if let Some(crc) = self.known_box_crc.take() {
            return crc;
        }
        self.box_sums
            .crc(&self.grid, &self.particles, &self.catalog)
    }
    /// Byte ranges of the box the last [`Engine::box_crc`] read: every
    /// byte written since the call before it lies in one.
    pub fn box_crc_ranges(&self) -> &[std::ops::Range<usize>] {
        self.box_sums.read_ranges()
    }
    /// Makes the next [`Engine::box_crc`] read the whole box.
    pub fn forget_box_crc(&mut self) {
        self.box_sums.forget();
    }
    /// Particles in the box, in sweep order (not by id).
    pub fn particles(&self) -> &[Particle] {
        &self.particles
    }
    /// Time steps done.
    pub fn step(&self) -> u64 {
        self.step
    }
    pub fn moves(&self) -> MoveCounts {
        self.moves
    }
    /// Time spent stepping, and in parallel phases.
    pub fn timing(&self) -> Timing {
        self.timing
    }
    /// Particles that still have to enter.
    pub fn waiting(&self) -> u64 {
        (self.schedule.len() - self.particles.len()) as u64
    }
    /// Why the run ended, once it has.
    pub fn stop_reason(&self) -> Option<StopReason> {
        self.stop
    }

    /// How far the bed's mean centroid height fell over the last settle
    /// window (the settled rule stops the run when it is below the
    /// tolerance, all particles in); `None` before two samples with every
    /// particle in, and after a resume until then.
    pub fn last_creep(&self) -> Option<f64> {
        self.last_creep
    }

    /// Runs steps until the stop rule holds, calling `progress` after each.
    pub fn run(&mut self, mut progress: impl FnMut(&Engine)) -> StopReason {
        loop {
            if let Some(reason) = self.stop {
                return reason;
            }
            self.step_once();
            progress(self);
        }
    }

    /// One time step: an insertion event when due, then every particle
    /// tries one move; then the stop rule is evaluated.
    pub fn step_once(&mut self) {
        if self.stop.is_some() {
            return;
        }
        let start = std::time::Instant::now();
        // The team is lent to the sweep, which borrows the engine's fields.
        let team = self.team.take();
        self.step_inner(team.as_ref());
        self.team = team;
        self.timing.total += start.elapsed().as_secs_f64();
    }

    /// The step itself, on `team`'s threads or on this one.
    fn step_inner(&mut self, team: Option<&Team>) {
        let t0 = std::time::Instant::now();
        if self.step.is_multiple_of(self.setup.scene().insertion.every) && self.waiting() > 0 {
            self.insert();
        }
        let t1 = std::time::Instant::now();
        self.sorter.sort(&mut self.particles, team);
        self.timing.insert += (t1 - t0).as_secs_f64();
        self.timing.sort += t1.elapsed().as_secs_f64();
        self.sweep(team);
        let t2 = std::time::Instant::now();
        self.step += 1;
        self.catalog.enforce_budget();
        self.update_stop();
        self.timing.after += t2.elapsed().as_secs_f64();
    }

    /// Where the insertion draws the anchors of `sprite`: the first x and
    /// how many, the first y and how many, and the z that puts its top at
    /// the top of the box. The anchors keep the sprite inside on a wall
    /// axis, or inside the container's bounding square.
    pub(crate) fn entry_spans(&self, sprite: &Sprite) -> ((i64, u64), (i64, u64), i64) {
        let dims = self.grid.dims();
        let (lo, hi) = (sprite.full.lo, sprite.full.hi);
        let window = self.setup.fixed().and_then(Fixed::entry_window);
        let span = |a: usize, n: u32, periodic: bool| {
            if let Some(w) = window {
                let room = (w[a][1] - w[a][0]) as i64 - (hi[a] - lo[a]) + 1;
                (w[a][0] as i64 - lo[a], room.max(1) as u64)
            } else if periodic {
                (0, n as u64)
            } else {
                (-lo[a], (n as i64 - (hi[a] - lo[a]) + 1) as u64)
            }
        };
        (
            span(0, dims.nx, dims.periodic_x),
            span(1, dims.ny, dims.periodic_y),
            dims.nz as i64 - hi[2],
        )
    }

    /// The next particle waiting to enter: its species, id and orientation
    /// (drawn from its own entry stream), or `None` when all are in. The one
    /// place both insertions (one process, ranks) take it from.
    pub(crate) fn next_entrant(&self) -> Option<(u16, u32, u32)> {
        let &species = self.schedule.get(self.particles.len())?;
        let id = self.particles.len() as u32;
        let orient = self.catalog.rule(species).map_or(0, |r| {
            r.initial_orientation(&mut entry_stream(self.rule.seed, id))
        });
        Some((species, id, orient))
    }

    /// Places up to `per_event` waiting particles at random (x, y) at the
    /// top; a particle that finds no free spot in `attempts` tries waits.
    fn insert(&mut self) {
        let mut rng = stream(self.rule.seed, INSERTION_STREAM, self.step);
        let mut placed = 0;
        for _ in 0..self.setup.scene().insertion.per_event {
            let Some((species, id, orient)) = self.next_entrant() else {
                break;
            };
            let sprite = self.catalog.get(species, orient);
            let (sx, sy, z) = self.entry_spans(sprite);
            // The whole box, or a rank's window holding the top layers.
            let mut view: GridView = self.grid.view();
            let mut spot = None;
            for _ in 0..self.setup.scene().insertion.attempts {
                let (x, y) = entry_xy(&mut rng, sx, sy);
                if !view.hits(&sprite.full, [x, y, z]) {
                    spot = Some([x, y, z]);
                    break;
                }
            }
            let Some(origin) = spot else { break };
            view.draw(&sprite.full, origin);
            let p = Particle {
                id,
                species,
                orient,
                pos: origin.map(|v| v as i32),
            };
            if let Some(stamps) = &mut self.stamps {
                stamps.enter(&p, &self.catalog, self.step);
            }
            self.particles.push(p);
            placed += 1;
        }
        self.failed_events = if placed == 0 {
            self.failed_events + 1
        } else {
            0
        };
    }

    /// Whether the box shakes at the current step.
    pub fn shaking(&self) -> bool {
        self.setup
            .scene()
            .vibration
            .as_ref()
            .is_some_and(|v| v.shaking(self.step))
    }

    /// The effects the sweep kernel needs this step.
    fn effects(&self) -> Effects {
        Effects {
            turn: (0..self.catalog.species()).any(|s| self.catalog.rule(s as u16).is_some()),
            kick: self.rule_at(self.step).kick > 0.0,
            sleep: self.stamps.is_some(),
        }
    }

    /// Whether `p` would sleep through the next step (false without
    /// `[sleeping]`, or while the box shakes).
    pub fn asleep(&self, p: &Particle) -> bool {
        self.stamps
            .as_ref()
            .is_some_and(|s| !self.shaking() && s.asleep(p, &self.catalog, self.step))
    }

    /// The change stamps of a run with sleeping on.
    pub fn stamps(&self) -> Option<&Stamps> {
        self.stamps.as_ref()
    }

    /// Restores the change stamps saved with a checkpoint; an error if the
    /// scene has no sleeping or the grid's size differs.
    pub fn restore_stamps(&mut self, values: &[u32]) -> Result<()> {
        match &mut self.stamps {
            Some(s) => {
                if s.restore(values) {
                    return Ok(());
                }
                Err(Error::corrupt(
                    TABLE_FILE,
                    format!(
                        "{} change stamps; the scene's sleeping grid has {}",
                        values.len(),
                        s.cells().iter().map(|&c| c as u64).product::<u64>()
                    ),
                ))
            }
            None => Err(Error::corrupt(
                TABLE_FILE,
                "change stamps saved, but the scene has no [sleeping]",
            )),
        }
    }

    /// Restores the homes saved with a checkpoint (by id, one per particle);
    /// an error unless the scene's sleeping keeps homes (`rattle > 0`) and
    /// there is one for each particle.
    pub fn restore_homes(&mut self, homes: &[Home]) -> Result<()> {
        let n = self.particles.len();
        match &mut self.stamps {
            Some(s) if s.rattle() > 0 => {
                if s.restore_homes(homes, n) {
                    return Ok(());
                }
                Err(Error::corrupt(
                    TABLE_FILE,
                    format!("{} homes of rattlers for {n} particles", homes.len()),
                ))
            }
            _ => Err(Error::corrupt(
                TABLE_FILE,
                "homes of rattlers saved, but the scene's [sleeping] has no rattle",
            )),
        }
    }

    /// The movement rule at `step`: the scene's, or while the box shakes
    /// the vibration's rebound and kicks.
    pub fn rule_at(&self, step: u64) -> MoveRule {
        match &self.setup.scene().vibration {
            Some(v) if v.shaking(step) => MoveRule {
                rebound: v.rebound.unwrap_or(self.rule.rebound),
                kick: v.kick,
                ..self.rule
            },
            _ => self.rule,
        }
    }

    /// The box re-drawn from scratch: the fixed voxels and every particle
    /// of the table (see [`redraw_with`]).
    pub fn redrawn(&self) -> Grid {
        redraw_with(
            self.setup.fixed(),
            self.grid.dims(),
            &self.catalog,
            &self.particles,
        )
    }

    /// Mean height of the particles' centroids.
    pub fn mean_height(&self) -> f64 {
        if self.particles.is_empty() {
            return 0.0;
        }
        let sum: f64 = self
            .particles
            .iter()
            .map(|p| p.pos[2] as f64 + self.sprite(p).centroid[2])
            .sum();
        sum / self.particles.len() as f64
    }

    fn update_stop(&mut self) {
        let stop = &self.setup.scene().stop;
        if self.failed_events >= self.setup.scene().insertion.give_up_after {
            self.stop = Some(StopReason::BoxFull {
                placed: self.particles.len() as u64,
                total: self.schedule.len() as u64,
            });
        } else if self.step.is_multiple_of(stop.settle_window) {
            let h = self.mean_height();
            if self.waiting() == 0 {
                self.last_creep = self.last_sample.map(|prev| prev - h);
                if let Some(prev) = self.last_sample
                    && prev - h < stop.settle_tolerance
                    && !self.ignore_settled
                {
                    self.stop = Some(StopReason::Settled);
                }
                self.last_sample = Some(h);
            }
        }
        if self.stop.is_none() && self.step >= self.max_steps {
            self.stop = Some(StopReason::MaxSteps);
        }
    }
}

/// One insertion attempt's (x, y): the two draws from `rng` within the
/// spans [`Engine::entry_spans`] gives (first, count).
pub(crate) fn entry_xy(
    rng: &mut impl rand_xoshiro::rand_core::Rng,
    sx: (i64, u64),
    sy: (i64, u64),
) -> (i64, i64) {
    let x = sx.0 + below(rng, sx.1) as i64;
    let y = sy.0 + below(rng, sy.1) as i64;
    (x, y)
}

/// A box holding only `particles`, each drawn from its metadata (species,
/// orientation, anchor) into an empty box: equal to the live box exactly
/// when no particle overlaps another and nothing was lost or left behind,
/// in a scene without fixed voxels (else see [`redraw_with`]).
pub fn redraw(dims: Dims, catalog: &Catalog, particles: &[Particle]) -> Grid {
    redraw_with(None, dims, catalog, particles)
}

/// The box of `fixed` voxels (if any) and `particles` drawn into it: equal
/// to the live box exactly when no particle overlaps another or a fixed
/// voxel and nothing was lost or left behind.
pub fn redraw_with(
    fixed: Option<&Fixed>,
    dims: Dims,
    catalog: &Catalog,
    particles: &[Particle],
) -> Grid {
    let mut grid = Grid::in_memory(dims);
    if let Some(f) = fixed {
        f.draw(&mut grid);
    }
    let mut view = grid.view();
    for p in particles {
        view.draw(&catalog.get(p.species, p.orient).full, p.origin());
    }
    grid
}
