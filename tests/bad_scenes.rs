//! Every malformed or impossible scene is refused with an error that names
//! the key and the limit; none panics.

use voxpack::{Error, Setup};

const GOOD: &str = r#"
seed = 1
rebound = 0.2
[box]
nx = 40
ny = 40
nz = 40
[[species]]
shape = "sphere"
diameter = 8
count = 10
"#;

/// The error message of a scene that must be refused.
fn refused(text: &str) -> String {
    match Setup::parse(text) {
        Ok(_) => panic!("scene accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

fn assert_mentions(msg: &str, parts: &[&str]) {
    for p in parts {
        assert!(msg.contains(p), "message {msg:?} does not mention {p:?}");
    }
}

#[test]
fn the_good_scene_is_accepted() {
    Setup::parse(GOOD).unwrap();
}

#[test]
fn zero_and_negative_sizes_are_refused() {
    assert_mentions(
        &refused(&GOOD.replace("diameter = 8", "diameter = 0")),
        &["species[0].diameter", "> 0"],
    );
    assert_mentions(
        &refused(&GOOD.replace("diameter = 8", "diameter = -3")),
        &["species[0].diameter"],
    );
    assert_mentions(
        &refused(&GOOD.replace("nx = 40", "nx = 0")),
        &["box.nx", "at least 2"],
    );
    // A negative box size does not fit the unsigned key: a syntax error
    // that names the key.
    assert_mentions(&refused(&GOOD.replace("nx = 40", "nx = -40")), &["nx"]);
    let cuboid = GOOD.replace(
        "shape = \"sphere\"\ndiameter = 8",
        "shape = \"cuboid\"\nsize = [4, 0, 4]",
    );
    assert_mentions(&refused(&cuboid), &["species[0].size"]);
    let nan = GOOD.replace("diameter = 8", "diameter = nan");
    assert_mentions(&refused(&nan), &["species[0].diameter", "finite"]);
}

#[test]
fn a_particle_wider_than_the_box_is_refused() {
    let msg = refused(&GOOD.replace("diameter = 8", "diameter = 40"));
    assert_mentions(&msg, &["species[0].size", "box.nx", "at least 41"]);
    let tall = GOOD.replace(
        "shape = \"sphere\"\ndiameter = 8",
        "shape = \"cylinder\"\ndiameter = 4\nlength = 45",
    );
    assert_mentions(&refused(&tall), &["box.nz", "at least 46"]);
}

#[test]
fn unknown_shapes_and_keys_are_refused() {
    assert_mentions(
        &refused(&GOOD.replace("\"sphere\"", "\"blob\"")),
        &["species[0].shape", "blob", "sphere, ellipsoid"],
    );
    assert_mentions(
        &refused(&GOOD.replace("seed = 1", "seed = 1\ncolour = 3")),
        &["unknown field", "colour"],
    );
    assert_mentions(
        &refused(&GOOD.replace("nz = 40", "nz = 40\nwidth = 3")),
        &["unknown field", "width"],
    );
    assert_mentions(
        &refused(&GOOD.replace("count = 10", "count = 10\nradius = 3")),
        &["radius"],
    );
    assert_mentions(
        &refused(&GOOD.replace("nx = 40", "nx = 40\nx = \"mirror\"")),
        &["mirror"],
    );
    // A key that belongs to another shape.
    assert_mentions(
        &refused(&GOOD.replace("count = 10", "count = 10\nlength = 3")),
        &["species[0].length", "does not apply to a sphere"],
    );
    assert_mentions(
        &refused(&GOOD.replace("diameter = 8", "size = [1, 2, 3]")),
        &["species[0]"],
    );
}

#[test]
fn rebound_outside_0_to_1_is_refused() {
    assert_mentions(
        &refused(&GOOD.replace("rebound = 0.2", "rebound = 1.5")),
        &["rebound", "0..=1"],
    );
    assert_mentions(
        &refused(&GOOD.replace("rebound = 0.2", "rebound = -0.1")),
        &["rebound", "0..=1"],
    );
}

#[test]
fn empty_and_degenerate_scenes_are_refused() {
    assert_mentions(
        &refused(&GOOD.replace("count = 10", "count = 0")),
        &["count", "at least one particle"],
    );
    assert_mentions(
        &refused(&GOOD.replace("diameter = 8", "diameter = 1.5")),
        &["species[0].shape", "no voxel"],
    );
    assert_mentions(
        &refused("seed = 1\nspecies = []\n[box]\nnx = 4\nny = 4\nnz = 4\n"),
        &["species", "at least one"],
    );
    assert_mentions(
        &refused(&format!("{GOOD}\n[insertion]\nevery = 0\n")),
        &["insertion.every"],
    );
    assert_mentions(
        &refused(&format!("{GOOD}\n[stop]\nmax_steps = 0\n")),
        &["stop.max_steps"],
    );
    assert_mentions(&refused("this is not toml ["), &["<scene>"]);
}

#[test]
fn load_names_the_file_and_value_errors_name_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.toml");
    std::fs::write(&path, GOOD.replace("seed = 1", "seed = \"one\"")).unwrap();
    let err = Setup::load(&path).unwrap_err();
    assert!(matches!(err, Error::SceneSyntax { .. }));
    assert_mentions(&err.to_string(), &["bad.toml", "seed"]);
    let missing = Setup::load(&dir.path().join("none.toml")).unwrap_err();
    assert_mentions(&missing.to_string(), &["none.toml"]);
}
