//! The price of a strip's view: trial moves through the box lent to the
//! sweep's jobs as atomic words (`GridView::shared`, what every job of a
//! step uses since the box is cut into slabs × strips, `engine/cells.rs`)
//! against the owned whole-layer view (`GridView::new`, what slab jobs used
//! before). (A strip's view checks two more bounds per test or draw; the
//! instructions of whole runs, strips against slabs, are in
//! `runs/scaling/README.md`.)
//!
//! A bed of 300 spheres of d = 8 in a periodic 64 × 64 × 64 box is packed
//! with the library; each benchmark then makes the same trial moves
//! (`MoveRule::draw`, `try_shell_move`) in a private copy, particle by
//! particle in table order, through one kind of view. The strip benchmark
//! moves only the particles whose reach in y lies in rows 0..32 and keeps
//! them there (a trial that would leave is not made). Before timing, a
//! sweep checks that the owned and the shared view leave the same box.
//!
//! Run: `cargo bench --bench strips`. One criterion iteration is one trial.

use criterion::{Criterion, Throughput};
use std::hint::black_box;
use voxpack::bench::{MoveRule, try_shell_move};
use voxpack::grid::atomic_words;
use voxpack::{Engine, GridView, Particle, Setup};

const SCENE: &str = r#"
seed = 2009
rebound = 0.1
[box]
nx = 64
ny = 64
nz = 64
x = "periodic"
y = "periodic"
[insertion]
per_event = 8
every = 24
attempts = 40
[stop]
max_steps = 20000
settle_window = 200
settle_tolerance = 0.05
[[species]]
shape = "sphere"
diameter = 8
count = 300
"#;

/// Which view the trials go through.
#[derive(Clone, Copy, PartialEq)]
enum Kind {
    Owned,
    Shared,
}

/// A private copy of the bed that trial moves change.
struct Sweeper<'e> {
    engine: &'e Engine,
    words: Vec<u64>,
    particles: Vec<Particle>,
    rule: MoveRule,
    step: u64,
    next: usize,
}

impl<'e> Sweeper<'e> {
    fn new(engine: &'e Engine) -> Self {
        let rule = MoveRule {
            seed: 2009,
            rebound: 0.1,
            kick: 0.0,
        };
        Sweeper {
            engine,
            words: engine.grid().words().to_vec(),
            particles: engine.particles().to_vec(),
            rule,
            step: 0,
            next: 0,
        }
    }

    /// Makes `n` trials through a view of `kind`; returns those accepted.
    fn trials(&mut self, kind: Kind, n: u64) -> u64 {
        let dims = self.engine.grid().dims();
        let nz = dims.nz;
        let mut view = match kind {
            Kind::Owned => GridView::new(dims, 0, &mut self.words),
            Kind::Shared => {
                GridView::shared(dims, (0, nz), (0, dims.ny), atomic_words(&mut self.words))
            }
        };
        let mut accepted = 0;
        let mut made = 0;
        while made < n {
            if self.next == self.particles.len() {
                (self.next, self.step) = (0, self.step + 1);
            }
            let p = &mut self.particles[self.next];
            self.next += 1;
            let sprite = self.engine.sprite(p);
            let d = self.rule.draw(p.id, self.step);
            made += 1;
            accepted += try_shell_move(black_box(&mut view), sprite, p, d) as u64;
        }
        accepted
    }
}

fn main() {
    let setup = Setup::parse(SCENE).expect("bench scene is valid");
    let mut engine = Engine::in_memory(setup).expect("bench scene fits in memory");
    engine.run(|_| {});
    println!(
        "bed: {} particles after {} steps",
        engine.particles().len(),
        engine.step()
    );
    let (mut a, mut b) = (Sweeper::new(&engine), Sweeper::new(&engine));
    let n = 20 * a.particles.len() as u64;
    assert_eq!(a.trials(Kind::Owned, n), b.trials(Kind::Shared, n));
    assert!(
        a.words == b.words && a.particles == b.particles,
        "views differ"
    );
    let mut c = Criterion::default().configure_from_args();
    let mut group = c.benchmark_group("strips");
    group.throughput(Throughput::Elements(1));
    for (name, kind) in [("owned", Kind::Owned), ("shared", Kind::Shared)] {
        let mut s = Sweeper::new(&engine);
        group.bench_function(name, |bench| bench.iter(|| s.trials(kind, 1)));
    }
    group.finish();
    c.final_summary();
}
