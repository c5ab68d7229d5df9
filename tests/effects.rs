//! Effects a scene can call for (issue #7): vibration. An effect that is
//! off leaves the packing exactly as the reference rule makes it.

mod common;

use common::*;
use voxpack::{Engine, Setup};

const BED: &str = r#"
seed = 14
rebound = 0.1
[box]
nx = 48
ny = 48
nz = 70
[insertion]
per_event = 4
[stop]
max_steps = 1200
settle_window = 1000000
[[species]]
shape = "sphere"
diameter = 8
count = 120
"#;

fn with_vibration(block: &str) -> String {
    BED.replace("[[species]]", &format!("[vibration]\n{block}\n[[species]]"))
}

#[test]
fn vibration_that_never_shakes_or_changes_nothing_leaves_the_run_alone() {
    let plain = run_scene(BED);
    // Periods that start after the run ends.
    let later = run_scene(&with_vibration(
        "every = 100\nduration = 10\nstart = 5000\nkick = 0.5",
    ));
    // Shaking with the scene's own rebound and no kicks.
    let same = run_scene(&with_vibration("every = 100\nduration = 50"));
    for other in [&later, &same] {
        assert!(other.grid().words() == plain.grid().words());
        assert_eq!(other.particles(), plain.particles());
    }
}

#[test]
fn kicks_lift_a_settled_bed_while_it_shakes_and_it_settles_back() {
    // All in by step 30; from step 600 shake for 100 steps every 300.
    let text =
        with_vibration("every = 300\nduration = 100\nstart = 600\nrebound = 0.5\nkick = 0.2");
    let mut e = Engine::in_memory(Setup::parse(&text).unwrap()).unwrap();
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
    for (block, key) in [
        ("every = 0\nduration = 1", "vibration.every"),
        ("every = 10\nduration = 11", "vibration.duration"),
        (
            "every = 10\nduration = 5\nrebound = 1.5",
            "vibration.rebound",
        ),
        ("every = 10\nduration = 5\nkick = -0.1", "vibration.kick"),
        ("every = 10\nduration = 5\nshake = 1", "shake"),
    ] {
        let err = Setup::parse(&with_vibration(block))
            .unwrap_err()
            .to_string();
        assert!(err.contains(key), "{block}: {err}");
    }
}
