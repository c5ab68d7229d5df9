//! The top surface of an earlier run folder, for a scene whose `[base]`
//! packs onto it (`from_run`): per column the highest solid voxel + 1 of
//! the box at the folder's last checkpoint. It reads the earlier scene's
//! box, the folder's state format and its box file, nothing of the engine.

use super::Scene;
use crate::error::{Error, Result};
use crate::fixed::RawMap;
use crate::fsio::checksum::crc32;
use crate::grid::{Dims, Grid, height_map};
use crate::run::layout::{BOX_FILE, SCENE_FILE, STATE_FILE};
use crate::run::state;
use std::path::{Path, PathBuf};

/// The top surface of the run folder `dir` at its last checkpoint (its own
/// base included), checked against the box checksum of its state.
pub fn read_run_surface(dir: &Path) -> Result<RawMap> {
    // Only the box's size is needed from the earlier scene.
    let scene = Scene::load(&dir.join(SCENE_FILE))?;
    let state = state::read(&dir.join(STATE_FILE))?;
    let b = &scene.box_;
    let dims = Dims::new(b.nx, b.ny, b.nz, false, false);
    let path: PathBuf = dir.join(BOX_FILE);
    if let Some(m) = state.box_step {
        // A table-only checkpoint: the file is an earlier step's box.
        return Err(Error::corrupt(
            &path,
            format!(
                "from step {m}, but the run's last checkpoint (step {}) holds the table only: its box is not in \
                 the folder; run `voxpack resume {}` to go on to the end of the run (its last checkpoint \
                 writes the box), then use the folder",
                state.engine.step,
                dir.display()
            ),
        ));
    }
    let bytes = std::fs::read(&path).map_err(|e| Error::io(&path, e))?;
    if bytes.len() as u64 != dims.bytes() || crc32(&bytes) != state.box_file.crc32 {
        return Err(Error::corrupt(
            &path,
            format!(
                "{} bytes, CRC-32 {}, but {STATE_FILE} names {} bytes, CRC-32 {}: the box is not that of the \
                 run's last checkpoint (resume or verify the run first)",
                bytes.len(),
                crc32(&bytes),
                state.box_file.bytes,
                state.box_file.crc32
            ),
        ));
    }
    let mut grid = Grid::in_memory(dims);
    for (w, chunk) in grid.words_mut().iter_mut().zip(bytes.chunks_exact(8)) {
        *w = u64::from_le_bytes(chunk.try_into().expect("chunks of 8"));
    }
    let heights = height_map(&grid);
    Ok(RawMap {
        width: b.nx as usize,
        height: b.ny as usize,
        values: heights.into_iter().map(|h| h as f64).collect(),
    })
}
