//! Effects a scene can call for (issue #7): vibration. An effect that is
//! off leaves the packing exactly as the reference rule makes it.

use crate::common::*;

/// 120 spheres of d = 8 poured four at a time, run long past settling.
fn bed() -> SceneBuilder {
    SceneBuilder::new(14)
        .rebound(0.1)
        .box_size(48, 48, 70)
        .insertion("per_event", 4)
        .max_steps(1200)
        .stop("settle_window", 1_000_000)
        .species(Species::sphere(8).count(120))
}

/// `bed()` with a `[vibration]` of `keys`.
fn with_vibration(keys: &[(&str, Value)]) -> String {
    keys.iter()
        .fold(bed(), |b, (k, v)| b.vibration(k, v.clone()))
        .toml()
}

#[test]
fn vibration_that_never_shakes_or_changes_nothing_leaves_the_run_alone() {
    let plain = run_scene(&bed().toml());
    // Periods that start after the run ends.
    let later = run_scene(&with_vibration(&[
        ("every", 100.into()),
        ("duration", 10.into()),
        ("start", 5000.into()),
        ("kick", 0.5.into()),
    ]));
    // Shaking with the scene's own rebound and no kicks.
    let same = run_scene(&with_vibration(&[
        ("every", 100.into()),
        ("duration", 50.into()),
    ]));
    for other in [&later, &same] {
        assert!(other.grid().words() == plain.grid().words());
        assert_eq!(other.particles(), plain.particles());
    }
}

#[test]
fn kicks_lift_a_settled_bed_while_it_shakes_and_it_settles_back() {
    // All in by step 30; from step 600 shake for 100 steps every 300.
    let text = with_vibration(&[
        ("every", 300.into()),
        ("duration", 100.into()),
        ("start", 600.into()),
        ("rebound", 0.5.into()),
        ("kick", 0.2.into()),
    ]);
    let mut e = engine(&text);
    let mut at = std::collections::HashMap::new();
    e.run(|e| {
        if [600, 700, 900].contains(&e.step()) {
            at.insert(e.step(), e.mean_height());
        }
    });
    assert!(
        at[&700] > at[&600] + 0.5,
        "shaking did not lift the bed: {at:?}"
    );
    assert!(
        at[&900] < at[&700],
        "the bed did not settle back after shaking: {at:?}"
    );
    assert_redraw_invariant(&e);
    assert_inside_walls(&e);
}

#[test]
fn bad_vibration_keys_are_refused_with_their_names() {
    let every = |e: i64, d: i64| vec![("every", Value::from(e)), ("duration", Value::from(d))];
    let and = |mut keys: Vec<(&'static str, Value)>, k, v: Value| {
        keys.push((k, v));
        keys
    };
    // A value out of range: a value error on the key.
    for (keys, key) in [
        (every(0, 1), "vibration.every"),
        (every(10, 11), "vibration.duration"),
        (
            and(every(10, 5), "rebound", 1.5.into()),
            "vibration.rebound",
        ),
        (and(every(10, 5), "kick", (-0.1).into()), "vibration.kick"),
    ] {
        let text = with_vibration(&keys);
        let err = scene_error(&text);
        assert!(
            matches!(&err, Error::SceneValue { key: k, .. } if k == key),
            "{keys:?}: {err:?}"
        );
        assert!(err.to_string().contains(key), "{keys:?}: {err}");
    }
    // An unknown key: a syntax error naming it.
    let keys = and(every(10, 5), "shake", 1.into());
    let err = scene_error(&with_vibration(&keys));
    assert!(matches!(err, Error::SceneSyntax { .. }), "{err:?}");
    assert!(err.to_string().contains("shake"), "{keys:?}: {err}");
}
