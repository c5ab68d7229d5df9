//! Sleeping (issue #7): particles that nothing near has moved for a while
//! skip their trials until a move wakes them; the run stays deterministic on
//! any thread count, resumable bit for bit, and a valid packing.

mod common;

use common::*;
use voxpack::{Engine, Setup};

/// Spheres entering one at a time: the bed below sleeps while newcomers
/// land on it and wake its top.
const ONE_BY_ONE: &str = r#"
seed = 21
rebound = 0.1
[box]
nx = 48
ny = 48
nz = 90
[insertion]
per_event = 1
every = 8
[stop]
max_steps = 1400
settle_window = 1000000
[sleeping]
after = 10
cell = 4
[[species]]
shape = "sphere"
diameter = 8
count = 120
"#;

fn engine(text: &str, threads: usize) -> Engine {
    let mut e = Engine::in_memory(Setup::parse(text).unwrap()).unwrap();
    e.set_threads(threads).unwrap();
    e
}

#[test]
fn sleeping_runs_are_identical_on_any_thread_count_and_valid() {
    let mut runs = Vec::new();
    for threads in [1, 2, 3] {
        let mut e = engine(ONE_BY_ONE, threads);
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
    let awake = run_scene(&ONE_BY_ONE.replace("[sleeping]\nafter = 10\ncell = 4\n", ""));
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
    let mut e = engine(ONE_BY_ONE, 1);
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
    let text = ONE_BY_ONE.replace(
        "[sleeping]",
        "[vibration]\nevery = 400\nduration = 100\nstart = 1100\nkick = 0.1\n[sleeping]",
    );
    let mut e = engine(&text, 1);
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
    for (block, needle) in [
        ("after = 0", "sleeping.after"),
        ("cell = 2", "sleeping.cell"),
        ("every = 3", "unknown field `every`"),
    ] {
        let text = ONE_BY_ONE.replace("after = 10\ncell = 4", block);
        let err = Setup::parse(&text).unwrap_err().to_string();
        assert!(err.contains(needle), "{block}: {err}");
    }
}

#[test]
fn a_sleeping_run_stopped_and_resumed_equals_the_straight_run() {
    use std::process::Command;
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("s.toml");
    std::fs::write(&scene, ONE_BY_ONE).unwrap();
    let voxpack = |args: &[&str]| {
        let o = Command::new(env!("CARGO_BIN_EXE_voxpack"))
            .args(args)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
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
