//! `verify`: checks a run folder without changing it. It reads the state,
//! the scene copy and the particle table; streams the box through a memory
//! budget block by block ([`super::blocks`]), re-drawing into each block
//! the fixed voxels of the container and base (if any) and the particles
//! of the table that reach it and comparing it with `box.bits` bit for
//! bit; checks that no two particles overlap, nor a particle a fixed voxel
//! (the re-drawn box holds as many solid voxels as they together); and
//! checks every file against the checksums of the state. It never holds a
//! whole box in memory: the budget, the table and its block index. The box
//! file of a table-only checkpoint is that of an earlier step: it is said
//! so and not compared, and the table's re-drawn box is checked for
//! overlaps.

use super::blocks::{self, Blocks, Difference, Redraw};
use super::load::{self, TableSource};
use super::{STATE_FILE, TABLE_FILE, TABLE_NEXT, table};
use crate::engine::{Engine, EngineState};
use crate::error::{Error, Result};
use crate::grid::{Dims, Grid};
use crate::run::layout::BOX_FILE;
use crate::run::state::{BackingKind, RunState};
use std::path::Path;

/// One finding.
#[derive(Debug, Clone)]
pub struct Check {
    pub ok: bool,
    pub message: String,
}

/// Everything `verify` found, in the order checked.
#[derive(Debug, Clone, Default)]
pub struct Report {
    pub checks: Vec<Check>,
}

impl Report {
    fn ok(&mut self, message: impl Into<String>) {
        self.checks.push(Check {
            ok: true,
            message: message.into(),
        });
    }
    fn fail(&mut self, message: impl Into<String>) {
        self.checks.push(Check {
            ok: false,
            message: message.into(),
        });
    }
    /// Checks that failed.
    pub fn failures(&self) -> usize {
        self.checks.iter().filter(|c| !c.ok).count()
    }
    pub fn passed(&self) -> bool {
        self.failures() == 0
    }
}

/// Memory for the box's blocks when the caller names none (`verify`'s
/// `--memory-mib` default).
pub const DEFAULT_BUDGET: u64 = 256 << 20;

/// Verifies the run folder `dir`, whose lock (shared or exclusive) the
/// caller holds ([`crate::run::RunFolder::open_shared`]), with
/// [`DEFAULT_BUDGET`] for the box's blocks.
pub fn verify(dir: &Path) -> Result<Report> {
    verify_within(dir, DEFAULT_BUDGET)
}

/// Verifies the run folder `dir` (see [`verify`]) with at most `budget`
/// bytes of box blocks in memory at once (at least one row per thread),
/// on the current rayon pool. Every finding about its files is in the
/// report.
pub fn verify_within(dir: &Path, budget: u64) -> Result<Report> {
    let mut report = Report::default();

    let state = match load::read_state(dir) {
        Ok(s) => {
            let stop = s
                .engine
                .stop
                .as_deref()
                .map_or("running".to_string(), |k| format!("finished: {k}"));
            report.ok(format!(
                "{STATE_FILE}: step {} ({stop}), {} particles, seed {}, {} backing, checkpoint {}",
                s.engine.step,
                s.particles,
                s.seed,
                s.backing.name(),
                s.checkpoints
            ));
            Some(s)
        }
        Err(e) => {
            report.fail(e.to_string());
            None
        }
    };

    let scene = match load::read_scene_text(dir) {
        Err(e) => {
            report.fail(e.to_string());
            None
        }
        Ok((text, sum)) => {
            if let Some(s) = &state {
                match load::check_scene_sum(dir, &sum, s) {
                    Ok(()) => report.ok(format!(
                        "scene.toml: {} bytes, CRC-32 matches {STATE_FILE}",
                        sum.bytes
                    )),
                    Err(e) => report.fail(e.to_string()),
                }
                if !s.shape_files.is_empty() {
                    match super::shapes::check_shape_sums(s) {
                        Ok(()) => report.ok(format!(
                            "{} shape file(s): sizes and CRC-32 match {STATE_FILE}",
                            s.shape_files.len()
                        )),
                        Err(e) => report.fail(e.to_string()),
                    }
                }
            }
            match load::parse_setup(dir, &text, None) {
                Ok(setup) => Some(setup),
                Err(e) => {
                    report.fail(e.to_string());
                    None
                }
            }
        }
    };

    let (particles, sleep_state) = match check_table(dir, state.as_ref(), &mut report) {
        Some(t) => (Some(t.particles), t.stamps),
        None => (None, None),
    };

    let Some(setup) = scene else {
        report.fail("no re-draw: the scene copy is unusable".to_string());
        return Ok(report);
    };
    let dims = setup.dims();
    let file = open_box(dir, dims, &mut report);
    // A table-only checkpoint's box file is not its box: it is not
    // compared, and the re-drawn box is checked for overlaps alone.
    let table_only = state
        .as_ref()
        .and_then(|s| s.box_step.map(|m| (s.engine.step, m)));
    let file = match (file, table_only) {
        (Some(_), Some((step, m))) => {
            report.ok(format!(
                "{BOX_FILE}: {} bytes, from the checkpoint of step {m}, not this one: the checkpoint of step {step} \
                 holds the table only, and `voxpack resume` re-draws the box from {TABLE_FILE} (not compared; \
                 not a failure)",
                dims.bytes()
            ));
            None
        }
        (file, _) => file,
    };
    let blocks = Blocks::plan(dims, budget, rayon::current_num_threads());
    let box_path = dir.join(BOX_FILE);
    let stream = |redraw: Option<&Redraw>| {
        blocks::pass(dims, blocks, file.as_ref(), redraw).map_err(|e| Error::io(&box_path, e))
    };
    let Some(particles) = particles else {
        // The file's checksum still says whether the box is the state's.
        let pass = stream(None)?;
        report_box_sum(dir, dims, state.as_ref(), pass.file_crc, &mut report);
        report.fail(format!("no re-draw: {TABLE_FILE} is unusable"));
        return Ok(report);
    };

    // The engine checks the table against the scene (ids, species of each
    // id, positions inside the box) before anything is drawn; it holds no
    // box (a window of no layers).
    let engine_state = state
        .as_ref()
        .map_or_else(blank_state, |s| s.engine.clone());
    let engine = Grid::window(dims, 0, 0)
        .and_then(|none| Engine::resume(setup, none, particles, engine_state));
    let engine = match engine {
        Ok(mut e) => {
            report_sleep(dir, &mut e, sleep_state.as_ref(), &mut report);
            e
        }
        Err(e) => {
            let pass = stream(None)?;
            report_box_sum(dir, dims, state.as_ref(), pass.file_crc, &mut report);
            report.fail(load::name_the_file(dir, e).to_string());
            return Ok(report);
        }
    };
    let redraw = Redraw {
        fixed: engine.fixed(),
        catalog: engine.catalog(),
        particles: engine.particles(),
    };
    let pass = stream(Some(&redraw))?;
    report_box_sum(dir, dims, state.as_ref(), pass.file_crc, &mut report);
    let solid = pass.solid;
    let claimed: u64 = engine
        .particles()
        .iter()
        .map(|p| engine.sprite(p).voxels)
        .sum();
    // Fixed voxels (container, base) count once, owned by no particle.
    let fixed = engine.fixed().map_or(0, |f| f.voxels());
    let with_fixed = if fixed > 0 {
        format!(" and the {fixed} fixed voxels of the container and base")
    } else {
        String::new()
    };
    if solid == claimed + fixed {
        report.ok(format!(
            "no two particles overlap{}: the {} particles re-drawn{with_fixed} hold {solid} solid voxels, their sum",
            if fixed > 0 { ", nor a particle a fixed voxel" } else { "" },
            engine.particles().len()
        ));
    } else {
        report.fail(format!(
            "particles overlap: re-drawn they{with_fixed} hold {solid} solid voxels, but {} together \
             ({} voxels claimed twice or more)",
            claimed + fixed,
            (claimed + fixed).saturating_sub(solid)
        ));
    }
    if file.is_some() {
        report_comparison(dir, dims, pass.difference, solid, &mut report);
    }
    Ok(report)
}

/// Reports whether the sleeping state of the table (change stamps, homes of
/// rattlers) is what the scene's `[sleeping]` keeps, as a resume checks it.
fn report_sleep(
    dir: &Path,
    engine: &mut Engine,
    st: Option<&table::StampSection>,
    report: &mut Report,
) {
    if st.is_none() && engine.stamps().is_none() {
        return;
    }
    match load::restore_sleep(engine, st) {
        Ok(()) => {
            let st = st.expect("restored stamps");
            let [x, y, z] = st.cells;
            let homes = if st.homes.is_empty() {
                String::new()
            } else {
                format!(" and {} homes of rattlers", st.homes.len())
            };
            report.ok(format!(
                "{TABLE_FILE}: change stamps of {x} x {y} x {z} cells of {} voxels{homes}, as the scene's [sleeping] keeps",
                st.cell
            ));
        }
        Err(e) => report.fail(load::name_the_file(dir, e).to_string()),
    }
}

/// A state for checking a table when the state file is unusable.
fn blank_state() -> EngineState {
    EngineState {
        step: 0,
        trials: 0,
        accepted: 0,
        serial: 0,
        slept: 0,
        failed_events: 0,
        last_sample: None,
        stop: None,
    }
}

/// Reads the table (the one the state names, if it can be told) and
/// reports on it.
fn check_table(dir: &Path, state: Option<&RunState>, report: &mut Report) -> Option<table::Table> {
    let path = dir.join(TABLE_FILE);
    if let Some(s) = state {
        return match load::read_full_table(dir, s) {
            Ok((table, source)) => {
                let particles = &table.particles;
                if particles.len() as u64 != s.particles {
                    report.fail(format!(
                        "{}: {} particles, but {STATE_FILE} says {}",
                        path.display(),
                        particles.len(),
                        s.particles
                    ));
                } else if source == TableSource::Pending {
                    report.ok(format!(
                        "{TABLE_FILE}: the last checkpoint's table is still {TABLE_NEXT} (interrupted between its \
                         last two renames); `voxpack resume` completes it; {} particles, CRC-32 matches {STATE_FILE}",
                        particles.len()
                    ));
                } else {
                    report.ok(format!(
                        "{TABLE_FILE}: {} particles, CRC-32 matches {STATE_FILE}",
                        particles.len()
                    ));
                }
                Some(table)
            }
            Err(e) => {
                report.fail(e.to_string());
                None
            }
        };
    }
    let read = std::fs::read(&path).map_err(|e| crate::error::Error::io(&path, e));
    match read.and_then(|bytes| table::decode_table(&path, &bytes)) {
        Ok(table) => {
            report.ok(format!(
                "{TABLE_FILE}: {} particles (no state to check it against)",
                table.particles.len()
            ));
            Some(table)
        }
        Err(e) => {
            report.fail(e.to_string());
            None
        }
    }
}

/// Opens the box file and checks its size; `None` (reported) when it
/// cannot be read or is not the box's size.
fn open_box(dir: &Path, dims: Dims, report: &mut Report) -> Option<std::fs::File> {
    let path = dir.join(BOX_FILE);
    let opened = std::fs::File::open(&path)
        .and_then(|f| f.metadata().map(|m| (f, m.len())))
        .map_err(|e| Error::io(&path, e))
        .and_then(|(f, len)| load::check_box_len(&path, len, dims).map(|()| f));
    match opened {
        Ok(f) => Some(f),
        Err(e) => {
            report.fail(e.to_string());
            None
        }
    }
}

/// Reports whether the box file's CRC-32 (`None`: no file read) is the
/// state's.
fn report_box_sum(
    dir: &Path,
    dims: Dims,
    state: Option<&RunState>,
    actual: Option<u32>,
    report: &mut Report,
) {
    let (Some(s), Some(actual)) = (state, actual) else {
        return;
    };
    let path = dir.join(BOX_FILE);
    if actual == s.box_file.crc32 {
        report.ok(format!(
            "{BOX_FILE}: {} bytes, CRC-32 matches {STATE_FILE}",
            dims.bytes()
        ));
    } else {
        // What leaves it ahead depends on where the run kept its box.
        let why = match s.backing {
            BackingKind::Mmap => {
                "a memory-mapped run that was killed between checkpoints leaves it ahead"
            }
            BackingKind::Memory => {
                "a run with its box kept in memory that was killed during a checkpoint leaves it ahead, \
                 since the box is renamed into place before the state"
            }
        };
        report.fail(format!(
            "{}: CRC-32 {actual}, but {STATE_FILE} says {} (step {}): the box was changed after the last \
             checkpoint ({why}, or the file was damaged; `voxpack resume` re-draws it)",
            path.display(),
            s.box_file.crc32,
            s.engine.step
        ));
    }
}

/// Reports the comparison of the box file with the re-drawn box.
fn report_comparison(
    dir: &Path,
    dims: Dims,
    difference: Option<Difference>,
    solid: u64,
    report: &mut Report,
) {
    match difference {
        None => report.ok(format!(
            "{BOX_FILE} equals the box re-drawn from {TABLE_FILE}, bit for bit ({solid} solid voxels)"
        )),
        Some(Difference { bits, word, bit }) => {
            let word = word as usize;
            let layer = dims.layer_words();
            let (z, rest) = (word / layer, word % layer);
            let (y, x) = (rest / dims.wpr, (rest % dims.wpr) * 64 + bit as usize);
            let at = if x < dims.nx as usize {
                format!("the first at (x, y, z) = ({x}, {y}, {z})")
            } else {
                format!(
                    "the first in the row padding at x = {x} (y = {y}, z = {z}), past nx = {}",
                    dims.nx
                )
            };
            report.fail(format!(
                "{}: differs from the box re-drawn from {TABLE_FILE} in {bits} voxel(s); {at}",
                dir.join(BOX_FILE).display()
            ));
        }
    }
}
