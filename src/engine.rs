//! Time stepping: insertion at the top, the sweep in which every particle
//! tries one move, and the stop rule.
//!
//! The sweep's unit of work is a horizontal slab: a range of z layers with
//! its own [`GridView`] and the particles whose reach lies inside it, taken
//! in the fixed sweep order (bottom to top, see [`Particle::sweep_key`]).
//! With one slab, as here, that is the whole box; every random number comes
//! from a stream keyed by (seed, particle id, step), so slabs can be swept by
//! different threads without changing the result.

use crate::error::{Error, Result};
use crate::grid::{Dims, Grid, GridView};
use crate::motion::{MoveRule, try_shell_move};
use crate::particle::Particle;
use crate::rng::{INSERTION_STREAM, SCHEDULE_STREAM, below, stream};
use crate::scene::{Boundary, Scene};
use crate::sprite::Sprite;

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
}

impl std::ops::AddAssign for MoveCounts {
    fn add_assign(&mut self, o: MoveCounts) {
        self.trials += o.trials;
        self.accepted += o.accepted;
    }
}

/// A packing in progress.
pub struct Engine {
    scene: Scene,
    rule: MoveRule,
    grid: Grid,
    sprites: Vec<Sprite>,
    /// Species of each particle, in the order they enter.
    schedule: Vec<u16>,
    /// The particles in the box, in sweep order.
    particles: Vec<Particle>,
    step: u64,
    moves: MoveCounts,
    failed_events: u64,
    /// Mean centre height at the last settle sample, if all had entered.
    last_sample: Option<f64>,
    stop: Option<StopReason>,
}

/// The box dimensions a scene asks for.
pub fn scene_dims(scene: &Scene) -> Dims {
    let b = &scene.box_;
    Dims::new(b.nx, b.ny, b.nz, b.x == Boundary::Periodic, b.y == Boundary::Periodic)
}

impl Engine {
    /// A new run of a validated `scene` in the empty box `grid`.
    pub fn new(scene: Scene, grid: Grid) -> Result<Engine> {
        let dims = grid.dims();
        if dims != scene_dims(&scene) {
            return Err(Error::value("box", "the grid does not match the scene's box"));
        }
        let mut sprites = Vec::with_capacity(scene.species.len());
        for i in 0..scene.species.len() {
            sprites.push(Sprite::new(&scene.shape_spec(i)?.voxelise(), &dims));
        }
        // Species enter in a shuffled order drawn from the seed.
        let mut schedule: Vec<u16> = Vec::with_capacity(scene.total_particles() as usize);
        for (i, s) in scene.species.iter().enumerate() {
            schedule.extend(std::iter::repeat_n(i as u16, s.count as usize));
        }
        let mut rng = stream(scene.seed, SCHEDULE_STREAM, 0);
        for i in (1..schedule.len()).rev() {
            schedule.swap(i, below(&mut rng, i as u64 + 1) as usize);
        }
        Ok(Engine {
            rule: MoveRule {
                seed: scene.seed,
                rebound: scene.rebound,
            },
            scene,
            grid,
            sprites,
            schedule,
            particles: Vec::new(),
            step: 0,
            moves: MoveCounts::default(),
            failed_events: 0,
            last_sample: None,
            stop: None,
        })
    }

    /// A new run of `scene` in an in-memory box.
    pub fn in_memory(scene: Scene) -> Result<Engine> {
        let grid = Grid::in_memory(scene_dims(&scene));
        Engine::new(scene, grid)
    }

    pub fn scene(&self) -> &Scene {
        &self.scene
    }
    pub fn grid(&self) -> &Grid {
        &self.grid
    }
    pub fn sprites(&self) -> &[Sprite] {
        &self.sprites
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
    /// Particles that still have to enter.
    pub fn waiting(&self) -> u64 {
        (self.schedule.len() - self.particles.len()) as u64
    }
    /// Why the run ended, once it has.
    pub fn stop_reason(&self) -> Option<StopReason> {
        self.stop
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
        if self.step.is_multiple_of(self.scene.insertion.every) && self.waiting() > 0 {
            self.insert();
        }
        self.particles.sort_unstable_by_key(Particle::sweep_key);
        let dims = self.grid.dims();
        let mut view = GridView::new(dims, 0, self.grid.words_mut());
        self.moves += sweep_slab(&mut view, &mut self.particles, &self.sprites, self.rule, self.step);
        self.step += 1;
        self.update_stop();
    }

    /// Places up to `per_event` waiting particles at random (x, y) at the
    /// top; a particle that finds no free spot in `attempts` tries waits.
    fn insert(&mut self) {
        let dims = self.grid.dims();
        let mut rng = stream(self.scene.seed, INSERTION_STREAM, self.step);
        let mut placed = 0;
        for _ in 0..self.scene.insertion.per_event {
            let Some(&species) = self.schedule.get(self.particles.len()) else {
                break;
            };
            let sprite = &self.sprites[species as usize];
            let [ex, ey, ez] = sprite.extent;
            let span = |n: u32, e: u32, periodic: bool| if periodic { n } else { n - e + 1 };
            let z = (dims.nz - ez) as i64;
            let mut view = GridView::new(dims, 0, self.grid.words_mut());
            let mut spot = None;
            for _ in 0..self.scene.insertion.attempts {
                let x = below(&mut rng, span(dims.nx, ex, dims.periodic_x) as u64) as i64;
                let y = below(&mut rng, span(dims.ny, ey, dims.periodic_y) as u64) as i64;
                if !view.hits(&sprite.full, [x, y, z]) {
                    spot = Some([x, y, z]);
                    break;
                }
            }
            let Some(origin) = spot else { break };
            view.draw(&sprite.full, origin);
            self.particles.push(Particle {
                id: self.particles.len() as u32,
                species,
                orient: 0,
                pos: origin.map(|v| v as u32),
            });
            placed += 1;
        }
        self.failed_events = if placed == 0 { self.failed_events + 1 } else { 0 };
    }

    /// Mean height of the particles' centroids.
    pub fn mean_height(&self) -> f64 {
        if self.particles.is_empty() {
            return 0.0;
        }
        let sum: f64 = self
            .particles
            .iter()
            .map(|p| p.pos[2] as f64 + self.sprites[p.species as usize].centroid[2])
            .sum();
        sum / self.particles.len() as f64
    }

    fn update_stop(&mut self) {
        let stop = &self.scene.stop;
        if self.failed_events >= self.scene.insertion.give_up_after {
            self.stop = Some(StopReason::BoxFull {
                placed: self.particles.len() as u64,
                total: self.schedule.len() as u64,
            });
        } else if self.step.is_multiple_of(stop.settle_window) {
            let h = self.mean_height();
            if self.waiting() == 0 {
                if let Some(prev) = self.last_sample
                    && prev - h < stop.settle_tolerance
                {
                    self.stop = Some(StopReason::Settled);
                }
                self.last_sample = Some(h);
            }
        }
        if self.stop.is_none() && self.step >= stop.max_steps {
            self.stop = Some(StopReason::MaxSteps);
        }
    }
}

/// One slab's share of a time step: each particle of `particles` (in
/// order) draws its move from its own stream and tries it in `view`.
pub fn sweep_slab(
    view: &mut GridView,
    particles: &mut [Particle],
    sprites: &[Sprite],
    rule: MoveRule,
    step: u64,
) -> MoveCounts {
    let mut counts = MoveCounts::default();
    for p in particles.iter_mut() {
        let d = rule.draw(p.id, step);
        counts.trials += 1;
        if try_shell_move(view, &sprites[p.species as usize], p, d) {
            counts.accepted += 1;
        }
    }
    counts
}

/// A box holding only `particles`, each drawn from its metadata into an
/// empty box: equal to the live box exactly when no particle overlaps
/// another and nothing was lost or left behind.
pub fn redraw(dims: Dims, sprites: &[Sprite], particles: &[Particle]) -> Grid {
    let mut grid = Grid::in_memory(dims);
    let mut view = grid.view();
    for p in particles {
        view.draw(&sprites[p.species as usize].full, p.origin());
    }
    grid
}
