//! One whole small packing per iteration: from `Engine::in_memory` to the
//! stop rule, on the calling thread. Throughput is counted in the packing's
//! trial moves, so criterion also prints trial moves per second.
//!
//! Run: `cargo bench --bench packing`. With `PACKING_ONCE=1` the binary
//! packs once and exits, for instruction counts under callgrind.

use criterion::{Criterion, Throughput, criterion_group};
use std::hint::black_box;
use std::time::Duration;
use voxpack::{Engine, Setup};

/// 200 spheres of diameter 8 settling in a periodic box 64 wide: a bed
/// about five layers deep.
const SCENE: &str = r#"
seed = 42
rebound = 0.1
[box]
nx = 64
ny = 64
nz = 96
x = "periodic"
y = "periodic"
[insertion]
per_event = 8
every = 20
attempts = 40
give_up_after = 1000
[stop]
max_steps = 20000
settle_window = 200
settle_tolerance = 0.05
[[species]]
shape = "sphere"
diameter = 8
count = 200
"#;

fn pack(setup: &Setup) -> Engine {
    let mut engine = Engine::in_memory(setup.clone()).expect("bench scene fits in memory");
    engine.run(|_| {});
    engine
}

fn packing(c: &mut Criterion) {
    let scene = Setup::parse(SCENE).expect("bench scene is valid");
    let reference = pack(&scene);
    let trials = reference.moves().trials;
    println!(
        "packing: {} particles, {} after {} steps, {trials} trial moves ({} accepted)",
        reference.particles().len(),
        reference.stop_reason().expect("the run ended"),
        reference.step(),
        reference.moves().accepted,
    );
    let mut group = c.benchmark_group("packing");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(10))
        .throughput(Throughput::Elements(trials));
    group.bench_function("spheres_d8_200", |b| {
        b.iter(|| {
            let engine = pack(black_box(&scene));
            assert_eq!(engine.moves().trials, trials);
            black_box(engine.step())
        })
    });
    group.finish();
}

criterion_group!(benches, packing);

fn main() {
    if std::env::var_os("PACKING_ONCE").is_some() {
        let engine = pack(&Setup::parse(SCENE).expect("bench scene is valid"));
        println!(
            "{} trial moves, {} accepted",
            engine.moves().trials,
            engine.moves().accepted
        );
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
