//! The distributed mode (`--features mpi`, docs/distributed.md): a run on
//! 1 to 4 MPI ranks gives the one-process run's files bit for bit, on any
//! thread count; a panic, an error or `kill -9` on one rank ends the whole
//! job within seconds, naming the rank; a killed job resumes on another
//! rank count, or in one process, to the same bits, and verifies. A wide
//! shallow bed, whose steps are cut into slabs x strips, gives the same
//! bits on ranks too, on ranks cut in y and on grids of y x z ranks
//! (periodic and walled y), and resumes on another grid to the same bits.
//!
//! The one-process runs are the same binary started without `mpirun`,
//! which takes the plain build's path. Skipped, saying so, without the
//! feature or without `mpirun`, unless `$VOXPACK_REQUIRE_MPI` is set.

use crate::common::mpi::{self, assert_same_results, command};
use crate::common::{
    SceneBuilder, Species, engine, ok, repo, run_quiet, s, tempdir, text, voxpack, write_file,
};
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

/// Each job's time limit: a hang fails the test, never blocks it.
const LIMIT: Duration = Duration::from_secs(120);

fn scene() -> std::path::PathBuf {
    repo("tests/mpi/mixed.toml")
}

/// The one-process run of the test scene into `out`.
fn one_process(out: &Path, extra: &[&str]) {
    let mut args = vec!["--threads", "1"];
    args.extend_from_slice(extra);
    run_quiet(&scene(), out, &args);
}

/// `mpirun -np ranks voxpack run SCENE --out out -q --threads threads`.
fn on_ranks(mpirun: &Path, ranks: usize, threads: usize, out: &Path, extra: &[&str]) -> Command {
    let (t, scene) = (threads.to_string(), scene());
    let mut args = vec!["run", s(&scene), "--out", s(out), "-q", "--threads", &t];
    args.extend_from_slice(extra);
    command(mpirun, ranks, &args, &[])
}

#[test]
fn one_to_four_ranks_give_the_one_process_bits() {
    let Some(mpirun) = mpi::mpirun("one_to_four_ranks_give_the_one_process_bits") else {
        return;
    };
    let dir = tempdir();
    let plain = dir.path().join("plain");
    one_process(&plain, &[]);
    for (ranks, threads) in [(1, 2), (2, 1), (3, 2), (4, 1)] {
        let out = dir.path().join(format!("r{ranks}t{threads}"));
        let o = ok(mpi::run(
            on_ranks(&mpirun, ranks, threads, &out, &[]),
            LIMIT,
        ));
        // -q prints nothing on stdout; a note (more threads than the
        // cores a rank has here) comes once for the job, not per rank.
        let err = crate::common::stderr(&o);
        assert!(o.stdout.is_empty(), "-q: {}", text(&o));
        for line in err.lines() {
            assert_eq!(err.matches(line).count(), 1, "once per job:\n{err}");
        }
        assert_same_results(
            &plain,
            &out,
            &format!("{ranks} rank(s) x {threads} thread(s)"),
        );
    }
}

/// A wide shallow bed: one slab once settled, so its steps are cut into
/// strips along y; 30 layers hold four ranks' windows.
fn wide_shallow() -> String {
    SceneBuilder::new(6)
        .rebound(0.1)
        .box_size(160, 160, 30)
        .insertion("per_event", 40)
        .insertion("every", 2)
        .max_steps(160)
        .stop("settle_window", 5000)
        .species(Species::sphere(6).count(240))
        .species(
            Species::cuboid([7, 4, 3])
                .count(60)
                .turning(15, [45, 45, 180]),
        )
        .toml()
}

#[test]
fn a_wide_shallow_bed_in_strips_gives_the_one_process_bits_on_ranks() {
    let Some(mpirun) = mpi::mpirun("a_wide_shallow_bed_in_strips_gives_the_one_process_bits")
    else {
        return;
    };
    let text = wide_shallow();
    // The one-process engine cuts most of its steps into strips.
    let mut e = engine(&text);
    e.run(|_| {});
    let a = e.available();
    assert!(a.strip_steps * 2 > a.steps, "strips in most steps: {a:?}");
    let dir = tempdir();
    let scene = write_file(dir.path(), "wide.toml", text);
    let plain = dir.path().join("plain");
    run_quiet(&scene, &plain, &["--threads", "1"]);
    for (ranks, threads) in [(1, 2), (2, 1), (3, 2), (4, 1)] {
        let out = dir.path().join(format!("r{ranks}t{threads}"));
        let t = threads.to_string();
        let args = ["run", s(&scene), "--out", s(&out), "-q", "--threads", &t];
        ok(mpi::run(command(&mpirun, ranks, &args, &[]), LIMIT));
        assert_same_results(
            &plain,
            &out,
            &format!("wide bed, {ranks} rank(s) x {threads} thread(s)"),
        );
    }
}

/// The wide shallow bed with walls on y instead of periodic.
fn wide_shallow_walled() -> String {
    wide_shallow().replace("nz = 30\n", "nz = 30\ny = \"wall\"\n")
}

/// What a rank reports of its rows: held, owned, and the grid (ry, rz).
#[derive(Debug)]
struct ReportedRows {
    held: (i64, i64),
    owned: (i64, i64),
    grid: (usize, usize),
}

/// The rows parts of the `VOXPACK_MPI_REPORT` lines of `err`, by rank.
fn reported_rows(err: &str) -> Vec<ReportedRows> {
    let pair = |t: &str, sep: &str| -> Option<(i64, i64)> {
        let (a, b) = t.split_once(sep)?;
        Some((a.trim().parse().ok()?, b.trim().parse().ok()?))
    };
    let mut out: Vec<(usize, ReportedRows)> = err
        .lines()
        .filter_map(|l| {
            let (rank, rest) = l.strip_prefix("rank ")?.split_once(':')?;
            let (_, rest) = rest.split_once("; rows ")?;
            let (held, rest) = rest.split_once(" held, ")?;
            let (owned, rest) = rest.split_once(" owned, grid ")?;
            let (grid, _) = rest.split_once(" (y x z)")?;
            let (ry, rz) = pair(grid, " x ")?;
            let r = ReportedRows {
                held: pair(held, "..")?,
                owned: pair(owned, "..")?,
                grid: (ry as usize, rz as usize),
            };
            Some((rank.parse().ok()?, r))
        })
        .collect();
    out.sort_by_key(|r| r.0);
    out.into_iter().map(|r| r.1).collect()
}

#[test]
fn ranks_cut_in_y_and_grids_of_y_x_z_ranks_give_the_one_process_bits() {
    let Some(mpirun) = mpi::mpirun("ranks_cut_in_y_and_grids_of_y_x_z_ranks") else {
        return;
    };
    let dir = tempdir();
    for (name, body, periodic) in [
        ("periodic", wide_shallow(), true),
        ("walled", wide_shallow_walled(), false),
    ] {
        let scene = write_file(dir.path(), &format!("{name}.toml"), body);
        let plain = dir.path().join(format!("{name}-plain"));
        run_quiet(&scene, &plain, &["--threads", "1"]);
        // None: the shape the layout chooses (this bed: cut in y).
        for (grid, threads) in [(None, 1), (Some((3, 1)), 2), (Some((2, 2)), 1)] {
            let ranks = grid.map_or(2, |(y, z)| y * z);
            let out = dir.path().join(format!("{name}-{ranks}"));
            let t = threads.to_string();
            let args = [
                "run",
                s(&scene),
                "--out",
                s(&out),
                "-q",
                "--threads",
                &t,
                "--checkpoint-steps",
                "40",
            ];
            let shape = grid.map(|(y, z)| format!("{y}x{z}"));
            let mut env = vec![("VOXPACK_MPI_REPORT", "1")];
            if let Some(shape) = &shape {
                env.push(("VOXPACK_MPI_GRID", shape));
            }
            let o = ok(mpi::run(command(&mpirun, ranks, &args, &env), LIMIT));
            let rows = reported_rows(&crate::common::stderr(&o));
            assert_eq!(
                rows.len(),
                ranks,
                "one line per rank:
{}",
                text(&o)
            );
            let (ry, rz) = grid.unwrap_or((2, 1));
            assert!(rows.iter().all(|r| r.grid == (ry, rz)), "{rows:?}");
            // The rows owned tile 0..160 within each z range; a window
            // holds its owned rows and a halo on each side, past 0 and
            // 160 on a periodic y, clipped there at walls.
            for iz in 0..rz {
                let line = &rows[iz * ry..(iz + 1) * ry];
                assert_eq!((line[0].owned.0, line[ry - 1].owned.1), (0, 160));
                for w in line.windows(2) {
                    assert_eq!(w[0].owned.1, w[1].owned.0, "{rows:?}");
                }
            }
            let halo = rows[0].held.1 - rows[0].owned.1;
            assert!(halo > 0 && halo < 40, "{rows:?}");
            for r in &rows {
                let (lo, hi) = (r.owned.0 - halo, r.owned.1 + halo);
                let want = if periodic {
                    (lo, hi)
                } else {
                    (lo.max(0), hi.min(160))
                };
                assert_eq!(r.held, want, "{name}: {rows:?}");
            }
            assert_same_results(
                &plain,
                &out,
                &format!("{name} y, {ry} x {rz} ranks x {threads} thread(s)"),
            );
        }
    }
}

#[test]
fn a_run_cut_in_y_resumes_on_another_grid_and_in_one_process_to_the_same_bits() {
    let Some(mpirun) = mpi::mpirun("a_run_cut_in_y_resumes_on_another_grid") else {
        return;
    };
    let dir = tempdir();
    let scene = write_file(dir.path(), "wide.toml", wide_shallow());
    let plain = dir.path().join("plain");
    run_quiet(&scene, &plain, &["--threads", "1"]);
    // 80 steps on 4 ranks cut in y, then to the end on a 2 x 2 grid, on 3
    // ranks as chosen, and in one process: the one run's bits each time.
    let half = dir.path().join("half");
    let first = ["run", s(&scene), "--out", s(&half), "-q", "--threads", "1"];
    let mut args = first.to_vec();
    args.extend(["--max-steps", "80"]);
    ok(mpi::run(
        command(&mpirun, 4, &args, &[("VOXPACK_MPI_GRID", "4x1")]),
        LIMIT,
    ));
    assert_eq!(checkpoint_step(&half), Some(80));
    let copies: Vec<_> = ["grid", "three", "one"]
        .iter()
        .map(|n| {
            let d = dir.path().join(n);
            ok(Command::new("cp")
                .args(["-r", s(&half), s(&d)])
                .output()
                .unwrap());
            d
        })
        .collect();
    let until = |d: &Path| -> Vec<String> {
        ["resume", s(d), "-q", "--until", "160", "--threads", "1"]
            .map(String::from)
            .to_vec()
    };
    let a = until(&copies[0]);
    let a: Vec<&str> = a.iter().map(String::as_str).collect();
    ok(mpi::run(
        command(&mpirun, 4, &a, &[("VOXPACK_MPI_GRID", "2x2")]),
        LIMIT,
    ));
    let b = until(&copies[1]);
    let b: Vec<&str> = b.iter().map(String::as_str).collect();
    ok(mpi::run(command(&mpirun, 3, &b, &[]), LIMIT));
    let c = until(&copies[2]);
    let c: Vec<&str> = c.iter().map(String::as_str).collect();
    ok(voxpack(&c));
    // The one-process run to 80 and on to 160, as --until leaves the
    // settled rule off.
    let check = dir.path().join("check");
    run_quiet(&scene, &check, &["--threads", "1", "--max-steps", "80"]);
    ok(voxpack(&["resume", s(&check), "-q", "--until", "160"]));
    for (d, what) in copies
        .iter()
        .zip(["a 2 x 2 grid", "3 ranks", "one process"])
    {
        assert_same_results(
            &check,
            d,
            &format!("80 steps on 4 x 1, on to 160 on {what}"),
        );
        ok(voxpack(&["verify", s(d)]));
    }
}

/// What a rank reports with `VOXPACK_MPI_REPORT`: the layers it held and
/// owned at the end, and how many times its layout changed.
#[derive(Debug)]
struct Reported {
    held: (u32, u32),
    owned: (u32, u32),
    changes: u64,
}

/// The `VOXPACK_MPI_REPORT` lines of `err`, by rank.
fn reported_layers(err: &str) -> Vec<Reported> {
    let pair = |t: &str, sep: &str| -> Option<(u32, u32)> {
        let (a, b) = t.split_once(sep)?;
        Some((a.trim().parse().ok()?, b.trim().parse().ok()?))
    };
    let mut out: Vec<(usize, Reported)> = err
        .lines()
        .filter_map(|l| {
            let (rank, rest) = l.strip_prefix("rank ")?.split_once(": layers ")?;
            let (held, rest) = rest.split_once(" held, (")?;
            let (owned, rest) = rest.split_once(')')?;
            let (_, times) = rest.split_once("changed ")?;
            let changes = times.split_whitespace().next()?.parse().ok()?;
            let r = Reported {
                held: pair(held, "..")?,
                owned: pair(owned, ",")?,
                changes,
            };
            Some((rank.parse().ok()?, r))
        })
        .collect();
    out.sort_by_key(|r| r.0);
    out.into_iter().map(|r| r.1).collect()
}

#[test]
fn the_layout_follows_the_bed_at_checkpoints_to_the_same_bits() {
    let Some(mpirun) = mpi::mpirun("the_layout_follows_the_bed_at_checkpoints") else {
        return;
    };
    let dir = tempdir();
    let plain = dir.path().join("plain");
    one_process(&plain, &[]);
    for (ranks, threads) in [(2, 1), (3, 2)] {
        let out = dir.path().join(format!("r{ranks}"));
        let mut c = on_ranks(&mpirun, ranks, threads, &out, &["--checkpoint-steps", "25"]);
        c.env("VOXPACK_MPI_REPORT", "1");
        let o = ok(mpi::run(c, LIMIT));
        let layers = reported_layers(&crate::common::stderr(&o));
        assert_eq!(layers.len(), ranks, "one line per rank:\n{}", text(&o));
        // The owned layers tile the box (120 layers), and the layout taken
        // at the checkpoints from the particles is not the even split of
        // the start.
        assert_eq!(layers[0].owned.0, 0);
        assert_eq!(layers[ranks - 1].owned.1, 120);
        for w in layers.windows(2) {
            assert_eq!(w[0].owned.1, w[1].owned.0, "{layers:?}");
        }
        assert_ne!(layers[0].owned.1, 120 / ranks as u32, "{layers:?}");
        assert!(layers.iter().all(|l| l.changes >= 2), "re-laid: {layers:?}");
        // Memory per rank: a window is its owned layers and the same halo
        // on each side (clipped to the box), and no rank owns more than
        // about twice its even share.
        let halo = layers[0].held.1 - layers[0].owned.1;
        assert!(halo > 0 && halo < 30, "{layers:?}");
        for l in &layers {
            assert_eq!(l.held.0, l.owned.0.saturating_sub(halo), "{layers:?}");
            assert_eq!(l.held.1, (l.owned.1 + halo).min(120), "{layers:?}");
            assert!(
                l.owned.1 - l.owned.0 <= 2 * 120 / ranks as u32 + 1,
                "{layers:?}"
            );
        }
        assert_same_results(&plain, &out, &format!("re-laid on {ranks} ranks"));
        ok(voxpack(&["verify", s(&out)]));
    }
}

#[test]
fn the_closing_report_prints_once_on_three_ranks() {
    let Some(mpirun) = mpi::mpirun("the_closing_report_prints_once_on_three_ranks") else {
        return;
    };
    let dir = tempdir();
    let out = dir.path().join("r3");
    let scene = scene();
    let args = [
        "run",
        s(&scene),
        "--out",
        s(&out),
        "--threads",
        "1",
        "--max-steps",
        "60",
    ];
    let o = ok(mpi::run(command(&mpirun, 3, &args, &[]), LIMIT));
    let report = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        report.matches("packed ").count(),
        1,
        "one closing line for the job:\n{report}"
    );
}

/// Runs the test scene on 3 ranks with `fault` injected and asserts that
/// the job fails within seconds, naming `rank` and `words`.
fn assert_fault_ends_the_job(mpirun: &Path, fault: &str, rank: usize, words: &str) {
    let dir = tempdir();
    let out = dir.path().join("f");
    let mut c = on_ranks(mpirun, 3, 1, &out, &[]);
    c.env("VOXPACK_TEST_FAULT", fault);
    let (o, took) = mpi::wait(mpi::spawn(c), LIMIT);
    let all = text(&o);
    assert!(!o.status.success(), "{fault}: the job must fail:\n{all}");
    assert!(
        took < Duration::from_secs(30),
        "{fault}: ended after {took:?}"
    );
    let named = format!("rank {rank} of 3");
    assert!(
        all.contains(&named) && all.contains(words),
        "{fault}: the error names the rank and says what:\n{all}"
    );
}

#[test]
fn a_panic_or_an_error_on_one_rank_ends_the_job_naming_it() {
    let Some(mpirun) = mpi::mpirun("a_panic_or_an_error_on_one_rank_ends_the_job_naming_it") else {
        return;
    };
    assert_fault_ends_the_job(&mpirun, "panic:1:40", 1, "injected fault at step 40");
    assert_fault_ends_the_job(&mpirun, "error:2:40", 2, "injected error at step 40");
}

/// The last checkpoint's step in `dir`, if any.
fn checkpoint_step(dir: &Path) -> Option<u64> {
    let text = std::fs::read_to_string(dir.join("state.json")).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    v["state"]["engine"]["step"].as_u64()
}

#[test]
fn kill_nine_of_one_rank_ends_the_job_which_resumes_on_other_rank_counts() {
    let Some(mpirun) = mpi::mpirun("kill_nine_of_one_rank_ends_the_job") else {
        return;
    };
    let dir = tempdir();
    let plain = dir.path().join("plain");
    one_process(&plain, &[]);
    let killed = dir.path().join("killed");
    let c = on_ranks(&mpirun, 2, 1, &killed, &["--checkpoint-steps", "10"]);
    let child = mpi::spawn(c);
    // Wait for a checkpoint past the first, then kill one rank (a child of
    // mpirun) with SIGKILL.
    let start = Instant::now();
    while checkpoint_step(&killed).is_none_or(|s| s < 20) {
        assert!(start.elapsed() < LIMIT, "no checkpoint past step 20");
        std::thread::sleep(Duration::from_millis(20));
    }
    let ranks = Command::new("pgrep")
        .args(["-P", &child.id().to_string()])
        .output()
        .expect("pgrep");
    let pids = String::from_utf8_lossy(&ranks.stdout).to_string();
    let victim = pids.lines().last().expect("mpirun has rank processes");
    ok(Command::new("kill").args(["-9", victim]).output().unwrap());
    let (o, took) = mpi::wait(child, LIMIT);
    assert!(
        !o.status.success(),
        "the job ends with an error:\n{}",
        text(&o)
    );
    assert!(
        took < Duration::from_secs(30),
        "ended {took:?} after the kill"
    );
    let at = checkpoint_step(&killed).unwrap();
    assert!(at < 300, "killed before its end (checkpoint at {at})");
    // Resumed in one process, and on 3 ranks, to the same bits.
    let copy = dir.path().join("copy");
    ok(Command::new("cp")
        .args(["-r", s(&killed), s(&copy)])
        .output()
        .unwrap());
    ok(voxpack(&["verify", s(&killed)]));
    ok(voxpack(&["resume", s(&copy), "-q", "--threads", "2"]));
    assert_same_results(&plain, &copy, "resumed in one process");
    let resume = ["resume", s(&killed), "-q", "--threads", "1"];
    ok(mpi::run(command(&mpirun, 3, &resume, &[]), LIMIT));
    assert_same_results(&plain, &killed, "resumed on 3 ranks");
    ok(voxpack(&["verify", s(&killed)]));
}

#[test]
fn a_one_process_run_is_extended_on_four_ranks_to_the_same_bits() {
    let Some(mpirun) = mpi::mpirun("a_one_process_run_is_extended_on_four_ranks") else {
        return;
    };
    let dir = tempdir();
    // 150 steps in one process, then on to the end on 4 ranks.
    let half = dir.path().join("half");
    one_process(&half, &["--max-steps", "150"]);
    let until = ["resume", s(&half), "-q", "--until", "300", "--threads", "1"];
    ok(mpi::run(command(&mpirun, 4, &until, &[]), LIMIT));
    // The settled rule is off after --until, as for one process.
    let check = dir.path().join("check");
    one_process(&check, &["--max-steps", "150"]);
    ok(voxpack(&["resume", s(&check), "-q", "--until", "300"]));
    assert_same_results(&check, &half, "150 steps, then to 300 on 4 ranks");
}

#[test]
fn a_build_without_mpi_refuses_to_run_as_several_ranks() {
    if cfg!(feature = "mpi") {
        eprintln!("a_build_without_mpi_refuses_to_run_as_several_ranks: for the plain build only");
        return;
    }
    let Some(mpirun) = mpi::mpirun_path() else {
        eprintln!("a_build_without_mpi_refuses_to_run_as_several_ranks: skipped: no mpirun");
        return;
    };
    let dir = tempdir();
    let out = dir.path().join("r2");
    let o = mpi::run(on_ranks(&mpirun, 2, 1, &out, &[]), LIMIT);
    let all = text(&o);
    assert!(!o.status.success(), "{all}");
    assert_eq!(
        all.matches("built without the distributed mode").count(),
        1,
        "rank 0 says it, once:\n{all}"
    );
    assert!(!out.join("state.json").exists(), "nothing is run");
}

#[test]
fn a_scene_with_sleeping_is_refused_on_ranks_before_anything_is_written() {
    let Some(mpirun) = mpi::mpirun("a_scene_with_sleeping_is_refused_on_ranks") else {
        return;
    };
    let dir = tempdir();
    let body = std::fs::read_to_string(scene()).unwrap() + "\n[sleeping]\nafter = 10\ncell = 4\n";
    let sleepy = crate::common::write_file(dir.path(), "sleepy.toml", body);
    let out = dir.path().join("out");
    let args = ["run", s(&sleepy), "--out", s(&out), "-q", "--threads", "1"];
    let o = mpi::run(command(&mpirun, 2, &args, &[]), LIMIT);
    let all = text(&o);
    assert!(!o.status.success(), "{all}");
    assert_eq!(
        all.matches("does not support [sleeping]").count(),
        1,
        "once:\n{all}"
    );
    assert!(!out.exists(), "nothing written:\n{all}");
}
