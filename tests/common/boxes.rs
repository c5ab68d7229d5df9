//! Hand-built boxes for the statistics and export tests: solid blocks as
//! sprites, particles drawn at given anchors, and the `Packing` and
//! `Options` the statistics take, built without an engine.
#![allow(dead_code)]

use voxpack::stats::{BulkChoice, Options, Packing};
use voxpack::{Dims, Grid, Particle, Sprite, VoxelMap};

/// A solid block of `size` voxels as a sprite for `dims`.
pub fn block(size: [u32; 3], dims: &Dims) -> Sprite {
    let mut m = VoxelMap::empty(size);
    for k in 0..size[2] {
        for j in 0..size[1] {
            for i in 0..size[0] {
                m.set(i, j, k);
            }
        }
    }
    Sprite::new(&m, dims)
}

/// A box holding `placed` (species, anchor) particles of `sprites`, each
/// drawn once; panics if two overlap.
pub fn build(dims: Dims, sprites: &[Sprite], placed: &[(u16, [i32; 3])]) -> (Grid, Vec<Particle>) {
    let mut grid = Grid::in_memory(dims);
    let mut particles = Vec::new();
    {
        let mut view = grid.view();
        for (id, &(species, pos)) in placed.iter().enumerate() {
            let segs = &sprites[species as usize].full;
            let origin = pos.map(|v| v as i64);
            assert!(!view.hits(segs, origin), "particle {id} overlaps");
            view.draw(segs, origin);
            particles.push(Particle {
                id: id as u32,
                species,
                orient: 0,
                pos,
            });
        }
    }
    (grid, particles)
}

pub fn packing<'a>(
    grid: &'a Grid,
    particles: &'a [Particle],
    sprites: &'a Vec<Sprite>,
) -> Packing<'a> {
    Packing {
        grid,
        particles,
        sprites,
        species: sprites.len(),
        fixed: None,
        setup: None,
        drawn: false,
    }
}

pub fn options(margin: u32) -> Options {
    Options {
        bulk: BulkChoice::margin(margin),
        memory_bytes: 1 << 20,
    }
}

pub fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9 * (1.0 + b.abs())
}
