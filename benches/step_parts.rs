//! Where a step's wall time goes, part by part: insertion, the sort into
//! sweep order, the decomposition (sleepers, cells, the gather of the
//! table), the pipelined phases, and what follows them (the remainder, the
//! scatter back, the stop rule), from the engine's [`voxpack::Timing`].
//! The serial parts run on the calling thread while the team waits, so at
//! two threads each second of them costs a second of the step.
//!
//! Besides, the CPU seconds of the steps (all threads; the team's
//! spinning counts) and the seconds they waited for a core (a loaded
//! machine's share), from the kernel's scheduler statistics.
//!
//! Run: `cargo bench --bench step_parts -- SCENE_OR_RUN_DIR THREADS STEPS
//! [WARMUP]`. A scene is packed from its first step, in memory; a run
//! folder is opened at its last checkpoint (nothing in it is changed: the
//! engine works on a copy in memory) and extended by WARMUP + STEPS steps,
//! of which the first WARMUP (default 0) are not measured. An opened
//! folder's first steps are not its run's: the sweep's hints start empty
//! (every particle counts as falling, so the first step moves each one the
//! way a falling one is moved, and the settled trials then scan for their
//! blockers until they are remembered), so a settled bed wants a warm-up
//! of 20 steps or so.

use std::path::Path;
use std::time::Instant;
use voxpack::run::folder::RunFolder;
use voxpack::{Engine, Setup, Timing};

fn open(path: &Path, steps: u64) -> Engine {
    if path.is_dir() {
        let folder = RunFolder::open_shared(path).expect("a run folder");
        let mut engine = folder.load_unchanged().expect("its checkpoint").engine;
        let until = engine.step() + steps;
        engine.extend_to(until, true);
        engine
    } else {
        let setup = Setup::load(path).expect("a valid scene");
        let mut engine = Engine::in_memory(setup).expect("the scene fits in memory");
        engine.extend_to(steps, false);
        engine
    }
}

/// The CPU seconds this process's threads ran and waited to run (runnable,
/// but the cores busy with others), summed, from `/proc/self/task/*/schedstat`
/// (zero where it cannot be read).
fn cpu_and_wait() -> (f64, f64) {
    let mut sum = (0.0, 0.0);
    for task in std::fs::read_dir("/proc/self/task").into_iter().flatten() {
        let Ok(task) = task else { continue };
        let Ok(text) = std::fs::read_to_string(task.path().join("schedstat")) else {
            continue;
        };
        let mut v = text
            .split_whitespace()
            .map(|f| f.parse::<f64>().unwrap_or(0.0));
        sum.0 += v.next().unwrap_or(0.0) * 1e-9;
        sum.1 += v.next().unwrap_or(0.0) * 1e-9;
    }
    sum
}

/// The seconds of `now` less those of `before`, part by part.
fn since(now: Timing, before: Timing) -> Timing {
    Timing {
        total: now.total - before.total,
        parallel: now.parallel - before.parallel,
        jobs: now.jobs - before.jobs,
        insert: now.insert - before.insert,
        sort: now.sort - before.sort,
        decompose: now.decompose - before.decompose,
        after: now.after - before.after,
    }
}

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let (path, threads, steps, warmup) = match &args[..] {
        [p, t, s] => (p, t, s, "0"),
        [p, t, s, w] => (p, t, s, w.as_str()),
        _ => panic!("usage: step_parts SCENE_OR_RUN_DIR THREADS STEPS [WARMUP]"),
    };
    let (threads, steps, warmup): (usize, u64, u64) = (
        threads.parse().unwrap(),
        steps.parse().unwrap(),
        warmup.parse().unwrap(),
    );
    let mut engine = open(Path::new(path), warmup + steps);
    engine.set_threads(threads).unwrap();
    let first = engine.step();
    while engine.stop_reason().is_none() && engine.step() < first + warmup {
        engine.step_once();
    }
    let (start, moves0, t0) = (engine.step(), engine.moves(), engine.timing());
    let (wall, cpu0) = (Instant::now(), cpu_and_wait());
    while engine.stop_reason().is_none() {
        engine.step_once();
    }
    let (wall, cpu1) = (wall.elapsed().as_secs_f64(), cpu_and_wait());
    let (t, moves) = (since(engine.timing(), t0), engine.moves());
    let trials = moves.trials - moves0.trials;
    let phases = t.parallel;
    println!(
        "{} steps ({start}..{}) on {threads} thread(s), {} particles, {trials} trials, {:.3} s",
        engine.step() - start,
        engine.step(),
        engine.particles().len(),
        wall
    );
    println!(
        "cpu {:.3} s of the threads, {:.3} s waiting for a core",
        cpu1.0 - cpu0.0,
        cpu1.1 - cpu0.1
    );
    let c = engine.catalog().stats();
    println!(
        "jobs {:.3} s summed ({:.1} % of threads x phases); sprites built {}, evicted {}, accepted {:.1} %",
        t.jobs,
        100.0 * t.jobs / (threads as f64 * phases.max(1e-12)),
        c.built,
        c.evictions,
        100.0 * (moves.accepted - moves0.accepted) as f64 / trials.max(1) as f64
    );
    let parts = [
        ("insert", t.insert),
        ("sort", t.sort),
        ("decompose", t.decompose),
        ("phases", phases),
        ("after", t.after),
    ];
    let named: f64 = parts.iter().map(|p| p.1).sum();
    for (name, s) in parts.into_iter().chain([("other", t.total - named)]) {
        println!(
            "{name:>10} {s:9.3} s {:5.1} %  {:8.1} ns/trial",
            100.0 * s / t.total,
            1e9 * s / trials.max(1) as f64
        );
    }
}
