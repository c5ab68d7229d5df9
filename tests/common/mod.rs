//! Helpers shared by the end-to-end tests.
#![allow(dead_code)]

use std::path::PathBuf;
use voxpack::engine::redraw;
use voxpack::{Engine, Scene};

/// Path of a file in the repository.
pub fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(path)
}

/// Runs a scene given as TOML text to its stop.
pub fn run_scene(text: &str) -> Engine {
    let mut engine = Engine::in_memory(Scene::parse(text).expect("valid scene")).expect("engine");
    engine.run(|_| {});
    engine
}

/// Asserts the re-draw invariant: the box re-drawn from the particle table
/// equals the live box bit for bit, and holds exactly the particles' voxels.
pub fn assert_redraw_invariant(engine: &Engine) {
    let grid = engine.grid();
    let again = redraw(grid.dims(), engine.sprites(), engine.particles());
    assert!(again.words() == grid.words(), "re-drawn box differs from the live box");
    let expected: u64 = engine.particles().iter().map(|p| engine.sprites()[p.species as usize].voxels).sum();
    assert_eq!(grid.count_solid(), expected, "solid voxels != sum of particle voxels");
}

/// Asserts every particle lies inside the box on its wall axes and above
/// the floor and below the top.
pub fn assert_inside_walls(engine: &Engine) {
    let d = engine.grid().dims();
    for p in engine.particles() {
        let e = engine.sprites()[p.species as usize].extent;
        let limits = [(d.nx, d.periodic_x), (d.ny, d.periodic_y), (d.nz, false)];
        for a in 0..3 {
            let (n, periodic) = limits[a];
            if periodic {
                assert!(p.pos[a] < n, "particle {} axis {a} at {} >= {n}", p.id, p.pos[a]);
            } else {
                assert!(p.pos[a] + e[a] <= n, "particle {} leaves the box on axis {a}", p.id);
            }
        }
    }
}
