//! A rank's layers and `box.bits`: a window read from the file at its
//! offset, and the owned layers written back at theirs (each rank its
//! own byte range, so the ranks write the whole box between them).

use crate::error::{Error, Result};
use crate::grid::{Dims, Grid};
use std::fs::OpenOptions;
use std::os::unix::fs::FileExt;
use std::path::Path;

/// The layers `[lo, hi)` of the box file `path`, as a window grid.
pub fn read(path: &Path, dims: Dims, (lo, hi): (u32, u32)) -> Result<Grid> {
    let mut grid = Grid::window(dims, lo, hi)?;
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let offset = lo as u64 * dims.layer_words() as u64 * 8;
    let bytes: &mut [u8] = bytemuck::cast_slice_mut(grid.words_mut());
    file.read_exact_at(bytes, offset)
        .map_err(|e| Error::io(path, e))?;
    Ok(grid)
}

/// Writes the layers `[lo, hi)` of the window `grid` into the box file
/// `path` at their offset, synced.
pub fn write_owned(path: &Path, grid: &Grid, (lo, hi): (u32, u32)) -> Result<()> {
    let layer = grid.dims().layer_words();
    let from = (lo - grid.z0()) as usize * layer;
    let words = &grid.words()[from..from + (hi - lo) as usize * layer];
    let file = OpenOptions::new()
        .write(true)
        .open(path)
        .map_err(|e| Error::io(path, e))?;
    file.write_all_at(bytemuck::cast_slice(words), lo as u64 * layer as u64 * 8)
        .and_then(|()| file.sync_data())
        .map_err(|e| Error::io(path, e))
}
