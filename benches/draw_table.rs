//! Opening a run folder draws its box from the particle table
//! (`engine/draw_table.rs`). 64,000 spheres of d = 8 on a lattice fill a
//! box of 720 × 720 × 90 (5.8 MiB): the table is shuffled, as a
//! checkpoint's records by id lie scattered over the box. Drawn in table
//! order against drawn bottom to top (what `draw_table` does: neighbours in
//! the box, so its words stay in cache), each one pass per particle
//! (`GridView::draw_hits`); and `draw_table` itself (the sort included).
//! The same box either way (checked).

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use voxpack::{Engine, Grid, Particle, Setup};

const SIDE: i32 = 80;
const LAYERS: i32 = 10;

fn setup() -> Setup {
    let n = SIDE * SIDE * LAYERS;
    Setup::parse(&format!(
        "seed = 1\n[box]\nnx = {}\nny = {}\nnz = {}\n[[species]]\nshape = \"sphere\"\ndiameter = 8\ncount = {n}\n",
        9 * SIDE,
        9 * SIDE,
        9 * LAYERS
    ))
    .unwrap()
}

/// The lattice, in a shuffled order of ids.
fn table() -> Vec<Particle> {
    let mut spots: Vec<[i32; 3]> = (0..LAYERS)
        .flat_map(|k| (0..SIDE).flat_map(move |j| (0..SIDE).map(move |i| [9 * i, 9 * j, 9 * k])))
        .collect();
    let mut x = 0x9e37_79b9_7f4a_7c15u64;
    for i in (1..spots.len()).rev() {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        spots.swap(i, (x % (i as u64 + 1)) as usize);
    }
    spots
        .into_iter()
        .enumerate()
        .map(|(id, pos)| Particle {
            id: id as u32,
            species: 0,
            orient: 0,
            pos,
        })
        .collect()
}

fn engine() -> Engine {
    let state = Engine::in_memory(setup()).unwrap().state();
    Engine::resume(setup(), Grid::in_memory(setup().dims()), table(), state).unwrap()
}

/// The box of `order` drawn into an empty one.
fn drawn(e: &Engine, order: &[usize]) -> Grid {
    let mut grid = Grid::in_memory(e.grid().dims());
    let mut view = grid.view();
    for &i in order {
        let p = &e.particles()[i];
        let hit = view.draw_hits(&e.sprite(p).full, p.origin());
        assert!(!hit);
    }
    grid
}

fn draw_table(c: &mut Criterion) {
    let e = engine();
    // The engine holds the table by id: positions scattered.
    let by_id: Vec<usize> = (0..e.particles().len()).collect();
    let mut bottom_up = by_id.clone();
    bottom_up.sort_unstable_by_key(|&i| {
        let p = &e.particles()[i];
        (p.pos[2], p.pos[1], p.pos[0])
    });
    let mut whole = engine();
    whole.draw_table().unwrap();
    assert_eq!(drawn(&e, &by_id).words(), whole.grid().words());
    assert_eq!(drawn(&e, &bottom_up).words(), whole.grid().words());
    let mut group = c.benchmark_group("draw_table_64000_spheres");
    group.sample_size(10);
    group.bench_function("by_id", |b| b.iter(|| drawn(&e, black_box(&by_id))));
    group.bench_function("bottom_to_top", |b| {
        b.iter(|| drawn(&e, black_box(&bottom_up)))
    });
    group.bench_function("draw_table", |b| {
        b.iter_batched(
            engine,
            |mut e| e.draw_table().unwrap(),
            criterion::BatchSize::LargeInput,
        )
    });
    group.finish();
}

criterion_group!(benches, draw_table);
criterion_main!(benches);
