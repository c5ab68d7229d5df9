//! Sleeping (issue #7): particles that nothing near has moved for a while
//! skip their trials until a move wakes them; the run stays deterministic on
//! any thread count, resumable bit for bit, and a valid packing.

use crate::common::*;

/// Spheres entering one at a time, without `[sleeping]`.
fn awake() -> SceneBuilder {
    SceneBuilder::new(21)
        .rebound(0.1)
        .box_size(48, 48, 90)
        .insertion("per_event", 1)
        .insertion("every", 8)
        .max_steps(1400)
        .stop("settle_window", 1_000_000)
        .species(Species::sphere(8).count(120))
}

/// The same with sleeping: the bed below sleeps while newcomers land on it
/// and wake its top.
fn one_by_one() -> SceneBuilder {
    awake().sleeping("after", 10).sleeping("cell", 4)
}

fn engine_on_threads(text: &str, threads: usize) -> Engine {
    let mut e = engine(text);
    e.set_threads(threads).unwrap();
    e
}

#[test]
fn sleeping_runs_are_identical_on_any_thread_count_and_valid() {
    let mut runs = Vec::new();
    for threads in [1, 2, 3] {
        let mut e = engine_on_threads(&one_by_one().toml(), threads);
        e.run(|_| {});
        assert_redraw_invariant(&e);
        assert_inside_walls(&e);
        runs.push(e);
    }
    for e in &runs[1..] {
        assert!(e.grid().words() == runs[0].grid().words());
        assert_eq!(e.particles(), runs[0].particles());
        assert_eq!(e.moves(), runs[0].moves());
    }
    let m = runs[0].moves();
    // Some particle-steps of a bed at rest are skipped (few: beds of this
    // rule rattle, see runs/effects).
    assert!(m.slept > m.trials / 100, "{m:?}");
    let awake = run_scene(&awake().toml());
    assert_eq!(awake.moves().slept, 0);
    assert_eq!(
        m.trials + m.slept,
        awake.moves().trials,
        "every particle-step is a trial or a sleep"
    );
}

#[test]
fn sleepers_stay_put_and_wake_when_something_near_moves() {
    use std::collections::HashMap;
    let mut e = engine_on_threads(&one_by_one().toml(), 1);
    let mut sleepers: HashMap<u32, [i32; 3]> = HashMap::new();
    let (mut slept, mut woke, mut moved_asleep) = (0, 0, 0);
    e.run(|e| {
        // `asleep` now means: skipped in the coming step.
        let mut next = HashMap::new();
        for p in e.particles() {
            if let Some(pos) = sleepers.get(&p.id) {
                moved_asleep += (*pos != p.pos) as u32;
            }
            if e.asleep(p) {
                next.insert(p.id, p.pos);
            } else if sleepers.contains_key(&p.id) {
                woke += 1;
            }
        }
        slept += next.len();
        sleepers = next;
    });
    assert_eq!(moved_asleep, 0, "a sleeper moved");
    assert!(slept > 1000, "hardly anyone slept: {slept} particle-steps");
    assert!(woke > 10, "sleepers never woke: {woke}");
}

#[test]
fn shaking_wakes_everyone() {
    let text = one_by_one()
        .vibration("every", 400)
        .vibration("duration", 100)
        .vibration("start", 1100)
        .vibration("kick", 0.1)
        .toml();
    let mut e = engine_on_threads(&text, 1);
    let mut slept = Vec::new();
    e.run(|e| {
        if [1100, 1200].contains(&e.step()) {
            slept.push(e.moves().slept);
        }
    });
    assert!(slept[0] > 0);
    assert_eq!(slept[0], slept[1], "particles slept while the box shook");
}

#[test]
fn bad_sleeping_values_are_named() {
    // A value out of range: a value error on the key.
    for (block, needle) in [
        (awake().sleeping("after", 0), "sleeping.after"),
        (awake().sleeping("cell", 2), "sleeping.cell"),
    ] {
        let err = scene_error(&block.toml());
        assert!(
            matches!(&err, Error::SceneValue { key, .. } if key == needle),
            "{needle}: {err:?}"
        );
        assert!(err.to_string().contains(needle), "{needle}: {err}");
    }
    // An unknown key: a syntax error naming it.
    let err = scene_error(&awake().sleeping("every", 3).toml());
    assert!(matches!(err, Error::SceneSyntax { .. }), "{err:?}");
    let err = err.to_string();
    assert!(err.contains("unknown field `every`"), "every: {err}");
}

#[test]
fn a_sleeping_run_stopped_and_resumed_equals_the_straight_run() {
    let dir = tempdir();
    let scene = one_by_one().write(dir.path(), "s.toml");
    let voxpack = |args: &[&str]| {
        ok(voxpack(args));
    };
    let (straight, stopped) = (dir.path().join("straight"), dir.path().join("stopped"));
    let path = |p: &std::path::Path| p.to_str().unwrap().to_string();
    let scene = path(&scene);
    voxpack(&["run", &scene, "--out", &path(&straight), "-q", "-j", "1"]);
    voxpack(&[
        "run",
        &scene,
        "--out",
        &path(&stopped),
        "-q",
        "-j",
        "2",
        "--max-steps",
        "900",
    ]);
    voxpack(&[
        "resume",
        &path(&stopped),
        "--until",
        "1400",
        "-q",
        "-j",
        "1",
    ]);
    for f in ["box.bits", "particles.bin", "particles.csv"] {
        let (a, b) = (straight.join(f), stopped.join(f));
        assert!(
            std::fs::read(a).unwrap() == std::fs::read(b).unwrap(),
            "{f} differs"
        );
    }
    let table = std::fs::read(straight.join("particles.bin")).unwrap();
    let t = voxpack::checkpoint::table::decode_table(std::path::Path::new("t"), &table).unwrap();
    assert!(t.stamps.is_some(), "the table carries the change stamps");
}
