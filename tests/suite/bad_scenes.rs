//! Every malformed or impossible scene is refused with an error that names
//! the key and the limit; none panics. Each refusal is checked by the
//! error's variant and key, and by what its message says.

use crate::common::{Error, SceneBuilder, Species, scene, scene_error, tempdir};

/// The scene every test here breaks one key of.
fn good() -> SceneBuilder {
    SceneBuilder::new(1)
        .rebound(0.2)
        .box_size(40, 40, 40)
        .species(sphere())
}

/// The species of `good()`.
fn sphere() -> Species {
    Species::sphere(8).count(10)
}

/// `good()` with its species replaced by `s`.
fn with_species(s: Species) -> SceneBuilder {
    good().edit_species(0, |_| s)
}

/// The message of a scene refused with a value error on `key`.
fn refused_key(scene: &SceneBuilder, key: &str) -> String {
    refused_text_key(&scene.toml(), key)
}

fn refused_text_key(text: &str, want: &str) -> String {
    match scene_error(text) {
        Error::SceneValue { ref key, .. } if key == want => {}
        e => panic!("expected a value error on {want:?}, got {e:?}\n{text}"),
    }
    scene_error(text).to_string()
}

/// The message of a scene refused as bad TOML or a key of the wrong type
/// or name.
fn refused_syntax(scene: &SceneBuilder) -> String {
    refused_text_syntax(&scene.toml())
}

fn refused_text_syntax(text: &str) -> String {
    let e = scene_error(text);
    assert!(
        matches!(e, Error::SceneSyntax { .. }),
        "expected a syntax error, got {e:?}\n{text}"
    );
    e.to_string()
}

fn assert_mentions(msg: &str, parts: &[&str]) {
    for p in parts {
        assert!(msg.contains(p), "message {msg:?} does not mention {p:?}");
    }
}

#[test]
fn the_good_scene_is_accepted() {
    scene(&good().toml());
}

#[test]
fn zero_and_negative_sizes_are_refused() {
    assert_mentions(
        &refused_key(
            &with_species(Species::sphere(0).count(10)),
            "species[0].diameter",
        ),
        &["species[0].diameter", "> 0"],
    );
    assert_mentions(
        &refused_key(
            &with_species(Species::sphere(-3).count(10)),
            "species[0].diameter",
        ),
        &["species[0].diameter"],
    );
    assert_mentions(
        &refused_key(&good().set("box.nx", 0), "box.nx"),
        &["box.nx", "at least 2"],
    );
    // A negative box size does not fit the unsigned key: a syntax error
    // that names the key.
    assert_mentions(&refused_syntax(&good().set("box.nx", -40)), &["nx"]);
    let cuboid = with_species(Species::cuboid([4, 0, 4]).count(10));
    assert_mentions(
        &refused_key(&cuboid, "species[0].size"),
        &["species[0].size"],
    );
    let nan = with_species(Species::sphere(f64::NAN).count(10));
    assert_mentions(
        &refused_key(&nan, "species[0].diameter"),
        &["species[0].diameter", "finite"],
    );
}

#[test]
fn a_particle_wider_than_the_box_is_refused() {
    let msg = refused_key(
        &with_species(Species::sphere(40).count(10)),
        "species[0].size",
    );
    assert_mentions(&msg, &["species[0].size", "box.nx", "at least 41"]);
    let tall = with_species(Species::cylinder(4, 45).count(10));
    assert_mentions(
        &refused_key(&tall, "species[0].size"),
        &["box.nz", "at least 46"],
    );
}

#[test]
fn unknown_shapes_and_keys_are_refused() {
    assert_mentions(
        &refused_key(
            &with_species(sphere().set("shape", "blob")),
            "species[0].shape",
        ),
        &["species[0].shape", "blob", "sphere, ellipsoid"],
    );
    assert_mentions(
        &refused_syntax(&good().set("colour", 3)),
        &["unknown field", "colour"],
    );
    assert_mentions(
        &refused_syntax(&good().set("box.width", 3)),
        &["unknown field", "width"],
    );
    assert_mentions(
        &refused_syntax(&with_species(sphere().set("radius", 3))),
        &["radius"],
    );
    assert_mentions(&refused_syntax(&good().set("box.x", "mirror")), &["mirror"]);
    // A key that belongs to another shape.
    assert_mentions(
        &refused_key(
            &with_species(sphere().set("length", 3)),
            "species[0].length",
        ),
        &["species[0].length", "does not apply to a sphere"],
    );
    assert_mentions(
        &refused_key(
            &with_species(sphere().unset("diameter").set("size", vec![1, 2, 3])),
            "species[0].size",
        ),
        &["species[0]"],
    );
}

#[test]
fn rebound_outside_0_to_1_is_refused() {
    assert_mentions(
        &refused_key(&good().rebound(1.5), "rebound"),
        &["rebound", "0..=1"],
    );
    assert_mentions(
        &refused_key(&good().rebound(-0.1), "rebound"),
        &["rebound", "0..=1"],
    );
}

#[test]
fn empty_and_degenerate_scenes_are_refused() {
    assert_mentions(
        &refused_key(&with_species(sphere().count(0)), "species.count"),
        &["count", "at least one particle"],
    );
    assert_mentions(
        &refused_key(
            &with_species(Species::sphere(1.5).count(10)),
            "species[0].shape",
        ),
        &["species[0].shape", "no voxel"],
    );
    assert_mentions(
        &refused_key(&good().box_size(4, 4, 4).no_species(), "species"),
        &["species", "at least one"],
    );
    assert_mentions(
        &refused_key(&good().insertion("every", 0), "insertion.every"),
        &["insertion.every"],
    );
    assert_mentions(
        &refused_key(&good().max_steps(0), "stop.max_steps"),
        &["stop.max_steps"],
    );
    assert_mentions(&refused_text_syntax("this is not toml ["), &["<scene>"]);
}

#[test]
fn load_names_the_file_and_value_errors_name_the_key() {
    let dir = tempdir();
    let path = good().set("seed", "one").write(dir.path(), "bad.toml");
    let err = crate::common::load(&path).unwrap_err();
    assert!(matches!(err, Error::SceneSyntax { .. }));
    assert_mentions(&err.to_string(), &["bad.toml", "seed"]);
    let missing = crate::common::load(&dir.path().join("none.toml")).unwrap_err();
    assert!(
        crate::common::is_file_error(&missing, "none.toml"),
        "{missing:?}"
    );
    assert_mentions(&missing.to_string(), &["none.toml"]);
}
