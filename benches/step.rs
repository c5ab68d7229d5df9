//! One time step of a packing at 1 and 2 threads: the slab-parallel sweep
//! (two parallel phases and the serial remainder) with its serial overhead
//! (sorting into sweep order, planning the slabs).
//!
//! A bed of 6,000 spheres of diameter 10 in a periodic 192 × 192 × 240 box
//! is packed for 1,500 steps (all particles in, the bed settling), then
//! each criterion iteration is one `Engine::step_once`. The two engines are
//! built the same way and differ only in their thread count, so they step
//! through the same states (the result does not depend on the threads).
//!
//! Run: `cargo bench --bench step`.

use criterion::{Criterion, Throughput};
use std::time::Duration;
use voxpack::{Engine, Setup};

const SCENE: &str = r#"
seed = 12
rebound = 0.1
[box]
nx = 192
ny = 192
nz = 240
[insertion]
per_event = 8
every = 2
[stop]
max_steps = 1000000
settle_window = 1000000
[[species]]
shape = "sphere"
diameter = 10
count = 6000
"#;

fn bed(threads: usize) -> Engine {
    let mut engine = Engine::in_memory(Setup::parse(SCENE).unwrap()).unwrap();
    engine.set_threads(threads).unwrap();
    for _ in 0..1500 {
        engine.step_once();
    }
    engine
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    let mut group = c.benchmark_group("time_step");
    group.sample_size(30);
    group.measurement_time(Duration::from_secs(10));
    for threads in [1, 2] {
        let mut engine = bed(threads);
        group.throughput(Throughput::Elements(engine.particles().len() as u64));
        group.bench_function(format!("threads_{threads}"), |b| {
            b.iter(|| engine.step_once())
        });
    }
    group.finish();
    c.final_summary();
}
