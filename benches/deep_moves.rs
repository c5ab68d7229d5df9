//! The two ways the sweep now tries a sphere's move, each against the one
//! test-then-flip way it had before (`motion::try_shell_move`), on spheres
//! of d = 17 (the deep-bed scenes of `runs/deep`):
//!
//! - `accepted/*`: one sphere in free space moved back and forth, every
//!   trial accepted: the leading shell tested, then both shells flipped
//!   (`test-then-flip`), against one pass over the rows the move changes
//!   (`one-pass`, `motion::try_shell_move_eager`, which the sweep takes for
//!   a particle whose last trial was accepted).
//! - `settled/*`: the particles of a settled bed (`runs/deep/cube-100.toml`
//!   packed first) in sweep order, each drawing its move and trying it, the
//!   leading shell scanned from the start (`scan`) against the segment that
//!   blocked the last trial that way tested first (`remembered`,
//!   `motion::try_shell_move_hinted`, which the sweep takes for a particle
//!   whose last trial was rejected).
//!
//! Before timing, both ways of each pair run side by side and must leave
//! the same box and particles. One criterion iteration is one trial move.
//! Run: `cargo bench --bench deep_moves`.

use criterion::{Criterion, Throughput};
use std::hint::black_box;
use std::time::{Duration, Instant};
use voxpack::bench::{
    Hints, MoveRule, try_shell_move, try_shell_move_eager, try_shell_move_hinted,
};
use voxpack::{Dims, Engine, Grid, GridView, Particle, Setup, ShapeSpec, Sprite};

/// A trial mover with the hints it may use.
type Mover = fn(&mut GridView, &Sprite, &mut Particle, [i64; 3], &Hints) -> bool;

fn scan(v: &mut GridView, s: &Sprite, p: &mut Particle, d: [i64; 3], _: &Hints) -> bool {
    try_shell_move(v, s, p, d)
}
fn one_pass(v: &mut GridView, s: &Sprite, p: &mut Particle, d: [i64; 3], _: &Hints) -> bool {
    try_shell_move_eager(v, s, p, d)
}

/// One sphere of d = 17 in an empty walled box.
struct Free {
    grid: Grid,
    sprite: Sprite,
    particle: Particle,
    k: u64,
}

impl Free {
    fn new() -> Free {
        let dims = Dims::new(64, 64, 64, false, false);
        let sprite = Sprite::new(&ShapeSpec::Sphere { diameter: 17.0 }.voxelise(), &dims);
        let mut grid = Grid::in_memory(dims);
        let particle = Particle {
            id: 0,
            species: 0,
            orient: 0,
            pos: [20; 3],
        };
        grid.view().draw(&sprite.full, particle.origin());
        Free {
            grid,
            sprite,
            particle,
            k: 0,
        }
    }

    /// `n` accepted trials: the diagonal move down, then back up, and so on.
    fn trials(&mut self, n: u64, mover: Mover, hints: &Hints) -> Duration {
        let mut view = self.grid.view();
        let t = Instant::now();
        for _ in 0..n {
            let d = if self.k.is_multiple_of(2) {
                [1, 1, -1]
            } else {
                [-1, -1, 1]
            };
            self.k += 1;
            let ok = mover(&mut view, &self.sprite, &mut self.particle, d, hints);
            assert!(black_box(ok));
        }
        t.elapsed()
    }
}

/// A settled bed and a copy of it that trials change.
struct Bed {
    engine: Engine,
    rule: MoveRule,
    grid: Grid,
    particles: Vec<Particle>,
    hints: Hints,
    step: u64,
    next: usize,
}

impl Bed {
    fn build() -> Bed {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/runs/deep/cube-100.toml");
        let setup = Setup::load(std::path::Path::new(path)).expect("the deep-bed scene");
        let rule = MoveRule {
            seed: setup.scene().seed,
            rebound: setup.scene().rebound,
            kick: 0.0,
        };
        let mut engine = Engine::in_memory(setup).expect("the scene fits in memory");
        let reason = engine.run(|_| {});
        println!(
            "bed: {} spheres of d = 17, {reason} after {} steps",
            engine.particles().len(),
            engine.step()
        );
        let mut hints = Hints::default();
        hints.grow(engine.particles().len());
        Bed {
            grid: engine.redrawn(),
            particles: engine.particles().to_vec(),
            step: engine.step(),
            engine,
            rule,
            hints,
            next: 0,
        }
    }

    /// `n` trials, particle after particle in table order, a step per pass.
    fn trials(&mut self, n: u64, mover: Mover) -> (Duration, u64) {
        let mut view = self.grid.view();
        let mut accepted = 0;
        let t = Instant::now();
        for _ in 0..n {
            let p = &mut self.particles[self.next];
            let d = self.rule.draw(p.id, self.step);
            let sprite = self.engine.catalog().get(p.species, p.orient);
            accepted += mover(&mut view, sprite, p, d, &self.hints) as u64;
            self.next += 1;
            if self.next == self.particles.len() {
                (self.next, self.step) = (0, self.step + 1);
            }
        }
        (t.elapsed(), accepted)
    }
}

/// Both ways of a pair must leave the same box and particles.
fn check_same() {
    let (mut a, mut b) = (Bed::build(), Bed::build());
    let n = 50 * a.particles.len() as u64;
    let (ra, rb) = (a.trials(n, scan).1, b.trials(n, try_shell_move_hinted).1);
    assert_eq!(ra, rb, "accepted moves differ");
    assert!(a.particles == b.particles && a.grid.words() == b.grid.words());
    let (mut f, mut g) = (Free::new(), Free::new());
    f.trials(101, scan, &Hints::default());
    g.trials(101, one_pass, &Hints::default());
    assert!(f.particle == g.particle && f.grid.words() == g.grid.words());
    println!("settled bed: {ra} of {n} trials accepted, the same both ways");
}

fn main() {
    check_same();
    let mut c = Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3))
        .configure_from_args();
    let mut group = c.benchmark_group("deep_moves");
    group.throughput(Throughput::Elements(1));
    for (name, mover) in [
        ("accepted/test-then-flip", scan as Mover),
        ("accepted/one-pass", one_pass),
    ] {
        group.bench_function(name, |b| {
            let (mut free, hints) = (Free::new(), Hints::default());
            b.iter_custom(|iters| free.trials(iters, mover, &hints));
        });
    }
    let mut bed = Bed::build();
    for (name, mover) in [
        ("settled/scan", scan as Mover),
        ("settled/remembered", try_shell_move_hinted),
    ] {
        group.bench_function(name, |b| b.iter_custom(|iters| bed.trials(iters, mover).0));
    }
    group.finish();
}
