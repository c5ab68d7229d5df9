//! Counting solid voxels on the raw box words: `count_ones` per word, with
//! masks for partial rows and the row padding, never voxel by voxel.

use crate::grid::Grid;
use rayon::prelude::*;

/// Mask of the bits `lo..64` of a word.
pub fn mask_from(lo: u32) -> u64 {
    !0u64 << lo
}

/// Mask of the bits `0..hi` of a word, `hi` in `0..=64`.
pub fn mask_below(hi: u32) -> u64 {
    if hi >= 64 { !0 } else { (1u64 << hi) - 1 }
}

/// Solid voxels of x in `x0..x1` in one row of words.
pub fn count_row(row: &[u64], x0: u32, x1: u32) -> u64 {
    if x0 >= x1 {
        return 0;
    }
    let (w0, w1) = ((x0 / 64) as usize, ((x1 - 1) / 64) as usize);
    let lo = mask_from(x0 % 64);
    let hi = mask_below((x1 - 1) % 64 + 1);
    if w0 == w1 {
        return (row[w0] & lo & hi).count_ones() as u64;
    }
    let middle: u64 = row[w0 + 1..w1].iter().map(|w| w.count_ones() as u64).sum();
    (row[w0] & lo).count_ones() as u64 + middle + (row[w1] & hi).count_ones() as u64
}

/// The words of row `(y, z)`.
pub fn row(grid: &Grid, y: u32, z: u32) -> &[u64] {
    let d = grid.dims();
    let start = (z as usize * d.ny as usize + y as usize) * d.wpr;
    &grid.words()[start..start + d.wpr]
}

/// Regions of more voxels than this are counted on every core.
const PARALLEL_VOXELS: u64 = 1 << 22;

/// Solid voxels in the region `x`, `y`, `z` (each a half-open range); a
/// large region is counted layer by layer on every core (the sum of
/// integers is the same in any order).
pub fn count_region(grid: &Grid, x: [u32; 2], y: [u32; 2], z: [u32; 2]) -> u64 {
    let layer = |zz: u32| -> u64 {
        (y[0]..y[1])
            .map(|yy| count_row(row(grid, yy, zz), x[0], x[1]))
            .sum()
    };
    let voxels = [x, y, z]
        .iter()
        .map(|r| r[1].saturating_sub(r[0]) as u64)
        .product::<u64>();
    if voxels > PARALLEL_VOXELS {
        (z[0]..z[1]).into_par_iter().map(layer).sum()
    } else {
        (z[0]..z[1]).map(layer).sum()
    }
}

/// Solid voxels in layers `z0..z1`, whole rows.
pub fn count_layers(grid: &Grid, z0: u32, z1: u32) -> u64 {
    let d = grid.dims();
    count_region(grid, [0, d.nx], [0, d.ny], [z0, z1])
}

/// The runs `z0..z1` of consecutive layers of `z` in `lo..hi` where
/// `layers[z]`, bottom first.
pub fn runs(layers: &[bool], lo: u32, hi: u32) -> Vec<[u32; 2]> {
    let mut out: Vec<[u32; 2]> = Vec::new();
    for z in lo..hi {
        if layers.get(z as usize).copied().unwrap_or(true) {
            match out.last_mut() {
                Some(r) if r[1] == z => r[1] = z + 1,
                _ => out.push([z, z + 1]),
            }
        }
    }
    out
}

/// Solid voxels in layers `z0..z1` of a box that holds solid voxels only
/// in the layers where `layers` is true: those are counted (each run of
/// them on every core), the others are not read.
pub fn count_layers_over(grid: &Grid, layers: &[bool], z0: u32, z1: u32) -> u64 {
    runs(layers, z0, z1)
        .iter()
        .map(|r| count_layers(grid, r[0], r[1]))
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_join_neighbouring_layers() {
        let l = [true, true, false, true, false, false, true];
        assert_eq!(runs(&l, 0, 7), vec![[0, 2], [3, 4], [6, 7]]);
        assert_eq!(runs(&l, 1, 6), vec![[1, 2], [3, 4]]);
        assert!(runs(&l, 4, 6).is_empty());
    }

    #[test]
    fn count_row_masks_partial_words() {
        let row = [!0u64, !0, !0];
        assert_eq!(count_row(&row, 0, 192), 192);
        assert_eq!(count_row(&row, 3, 5), 2);
        assert_eq!(count_row(&row, 63, 65), 2);
        assert_eq!(count_row(&row, 10, 140), 130);
        assert_eq!(count_row(&row, 64, 128), 64);
        assert_eq!(count_row(&row, 7, 7), 0);
        assert_eq!(count_row(&[0b1010], 0, 4), 2);
        assert_eq!(mask_below(0), 0);
    }
}
