//! Helpers shared by the end-to-end tests.
#![allow(dead_code)]

use std::path::PathBuf;
use voxpack::engine::redraw;
use voxpack::{Engine, Setup};

/// Path of a file in the repository.
pub fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(path)
}

/// Runs a scene given as TOML text to its stop.
pub fn run_scene(text: &str) -> Engine {
    let mut engine = Engine::in_memory(Setup::parse(text).expect("valid scene")).expect("engine");
    engine.run(|_| {});
    engine
}

/// Asserts the re-draw invariant: the box re-drawn from the particle table
/// (over the fixed voxels of a container or base, if any) equals the live
/// box bit for bit, and holds exactly the particles' and fixed voxels.
pub fn assert_redraw_invariant(engine: &Engine) {
    let grid = engine.grid();
    let again = engine.redrawn();
    assert!(
        again.words() == grid.words(),
        "re-drawn box differs from the live box"
    );
    if engine.fixed().is_none() {
        let plain = redraw(grid.dims(), engine.catalog(), engine.particles());
        assert!(plain.words() == grid.words(), "redraw differs from redrawn");
    }
    let expected: u64 = engine
        .particles()
        .iter()
        .map(|p| engine.sprite(p).voxels)
        .sum::<u64>()
        + engine.fixed().map_or(0, |f| f.voxels());
    assert_eq!(
        grid.count_solid(),
        expected,
        "solid voxels != sum of particle and fixed voxels"
    );
}

/// Asserts every particle lies inside the box on its wall axes and above
/// the floor and below the top.
pub fn assert_inside_walls(engine: &Engine) {
    let d = engine.grid().dims();
    for p in engine.particles() {
        let segs = &engine.sprite(p).full;
        let limits = [(d.nx, d.periodic_x), (d.ny, d.periodic_y), (d.nz, false)];
        for (a, &(n, periodic)) in limits.iter().enumerate() {
            let v = p.pos[a] as i64;
            if periodic {
                assert!(
                    v >= 0 && v < n as i64,
                    "particle {} axis {a} at {v} outside 0..{n}",
                    p.id
                );
            } else {
                assert!(
                    v + segs.lo[a] >= 0 && v + segs.hi[a] <= n as i64,
                    "particle {} leaves the box on axis {a}",
                    p.id
                );
            }
        }
    }
}

/// The 12 triangles of the cube [0, side]^3, as an STL file holds them.
pub fn cube_mesh(side: f64) -> Vec<[[f64; 3]; 3]> {
    let c = |i: u32| {
        [
            (i & 1) as f64 * side,
            (i >> 1 & 1) as f64 * side,
            (i >> 2 & 1) as f64 * side,
        ]
    };
    [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ]
    .iter()
    .flat_map(|q| [[c(q[0]), c(q[1]), c(q[2])], [c(q[0]), c(q[2]), c(q[3])]])
    .collect()
}
