//! What each effect of a scene costs per trial move, and that an effect
//! switched off costs nothing (issue #7).
//!
//! Two settled beds, packed once: 2,000 spheres of diameter 10, and 1,200
//! turning ellipsoids 14 × 14 × 6 (15° steps). Each criterion iteration is
//! one sweep of the whole bed from the same saved state (box and table
//! copied back before each, outside the timing), with:
//!
//! - `reference_rule_alone`: a loop of the reference rule and nothing else
//!   (stream, draw, shell move), as a build without effects would run it;
//! - `kernel_off`: the engine's kernel compiled for a scene without effects;
//! - `kernel_all_compiled_in`: the kernel compiled with turning, kicks and
//!   sleeping, on a scene that uses none of them (what one general kernel
//!   would cost);
//! - `vibration_on`: shaking, kick 0.2, rebound 0.5;
//! - `sleeping_on`: the pre-pass that marks sleepers, then the sweep that
//!   skips them and stamps accepted moves (stamps from a run with sleeping);
//! - ellipsoids `rotation_off` / `rotation_on`: a bed of the ellipsoids
//!   without a rotation block (they keep their orientation), and the bed of
//!   turning ones.
//!
//! Throughput is in particles per sweep, so criterion's time per element
//! is the time per particle-step. Run: `cargo bench --bench effects`.

use criterion::{BatchSize, Criterion, Throughput};
use std::hint::black_box;
use std::time::Duration;
use voxpack::bench::{Effects, Hints, MoveRule, Stamps, SweepContext, sweep_slab, try_shell_move};
use voxpack::grid::Grid;
use voxpack::rng::stream;
use voxpack::scene::Sleeping;
use voxpack::{Engine, Particle, Setup};

const SPHERES: &str = r#"
seed = 5
rebound = 0.1
[box]
nx = 128
ny = 128
nz = 160
[insertion]
per_event = 8
every = 2
[stop]
max_steps = 1500
settle_window = 1000000
[sleeping]
after = 30
cell = 8
[[species]]
shape = "sphere"
diameter = 10
count = 2000
"#;

const ELLIPSOIDS: &str = r#"
seed = 5
rebound = 0.1
[box]
nx = 128
ny = 128
nz = 160
[insertion]
per_event = 6
every = 2
[stop]
max_steps = 1500
settle_window = 1000000
[[species]]
shape = "ellipsoid"
size = [14, 14, 6]
count = 1200
[species.rotation]
step = 15
"#;

/// A packed bed to sweep again and again from the same state.
struct Bed {
    engine: Engine,
    particles: Vec<Particle>,
}

impl Bed {
    fn new(scene: &str) -> Bed {
        let mut engine = Engine::in_memory(Setup::parse(scene).unwrap()).unwrap();
        engine.run(|_| {});
        let mut particles = engine.particles().to_vec();
        particles.sort_unstable_by(Particle::sweep_order);
        Bed { engine, particles }
    }

    fn copy(&self) -> (Grid, Vec<Particle>) {
        let src = self.engine.grid();
        let mut grid = Grid::in_memory(src.dims());
        grid.words_mut().copy_from_slice(src.words());
        (grid, self.particles.clone())
    }

    fn rule(&self) -> MoveRule {
        self.engine.rule_at(self.engine.step())
    }
}

/// One sweep of the whole bed from the copy `state` with `effects`: the
/// sleepers marked first when there are `stamps`.
fn sweep_all(
    bed: &Bed,
    (mut grid, mut particles): (Grid, Vec<Particle>),
    effects: Effects,
    rule: MoveRule,
    stamps: Option<&Stamps>,
) -> u64 {
    let step = bed.engine.step();
    let mut moved = vec![false; particles.len()];
    if let Some(s) = stamps {
        s.mark_sleepers(&particles, bed.engine.catalog(), step, &mut moved, None);
    }
    let cx = SweepContext {
        hints: &Hints::default(),
        catalog: bed.engine.catalog(),
        rule,
        step,
        stamps,
    };
    let counts = sweep_slab(effects, &mut grid.view(), &mut particles, &mut moved, cx);
    black_box(counts.accepted)
}

/// One sweep of the reference rule alone.
fn reference_alone(bed: &Bed, (mut grid, mut particles): (Grid, Vec<Particle>)) -> u64 {
    let (rule, step) = (bed.rule(), bed.engine.step());
    let mut view = grid.view();
    let mut accepted = 0;
    for p in &mut particles {
        let d = rule.draw_with::<false>(&mut stream(rule.seed, p.id as u64, step));
        accepted += try_shell_move(&mut view, bed.engine.sprite(p), p, d) as u64;
    }
    black_box(accepted)
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    let spheres = Bed::new(SPHERES);
    let awake = Bed::new(&SPHERES.replace("[sleeping]\nafter = 30\ncell = 8\n", ""));
    let live = spheres.engine.stamps().expect("the scene sleeps");
    let mut stamps = Stamps::new(
        spheres.engine.grid().dims(),
        &Sleeping {
            after: 30,
            cell: 8,
            rattle: 0,
        },
    );
    assert!(stamps.restore(&live.values()));

    let mut group = c.benchmark_group("effects_spheres");
    group.sample_size(40);
    group.measurement_time(Duration::from_secs(6));
    group.throughput(Throughput::Elements(awake.particles.len() as u64));
    let off = Effects::default();
    let all = Effects {
        turn: true,
        kick: true,
        sleep: true,
    };
    let shaking = MoveRule {
        rebound: 0.5,
        kick: 0.2,
        ..awake.rule()
    };
    let batch = BatchSize::LargeInput;
    group.bench_function("reference_rule_alone", |b| {
        b.iter_batched(|| awake.copy(), |s| reference_alone(&awake, s), batch)
    });
    let sweeps: [(&str, &Bed, Effects, MoveRule, Option<&Stamps>); 5] = [
        ("kernel_off", &awake, off, awake.rule(), None),
        ("kernel_all_compiled_in", &awake, all, awake.rule(), None),
        (
            "vibration_on",
            &awake,
            Effects { kick: true, ..off },
            shaking,
            None,
        ),
        ("sleeping_off", &spheres, off, spheres.rule(), None),
        (
            "sleeping_on",
            &spheres,
            Effects { sleep: true, ..off },
            spheres.rule(),
            Some(&stamps),
        ),
    ];
    for (name, bed, effects, rule, stamps) in sweeps {
        group.bench_function(name, |b| {
            b.iter_batched(
                || bed.copy(),
                |s| sweep_all(bed, s, effects, rule, stamps),
                batch,
            )
        });
    }
    group.finish();

    let mut group = c.benchmark_group("effects_ellipsoids");
    group.sample_size(30);
    group.measurement_time(Duration::from_secs(6));
    let fixed = ELLIPSOIDS.replace("[species.rotation]\nstep = 15\n", "");
    for (name, scene, turn) in [
        ("rotation_off", &fixed[..], false),
        ("rotation_on", ELLIPSOIDS, true),
    ] {
        let bed = Bed::new(scene);
        group.throughput(Throughput::Elements(bed.particles.len() as u64));
        let k = Effects { turn, ..off };
        group.bench_function(name, |b| {
            b.iter_batched(
                || bed.copy(),
                |s| sweep_all(&bed, s, k, bed.rule(), None),
                batch,
            )
        });
    }
    group.finish();
    c.final_summary();
}
