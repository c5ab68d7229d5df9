//! The fuzzer's seeds: the example scenes of `runs/` and the small scenes
//! and shape files of `tests/fuzz/seeds/`, and the files every mutant finds
//! beside it (the shape files and the base map the seed scenes name).

use std::path::Path;

/// What a mutant is fed to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A scene file: `check`, then a short `run` when check accepts it.
    Scene,
    /// A shape file: `shape FILE`.
    Shape,
}

/// One seed input.
#[derive(Clone, Debug)]
pub struct Seed {
    /// Relative to the repository root.
    pub path: &'static str,
    pub kind: Kind,
    /// Whether raw binary fields may be overwritten (not only text).
    pub binary: bool,
}

const fn scene(path: &'static str) -> Seed {
    Seed {
        path,
        kind: Kind::Scene,
        binary: false,
    }
}

const fn shape(path: &'static str, binary: bool) -> Seed {
    Seed {
        path,
        kind: Kind::Shape,
        binary,
    }
}

/// Every seed: mutant i of a session is made from seed i mod the length
/// of this list, so a change of the list changes the mutants (the figures
/// say which commit made them).
pub const SEEDS: &[Seed] = &[
    scene("runs/examples/spheres.toml"),
    scene("runs/examples/mixture.toml"),
    scene("runs/examples/platelets.toml"),
    scene("runs/examples/stl_mixture/scene.toml"),
    scene("runs/rotation/platelets-flat.toml"),
    scene("runs/rotation/platelets-tilting.toml"),
    scene("runs/rotation/platelets-turning.toml"),
    scene("runs/effects/coating.toml"),
    scene("runs/effects/coating-flat.toml"),
    scene("runs/effects/cylinder.toml"),
    scene("runs/effects/cylinder-box.toml"),
    scene("runs/effects/spheres-shaken.toml"),
    scene("runs/effects/spheres-still.toml"),
    scene("runs/accuracy/scenes/sphere-d06.toml"),
    scene("runs/accuracy/scenes/freefall-8x8x16.toml"),
    scene("runs/accuracy/scenes/ellipsoid-16x8x8-step10-change30.toml"),
    scene("tests/fuzz/seeds/files.toml"),
    scene("tests/fuzz/seeds/analytic.toml"),
    shape("tests/fuzz/seeds/octahedron.stl", false),
    shape("tests/fuzz/seeds/octahedron_binary.stl", true),
    shape("tests/fuzz/seeds/ball.npy", true),
    shape("tests/fuzz/seeds/brick.nhdr", false),
    shape("tests/fuzz/seeds/slab.nrrd", true),
    shape("runs/examples/stl_mixture/torus.stl", true),
];

/// The files copied beside every mutant, by name: what the seed scenes and
/// headers name (`file = "ball.npy"`, `data file: brick.raw`).
pub const BESIDE: &[&str] = &[
    "tests/fuzz/seeds/ball.npy",
    "tests/fuzz/seeds/brick.nhdr",
    "tests/fuzz/seeds/brick.raw",
    "tests/fuzz/seeds/slab.nrrd",
    "tests/fuzz/seeds/octahedron.stl",
    "tests/fuzz/seeds/octahedron_binary.stl",
    "tests/fuzz/seeds/base.csv",
    "runs/examples/stl_mixture/torus.stl",
];

/// The kind of an input by its extension (`None`: not an input).
pub fn kind_of(path: &Path) -> Option<Kind> {
    match path.extension()?.to_str()? {
        "toml" => Some(Kind::Scene),
        "stl" | "npy" | "nhdr" | "nrrd" => Some(Kind::Shape),
        _ => None,
    }
}

/// Copies the [`BESIDE`] files into `dir`.
pub fn lay_out_beside(repo: &Path, dir: &Path) {
    for f in BESIDE {
        let from = repo.join(f);
        let to = dir.join(from.file_name().unwrap());
        std::fs::copy(&from, &to).unwrap_or_else(|e| panic!("{}: {e}", from.display()));
    }
}
