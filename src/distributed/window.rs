//! A rank's block of the box and `box.bits`: a window read from the file
//! row range by row range, and the owned block written back at its
//! offsets (each rank its own byte ranges, so the ranks write the whole
//! box between them).
//!
//! A window is held as whole layers ([`Grid::window`], addressed with the
//! box's own strides, so the engine's sprites and moves work on it
//! unchanged); of a window cut in y only its rows are read, drawn and
//! written, and the words of the other rows are never touched, so their
//! pages are never made resident.

use crate::engine::Block;
use crate::error::{Error, Result};
use crate::grid::{Dims, Grid};
use std::fs::OpenOptions;
use std::os::unix::fs::FileExt;
use std::path::Path;

/// The rows of `block` as ranges inside `0..ny`: one, or two where they
/// wrap a periodic y.
pub fn row_ranges(dims: Dims, block: &Block) -> Vec<(u32, u32)> {
    let ny = dims.ny as i64;
    let (lo, hi) = block.y;
    if hi - lo >= ny {
        return vec![(0, dims.ny)];
    }
    let (a, b) = (lo.rem_euclid(ny), lo.rem_euclid(ny) + (hi - lo));
    if b <= ny {
        vec![(a as u32, b as u32)]
    } else {
        vec![(0, (b - ny) as u32), (a as u32, dims.ny)]
    }
}

/// The pieces of `block` in the file, in file order: for each run of
/// bytes, its first word in the box and its length in words (whole layers
/// at once where the block has every row).
pub fn pieces(dims: Dims, block: &Block) -> Vec<(usize, usize)> {
    let (wpr, layer) = (dims.wpr, dims.layer_words());
    let ranges = row_ranges(dims, block);
    let (z0, z1) = block.z;
    if ranges == [(0, dims.ny)] {
        return vec![(z0 as usize * layer, (z1 - z0) as usize * layer)];
    }
    let mut out = Vec::new();
    for z in z0..z1 {
        for &(a, b) in &ranges {
            out.push((
                z as usize * layer + a as usize * wpr,
                (b - a) as usize * wpr,
            ));
        }
    }
    out
}

/// The block `block` of the box file `path`, as a window grid of its
/// layers (its other rows zero, untouched).
pub fn read(path: &Path, dims: Dims, block: &Block) -> Result<Grid> {
    let mut grid = Grid::window(dims, block.z.0, block.z.1)?;
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let first = block.z.0 as usize * dims.layer_words();
    let words = grid.words_mut();
    for (at, len) in pieces(dims, block) {
        let bytes: &mut [u8] = bytemuck::cast_slice_mut(&mut words[at - first..at - first + len]);
        file.read_exact_at(bytes, at as u64 * 8)
            .map_err(|e| Error::io(path, e))?;
    }
    Ok(grid)
}

/// Writes the block `owned` of the window `grid` into the box file `path`
/// at its offsets, synced.
pub fn write_owned(path: &Path, grid: &Grid, owned: &Block) -> Result<()> {
    let dims = grid.dims();
    let first = grid.z0() as usize * dims.layer_words();
    let file = OpenOptions::new()
        .write(true)
        .open(path)
        .map_err(|e| Error::io(path, e))?;
    for (at, len) in pieces(dims, owned) {
        let words = &grid.words()[at - first..at - first + len];
        file.write_all_at(bytemuck::cast_slice(words), at as u64 * 8)
            .map_err(|e| Error::io(path, e))?;
    }
    file.sync_data().map_err(|e| Error::io(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pieces_of_a_block_are_its_rows_layer_by_layer_in_file_order() {
        let dims = Dims::new(130, 10, 4, true, true);
        // 3 words per row, 30 per layer.
        let whole = Block {
            z: (1, 3),
            y: (0, 10),
        };
        assert_eq!(pieces(dims, &whole), vec![(30, 60)]);
        let rows = Block {
            z: (1, 3),
            y: (2, 5),
        };
        assert_eq!(pieces(dims, &rows), vec![(36, 9), (66, 9)]);
        // Rows -2..3 wrap: 0..3 then 8..10 of each layer.
        let wrapped = Block {
            z: (0, 1),
            y: (-2, 3),
        };
        assert_eq!(row_ranges(dims, &wrapped), vec![(0, 3), (8, 10)]);
        assert_eq!(pieces(dims, &wrapped), vec![(0, 9), (24, 6)]);
        let past = Block {
            z: (0, 1),
            y: (8, 12),
        };
        assert_eq!(row_ranges(dims, &past), vec![(0, 2), (8, 10)]);
    }

    #[test]
    fn a_block_read_and_written_back_round_trips_its_rows_only() {
        let dims = Dims::new(70, 9, 5, true, true);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("box.bits");
        let all: Vec<u64> = (0..dims.total_words() as u64).map(|i| i * 7 + 1).collect();
        std::fs::write(&path, bytemuck::cast_slice::<u64, u8>(&all)).unwrap();
        let block = Block {
            z: (1, 4),
            y: (7, 11),
        };
        let mut grid = read(&path, dims, &block).unwrap();
        for z in 1..4 {
            for y in 0..9 {
                let (w, _) = dims.locate(0, y, z - 1);
                let held = [7, 8, 0, 1].contains(&y);
                let want = if held { all[w + dims.layer_words()] } else { 0 };
                assert_eq!(grid.words()[w], want, "row {y} layer {z}");
            }
        }
        // Changed words of its rows go back, nothing else.
        for w in grid.words_mut() {
            if *w != 0 {
                *w = !*w;
            }
        }
        write_owned(
            &path,
            &grid,
            &Block {
                z: (2, 3),
                y: (7, 9),
            },
        )
        .unwrap();
        let back: Vec<u64> = bytemuck::cast_slice(&std::fs::read(&path).unwrap()).to_vec();
        for (i, (&a, &b)) in all.iter().zip(&back).enumerate() {
            let (z, y) = (i / dims.layer_words(), i % dims.layer_words() / dims.wpr);
            let written = z == 2 && (7..9).contains(&y);
            assert_eq!(b, if written { !a } else { a }, "word {i}");
        }
    }
}
