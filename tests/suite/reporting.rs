//! How the commands report: with stderr a pipe, `run` logs plain status
//! lines every `--log-every` seconds and one at the end; the report's last
//! line gives the bulk packing fraction; `--quiet` prints nothing but
//! errors; `--json` prints one JSON document on stdout and nothing else,
//! on success and on error.

use crate::common::{SceneBuilder, Species, ok, run_quiet, s, stderr, stdout, tempdir, voxpack};
use std::path::{Path, PathBuf};

fn scene(dir: &Path) -> PathBuf {
    SceneBuilder::new(3)
        .box_size(30, 30, 60)
        .insertion("per_event", 3)
        .max_steps(300)
        .stop("settle_window", 5000)
        .species(Species::sphere(6).count(150))
        .write(dir, "s.toml")
}

/// The one JSON document of a command's stdout.
fn document(o: &std::process::Output) -> serde_json::Value {
    serde_json::from_slice(&o.stdout)
        .unwrap_or_else(|e| panic!("stdout is not one JSON document ({e}):\n{}", stdout(o)))
}

#[test]
fn a_batch_log_gets_status_lines_and_the_last_line_the_bulk_fraction() {
    let dir = tempdir();
    let out = dir.path().join("run");
    let o = ok(voxpack(&[
        "run",
        s(&scene(dir.path())),
        "--out",
        s(&out),
        "--log-every",
        "0.001",
    ]));
    let err = stderr(&o);
    let lines: Vec<&str> = err.lines().filter(|l| l.contains(" step ")).collect();
    assert!(!lines.is_empty(), "no status line:\n{err}");
    let mut last = 0;
    for l in &lines {
        // "H:MM:SS  step N/300 (p %), R steps/s, T to the step limit; ..."
        let (clock, rest) = l.split_once("  step ").unwrap_or_else(|| panic!("{l}"));
        assert_eq!(clock.split(':').count(), 3, "{l}");
        let step: u64 = rest.split('/').next().unwrap().parse().unwrap();
        assert!(rest.starts_with(&format!("{step}/300 (")), "{l}");
        assert!(step >= last, "steps go back: {l}");
        last = step;
        assert!(
            l.contains("particles in, phi~") && l.contains("checkpoint at step"),
            "{l}"
        );
        assert!(
            l.contains("steps/s") && l.contains("to the step limit"),
            "{l}"
        );
    }
    assert_eq!(last, 300, "the last status line is the last step:\n{err}");
    let report = stdout(&o);
    let final_line = report.lines().last().unwrap();
    assert!(
        final_line.starts_with("packed 150 of 150")
            && final_line.contains("bulk packing fraction 0."),
        "{report}"
    );
}

#[test]
fn quiet_prints_nothing_and_a_bad_log_interval_is_one_line() {
    let dir = tempdir();
    let sc = scene(dir.path());
    let out = dir.path().join("run");
    let o = ok(voxpack(&["run", s(&sc), "--out", s(&out), "--quiet"]));
    assert_eq!((stdout(&o), stderr(&o)), (String::new(), String::new()));
    let o = ok(voxpack(&["resume", s(&out), "--steps", "10", "-q"]));
    assert_eq!((stdout(&o), stderr(&o)), (String::new(), String::new()));
    for bad in ["0", "-1", "nan"] {
        let flag = format!("--log-every={bad}");
        let o = voxpack(&["run", s(&sc), "--out", s(&dir.path().join("x")), &flag]);
        assert_eq!(o.status.code(), Some(1));
        let err = stderr(&o);
        assert!(
            err.lines().count() == 1 && err.contains("--log-every"),
            "{err}"
        );
        assert!(!dir.path().join("x").exists());
    }
}

#[test]
fn every_json_command_prints_one_document_and_nothing_else() {
    let dir = tempdir();
    let sc = scene(dir.path());
    let out = dir.path().join("run");
    let v = document(&ok(voxpack(&["run", s(&sc), "--out", s(&out), "--json"])));
    assert_eq!(v["command"], "run");
    assert_eq!(v["outcome"], "finished");
    assert_eq!(v["stop"]["kind"], "max_steps");
    assert_eq!(v["step"], 300);
    assert_eq!(v["particles_total"], 150);
    assert_eq!(v["exit_code"], 0);
    let bulk = v["fractions"]["bulk_fraction"].as_f64().unwrap();
    assert!(bulk > 0.3 && bulk < 0.7, "{bulk}");
    assert!(v["fractions"]["box_fraction"].as_f64().unwrap() > 0.0);

    let v = document(&ok(voxpack(&[
        "resume",
        s(&out),
        "--steps",
        "20",
        "--json",
    ])));
    assert_eq!(
        (v["command"].as_str(), v["step"].as_u64()),
        (Some("resume"), Some(320))
    );
    let v = document(&ok(voxpack(&["resume", s(&out), "--json"])));
    assert_eq!(v["outcome"], "already_finished");

    let v = document(&ok(voxpack(&["stats", s(&out), "--json", "--no-write"])));
    assert_eq!(v["step"], 320);
    assert!(v["written"].is_null());
    assert_eq!(v["summary"]["particles"]["total"], 150);
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(
        v["summary"]["bed"], summary["bed"],
        "the same measures as summary.json"
    );

    let v = document(&ok(voxpack(&["verify", s(&out), "--json"])));
    assert_eq!(v["passed"], true);
    assert!(
        v["checks"]
            .as_array()
            .unwrap()
            .iter()
            .all(|c| c["ok"] == true)
    );

    let v = document(&ok(voxpack(&["check", s(&sc), "--json"])));
    assert_eq!(v["box"]["nx"], 30);
    assert_eq!(v["species"][0]["count"], 150);
    assert!(v["report"].as_array().unwrap().len() > 3);

    let png = dir.path().join("p.png");
    let v = document(&ok(voxpack(&[
        "shape",
        "shape = \"sphere\", diameter = 16",
        "--png",
        s(&png),
        "--json",
    ])));
    assert_eq!(v["voxels"], 2176);
    assert_eq!(v["png"], s(&png));
}

#[test]
fn a_json_command_that_fails_says_so_in_json_too() {
    let dir = tempdir();
    let o = voxpack(&["verify", s(&dir.path().join("none")), "--json"]);
    assert_eq!(o.status.code(), Some(1));
    let v = document(&o);
    assert!(v["error"].as_str().unwrap().contains("none"), "{v}");
    assert_eq!(v["exit_code"], 1);
    assert!(stderr(&o).starts_with("error: "), "{}", stderr(&o));
    // A failed check is one document, with the exit code.
    let out = dir.path().join("run");
    run_quiet(&scene(dir.path()), &out, &["--max-steps", "50"]);
    let mut bits = std::fs::read(out.join("box.bits")).unwrap();
    bits[7] ^= 1;
    std::fs::write(out.join("box.bits"), bits).unwrap();
    let o = voxpack(&["verify", s(&out), "--json"]);
    assert_eq!(o.status.code(), Some(1));
    let v = document(&o);
    assert_eq!(
        (v["passed"].as_bool(), v["exit_code"].as_i64()),
        (Some(false), Some(1))
    );
}

#[test]
fn without_threads_run_picks_one_for_a_shallow_bed_and_says_why() {
    let dir = tempdir();
    // 20 spheres of d = 8 make a bed of about 5 layers of 30 x 30: one slab.
    let sc = SceneBuilder::new(1)
        .box_size(30, 30, 40)
        .max_steps(40)
        .species(Species::sphere(8).count(20))
        .write(dir.path(), "shallow.toml");
    let o = ok(voxpack(&["run", s(&sc), "--out", s(&dir.path().join("a"))]));
    let err = stderr(&o);
    assert!(
        err.contains("threads: 1 (no --threads given: ") && err.contains("serialised"),
        "{err}"
    );
    assert!(stdout(&o).contains("on 1 thread(s)"), "{}", stdout(&o));
    let v = document(&ok(voxpack(&[
        "resume",
        s(&dir.path().join("a")),
        "--steps",
        "5",
        "--json",
    ])));
    assert_eq!(v["threads"], 1);
    assert!(
        v["threads_reason"].as_str().unwrap().contains("one slab"),
        "{v}"
    );
    // A given count is kept, without a word.
    let o = ok(voxpack(&[
        "run",
        s(&sc),
        "--out",
        s(&dir.path().join("b")),
        "-j",
        "2",
    ]));
    assert!(!stderr(&o).contains("threads:"), "{}", stderr(&o));
    assert!(stdout(&o).contains("on 2 thread(s)"), "{}", stdout(&o));
}
