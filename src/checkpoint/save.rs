//! Writing a checkpoint: complete or absent, never half (docs/design.md, §5).
//!
//! 1. The box: its CRC-32 is taken, reading only the layers particles
//!    changed since the last checkpoint (`engine/box_sums.rs`). A mapped box
//!    is flushed to `box.bits` (and waited for); a box in memory has those
//!    layers written into `box.bits` in place and synced, or, the first time
//!    (or when the file is not the last checkpoint's size), is written whole
//!    to `box.bits.tmp` (its runs of zero words left as holes), synced and
//!    renamed over `box.bits`.
//! 2. The particle table is written to `particles.bin.next` and synced
//!    (on this thread while step 1 runs on another: both end before 3).
//! 3. The state, naming the box, the table and the scene by size and
//!    CRC-32, is written to `state.json.tmp` and synced; the folder is
//!    synced; `state.json.tmp` is renamed over `state.json` and the folder
//!    synced again. From this instant the new checkpoint is the one that
//!    counts.
//! 4. `particles.bin.next` is renamed over `particles.bin`; the folder is
//!    synced.
//!
//! A table-only checkpoint ([`BoxWrite::TableOnly`]) leaves out step 1:
//! the box is derived data (the fixed voxels and the table's particles),
//! so the state names the box file of the last checkpoint that wrote it,
//! with that step as `box_step`, and opening the folder re-draws the box
//! from the table (`load.rs`). The first checkpoint of a folder always
//! writes the box.
//!
//! A crash before the rename of step 3 leaves the previous checkpoint in
//! force: its table is untouched, and a box that ran ahead of it (mapped,
//! or patched in place) no longer matches its checksum, so resume re-draws
//! the box from the table. A crash
//! between the renames of steps 3 and 4 leaves a state whose table is
//! `particles.bin.next`; resume finds it by its checksum and completes the
//! rename.

use super::{STATE_FILE, TABLE_FILE, TABLE_NEXT, table};
use crate::engine::Engine;
use crate::error::Result;
use crate::fsio::atomic::{rename, sync_dir, tmp_path, write_synced};
use crate::fsio::patch::{patch_synced, patchable, rewrite_prefix_synced, write_sparse_synced};
use crate::run::layout::BOX_FILE;
use crate::run::state::{self, BackingKind, FileSum, RunState};
use std::path::Path;
use std::time::Instant;

/// What a checkpoint records that the engine does not know.
#[derive(Debug, Clone)]
pub struct RunMeta {
    /// Whether the settled rule can end the run (false after an extension).
    pub settle_rule: bool,
    /// The `--slabs` cap the run uses.
    pub slab_limit: Option<usize>,
    /// Size and CRC-32 of the folder's `scene.toml`.
    pub scene_file: FileSum,
    /// Size and CRC-32 of the shape files the scene names.
    pub shape_files: Vec<FileSum>,
    /// Wall-clock seconds the run has spent so far, over all sessions.
    pub wall_seconds: f64,
    /// Checkpoints written before this one.
    pub checkpoints: u64,
    /// The builds that wrote the run's earlier checkpoints (this one is
    /// added when it differs from the last).
    pub builds: Vec<crate::provenance::Build>,
    /// The box file as the last checkpoint that wrote it left it, and that
    /// checkpoint's step; `None` before the folder's first box (the next
    /// checkpoint then writes it, whatever it is asked).
    pub last_box: Option<(FileSum, u64)>,
    /// Whether a box in memory may be patched into `box.bits`: the file
    /// holds the box as the engine's last box sum saw it (false after the
    /// box was re-drawn on opening, or a checkpoint failed: the next one
    /// writes it whole).
    pub box_patchable: bool,
}

/// What a checkpoint writes besides the table and the state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BoxWrite {
    /// The box too, with its CRC-32: the folder is complete as it is.
    Full,
    /// Not the box: it is re-drawn from the table when the folder is
    /// opened (see the module documentation).
    TableOnly,
}

/// A checkpoint just written.
#[derive(Debug, Clone)]
pub struct Saved {
    pub state: RunState,
    /// Wall-clock seconds it took.
    pub seconds: f64,
}

/// Writes a checkpoint of `engine` into its run folder `dir`, with the box
/// or without it (`what`; see [`BoxWrite`]).
pub fn save(dir: &Path, engine: &mut Engine, meta: &RunMeta, what: BoxWrite) -> Result<Saved> {
    let start = Instant::now();
    let (backing, table, box_file, box_step) = match (what, &meta.last_box) {
        (BoxWrite::TableOnly, Some((file, step))) => {
            let backing = if engine.grid().is_mapped() {
                BackingKind::Mmap
            } else {
                BackingKind::Memory
            };
            (
                backing,
                write_table(dir, engine)?,
                file.clone(),
                Some(*step),
            )
        }
        _ => {
            // Only the layers changed since the last box sum are read.
            let box_crc = engine.box_crc();
            let grid = engine.grid();
            let box_path = dir.join(BOX_FILE);
            let changed = engine.box_crc_ranges();
            let patch = meta.box_patchable;
            // The box is written and synced on its own thread while the
            // table is encoded, written and synced on this one: both are
            // done before the state names them.
            let (backing, table) = std::thread::scope(|scope| {
                let boxed = scope.spawn(|| write_box(grid, &box_path, changed, patch));
                let table = write_table(dir, engine);
                let backing = boxed
                    .join()
                    .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
                (backing, table)
            });
            let box_file = FileSum {
                file: BOX_FILE.into(),
                bytes: grid.dims().bytes(),
                crc32: box_crc,
            };
            (backing?, table?, box_file, None)
        }
    };

    let state = RunState {
        seed: engine.scene().seed,
        engine: engine.state(),
        max_steps: engine.max_steps(),
        settle_rule: meta.settle_rule,
        slab_limit: meta.slab_limit,
        backing,
        wall_seconds: meta.wall_seconds,
        checkpoints: meta.checkpoints + 1,
        particles: engine.particles().len() as u64,
        box_file,
        box_step,
        table_file: FileSum {
            file: TABLE_FILE.into(),
            bytes: table.len() as u64,
            crc32: crate::fsio::checksum::crc32(&table),
        },
        scene_file: meta.scene_file.clone(),
        shape_files: meta.shape_files.clone(),
        builds: crate::provenance::with_this(&meta.builds),
    };
    let state_path = dir.join(STATE_FILE);
    let state_tmp = tmp_path(&state_path);
    write_synced(&state_tmp, &state::encode(&state))?;
    sync_dir(dir)?;
    rename(&state_tmp, &state_path)?;
    sync_dir(dir)?;

    rename(&dir.join(TABLE_NEXT), &dir.join(TABLE_FILE))?;
    sync_dir(dir)?;
    Ok(Saved {
        state,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// Writes the box into `box.bits` (see the module documentation): a mapped
/// box flushed, a box in memory patched in place at the byte ranges
/// `changed` since the last box sum (where `patch` says the file holds
/// that sum's box), or rewritten in place up to its last solid layer, or
/// written whole.
fn write_box(
    grid: &crate::grid::Grid,
    box_path: &Path,
    changed: &[std::ops::Range<usize>],
    patch: bool,
) -> Result<BackingKind> {
    if grid.is_mapped() {
        grid.save(box_path)?;
        return Ok(BackingKind::Mmap);
    }
    let bytes: &[u8] = bytemuck::cast_slice(grid.words());
    let read: usize = changed.iter().map(|r| r.len()).sum();
    if patch && read < bytes.len() && patchable(box_path, bytes.len() as u64) {
        // The file holds the box of the last checkpoint (or the one
        // resumed from) but for the layers read again: those are written
        // in place. A crash during it leaves a box that matches no
        // checksum, which resume re-draws, as for a mapped box.
        patch_synced(box_path, bytes, changed)?;
    } else if let Some(end) = solid_below(changed, grid.words())
        && patchable(box_path, bytes.len() as u64)
    {
        // The file's contents are not known (the box was re-drawn on
        // opening), but every solid word lies below `end`: those bytes are
        // written in place and the rest of the file made a hole. A crash
        // during it leaves a box that matches no checksum, as a patch does.
        rewrite_prefix_synced(box_path, bytes, end)?;
    } else {
        // Whole, but for its runs of zero words (a new box is nearly all
        // of them): holes of the file, which read as zeros.
        let tmp = tmp_path(box_path);
        write_sparse_synced(&tmp, grid.words())?;
        rename(&tmp, box_path)?;
    }
    Ok(BackingKind::Memory)
}

/// The end of the ranges the box sum read, when they are one run from the
/// box's start, short of its end, and every word past it is zero (after a
/// box drawn on opening, the layers above everything drawn); `None` else.
fn solid_below(read: &[std::ops::Range<usize>], words: &[u64]) -> Option<usize> {
    let mut end = 0;
    for r in read {
        if r.start != end {
            return None;
        }
        end = r.end;
    }
    let tail = words.get(end / 8..)?;
    (end % 8 == 0 && !tail.is_empty() && tail.iter().all(|&w| w == 0)).then_some(end)
}

/// Encodes the engine's table and writes it to `particles.bin.next`,
/// synced; returns its bytes.
fn write_table(dir: &Path, engine: &Engine) -> Result<Vec<u8>> {
    let stamps = engine.stamps().map(|s| table::StampSection {
        cell: s.cell(),
        cells: s.cells(),
        values: s.values(),
        homes: s.homes(),
    });
    let table = table::encode_with(engine.particles(), stamps.as_ref());
    write_synced(&dir.join(TABLE_NEXT), &table)?;
    Ok(table)
}
