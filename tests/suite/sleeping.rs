//! Sleeping (issue #7): particles that nothing near has moved for a while
//! skip their trials until a move wakes them; the run stays deterministic on
//! any thread count, resumable bit for bit, and a valid packing. Rattlers
//! (issue #20, `rattle = R`): moves near a particle's home stamp nothing,
//! and only a particle at home sleeps.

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

/// `text` run whole on 1, 2 and 3 threads: each run valid (sprites
/// redrawn equal the box, everything inside the walls), and all three with
/// the same box, table and counts; the runs, for more checks.
fn valid_and_alike_on_1_2_3_threads(text: &str) -> Vec<Engine> {
    let mut runs = Vec::new();
    for threads in [1, 2, 3] {
        let mut e = engine_on_threads(text, threads);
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
    runs
}

#[test]
fn sleeping_runs_are_identical_on_any_thread_count_and_valid() {
    let runs = valid_and_alike_on_1_2_3_threads(&one_by_one().toml());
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
        (awake().sleeping("rattle", 17), "sleeping.rattle"),
    ] {
        let err = scene_error(&block.toml());
        assert!(
            matches!(&err, Error::SceneValue { key, .. } if key == needle),
            "{needle}: {err:?}"
        );
        assert!(err.to_string().contains(needle), "{needle}: {err}");
    }
    let err = scene_error(&awake().sleeping("rattle", 17).toml()).to_string();
    assert!(err.contains("17; between 0 and 16 voxels"), "{err}");
    let err = scene_error(&awake().sleeping("rattle", -1).toml());
    assert!(matches!(err, Error::SceneSyntax { .. }), "{err:?}");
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
    let st = t.stamps.expect("the table carries the change stamps");
    assert!(st.homes.is_empty(), "no homes without rattlers");
    assert_eq!(&table[8..12], &2u32.to_le_bytes(), "a version 2 table");
}

/// [`one_by_one`] with rattlers of reach 2.
fn rattlers() -> SceneBuilder {
    one_by_one().sleeping("rattle", 2)
}

#[test]
fn rattle_0_is_the_plain_rule() {
    let plain = run_scene(&one_by_one().toml());
    let zero = run_scene(&one_by_one().sleeping("rattle", 0).toml());
    assert!(zero.grid().words() == plain.grid().words());
    assert_eq!(zero.particles(), plain.particles());
    assert_eq!(zero.moves(), plain.moves());
    assert!(zero.stamps().unwrap().homes().is_empty());
}

#[test]
fn rattler_runs_are_identical_on_any_thread_count_sleep_more_and_stay_valid() {
    let runs = valid_and_alike_on_1_2_3_threads(&rattlers().toml());
    for e in &runs[1..] {
        assert_eq!(
            e.stamps().unwrap().homes(),
            runs[0].stamps().unwrap().homes()
        );
    }
    let (m, plain) = (runs[0].moves(), run_scene(&one_by_one().toml()).moves());
    assert!(
        m.slept > 2 * plain.slept,
        "rattlers sleep more: {m:?} against {plain:?}"
    );
    assert_eq!(runs[0].stamps().unwrap().homes().len(), 120);
}

#[test]
fn only_rattlers_at_home_sleep_and_they_stay_put() {
    use std::collections::HashMap;
    let mut e = engine_on_threads(&rattlers().toml(), 1);
    let mut sleepers: HashMap<u32, [i32; 3]> = HashMap::new();
    let (mut slept, mut away, mut moved_asleep, mut rattling) = (0, 0, 0, 0);
    e.run(|e| {
        let stamps = e.stamps().unwrap();
        let mut next = HashMap::new();
        for p in e.particles() {
            if let Some(pos) = sleepers.get(&p.id) {
                moved_asleep += (*pos != p.pos) as u32;
            }
            let home = stamps.home(p.id).expect("every particle has a home");
            let at_home = home.pos == p.pos;
            // Away from home, within the reach (the shorter way round
            // the periodic x and y of 48), not below: a rattle.
            if !at_home {
                let d: Vec<i32> = (0..3)
                    .map(|a| match p.pos[a] - home.pos[a] {
                        d if a < 2 && d > 24 => d - 48,
                        d if a < 2 && d < -24 => d + 48,
                        d => d,
                    })
                    .collect();
                if d[0].abs() <= 2 && d[1].abs() <= 2 && (0..=2).contains(&d[2]) {
                    rattling += 1;
                } else {
                    panic!("particle {} is {d:?} from home", p.id);
                }
            }
            if e.asleep(p) {
                away += !at_home as u32;
                next.insert(p.id, p.pos);
            }
        }
        slept += next.len();
        sleepers = next;
    });
    assert_eq!(moved_asleep, 0, "a sleeper moved");
    assert_eq!(away, 0, "a particle away from home slept");
    assert!(slept > 1000, "hardly anyone slept: {slept} particle-steps");
    assert!(rattling > 100, "nobody rattled: {rattling} particle-steps");
}

#[test]
fn a_rattler_run_stopped_and_resumed_equals_the_straight_run_on_1_and_2_threads() {
    let dir = tempdir();
    let scene = rattlers().write(dir.path(), "s.toml");
    let voxpack = |args: &[&str]| ok(voxpack(args));
    let path = |p: &std::path::Path| p.to_str().unwrap().to_string();
    let scene = path(&scene);
    let straight = dir.path().join("straight");
    voxpack(&["run", &scene, "--out", &path(&straight), "-q", "-j", "1"]);
    // Stopped on one thread count, resumed on the other, both ways.
    for (first, then) in [("1", "2"), ("2", "1")] {
        let stopped = dir.path().join(format!("stopped-{first}"));
        let (stopped, run) = (path(&stopped), &["run", &scene, "--out"]);
        voxpack(
            &[
                run,
                &[&stopped, "-q", "-j", first, "--max-steps", "900"][..],
            ]
            .concat(),
        );
        let table = std::fs::read(format!("{stopped}/particles.bin")).unwrap();
        assert_eq!(&table[8..12], &3u32.to_le_bytes(), "a version 3 table");
        let o = voxpack(&["verify", &stopped]);
        let out = String::from_utf8_lossy(&o.stdout).to_string();
        assert!(out.contains("and 113 homes of rattlers"), "{out}");
        voxpack(&["resume", &stopped, "--until", "1400", "-q", "-j", then]);
        for f in ["box.bits", "particles.bin", "particles.csv"] {
            let (a, b) = (straight.join(f), std::path::Path::new(&stopped).join(f));
            assert!(
                std::fs::read(a).unwrap() == std::fs::read(b).unwrap(),
                "{f} differs (stopped on {first}, resumed on {then} threads)"
            );
        }
    }
    let table = std::fs::read(straight.join("particles.bin")).unwrap();
    let t = voxpack::checkpoint::table::decode_table(std::path::Path::new("t"), &table).unwrap();
    assert_eq!(t.stamps.expect("stamps").homes.len(), 120);
}

#[test]
fn homes_that_do_not_fit_the_scene_are_refused() {
    let mut e = engine(&rattlers().max_steps(200).toml());
    e.run(|_| {});
    let homes = e.stamps().unwrap().homes();
    assert_eq!(homes.len(), e.particles().len());
    let err = e.restore_homes(&homes[1..]).unwrap_err().to_string();
    assert!(
        err.contains(&format!(
            "{} homes of rattlers for {} particles",
            homes.len() - 1,
            homes.len()
        )),
        "{err}"
    );
    e.restore_homes(&homes).unwrap();
    let mut plain = engine(&one_by_one().max_steps(200).toml());
    plain.run(|_| {});
    let err = plain.restore_homes(&homes).unwrap_err().to_string();
    assert!(
        err.contains("the scene's [sleeping] has no rattle"),
        "{err}"
    );
}

#[test]
fn turning_rattlers_are_identical_on_any_thread_count_and_resume_bit_for_bit() {
    // Cuboids that turn in 15-degree steps, among spheres: a turn in place
    // is a rattle too.
    let scene = SceneBuilder::new(5)
        .rebound(0.1)
        .box_size(40, 40, 70)
        .insertion("per_event", 2)
        .insertion("every", 6)
        .max_steps(900)
        .stop("settle_window", 1_000_000)
        .species(Species::sphere(7).count(40))
        .species(Species::cuboid([9, 6, 4]).count(40).rotation("step", 15))
        .sleeping("after", 10)
        .sleeping("cell", 4)
        .sleeping("rattle", 2);
    let mut runs = Vec::new();
    for threads in [1, 2] {
        let mut e = engine_on_threads(&scene.toml(), threads);
        e.run(|_| {});
        assert_redraw_invariant(&e);
        runs.push(e);
    }
    assert!(runs[1].grid().words() == runs[0].grid().words());
    assert_eq!(runs[1].particles(), runs[0].particles());
    assert_eq!(runs[1].moves(), runs[0].moves());
    assert!(runs[0].moves().slept > 0, "{:?}", runs[0].moves());
    let dir = tempdir();
    let path = |p: &std::path::Path| p.to_str().unwrap().to_string();
    let file = path(&scene.write(dir.path(), "s.toml"));
    let (straight, stopped) = (dir.path().join("straight"), dir.path().join("stopped"));
    ok(voxpack(&[
        "run",
        &file,
        "--out",
        &path(&straight),
        "-q",
        "-j",
        "2",
    ]));
    ok(voxpack(&[
        "run",
        &file,
        "--out",
        &path(&stopped),
        "-q",
        "-j",
        "1",
        "--max-steps",
        "500",
    ]));
    ok(voxpack(&[
        "resume",
        &path(&stopped),
        "--until",
        "900",
        "-q",
        "-j",
        "2",
    ]));
    for f in ["box.bits", "particles.bin"] {
        assert!(
            std::fs::read(straight.join(f)).unwrap() == std::fs::read(stopped.join(f)).unwrap(),
            "{f} differs"
        );
    }
}
