//! Reading a run folder back: its state, scene copy and particle table,
//! each checked against the checksums of the state, the box drawn from the
//! table (or, for a command that changes nothing, read and checked), and
//! the engine rebuilt from them so that the run goes on exactly where its
//! last complete checkpoint left it (docs/design.md §5).
//!
//! Nothing here overwrites a file, with two exceptions that only finish the
//! checkpoint the state names: a mapped box is drawn into `box.bits` (the
//! box is derived data: the fixed voxels and the table's particles), and a
//! table left as `particles.bin.next` by a checkpoint interrupted between
//! its last two renames is renamed into place.

use super::{SCENE_FILE, STATE_FILE, TABLE_FILE, TABLE_NEXT, table};
use crate::engine::{Engine, Overlap};
use crate::error::{Error, Result};
use crate::fsio::atomic::{rename, sync_dir, tmp_path, write_synced};
use crate::fsio::checksum::{crc32, crc32_words};
use crate::fsio::lock::DirLock;
use crate::grid::{Backing, Dims, Grid};
use crate::particle::Particle;
use crate::run::layout::BOX_FILE;
use crate::run::state::{self, BackingKind, FileSum, RunState};
use crate::scene::{Scene, Setup};
use std::io::Read;
use std::path::Path;

/// The state of the folder `dir`; a folder without one is said to hold no
/// checkpoint.
pub fn read_state(dir: &Path) -> Result<RunState> {
    let path = dir.join(STATE_FILE);
    if !path.exists() {
        return Err(Error::corrupt(
            &path,
            "missing: the folder holds no checkpoint to resume (it is not a voxpack run folder, or its run \
             was stopped before the first checkpoint was complete: remove the folder, or choose another, \
             and start the run again with `voxpack run`)",
        ));
    }
    state::read(&path)
}

/// The text of the folder's `scene.toml` and its size and checksum.
pub fn read_scene_text(dir: &Path) -> Result<(String, FileSum)> {
    let path = dir.join(SCENE_FILE);
    let bytes = std::fs::read(&path).map_err(|e| Error::io(&path, e))?;
    let sum = FileSum {
        file: SCENE_FILE.into(),
        bytes: bytes.len() as u64,
        crc32: crc32(&bytes),
    };
    let text = String::from_utf8(bytes).map_err(|_| Error::corrupt(&path, "not UTF-8 text"))?;
    Ok((text, sum))
}

/// An error unless the scene copy is the one the state names.
pub fn check_scene_sum(dir: &Path, actual: &FileSum, state: &RunState) -> Result<()> {
    let expected = &state.scene_file;
    if actual.bytes != expected.bytes || actual.crc32 != expected.crc32 {
        return Err(Error::corrupt(
            dir.join(SCENE_FILE),
            format!(
                "changed since the run wrote it ({} bytes, CRC-32 {}; {STATE_FILE} says {} bytes, CRC-32 {}): \
                 a run goes on only with the scene it started with; put that back",
                actual.bytes, actual.crc32, expected.bytes, expected.crc32
            ),
        ));
    }
    Ok(())
}

/// The setup of the folder's scene text, run to `max_steps` when given;
/// errors name the file.
pub fn parse_setup(dir: &Path, text: &str, max_steps: Option<u64>) -> Result<Setup> {
    let path = dir.join(SCENE_FILE);
    let setup = Scene::parse_in(text, dir).and_then(|mut scene| {
        if let Some(max) = max_steps {
            scene.stop.max_steps = max;
        }
        Setup::new(scene)
    });
    setup.map_err(|e| match e {
        Error::SceneSyntax { message, .. } => Error::SceneSyntax { path, message },
        Error::SceneValue { key, message } => {
            Error::corrupt(&path, format!("scene key `{key}`: {message}"))
        }
        other => other,
    })
}

/// Which file holds the table the state names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TableSource {
    /// `particles.bin`, as usual.
    Current,
    /// `particles.bin.next`: the checkpoint was interrupted after the state
    /// was renamed into place and before the table was.
    Pending,
}

/// The particle table the state names, from `particles.bin` or else from a
/// pending `particles.bin.next`, with the sleeping state of a run with
/// sleeping.
pub fn read_full_table(dir: &Path, state: &RunState) -> Result<(table::Table, TableSource)> {
    let path = dir.join(TABLE_FILE);
    let matches = |bytes: &[u8]| {
        bytes.len() as u64 == state.table_file.bytes && crc32(bytes) == state.table_file.crc32
    };
    let current = std::fs::read(&path);
    if let Ok(bytes) = &current
        && matches(bytes)
    {
        return Ok((table::decode_table(&path, bytes)?, TableSource::Current));
    }
    let next_path = dir.join(TABLE_NEXT);
    if let Ok(bytes) = std::fs::read(&next_path)
        && matches(&bytes)
    {
        return Ok((
            table::decode_table(&next_path, &bytes)?,
            TableSource::Pending,
        ));
    }
    let bytes = current.map_err(|e| Error::io(&path, e))?;
    // Say what is wrong with the file itself first (truncated, foreign, ...).
    table::decode(&path, &bytes)?;
    Err(Error::corrupt(
        &path,
        format!(
            "{} bytes, CRC-32 {}, but {STATE_FILE} names a table of {} bytes, CRC-32 {} (the table was \
             changed, or is not the one of the last checkpoint)",
            bytes.len(),
            crc32(&bytes),
            state.table_file.bytes,
            state.table_file.crc32
        ),
    ))
}

/// Fills the in-memory `grid` from the box file `path`, which must hold
/// exactly its words.
pub fn read_box_into(path: &Path, grid: &mut Grid) -> Result<()> {
    let dims = grid.dims();
    let mut file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let len = file.metadata().map_err(|e| Error::io(path, e))?.len();
    check_box_len(path, len, dims)?;
    file.read_exact(bytemuck::cast_slice_mut(grid.words_mut()))
        .map_err(|e| Error::io(path, e))
}

/// An error unless a box file of `len` bytes fits `dims`.
pub fn check_box_len(path: &Path, len: u64, dims: Dims) -> Result<()> {
    if len != dims.bytes() {
        return Err(Error::corrupt(
            path,
            format!(
                "{len} bytes, but the box of the scene ({} x {} x {}) needs {} bytes \
                 (the file is truncated or belongs to another box)",
                dims.nx,
                dims.ny,
                dims.nz,
                dims.bytes()
            ),
        ));
    }
    Ok(())
}

/// An engine error about the table or the state, said of its file: the
/// engine names the file of the run folder ([`TABLE_FILE`], [`STATE_FILE`]),
/// this puts it in `dir`.
pub fn name_the_file(dir: &Path, e: Error) -> Error {
    match e {
        Error::Corrupt { path, what } if path.is_relative() => Error::Corrupt {
            path: dir.join(path),
            what,
        },
        other => other,
    }
}

/// Puts the sleeping state a table carries (change stamps, and homes of
/// rattlers) back into `engine`: an error unless it is exactly what the
/// scene's `[sleeping]` section keeps.
pub fn restore_sleep(engine: &mut Engine, stamps: Option<&table::StampSection>) -> Result<()> {
    match (stamps, engine.stamps()) {
        (Some(st), Some(live)) if st.cell == live.cell() && st.cells == live.cells() => {
            let rattle = live.rattle();
            engine.restore_stamps(&st.values)?;
            // The homes of rattlers go back with them; a table without
            // them is not of this scene's rule.
            if st.homes.is_empty() && rattle > 0 {
                return Err(Error::corrupt(
                    TABLE_FILE,
                    format!(
                        "no homes of rattlers, but the scene's [sleeping] has rattle = {rattle}"
                    ),
                ));
            }
            if !st.homes.is_empty() {
                engine.restore_homes(&st.homes)?;
            }
            Ok(())
        }
        (None, None) => Ok(()),
        (Some(_), _) | (None, Some(_)) => Err(Error::corrupt(
            TABLE_FILE,
            "the table's change stamps do not match the scene's [sleeping] section",
        )),
    }
}

/// A run folder opened to go on.
pub struct Resumed {
    pub engine: Engine,
    pub state: RunState,
    /// What was repaired, to tell the user (one line each).
    pub notes: Vec<String>,
}

/// Opens the run folder `dir` at its last complete checkpoint; the caller
/// holds its exclusive `lock`, which a memory-mapped box needs. With
/// `repair` (a command that may change the folder), the box is drawn from
/// the checked table, never read: into `box.bits` for a mapped box, in
/// memory else; and a pending table is renamed into place. Without,
/// nothing in the folder is changed: the box of a checkpoint that wrote it
/// is read (and re-drawn in memory if it ran ahead of the checkpoint), that
/// of a table-only checkpoint drawn in memory. Either way a table whose
/// particles overlap is an error naming them.
pub fn open_run(dir: &Path, lock: &DirLock, repair: bool) -> Result<Resumed> {
    let state = read_state(dir)?;
    let (text, scene_sum) = read_scene_text(dir)?;
    check_scene_sum(dir, &scene_sum, &state)?;
    super::shapes::check_shape_sums(&state)?;
    let setup = parse_setup(dir, &text, Some(state.max_steps))?;
    let seed = setup.scene().seed;
    if seed != state.seed {
        return Err(Error::corrupt(
            dir.join(STATE_FILE),
            format!("seed {}, but {SCENE_FILE} says {seed}", state.seed),
        ));
    }
    let (table, source) = read_full_table(dir, &state)?;
    let (particles, stamps) = (table.particles, table.stamps);
    let dims = setup.dims();
    let box_path = dir.join(BOX_FILE);
    if state.box_file.bytes != dims.bytes() {
        return Err(Error::corrupt(
            dir.join(STATE_FILE),
            format!(
                "names a box of {} bytes; the scene's needs {}",
                state.box_file.bytes,
                dims.bytes()
            ),
        ));
    }
    // The stamps of a run with sleeping go back with the table they came in.
    let resume = |grid: Grid, particles: Vec<Particle>| {
        let mut engine = Engine::resume(setup.clone(), grid, particles, state.engine.clone())?;
        restore_sleep(&mut engine, stamps.as_ref())?;
        Ok(engine)
    };
    let resume = |grid: Grid, particles: Vec<Particle>| {
        resume(grid, particles).map_err(|e| name_the_file(dir, e))
    };
    // The box file is not read here, but one of another size is not this
    // run's: refused, as it always was.
    let len = std::fs::metadata(&box_path)
        .map_err(|e| Error::io(&box_path, e))?
        .len();
    check_box_len(&box_path, len, dims)?;
    let mut notes = Vec::new();
    // A finished run's box in memory is read and checked, and repaired
    // where it does not match: no later checkpoint would rewrite it.
    let finished_in_memory = state.box_step.is_none()
        && state.engine.stop.is_some()
        && state.backing == BackingKind::Memory;
    let engine = if (repair && !finished_in_memory) || state.box_step.is_some() {
        // The box is derived data: drawn from the checked table into an
        // empty box, O(particle voxels), box.bits not read. A mapped box's
        // file is made zero without being read (truncated, its blocks
        // reserved again); a box in memory is written whole by the next
        // checkpoint that writes the box.
        let mapped = repair && state.backing == BackingKind::Mmap;
        let grid = if mapped {
            Grid::new(dims, &Backing::Mapped(box_path.clone()), Some(lock))?
        } else {
            Grid::new(dims, &Backing::Memory, None).map_err(|e| match (&e, state.box_step) {
                (Error::TooLarge { bytes, .. }, Some(m)) => Error::TooLarge {
                    bytes: *bytes,
                    message: format!(
                        "{}: the checkpoint of step {} holds the table only ({BOX_FILE} is from step {m}), and \
                         its box does not fit in memory to be re-drawn for a command that changes nothing; \
                         run `voxpack resume {}`, which re-draws a mapped box into {BOX_FILE}",
                        dir.display(),
                        state.engine.step,
                        dir.display()
                    ),
                },
                _ => e,
            })?
        };
        let mut engine = resume(grid, particles)?;
        engine
            .draw_table()
            .map_err(|o| overlap_error(dir, &o, mapped))?;
        if let Some(m) = state.box_step {
            notes.push(format!(
                "{}: the checkpoint of step {} holds the table only ({BOX_FILE} is from step {m}); the box was \
                 re-drawn from {TABLE_FILE} {}",
                dir.display(),
                state.engine.step,
                if mapped {
                    format!("into {BOX_FILE}")
                } else {
                    "in memory for this command".to_string()
                }
            ));
        }
        engine
    } else {
        read_box(
            dir, lock, &state, &setup, repair, &mut notes, &resume, particles,
        )?
    };
    if source == TableSource::Pending && !repair {
        notes.push(format!(
            "{}: the checkpoint of step {} was interrupted between its last two renames; read from {TABLE_NEXT}, \
             left as it is",
            dir.join(TABLE_FILE).display(),
            state.engine.step
        ));
    } else if source == TableSource::Pending {
        rename(&dir.join(TABLE_NEXT), &dir.join(TABLE_FILE))?;
        sync_dir(dir)?;
        notes.push(format!(
            "{}: completed the checkpoint of step {}, which was interrupted between its last two renames",
            dir.join(TABLE_FILE).display(),
            state.engine.step
        ));
    }
    let mut engine = engine;
    if !state.settle_rule && engine.stop_reason().is_none() {
        engine.extend_to(state.max_steps, true);
    }
    Ok(Resumed {
        engine,
        state,
        notes,
    })
}

/// The engine of a checkpoint that wrote its box, with that box read from
/// `box.bits`: mapped privately where the lock is exclusive, else read
/// whole; a box that does not match the checkpoint's CRC-32 (it ran ahead,
/// or was damaged) is re-drawn in memory, and with `repair` written into
/// the file (whole beside it, synced, renamed into place).
#[allow(clippy::too_many_arguments)]
fn read_box(
    dir: &Path,
    lock: &DirLock,
    state: &RunState,
    setup: &Setup,
    repair: bool,
    notes: &mut Vec<String>,
    resume: &dyn Fn(Grid, Vec<Particle>) -> Result<Engine>,
    particles: Vec<Particle>,
) -> Result<Engine> {
    let dims = setup.dims();
    let box_path = dir.join(BOX_FILE);
    // A command that changes nothing and holds the folder alone maps the
    // box privately, whatever the run's backing: it is neither copied into
    // memory nor writable through to the file. Readers that share the lock (Python's
    // `load` of a box kept in memory) read it whole instead, so that the
    // packing they keep holds no lock on the folder.
    let grid = if !repair && lock.is_exclusive() {
        Grid::open_private(dims, &box_path, lock)?
    } else {
        match state.backing {
            BackingKind::Mmap => Grid::open_mapped(dims, &box_path, lock)?,
            BackingKind::Memory => {
                let mut grid = Grid::new(dims, &Backing::Memory, None)?;
                read_box_into(&box_path, &mut grid)?;
                grid
            }
        }
    };
    let mut engine = resume(grid, particles)?;
    let box_crc = engine.box_crc();
    if box_crc == state.box_file.crc32 {
        return Ok(engine);
    }
    let particles = engine.particles().to_vec();
    drop(engine);
    let mut engine = resume(Grid::new(dims, &Backing::Memory, None)?, particles)?;
    engine
        .draw_table()
        .map_err(|o| overlap_error(dir, &o, false))?;
    let redrawn_crc = crc32_words(engine.grid().words());
    if redrawn_crc != state.box_file.crc32 {
        return Err(Error::corrupt(
            &box_path,
            format!(
                "its CRC-32 ({box_crc}) is not the last checkpoint's ({}), and neither is that of the box \
                 re-drawn from {TABLE_FILE} ({redrawn_crc}): the checkpoint is inconsistent; nothing was changed",
                state.box_file.crc32
            ),
        ));
    }
    if repair {
        let tmp = tmp_path(&box_path);
        write_synced(&tmp, bytemuck::cast_slice(engine.grid().words()))?;
        rename(&tmp, &box_path)?;
        sync_dir(dir)?;
    }
    notes.push(format!(
        "{}: its CRC-32 ({box_crc}) is not the last checkpoint's ({}, step {}): the box ran ahead of the \
         checkpoint (the run was stopped without one, e.g. killed) or was damaged; {}",
        box_path.display(),
        state.box_file.crc32,
        state.engine.step,
        if repair {
            format!("re-drawn from {TABLE_FILE}, it matches the checkpoint again")
        } else {
            format!("re-drawn from {TABLE_FILE} in memory for this command; the file is left as it is")
        }
    ));
    Ok(engine)
}

/// The error of a table whose particle `o.particle` overlaps what was
/// drawn before it; `into_file`: the box was being drawn into `box.bits`.
fn overlap_error(dir: &Path, o: &Overlap, into_file: bool) -> Error {
    let what = if o.fixed {
        "the fixed voxels of the container or base".to_string()
    } else if o.with.is_empty() {
        "particles drawn before it".to_string()
    } else {
        let ids: Vec<String> = o.with.iter().map(|id| id.to_string()).collect();
        format!("particle(s) {}", ids.join(", "))
    };
    Error::corrupt(
        dir.join(TABLE_FILE),
        format!(
            "the table does not draw a packing: particle {} overlaps {what} (the table was damaged or \
             edited; `voxpack verify {}` says more){}",
            o.particle,
            dir.display(),
            if into_file {
                format!("; {BOX_FILE} was being re-drawn from it and is left partly drawn")
            } else {
                "; nothing was changed".to_string()
            }
        ),
    )
}
