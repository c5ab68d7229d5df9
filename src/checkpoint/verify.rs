//! `verify`: checks a run folder without changing it. It reads the state,
//! the scene copy, the particle table and the box; re-draws the fixed voxels
//! of the container and base (if any) and every particle from the table
//! into an empty box and compares it with `box.bits` bit for bit; checks
//! that no two particles overlap, nor a particle a fixed voxel (the re-drawn
//! box holds as many solid voxels as they together); and checks every file
//! against the checksums of the state.

use super::load::{self, TableSource};
use super::{STATE_FILE, TABLE_FILE, TABLE_NEXT, table};
use crate::engine::{Engine, EngineState};
use crate::error::Result;
use crate::fsio::checksum::crc32_words;
use crate::grid::{Backing, Dims, Grid};
use crate::particle::Particle;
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

/// Verifies the run folder `dir`, whose lock (shared or exclusive) the
/// caller holds ([`crate::run::RunFolder::open_shared`]). Every finding
/// about its files is in the report.
pub fn verify(dir: &Path) -> Result<Report> {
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

    let particles = check_table(dir, state.as_ref(), &mut report);

    let Some(setup) = scene else {
        report.fail("no re-draw: the scene copy is unusable".to_string());
        return Ok(report);
    };
    let dims = setup.dims();
    let file_box = check_box(dir, dims, state.as_ref(), &mut report);
    let Some(particles) = particles else {
        report.fail(format!("no re-draw: {TABLE_FILE} is unusable"));
        return Ok(report);
    };

    // The engine checks the table against the scene (ids, species of each
    // id, positions inside the box) before anything is drawn.
    let engine_state = state
        .as_ref()
        .map_or_else(blank_state, |s| s.engine.clone());
    let have_box = file_box.is_some();
    let grid = file_box.unwrap_or_else(|| Grid::in_memory(dims));
    let engine = match Engine::resume(setup, grid, particles, engine_state) {
        Ok(e) => e,
        Err(e) => {
            report.fail(load::name_the_file(dir, e).to_string());
            return Ok(report);
        }
    };
    let redrawn = engine.redrawn();
    let solid = redrawn.count_solid();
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
    if have_box {
        compare_boxes(
            dir,
            dims,
            engine.grid().words(),
            redrawn.words(),
            &mut report,
        );
    }
    Ok(report)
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
fn check_table(dir: &Path, state: Option<&RunState>, report: &mut Report) -> Option<Vec<Particle>> {
    let path = dir.join(TABLE_FILE);
    if let Some(s) = state {
        return match load::read_table(dir, s) {
            Ok((particles, source)) => {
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
                Some(particles)
            }
            Err(e) => {
                report.fail(e.to_string());
                None
            }
        };
    }
    let read = std::fs::read(&path).map_err(|e| crate::error::Error::io(&path, e));
    match read.and_then(|bytes| table::decode(&path, &bytes)) {
        Ok(particles) => {
            report.ok(format!(
                "{TABLE_FILE}: {} particles (no state to check it against)",
                particles.len()
            ));
            Some(particles)
        }
        Err(e) => {
            report.fail(e.to_string());
            None
        }
    }
}

/// Reads the box file into memory and checks its size and checksum.
fn check_box(
    dir: &Path,
    dims: Dims,
    state: Option<&RunState>,
    report: &mut Report,
) -> Option<Grid> {
    let path = dir.join(BOX_FILE);
    let mut grid = match Grid::new(dims, &Backing::Memory, None) {
        Ok(g) => g,
        Err(e) => {
            report.fail(e.to_string());
            return None;
        }
    };
    if let Err(e) = load::read_box_into(&path, &mut grid) {
        report.fail(e.to_string());
        return None;
    }
    if let Some(s) = state {
        let actual = crc32_words(grid.words());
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
    Some(grid)
}

/// Compares the box file's words with the re-drawn ones.
fn compare_boxes(dir: &Path, dims: Dims, file: &[u64], redrawn: &[u64], report: &mut Report) {
    let mut differing = 0u64;
    let mut first = None;
    for (i, (a, b)) in file.iter().zip(redrawn).enumerate() {
        let d = a ^ b;
        if d != 0 {
            differing += d.count_ones() as u64;
            first.get_or_insert((i, d.trailing_zeros()));
        }
    }
    match first {
        None => report.ok(format!(
            "{BOX_FILE} equals the box re-drawn from {TABLE_FILE}, bit for bit ({} solid voxels)",
            redrawn.iter().map(|w| w.count_ones() as u64).sum::<u64>()
        )),
        Some((word, bit)) => {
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
                "{}: differs from the box re-drawn from {TABLE_FILE} in {differing} voxel(s); {at}",
                dir.join(BOX_FILE).display()
            ));
        }
    }
}
