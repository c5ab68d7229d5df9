//! Where a step's wall time goes, part by part: insertion, the sort into
//! sweep order, the decomposition (sleepers, cells, the gather of the
//! table), the pipelined phases, and what follows them (the remainder, the
//! scatter back, the stop rule), from the engine's [`voxpack::Timing`].
//! The serial parts run on the calling thread while the team waits, so at
//! two threads each second of them costs a second of the step.
//!
//! Run: `cargo bench --bench step_parts -- SCENE_OR_RUN_DIR THREADS STEPS`.
//! A scene is packed from its first step, in memory; a run folder is
//! opened at its last checkpoint (nothing in it is changed: the engine
//! works on a copy in memory) and extended by STEPS steps.

use std::path::Path;
use std::time::Instant;
use voxpack::run::folder::RunFolder;
use voxpack::{Engine, Setup};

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

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let [path, threads, steps] = &args[..] else {
        panic!("usage: step_parts SCENE_OR_RUN_DIR THREADS STEPS");
    };
    let (threads, steps): (usize, u64) = (threads.parse().unwrap(), steps.parse().unwrap());
    let mut engine = open(Path::new(path), steps);
    engine.set_threads(threads).unwrap();
    let (start, moves0) = (engine.step(), engine.moves());
    let wall = Instant::now();
    while engine.stop_reason().is_none() {
        engine.step_once();
    }
    let wall = wall.elapsed().as_secs_f64();
    let (t, moves) = (engine.timing(), engine.moves());
    let trials = moves.trials - moves0.trials;
    let phases = t.parallel;
    println!(
        "{} steps ({start}..{}) on {threads} thread(s), {} particles, {trials} trials, {:.3} s",
        engine.step() - start,
        engine.step(),
        engine.particles().len(),
        wall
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
