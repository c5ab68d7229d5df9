//! `run`, `load`, `resume` and `verify`: the library's run folder and
//! session ([`voxpack::run`]) driven from Python with the GIL released,
//! or, for `out=None`, a packing in memory with no folder at all.

use crate::errors::{OrRaise, resume_call};
use crate::packing::RawPacking;
use crate::scene_arg::{self, SceneArg};
use crate::watch::Watch;
use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;
use std::path::{Path, PathBuf};
use std::time::Instant;
use voxpack::checkpoint::BackingKind;
use voxpack::error::Setting;
use voxpack::grid::Backing;
use voxpack::output::RunFacts;
use voxpack::plan::{BackingChoice, Plan};
use voxpack::run::layout::{SCENE_FILE, STATE_FILE};
use voxpack::run::start::{self, Overrides, RunOptions};
use voxpack::run::{Interrupt, Outcome, RunFolder, Session, drive};
use voxpack::{Engine, Error, Grid, Setup};

/// The command line's defaults: boxes above 1 GiB are memory-mapped from
/// the run folder, and the cache of turned sprites gets 1 GiB.
const MMAP_ABOVE: u64 = 1024 << 20;
const SPRITE_CACHE: usize = 1024 << 20;

/// `threads`, or all cores; checked as the command line checks it.
fn threads_of(threads: Option<usize>) -> voxpack::Result<usize> {
    let threads =
        threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let max = voxpack::limits::MAX_THREADS;
    match threads {
        0 => Err(Error::setting(Setting::Threads, "0; at least 1")),
        t if t > max => Err(Error::setting(
            Setting::Threads,
            format!("{t}; at most {max}"),
        )),
        t => Ok(t),
    }
}

/// Passes each warning to Python's `warnings.warn`, said of the line that
/// called `voxpack.run` (or `load`, `resume`): level 1 is the package's
/// own function.
fn warn_all(py: Python<'_>, lines: &[String]) -> PyResult<()> {
    let warn = py.import("warnings")?.getattr("warn")?;
    for line in lines {
        warn.call1((
            line.as_str(),
            py.get_type::<pyo3::exceptions::PyUserWarning>(),
            2,
        ))?;
    }
    Ok(())
}

/// The scene argument as the Python side tagged it.
fn scene_arg<'a>(kind: &str, value: &'a str) -> PyResult<SceneArg<'a>> {
    match kind {
        "path" => Ok(SceneArg::Path(Path::new(value))),
        "toml" => Ok(SceneArg::Toml(value)),
        "json" => Ok(SceneArg::Json(value)),
        _ => Err(pyo3::exceptions::PyValueError::new_err(format!(
            "scene kind {kind:?}"
        ))),
    }
}

/// Packs a scene (see `voxpack.run`): into the run folder `out`, or in
/// memory when `out` is None.
#[pyfunction]
#[pyo3(signature = (kind, value, out, seed, threads, max_steps, reporter))]
#[allow(clippy::too_many_arguments)]
pub fn run(
    py: Python<'_>,
    kind: &str,
    value: &str,
    out: Option<PathBuf>,
    seed: Option<u64>,
    threads: Option<usize>,
    max_steps: Option<u64>,
    reporter: Option<Py<PyAny>>,
) -> PyResult<RawPacking> {
    let arg = scene_arg(kind, value)?;
    let threads = threads_of(threads).or_raise()?;
    // Shape files are read and every shape voxelised here: no GIL needed.
    let (setup, text) = py
        .detach(|| -> voxpack::Result<(Setup, String)> {
            let (scene, text) = scene_arg::load(arg)?;
            let checkpoint = scene.checkpoint.clone();
            checkpoint.check("checkpoint.every_seconds")?;
            let overrides = Overrides {
                seed,
                max_steps,
                checkpoint,
            };
            Ok((start::configure(scene, &overrides)?, text))
        })
        .or_raise()?;
    let interrupt = Interrupt::new();
    let mut watch = Watch::new(interrupt.clone(), reporter);
    match out {
        None => run_in_memory(py, setup, text, threads, &interrupt, &mut watch),
        Some(out) => {
            let opts = RunOptions {
                out,
                backing: BackingChoice::Auto,
                mmap_above: MMAP_ABOVE,
                threads,
                slab_limit: None,
                cache_bytes: SPRITE_CACHE,
            };
            let mut warnings = Vec::new();
            let session = py
                .detach(|| start::begin(setup, &opts, &mut |w| warnings.push(w.to_string())))
                .or_raise()?;
            warn_all(py, &warnings)?;
            drive_session(py, session, text, &interrupt, &mut watch)
        }
    }
}

/// A run in memory: no folder, no checkpoint; an interrupt loses it.
fn run_in_memory(
    py: Python<'_>,
    setup: Setup,
    text: String,
    threads: usize,
    interrupt: &Interrupt,
    watch: &mut Watch,
) -> PyResult<RawPacking> {
    warn_all(py, setup.warnings())?;
    let start = Instant::now();
    let packed = py.detach(|| -> voxpack::Result<(Engine, bool)> {
        let plan = Plan::new(&setup);
        plan.check_fits(&Backing::Memory, Path::new("."))?;
        let grid = Grid::new(plan.dims, &Backing::Memory, None)?;
        let mut engine = Engine::new(setup, grid)?;
        engine.set_threads(threads)?;
        engine.set_cache_budget(SPRITE_CACHE)?;
        while engine.stop_reason().is_none() && !interrupt.requested() {
            engine.step_once();
            watch.tick(&engine);
        }
        watch.close();
        Ok((engine, interrupt.requested()))
    });
    let (engine, interrupted) = packed.or_raise()?;
    if interrupted {
        return Err(stopped(
            watch,
            format!(
                "stopped at step {}; the run was in memory (out=None), so nothing was kept to \
                 resume: give out=FOLDER to keep checkpoints",
                engine.step()
            ),
        ));
    }
    let facts = RunFacts {
        wall_seconds: start.elapsed().as_secs_f64(),
        stop: engine.stop_reason(),
        backing: "memory".into(),
        threads: Some(threads),
        builds: vec![voxpack::provenance::Build::this()],
    };
    let packing = RawPacking::new(engine, None, None, text, facts);
    box_full_warning(py, &packing)?;
    Ok(packing)
}

/// The exception of a run stopped by `watch`: a `KeyboardInterrupt`
/// saying `message`, or what the reporter raised.
fn stopped(watch: &mut Watch, message: String) -> PyErr {
    match watch.raised.take() {
        Some(e) if !Python::attach(|py| e.is_instance_of::<PyKeyboardInterrupt>(py)) => e,
        _ => PyKeyboardInterrupt::new_err(message),
    }
}

/// Drives `session` to its end or to an interrupt, with the GIL released.
fn drive_session(
    py: Python<'_>,
    mut session: Session,
    text: String,
    interrupt: &Interrupt,
    watch: &mut Watch,
) -> PyResult<RawPacking> {
    let outcome = py.detach(|| drive(&mut session, interrupt, watch));
    watch.close();
    let outcome = outcome.or_raise()?;
    let dir = session.dir().to_path_buf();
    match outcome {
        Outcome::Interrupted { step } => Err(stopped(
            watch,
            format!(
                "stopped at step {step}: checkpoint written in {:.3} s; go on with {}",
                session.checkpoint_seconds().last().copied().unwrap_or(0.0),
                resume_call(&dir)
            ),
        )),
        Outcome::Finished { stop, wall, .. } => {
            let facts = RunFacts {
                wall_seconds: wall,
                stop: Some(stop),
                backing: session.backing_name().into(),
                threads: Some(session.threads()),
                builds: session.builds().to_vec(),
            };
            let (folder, engine) = session.into_parts();
            let packing = RawPacking::new(engine, Some(dir), Some(folder), text, facts);
            box_full_warning(py, &packing)?;
            Ok(packing)
        }
    }
}

/// The command line exits with code 3 when the box filled up before
/// every particle was in; here it is a warning.
fn box_full_warning(py: Python<'_>, packing: &RawPacking) -> PyResult<()> {
    if let Some((kind, words)) = packing.stop_of()
        && kind == "box_full"
    {
        warn_all(py, &[format!("{words}: the results are written")])?;
    }
    Ok(())
}

/// The scene text of a run folder.
fn folder_scene(dir: &Path) -> voxpack::Result<String> {
    let path = dir.join(SCENE_FILE);
    std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))
}

/// What the summary says of a run read back from its folder.
fn facts_of(state: &voxpack::checkpoint::RunState) -> RunFacts {
    RunFacts {
        wall_seconds: state.wall_seconds,
        stop: None,
        backing: match state.backing {
            BackingKind::Memory => "memory",
            BackingKind::Mmap => "mmap",
        }
        .into(),
        threads: None,
        builds: state.builds.clone(),
    }
}

/// The packing of the run folder `dir` at its last complete checkpoint,
/// nothing in the folder changed (see `voxpack.load`).
#[pyfunction]
pub fn load(py: Python<'_>, dir: PathBuf) -> PyResult<RawPacking> {
    let (packing, notes) = py
        .detach(|| -> voxpack::Result<(RawPacking, Vec<String>)> {
            RunFolder::expect_folder(&dir)?;
            // A box in memory is read whole, so that readers go together;
            // a mapped one needs the exclusive lock for as long as it is.
            let state = voxpack::run::state::read(&dir.join(STATE_FILE));
            let mapped = matches!(state, Ok(s) if s.backing == BackingKind::Mmap);
            let folder = if mapped {
                RunFolder::open(&dir)?
            } else {
                RunFolder::open_shared(&dir)?
            };
            let resumed = folder.load_unchanged()?;
            let text = folder_scene(&dir)?;
            let facts = facts_of(&resumed.state);
            let packing = RawPacking::new(resumed.engine, Some(dir), Some(folder), text, facts);
            Ok((packing, resumed.notes))
        })
        .or_raise()?;
    warn_all(py, &notes)?;
    Ok(packing)
}

/// Goes on with the run in `dir` from its last complete checkpoint (see
/// `voxpack.resume`).
#[pyfunction]
#[pyo3(signature = (dir, threads, reporter))]
pub fn resume(
    py: Python<'_>,
    dir: PathBuf,
    threads: Option<usize>,
    reporter: Option<Py<PyAny>>,
) -> PyResult<RawPacking> {
    let threads = threads_of(threads).or_raise()?;
    let opened = py
        .detach(|| -> voxpack::Result<_> {
            let folder = RunFolder::open(&dir)?;
            let resumed = folder.load()?;
            let text = folder_scene(&dir)?;
            Ok((folder, resumed, text))
        })
        .or_raise()?;
    let (folder, resumed, text) = opened;
    warn_all(py, &resumed.notes)?;
    let (state, mut engine) = (resumed.state, resumed.engine);
    engine.set_threads(threads).or_raise()?;
    engine.set_slab_limit(state.slab_limit);
    if engine.stop_reason().is_some() && folder.has_results() {
        // Finished, its results written: nothing to do.
        let facts = facts_of(&state);
        return Ok(RawPacking::new(
            engine,
            Some(dir),
            Some(folder),
            text,
            facts,
        ));
    }
    // A finished run stopped before its results were written goes on to
    // write them (no step is done).
    let spec = engine.scene().checkpoint.clone();
    let session = Session::resume(folder, engine, &state, threads, &spec, None);
    let interrupt = Interrupt::new();
    let mut watch = Watch::new(interrupt.clone(), reporter);
    drive_session(py, session, text, &interrupt, &mut watch)
}

/// Checks the run folder `dir` without changing it: (ok, message) per
/// check, as `voxpack verify` prints them.
#[pyfunction]
pub fn verify(py: Python<'_>, dir: PathBuf) -> PyResult<Vec<(bool, String)>> {
    let report = py
        .detach(|| RunFolder::open_shared(&dir).and_then(|f| f.verify()))
        .or_raise()?;
    Ok(report
        .checks
        .into_iter()
        .map(|c| (c.ok, c.message))
        .collect())
}
