//! The `voxpack` binary end to end: a real packing, its files, and the
//! errors a user can cause.

use crate::common::{SceneBuilder, Species, bin, s, stderr, tempdir, voxpack, write_file};
use std::path::Path;
use std::process::Command;

/// 100 particles, spheres and cuboids, in a box walled on x.
fn small() -> SceneBuilder {
    SceneBuilder::new(4)
        .box_size(48, 40, 60)
        .x("wall")
        .insertion("per_event", 2)
        .insertion("every", 2)
        .species(Species::sphere(7).name("ball").count(60))
        .species(Species::cuboid([6, 4, 3]).count(40))
}

fn write_scene(dir: &Path, name: &str, text: &str) -> String {
    s(&write_file(dir, name, text)).to_string()
}

#[test]
fn run_writes_every_result_and_says_where() {
    let dir = tempdir();
    let scene = write_scene(dir.path(), "small.toml", &small().toml());
    let out = dir.path().join("out");
    let o = voxpack(&["run", &scene, "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("packed 100 of 100 particles"), "{stdout}");
    assert!(stdout.contains(out.to_str().unwrap()), "{stdout}");
    for f in [
        "summary.json",
        "particles.csv",
        "profile.csv",
        "slice_xz.png",
        "heightmap.png",
        "box.bits",
        "scene.toml",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let csv = std::fs::read_to_string(out.join("particles.csv")).unwrap();
    assert_eq!(csv.lines().count(), 101);
    // The box file holds exactly the voxels of the particle table.
    let bits = std::fs::read(out.join("box.bits")).unwrap();
    let ones: u64 = bits.iter().map(|b| b.count_ones() as u64).sum();
    let voxels: u64 = csv
        .lines()
        .skip(1)
        .map(|l| l.rsplit(',').next().unwrap().parse::<u64>().unwrap())
        .sum();
    assert_eq!(ones, voxels);
    assert_eq!(bits.len(), 40 * 60 * 8);
}

#[test]
fn mmap_and_memory_backings_give_the_same_box() {
    let dir = tempdir();
    let scene = write_scene(dir.path(), "small.toml", &small().toml());
    let mut boxes = Vec::new();
    for backing in ["memory", "mmap"] {
        let out = dir.path().join(backing);
        let o = voxpack(&[
            "run",
            &scene,
            "--out",
            out.to_str().unwrap(),
            "--backing",
            backing,
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(String::from_utf8_lossy(&o.stdout).contains(&format!("({backing})")));
        boxes.push((
            std::fs::read(out.join("box.bits")).unwrap(),
            std::fs::read(out.join("particles.csv")).unwrap(),
        ));
    }
    assert!(boxes[0] == boxes[1], "backings differ");
}

#[test]
fn a_folder_holding_a_run_is_refused_and_left_alone() {
    let dir = tempdir();
    let scene = write_scene(dir.path(), "small.toml", &small().toml());
    let out = dir.path().join("out");
    assert!(
        voxpack(&["run", &scene, "--out", out.to_str().unwrap(), "--quiet"])
            .status
            .success()
    );
    let before = std::fs::read(out.join("summary.json")).unwrap();
    let o = voxpack(&[
        "run",
        &scene,
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--seed",
        "9",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("already holds a run"), "{}", stderr(&o));
    assert_eq!(std::fs::read(out.join("summary.json")).unwrap(), before);
}

#[test]
fn a_bad_scene_fails_naming_the_key_and_writes_nothing() {
    let dir = tempdir();
    let scene = write_scene(dir.path(), "bad.toml", &small().rebound(2.0).toml());
    let out = dir.path().join("out");
    let o = voxpack(&["run", &scene, "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("rebound"), "{}", stderr(&o));
    assert!(!out.exists());
    let o = voxpack(&["check", &scene]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("0..=1"));
}

#[test]
fn a_box_too_large_for_memory_or_disk_is_refused_before_anything_is_written() {
    let dir = tempdir();
    let huge = small().box_size(200_000, 200_000, 1000).toml();
    let scene = write_scene(dir.path(), "huge.toml", &huge);
    for backing in ["memory", "mmap"] {
        let out = dir.path().join(backing);
        let o = voxpack(&[
            "run",
            &scene,
            "--out",
            out.to_str().unwrap(),
            "--backing",
            backing,
        ]);
        assert_eq!(o.status.code(), Some(1));
        let msg = stderr(&o);
        assert!(msg.contains("does not fit"), "{msg}");
        assert!(
            msg.contains(if backing == "memory" {
                "memory"
            } else {
                "disk"
            }),
            "{msg}"
        );
        assert!(!out.exists(), "{backing}: output folder was created");
    }
}

#[test]
fn check_describes_the_scene() {
    let dir = tempdir();
    let scene = write_scene(dir.path(), "small.toml", &small().toml());
    let o = voxpack(&["check", &scene]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    for part in [
        "valid",
        "115200 voxels",
        "metadata 24 bytes each",
        "ball",
        "x60",
        "72 voxels each",
    ] {
        assert!(text.contains(part), "check output lacks {part:?}:\n{text}");
    }
}

#[test]
fn help_is_available_for_every_command() {
    for args in [
        vec!["--help"],
        vec!["run", "--help"],
        vec!["check", "--help"],
    ] {
        let o = voxpack(&args);
        assert!(o.status.success());
        assert!(String::from_utf8_lossy(&o.stdout).contains("Usage"));
    }
}

#[test]
fn bench_scaling_interleaves_rounds_and_writes_its_table() {
    let dir = tempdir();
    let scene = write_scene(dir.path(), "small.toml", &small().toml());
    let out = dir.path().join("scaling");
    let o = voxpack(&[
        "bench-scaling",
        &scene,
        "--threads",
        "1,2",
        "--repeats",
        "2",
        "--max-steps",
        "120",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // Round by round: both thread counts in round 1 before round 2.
    let log = stderr(&o);
    let at = |s: &str| log.find(s).unwrap_or_else(|| panic!("{s:?} in {log}"));
    assert!(at("round 1/2: 2 thread(s)") < at("round 2/2: 1 thread(s)"));
    let md = std::fs::read_to_string(out.join("scaling.md")).unwrap();
    assert!(md.contains("speedup at 2 threads round by round"), "{md}");
    let csv = std::fs::read_to_string(out.join("scaling.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert_eq!(rows.len(), 2, "{csv}");
    // Same packing on both thread counts.
    assert!(rows.iter().all(|r| r.contains(",true,")), "{csv}");
    let bad = voxpack(&["bench-scaling", &scene, "--threads", "0,2"]);
    assert!(!bad.status.success());
    assert!(stderr(&bad).contains("--threads"), "{}", stderr(&bad));
}

#[test]
fn a_reader_that_closes_the_pipe_early_causes_no_panic() {
    let dir = tempdir();
    let scene = write_scene(dir.path(), "small.toml", &small().toml());
    // `true` exits without reading, long before voxpack writes its report.
    let o = Command::new("sh")
        .arg("-c")
        .arg(format!("'{}' check '{scene}' | true", bin()))
        .output()
        .expect("run sh");
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
}
