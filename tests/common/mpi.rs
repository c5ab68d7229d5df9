//! Running `voxpack` under `mpirun` from the tests (the distributed mode,
//! `--features mpi`): whether the tests can, the launcher's command line
//! with a time limit, and the comparison of two run folders' results.
//!
//! Without the feature or without `mpirun` the distributed tests are
//! skipped, saying so on stderr, unless `$VOXPACK_REQUIRE_MPI` is set (as
//! `.ci/run` sets it): then that is a failure, so CI never hides them.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Whether a missing MPI fails the tests instead of skipping them.
pub fn required() -> bool {
    std::env::var_os("VOXPACK_REQUIRE_MPI").is_some_and(|v| !v.is_empty() && v != "0")
}

/// The `mpirun` on the PATH, if any.
pub fn mpirun_path() -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join("mpirun"))
        .find(|p| p.is_file())
}

/// `mpirun`, when this test build has the distributed mode and the machine
/// has Open MPI; else `None`, having said why (or failed, when required).
pub fn mpirun(test: &str) -> Option<PathBuf> {
    let why = if !cfg!(feature = "mpi") {
        "this build lacks the distributed mode (cargo test --features mpi)"
    } else if mpirun_path().is_none() {
        "mpirun is not on the PATH (apt-get install openmpi-bin libopenmpi-dev)"
    } else {
        return mpirun_path();
    };
    assert!(
        !required(),
        "{test}: {why}, and VOXPACK_REQUIRE_MPI is set (run .ci/run)"
    );
    eprintln!("{test}: skipped: {why}");
    None
}

/// `mpirun -np ranks voxpack args`, oversubscribed (more ranks than cores
/// are fine for correctness), allowed as root, waiting ranks yielding,
/// with `env` set.
pub fn command(mpirun: &Path, ranks: usize, args: &[&str], env: &[(&str, &str)]) -> Command {
    let mut c = Command::new(mpirun);
    c.args([
        "--oversubscribe",
        "--bind-to",
        "none",
        "-np",
        &ranks.to_string(),
    ])
    .arg(super::bin())
    .args(args)
    .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
    .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
    .envs(env.iter().copied());
    c
}

/// Starts `c` with its output piped.
pub fn spawn(mut c: Command) -> Child {
    c.stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start mpirun")
}

/// Waits for `child` at most `limit`, killing it past that (a hang fails
/// the test); returns its output and how long it ran.
pub fn wait(mut child: Child, limit: Duration) -> (Output, Duration) {
    let start = Instant::now();
    while child.try_wait().expect("wait for mpirun").is_none() {
        if start.elapsed() > limit {
            let _ = child.kill();
            let out = child.wait_with_output().expect("mpirun's output");
            panic!(
                "mpirun still running after {limit:?}, killed:\n{}",
                super::text(&out)
            );
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let elapsed = start.elapsed();
    (child.wait_with_output().expect("mpirun's output"), elapsed)
}

/// Runs `c` to its end within `limit`.
pub fn run(c: Command, limit: Duration) -> Output {
    wait(spawn(c), limit).0
}

/// The result files of a run folder that must be the same bit for bit.
pub const RESULT_FILES: [&str; 9] = [
    "box.bits",
    "particles.bin",
    "particles.csv",
    "particle_stats.csv",
    "profile.csv",
    "profile_species.csv",
    "coordination.csv",
    "orientation.csv",
    "heightmap.csv",
];

/// `summary.json` without the facts of how the run ran (wall time, rate,
/// backing, threads, the builds, and the sprite cache: each rank has its
/// own, and rank 0 measures the results with a fresh one).
pub fn summary_measures(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).expect("summary.json");
    let mut v: serde_json::Value = serde_json::from_str(&text).expect("summary.json parses");
    strip(&mut v);
    v
}

fn strip(v: &mut serde_json::Value) {
    const FACTS: [&str; 6] = [
        "sprite_cache",
        "wall_seconds",
        "trial_moves_per_second",
        "backing",
        "threads",
        "builds",
    ];
    match v {
        serde_json::Value::Object(m) => {
            for k in FACTS {
                m.remove(k);
            }
            m.values_mut().for_each(strip);
        }
        serde_json::Value::Array(a) => a.iter_mut().for_each(strip),
        _ => {}
    }
}

/// Asserts that the run folders `a` and `b` hold the same results.
pub fn assert_same_results(a: &Path, b: &Path, what: &str) {
    for f in RESULT_FILES {
        let (x, y) = (std::fs::read(a.join(f)), std::fs::read(b.join(f)));
        let (x, y) = (
            x.expect(f),
            y.unwrap_or_else(|e| panic!("{what}: {f}: {e}")),
        );
        assert!(x == y, "{what}: {f} differs from the one-process run's");
    }
    assert_eq!(
        summary_measures(a),
        summary_measures(b),
        "{what}: summary.json's measures differ"
    );
    // The checkpoint's checksum of box.bits (on ranks, the ranks' sums of
    // their layers combined) is the one-process run's.
    assert_eq!(
        box_crc(a),
        box_crc(b),
        "{what}: state.json's CRC-32 of box.bits differs"
    );
}

/// The CRC-32 of `box.bits` that `state.json` in `dir` records.
pub fn box_crc(dir: &Path) -> u64 {
    let text = std::fs::read_to_string(dir.join("state.json")).expect("state.json");
    let v: serde_json::Value = serde_json::from_str(&text).expect("state.json parses");
    v["state"]["box_file"]["crc32"]
        .as_u64()
        .unwrap_or_else(|| panic!("{}: no box_file.crc32 in state.json", dir.display()))
}
