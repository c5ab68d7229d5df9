//! The top surface of a box: per column the height of its highest solid
//! voxel, what the bed statistics measure and what a base from an earlier
//! run is made of.

use super::Grid;
use rayon::prelude::*;

/// The bits below `hi` (at most 64) of a word.
fn mask_below(hi: u32) -> u64 {
    if hi >= 64 { !0 } else { (1u64 << hi) - 1 }
}

/// Rows of the columns one task of [`height_map`] finds.
const BAND_ROWS: usize = 16;

/// Height of the top surface of each column (x, y), at index `nx·y + x`:
/// 1 + z of its highest solid voxel, or 0 for an empty column.
///
/// Bands of rows are done on every core, each independent of the others.
/// A band scans its rows of whole layers from the top down, keeping per
/// word the columns not yet found, and stops once every column has its
/// height: at most one pass over its words, in memory order within each
/// layer.
pub fn height_map(grid: &Grid) -> Vec<u32> {
    height_map_over(grid, &vec![true; grid.dims().nz as usize])
}

/// [`height_map`] of a box known to hold solid voxels only in the layers
/// `z` where `layers[z]` (a run knows where its particles and fixed voxels
/// are): the other layers are not read.
pub fn height_map_over(grid: &Grid, layers: &[bool]) -> Vec<u32> {
    let d = grid.dims();
    let nx = d.nx as usize;
    let scan: Vec<u32> = (0..d.nz)
        .rev()
        .filter(|&z| layers.get(z as usize).copied().unwrap_or(true))
        .collect();
    let mut heights = vec![0u32; nx * d.ny as usize];
    heights
        .par_chunks_mut(nx * BAND_ROWS)
        .enumerate()
        .for_each(|(band, out)| band_heights(grid, band * BAND_ROWS, &scan, out));
    heights
}

/// The heights of the rows from `y0` on that `out` holds (`nx` each),
/// scanning the layers `scan` (from the top down).
fn band_heights(grid: &Grid, y0: usize, scan: &[u32], out: &mut [u32]) {
    let d = grid.dims();
    let (nx, wpr) = (d.nx as usize, d.wpr);
    let rows = out.len() / nx;
    let last = mask_below((d.nx - 1) % 64 + 1);
    // Columns still to find, per word of the band's rows.
    let mut open: Vec<u64> = (0..rows * wpr)
        .map(|i| if i % wpr == wpr - 1 { last } else { !0 })
        .collect();
    let mut left = out.len() as u64;
    let words = grid.words();
    for &z in scan {
        if left == 0 {
            break;
        }
        let start = z as usize * d.layer_words() + y0 * wpr;
        let band = &words[start..start + rows * wpr];
        for (i, (w, o)) in band.iter().zip(open.iter_mut()).enumerate() {
            let mut hit = *w & *o;
            if hit == 0 {
                continue;
            }
            *o &= !hit;
            left -= hit.count_ones() as u64;
            let base = (i / wpr) * nx + (i % wpr) * 64;
            while hit != 0 {
                out[base + hit.trailing_zeros() as usize] = z + 1;
                hit &= hit - 1;
            }
        }
    }
}
