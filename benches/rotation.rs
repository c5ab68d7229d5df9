//! What turning costs: a rotation trial against a translation trial of the
//! same d = 16 ellipsoid in the same settled bed, and a sphere packing with
//! and without a rotation block (a sphere never turns, so the two must cost
//! the same).
//!
//! The bed is packed without rotation; every particle then has orientation
//! 0. Translation trials use the shell move of the fixed sprite; rotation
//! trials turn by one lattice step of 10° within ±10° of the start on every
//! angle, so the 27 orientations they visit are all cached after the first
//! sweep ("once its maps are cached"), and use the turn move of the sprite
//! cache. One criterion iteration is one trial.
//!
//! Run: `cargo bench --bench rotation`.

use criterion::{Criterion, Throughput};
use std::hint::black_box;
use std::time::Duration;
use voxpack::bench::{MoveRule, try_shell_move, try_turn_move};
use voxpack::rng::stream;
use voxpack::{Engine, Grid, Particle, Setup};

/// A bed of 300 ellipsoids 16 × 10 × 10 voxels, with or without turning.
fn ellipsoid_scene(turning: bool) -> String {
    let rotation = if turning {
        "[species.rotation]\nstep = 10\nmax_deviation = [10, 10, 10]\nmax_change = 10\n"
    } else {
        ""
    };
    format!(
        "seed = 16\nrebound = 0.1\n[box]\nnx = 128\nny = 128\nnz = 128\n[insertion]\nper_event = 8\nevery = 30\n\
         [stop]\nmax_steps = 4000\n[[species]]\nshape = \"ellipsoid\"\nsize = [16, 10, 10]\ncount = 300\n{rotation}"
    )
}

fn sphere_scene(turning: bool) -> String {
    let rotation = if turning {
        "[species.rotation]\nstep = 5\ninitial = \"random\"\n"
    } else {
        ""
    };
    format!(
        "seed = 5\n[box]\nnx = 64\nny = 64\nnz = 96\n[insertion]\nper_event = 2\nevery = 2\n[stop]\nmax_steps = 600\n\
         [[species]]\nshape = \"sphere\"\ndiameter = 10\ncount = 150\n{rotation}"
    )
}

/// The settled bed of the fixed ellipsoids, copied so it can be moved in.
fn bed() -> (Engine, Grid, Vec<Particle>) {
    let mut engine = Engine::in_memory(Setup::parse(&ellipsoid_scene(false)).unwrap()).unwrap();
    engine.run(|_| {});
    let mut grid = Grid::in_memory(engine.grid().dims());
    grid.words_mut().copy_from_slice(engine.grid().words());
    let particles = engine.particles().to_vec();
    (engine, grid, particles)
}

fn trials(c: &mut Criterion) {
    let (fixed, mut grid, mut particles) = bed();
    let turning = Engine::in_memory(Setup::parse(&ellipsoid_scene(true)).unwrap()).unwrap();
    let catalog = turning.catalog();
    let rule = *catalog.rule(0).expect("the ellipsoid turns");
    let moves = MoveRule {
        seed: 16,
        rebound: 0.1,
        kick: 0.0,
    };
    let shells = fixed.catalog().get(0, 0);
    let mut group = c.benchmark_group("ellipsoid_d16");
    group.throughput(Throughput::Elements(1));
    group.measurement_time(Duration::from_secs(5));
    let mut step = 0u64;
    let mut i = 0usize;
    group.bench_function("translation", |b| {
        b.iter(|| {
            let p = &mut particles[i];
            let d = moves.draw(p.id, step);
            black_box(try_shell_move(&mut grid.view(), shells, p, d));
            i += 1;
            if i == particles.len() {
                (i, step) = (0, step + 1);
            }
        })
    });
    // The same bed, now turning: sprites of the cache.
    group.bench_function("rotation", |b| {
        b.iter(|| {
            let p = &mut particles[i];
            let mut rng = stream(16, p.id as u64, step);
            let d = moves.draw_from(&mut rng);
            let old = catalog.get(0, p.orient);
            let turned = match rule.draw(p.orient, 0, &mut rng) {
                Some(o) => try_turn_move(&mut grid.view(), old, catalog.get(0, o), p, d, o),
                None => try_turn_move(&mut grid.view(), old, old, p, d, p.orient),
            };
            black_box(turned);
            i += 1;
            if i == particles.len() {
                (i, step) = (0, step + 1);
            }
        })
    });
    group.finish();
    let stats = catalog.stats();
    println!(
        "rotation cache: {} sprites built, {} bytes",
        stats.built, stats.bytes
    );
}

fn sphere_packings(c: &mut Criterion) {
    let mut group = c.benchmark_group("sphere_packing");
    group.sample_size(10);
    for (name, turning) in [("rotation_off", false), ("rotation_on", true)] {
        let setup = Setup::parse(&sphere_scene(turning)).unwrap();
        group.bench_function(name, |b| {
            b.iter(|| {
                let mut e = Engine::in_memory(setup.clone()).unwrap();
                e.run(|_| {});
                black_box(e.moves())
            })
        });
    }
    group.finish();
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    trials(&mut c);
    sphere_packings(&mut c);
    c.final_summary();
}
