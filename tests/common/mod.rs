//! Helpers shared by the integration tests: the one place that builds a
//! scene or an engine from scene text (so that a change of the library's
//! scene or engine API touches this folder only), the invariants every
//! packing keeps, temporary folders and a cube mesh. The submodules hold
//! the CLI runner (`cli`), the scene builder (`builder`), hand-built boxes
//! (`boxes`), the readers of exported volumes (`readers`), the Python
//! readers users open them with (`python`), the counting allocator
//! (`alloc`) and the mutation fuzzer (`fuzz`).
#![allow(dead_code)]

pub mod alloc;
pub mod boxes;
pub mod builder;
pub mod cli;
pub mod fuzz;
pub mod mpi;
pub mod python;
pub mod readers;

pub use builder::{SceneBuilder, Species, Value};
pub use cli::{bin, ok, run_quiet, s, spawn, stderr, stdout, text, voxpack, write_file};
pub use voxpack::{Engine, Error, Grid, Scene, Setup};

use std::path::{Path, PathBuf};
use voxpack::engine::redraw;

/// Path of a file in the repository.
pub fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(path)
}

/// A fresh temporary folder, removed when dropped.
pub fn tempdir() -> tempfile::TempDir {
    tempfile::tempdir().expect("a temporary folder")
}

/// The setup of the scene `text`, or the library's error.
pub fn parse(text: &str) -> voxpack::Result<Setup> {
    Setup::parse(text)
}

/// The setup of the scene `text`, which must be valid.
pub fn scene(text: &str) -> Setup {
    parse(text).unwrap_or_else(|e| panic!("invalid scene: {e}\n{text}"))
}

/// The error of a scene that must be refused.
pub fn scene_error(text: &str) -> Error {
    match parse(text) {
        Ok(_) => panic!("scene accepted:\n{text}"),
        Err(e) => e,
    }
}

/// The setup of the scene file at `path`, or the library's error.
pub fn load(path: &Path) -> voxpack::Result<Setup> {
    Setup::load(path)
}

/// The setup of the scene file at `path`, which must be valid.
pub fn load_scene(path: &Path) -> Setup {
    load(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The scene file at `path` as written, before it is checked (to change a
/// key the way a command-line override does).
pub fn raw_scene(path: &Path) -> Scene {
    Scene::load(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// An in-memory engine for `setup`, not yet stepped.
pub fn engine_of(setup: Setup) -> Engine {
    Engine::in_memory(setup).expect("engine")
}

/// An engine for `setup` on the box `grid` (e.g. a sparse mapped file).
pub fn engine_on(setup: Setup, grid: Grid) -> Engine {
    Engine::new(setup, grid).expect("engine")
}

/// An in-memory engine for the scene of `text`, not yet stepped.
pub fn engine(text: &str) -> Engine {
    engine_of(scene(text))
}

/// An in-memory engine for the scene file at `path`, not yet stepped.
pub fn engine_at(path: &Path) -> Engine {
    engine_of(load_scene(path))
}

/// Runs a scene given as TOML text to its stop.
pub fn run_scene(text: &str) -> Engine {
    let mut engine = engine(text);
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

/// 120 particles of two species (the spheres in two size classes) in a
/// walled 70 × 26 × 40 box, stopped at step 250: the scene of the export
/// and stats tests.
pub const EXPORT_SCENE: &str = r#"
seed = 11
[box]
nx = 70
ny = 26
nz = 40
x = "wall"
[stop]
max_steps = 250
[output]
bulk_margin = 3
[[species]]
name = "ball"
shape = "sphere"
count = 60
[species.sizes]
table = [[5.0, 0.5], [7.0, 0.5]]
[[species]]
name = "brick"
shape = "cuboid"
size = [9, 4, 3]
count = 60
"#;

/// Whether `e` is an error about the file `name` (missing, unreadable or
/// not what it should hold): the one place that knows which variants say
/// so, `Error::Io` (missing, unreadable) and `Error::Corrupt` (it holds what
/// it cannot).
pub fn is_file_error(e: &Error, name: &str) -> bool {
    matches!(e, Error::Io { path, .. } | Error::Corrupt { path, .. } if path.ends_with(name))
}
