//! Regression tests of issue 17 (hardening against bad input and misuse),
//! end to end through the `voxpack` binary: each bad input is refused with
//! one line naming the problem and exit code 1, nothing already written is
//! lost, and no command panics.

use crate::common::cli::stdout;
use crate::common::{s, stderr, voxpack};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The one-line error of a refused command (exit code 1, no panic).
fn refused(o: &Output) -> String {
    let err = stderr(o);
    assert_eq!(
        o.status.code(),
        Some(1),
        "stdout: {}\nstderr: {err}",
        stdout(o)
    );
    assert!(!err.contains("panicked"), "{err}");
    let lines: Vec<&str> = err.lines().filter(|l| !l.starts_with("note: ")).collect();
    assert_eq!(lines.len(), 1, "not one line: {err:?}");
    let line = lines[0].strip_prefix("error: ").expect("an error line");
    line.to_string()
}

fn ok(o: &Output) {
    assert!(
        o.status.success(),
        "exit {:?}\nstdout: {}\nstderr: {}",
        o.status.code(),
        stdout(o),
        stderr(o)
    );
}

/// A small scene that packs in well under a second.
const SMALL: &str = "seed = 3\n[box]\nnx = 24\nny = 24\nnz = 40\n[stop]\nmax_steps = 300\n\
                     [[species]]\nshape = \"sphere\"\ndiameter = 6\ncount = 12\n";

fn write(dir: &Path, name: &str, text: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_string()
}

/// A finished memory-backed run of `text` in `dir/name`.
fn finished_run(dir: &Path, name: &str, text: &str) -> PathBuf {
    let scene = write(dir, &format!("{name}.toml"), text);
    let out = dir.join(name);
    ok(&voxpack(&[
        "run",
        &scene,
        "--out",
        s(&out),
        "--backing",
        "memory",
        "--quiet",
        "-j",
        "1",
    ]));
    out
}

// Item 2: a checkpoint interval past what a duration holds.
#[test]
fn a_huge_checkpoint_interval_is_refused_before_the_folder_is_made() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write(dir.path(), "s.toml", SMALL);
    let out = dir.path().join("out");
    let line = refused(&voxpack(&[
        "run",
        &scene,
        "--out",
        s(&out),
        "--checkpoint-seconds",
        "1e20",
    ]));
    assert!(line.contains("--checkpoint-seconds"), "{line}");
    assert!(!out.exists(), "a refused run left {out:?} behind");
    let in_scene = write(
        dir.path(),
        "t.toml",
        &format!("{SMALL}[checkpoint]\nevery_seconds = 1e308\n"),
    );
    let line = refused(&voxpack(&["run", &in_scene, "--out", s(&out)]));
    assert!(line.contains("checkpoint.every_seconds"), "{line}");
    assert!(!out.exists());
    // resume refuses the flag too, and the folder still resumes after.
    let run = finished_run(dir.path(), "done", SMALL);
    let line = refused(&voxpack(&[
        "resume",
        s(&run),
        "--steps",
        "5",
        "--checkpoint-seconds",
        "1e20",
    ]));
    assert!(line.contains("--checkpoint-seconds"), "{line}");
    ok(&voxpack(&["verify", s(&run)]));
}

// Item 6: the particle table is checked before it is allocated, whatever
// the backing.
#[test]
fn more_particles_than_the_box_can_hold_are_refused_before_any_allocation() {
    let dir = tempfile::tempdir().unwrap();
    for count in ["1073741825", "4294967295"] {
        let scene = write(
            dir.path(),
            "many.toml",
            &SMALL.replace("count = 12", &format!("count = {count}")),
        );
        let out = dir.path().join("out");
        for backing in ["memory", "mmap"] {
            let started = std::time::Instant::now();
            let line = refused(&voxpack(&[
                "run",
                &scene,
                "--out",
                s(&out),
                "--backing",
                backing,
            ]));
            assert!(
                started.elapsed().as_secs() < 10,
                "took {:?}",
                started.elapsed()
            );
            assert!(line.contains("species"), "{line}");
            assert!(!line.contains("--backing mmap"), "{line}");
            assert!(!out.exists());
        }
        let line = refused(&voxpack(&["check", &scene]));
        assert!(line.contains("species"), "{line}");
    }
}

// Item 8: resume's repair of a damaged box of a finished memory run is
// real: the file is repaired, and verify passes after it.
#[test]
fn resume_repairs_the_box_file_it_says_it_redrew() {
    let dir = tempfile::tempdir().unwrap();
    let run = finished_run(dir.path(), "done", SMALL);
    ok(&voxpack(&["verify", s(&run)]));
    let box_path = run.join("box.bits");
    let mut bytes = std::fs::read(&box_path).unwrap();
    bytes[100] ^= 0x10;
    std::fs::write(&box_path, &bytes).unwrap();
    assert_eq!(voxpack(&["verify", s(&run)]).status.code(), Some(1));
    let o = voxpack(&["resume", s(&run), "--quiet"]);
    ok(&o);
    assert!(stderr(&o).contains("re-drawn"), "{}", stderr(&o));
    let v = voxpack(&["verify", s(&run)]);
    assert!(v.status.success(), "{}{}", stdout(&v), stderr(&v));
}

// Item 9: a memory run killed during a checkpoint (box renamed, state not
// yet) is explained as what it is.
#[test]
fn verify_explains_a_box_ahead_of_a_memory_runs_checkpoint() {
    let dir = tempfile::tempdir().unwrap();
    let text = SMALL.replace("max_steps = 300", "max_steps = 40");
    let run = finished_run(dir.path(), "done", &text);
    let keep = dir.path().join("keep");
    std::fs::create_dir(&keep).unwrap();
    for f in ["state.json", "particles.bin"] {
        std::fs::copy(run.join(f), keep.join(f)).unwrap();
    }
    ok(&voxpack(&["resume", s(&run), "--until", "80", "--quiet"]));
    // The state and table of step 40 with the box of step 80: what a
    // kill between the box's rename and the state's leaves.
    for f in ["state.json", "particles.bin"] {
        std::fs::copy(keep.join(f), run.join(f)).unwrap();
    }
    let v = voxpack(&["verify", s(&run)]);
    assert_eq!(v.status.code(), Some(1));
    let text = stdout(&v) + &stderr(&v);
    assert!(!text.contains("memory-mapped run"), "{text}");
    assert!(text.contains("box kept in memory"), "{text}");
    ok(&voxpack(&["resume", s(&run), "--quiet"]));
    ok(&voxpack(&["verify", s(&run)]));
}

// Item 10: a folder of a run stopped before its first checkpoint.
#[test]
fn a_run_stopped_before_its_first_checkpoint_is_no_dead_end() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write(dir.path(), "s.toml", SMALL);
    let out = dir.path().join("out");
    std::fs::create_dir(&out).unwrap();
    std::fs::copy(&scene, out.join("scene.toml")).unwrap();
    let run_line = refused(&voxpack(&["run", &scene, "--out", s(&out)]));
    let resume_line = refused(&voxpack(&["resume", s(&out)]));
    // Neither sends the user to the other.
    assert!(!run_line.contains("voxpack resume"), "{run_line}");
    assert!(run_line.contains("no checkpoint"), "{run_line}");
    assert!(resume_line.contains("no checkpoint"), "{resume_line}");
    assert!(resume_line.contains("remove"), "{resume_line}");
    // Nothing was removed by either.
    assert!(out.join("scene.toml").is_file());
}

// Item 11: --threads has an upper bound.
#[test]
fn threads_past_the_limit_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write(dir.path(), "s.toml", SMALL);
    let out = dir.path().join("out");
    for n in ["30000", "10000"] {
        let line = refused(&voxpack(&["run", &scene, "--out", s(&out), "--threads", n]));
        assert!(line.starts_with("option `--threads`"), "{line}");
        assert!(line.contains("at most 1024"), "{line}");
        assert!(!out.exists());
    }
    let run = finished_run(dir.path(), "done", SMALL);
    let line = refused(&voxpack(&[
        "resume",
        s(&run),
        "--steps",
        "5",
        "-j",
        "30000",
    ]));
    assert!(line.contains("at most 1024"), "{line}");
    let line = refused(&voxpack(&["bench-scaling", &scene, "--threads", "1,30000"]));
    assert!(line.contains("at most 1024"), "{line}");
}

// Item 12: results are never renamed over anything but a regular file.
#[cfg(unix)]
#[test]
fn a_result_path_that_is_not_a_regular_file_is_refused_or_followed() {
    let dir = tempfile::tempdir().unwrap();
    let spec = "shape = \"sphere\", diameter = 6";
    let fifo = dir.path().join("fifo");
    assert!(
        Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let line = refused(&voxpack(&["shape", spec, "--png", s(&fifo)]));
    assert!(line.contains("not a regular file"), "{line}");
    use std::os::unix::fs::FileTypeExt;
    assert!(
        std::fs::symlink_metadata(&fifo)
            .unwrap()
            .file_type()
            .is_fifo()
    );
    assert!(!dir.path().join("fifo.tmp").exists());
    // A symlink is followed: the file it names is written, the link stays.
    let target = dir.path().join("target.png");
    let link = dir.path().join("link.png");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    ok(&voxpack(&["shape", spec, "--png", s(&link)]));
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert!(target.is_file());
    // A symlink to something that is not a regular file is refused.
    let to_fifo = dir.path().join("to_fifo.png");
    std::os::unix::fs::symlink(&fifo, &to_fifo).unwrap();
    let line = refused(&voxpack(&["shape", spec, "--png", s(&to_fifo)]));
    assert!(line.contains("not a regular file"), "{line}");
    // --png none writes no picture.
    let o = Command::new(env!("CARGO_BIN_EXE_voxpack"))
        .args(["shape", spec, "--png", "none"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    ok(&o);
    assert!(!dir.path().join("none").exists());
    assert!(!dir.path().join("shape.png").exists());
}

// Item 13: box full has its own exit code, and check says what run cannot
// finish.
#[test]
fn a_box_full_run_exits_with_its_own_code_and_check_warns_of_it() {
    let dir = tempfile::tempdir().unwrap();
    let text = "seed = 2\n[box]\nnx = 16\nny = 16\nnz = 16\n[insertion]\ngive_up_after = 20\n\
                [[species]]\nshape = \"sphere\"\ndiameter = 6\ncount = 1000\n";
    let scene = write(dir.path(), "full.toml", text);
    let out = dir.path().join("out");
    let o = voxpack(&["run", &scene, "--out", s(&out), "-j", "1"]);
    assert_eq!(o.status.code(), Some(3), "{}{}", stdout(&o), stderr(&o));
    assert!(stdout(&o).contains("box full after"), "{}", stdout(&o));
    let c = voxpack(&["check", &scene]);
    ok(&c);
    assert!(
        stdout(&c).contains("warning") && stdout(&c).contains("cannot all fit"),
        "{}",
        stdout(&c)
    );
    // A box far larger than this machine: check says run would refuse it.
    let huge = "[box]\nnx = 50000\nny = 50000\nnz = 400000\n[[species]]\nshape = \"sphere\"\n\
                diameter = 6\ncount = 10\n";
    let scene = write(dir.path(), "huge.toml", huge);
    let c = voxpack(&["check", &scene]);
    ok(&c);
    assert!(
        stdout(&c).contains("warning") && stdout(&c).contains("would refuse"),
        "{}",
        stdout(&c)
    );
}

// Item 14: the smaller ones.
#[test]
fn a_toml_syntax_error_is_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write(dir.path(), "bad.toml", "[box]\nnx = 24\nny = = 3\n");
    let line = refused(&voxpack(&["check", &scene]));
    assert!(
        line.contains("bad.toml") && line.contains("line 3"),
        "{line}"
    );
}

#[test]
fn shape_size_zero_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write(
        dir.path(),
        "sizes.toml",
        "[box]\nnx = 40\nny = 40\nnz = 40\n[[species]]\nshape = \"sphere\"\ncount = 5\n\
         [species.sizes]\nlognormal = { median = 8.0, gsd = 1.2 }\n",
    );
    for size in ["0", "-3", "nan"] {
        let flag = format!("--size={size}");
        let line = refused(&voxpack(&["shape", &scene, &flag, "--png", "none"]));
        assert!(line.starts_with("option `--size`"), "{line}");
    }
}

#[test]
fn stats_no_write_leaves_a_pending_table_where_it_is() {
    let dir = tempfile::tempdir().unwrap();
    let run = finished_run(dir.path(), "done", SMALL);
    std::fs::rename(run.join("particles.bin"), run.join("particles.bin.next")).unwrap();
    let o = voxpack(&["stats", s(&run), "--no-write"]);
    ok(&o);
    assert!(run.join("particles.bin.next").is_file());
    assert!(!run.join("particles.bin").exists());
    // Without --no-write it completes the checkpoint.
    ok(&voxpack(&["stats", s(&run)]));
    assert!(run.join("particles.bin").is_file());
}

#[test]
fn the_threads_note_has_no_run_of_spaces() {
    let dir = tempfile::tempdir().unwrap();
    let run = finished_run(dir.path(), "done", SMALL);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let o = voxpack(&[
        "resume",
        s(&run),
        "--steps",
        "2",
        "--quiet",
        "-j",
        &(cores + 1).to_string(),
    ]);
    ok(&o);
    let err = stderr(&o);
    let note = err
        .lines()
        .find(|l| l.contains("--threads"))
        .expect("a note");
    assert!(!note.contains("  "), "{note:?}");
}
