//! Measurements of a packed box (DESIGN §7): the solid fraction globally,
//! per z layer and in a bulk region away from the floor, the walls and the
//! loose top; the height map of the top surface and its roughness.
//!
//! Every count works on the raw box words (`count_ones` per word, with masks
//! for partial rows and the row padding), never voxel by voxel. Fractions
//! count voxels, not nominal particle volumes: a digitised sphere of small
//! diameter holds noticeably more voxels than its ideal volume.

use crate::grid::{Dims, Grid};
use crate::scene::Scene;
use serde::Serialize;

/// Mask of the bits `lo..64` of a word.
fn mask_from(lo: u32) -> u64 {
    !0u64 << lo
}

/// Mask of the bits `0..hi` of a word, `hi` in `1..=64`.
fn mask_below(hi: u32) -> u64 {
    if hi >= 64 { !0 } else { (1u64 << hi) - 1 }
}

/// Solid voxels of x in `x0..x1` in one row of words.
fn count_row(row: &[u64], x0: u32, x1: u32) -> u64 {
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
fn row(grid: &Grid, y: u32, z: u32) -> &[u64] {
    let d = grid.dims();
    let start = (z as usize * d.ny as usize + y as usize) * d.wpr;
    &grid.words()[start..start + d.wpr]
}

/// Solid voxels in the region `x`, `y`, `z` (each a half-open range).
fn count_region(grid: &Grid, x: [u32; 2], y: [u32; 2], z: [u32; 2]) -> u64 {
    let mut n = 0;
    for zz in z[0]..z[1] {
        for yy in y[0]..y[1] {
            n += count_row(row(grid, yy, zz), x[0], x[1]);
        }
    }
    n
}

/// Solid voxels in layers `z0..z1`, whole rows.
fn count_layers(grid: &Grid, z0: u32, z1: u32) -> u64 {
    let d = grid.dims();
    count_region(grid, [0, d.nx], [0, d.ny], [z0, z1])
}

/// Solid fraction of each z layer, bottom first.
pub fn profile(grid: &Grid) -> Vec<f64> {
    let d = grid.dims();
    let per_layer = d.nx as f64 * d.ny as f64;
    (0..d.nz)
        .map(|z| count_layers(grid, z, z + 1) as f64 / per_layer)
        .collect()
}

/// Height of the top surface of each column (x, y), at index `nx·y + x`:
/// 1 + z of its highest solid voxel, or 0 for an empty column.
///
/// Scans whole layers from the top down, keeping per word the columns not
/// yet found, and stops once every column has its height: at most one pass
/// over the words, in memory order within each layer.
pub fn height_map(grid: &Grid) -> Vec<u32> {
    let d = grid.dims();
    let (nx, wpr) = (d.nx as usize, d.wpr);
    let mut heights = vec![0u32; nx * d.ny as usize];
    let last = mask_below((d.nx - 1) % 64 + 1);
    // Columns still to find, per word of a layer.
    let mut open: Vec<u64> = (0..d.layer_words())
        .map(|i| if i % wpr == wpr - 1 { last } else { !0 })
        .collect();
    let mut left = heights.len() as u64;
    let words = grid.words();
    for z in (0..d.nz).rev() {
        if left == 0 {
            break;
        }
        let layer = &words[z as usize * d.layer_words()..(z as usize + 1) * d.layer_words()];
        for (i, (w, o)) in layer.iter().zip(open.iter_mut()).enumerate() {
            let mut hit = *w & *o;
            if hit == 0 {
                continue;
            }
            *o &= !hit;
            left -= hit.count_ones() as u64;
            let base = (i / wpr) * nx + (i % wpr) * 64;
            while hit != 0 {
                heights[base + hit.trailing_zeros() as usize] = z + 1;
                hit &= hit - 1;
            }
        }
    }
    heights
}

/// The bulk region: away from the floor, the walls and the loose top. Each
/// range is half-open, `[lo, hi)`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Bulk {
    pub x: [u32; 2],
    pub y: [u32; 2],
    pub z: [u32; 2],
    /// Voxels in the region.
    pub voxels: u64,
    /// Solid voxels over voxels of the region.
    pub fraction: f64,
}

/// Packing measures of a finished bed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BedStats {
    /// Solid voxels in the box.
    pub solid_voxels: u64,
    /// Solid voxels over all voxels of the box.
    pub box_fraction: f64,
    /// Mean of the height map, in voxels.
    pub surface_mean: f64,
    /// RMS of the height map about its mean (ISO 25178 Sq), in voxels.
    pub surface_sq: f64,
    /// Solid fraction of the layers below `round(surface_mean)`; 0 when
    /// there are none.
    pub bed_fraction: f64,
    /// The margin used for the bulk region, in voxels.
    pub bulk_margin: u32,
    /// The bulk region, or `None` when the margin leaves nothing.
    pub bulk: Option<Bulk>,
}

/// The range `margin..n - margin` on a wall axis, `0..n` on a periodic one.
fn side_range(n: u32, periodic: bool, margin: u32) -> [u32; 2] {
    if periodic {
        [0, n]
    } else {
        [margin.min(n), n.saturating_sub(margin)]
    }
}

/// Mean and RMS deviation (Sq) of a height map.
fn surface(heights: &[u32]) -> (f64, f64) {
    if heights.is_empty() {
        return (0.0, 0.0);
    }
    let n = heights.len() as f64;
    let mean = heights.iter().map(|&h| h as f64).sum::<f64>() / n;
    let var = heights
        .iter()
        .map(|&h| (h as f64 - mean).powi(2))
        .sum::<f64>()
        / n;
    (mean, var.sqrt())
}

/// The bulk region of a box of `d` with a bed surface at `surface_mean`.
fn bulk_region(grid: &Grid, d: Dims, surface_mean: f64, margin: u32) -> Option<Bulk> {
    let x = side_range(d.nx, d.periodic_x, margin);
    let y = side_range(d.ny, d.periodic_y, margin);
    let top = (surface_mean - margin as f64)
        .floor()
        .clamp(0.0, d.nz as f64) as u32;
    let z = [margin.min(d.nz), top];
    if x[0] >= x[1] || y[0] >= y[1] || z[0] >= z[1] {
        return None;
    }
    let voxels = (x[1] - x[0]) as u64 * (y[1] - y[0]) as u64 * (z[1] - z[0]) as u64;
    let solid = count_region(grid, x, y, z);
    Some(Bulk {
        x,
        y,
        z,
        voxels,
        fraction: solid as f64 / voxels as f64,
    })
}

/// Bed measures of `grid` from its height map `heights` (see
/// [`height_map`]), with a bulk region `margin` voxels away from the floor,
/// the walls and the mean surface.
pub fn bed_stats_from(grid: &Grid, heights: &[u32], margin: u32) -> BedStats {
    let d = grid.dims();
    let solid_voxels = count_layers(grid, 0, d.nz);
    let (surface_mean, surface_sq) = surface(heights);
    let bed_top = (surface_mean.round() as u32).min(d.nz);
    let bed_voxels = bed_top as u64 * d.nx as u64 * d.ny as u64;
    let bed_fraction = if bed_voxels == 0 {
        0.0
    } else {
        count_layers(grid, 0, bed_top) as f64 / bed_voxels as f64
    };
    BedStats {
        solid_voxels,
        box_fraction: solid_voxels as f64 / d.voxels() as f64,
        surface_mean,
        surface_sq,
        bed_fraction,
        bulk_margin: margin,
        bulk: bulk_region(grid, d, surface_mean, margin),
    }
}

/// Bed measures of `grid` with a bulk region `margin` voxels away from the
/// floor, the walls and the mean surface.
pub fn bed_stats(grid: &Grid, margin: u32) -> BedStats {
    bed_stats_from(grid, &height_map(grid), margin)
}

/// The bulk margin of a scene: `output.bulk_margin` if set, else twice the
/// `largest_extent` of its particles' reference shapes.
pub fn bulk_margin(scene: &Scene, largest_extent: u32) -> u32 {
    scene.output.bulk_margin.unwrap_or(2 * largest_extent)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sprite::Sprite;

    /// A box with the voxels `x0..x1 × y0..y1 × z0..z1` solid.
    fn with_block(dims: Dims, lo: [u32; 3], hi: [u32; 3]) -> Grid {
        let mut g = Grid::in_memory(dims);
        for z in lo[2]..hi[2] {
            for y in lo[1]..hi[1] {
                for x in lo[0]..hi[0] {
                    g.put(x, y, z, true);
                }
            }
        }
        g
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
    }

    #[test]
    fn single_cube_in_a_box() {
        let dims = Dims::new(20, 10, 8, true, true);
        let g = with_block(dims, [3, 4, 2], [6, 7, 5]);
        let s = bed_stats(&g, 0);
        assert_eq!(s.solid_voxels, 27);
        assert_eq!(s.box_fraction, 27.0 / 1600.0);
        let h = height_map(&g);
        assert_eq!(h.len(), 200);
        for y in 0..10 {
            for x in 0..20 {
                let inside = (3..6).contains(&x) && (4..7).contains(&y);
                assert_eq!(h[20 * y + x], if inside { 5 } else { 0 }, "({x}, {y})");
            }
        }
        assert_eq!(s.surface_mean, 45.0 / 200.0);
        let p = profile(&g);
        assert_eq!(p.len(), 8);
        for (z, f) in p.iter().enumerate() {
            assert_eq!(
                *f,
                if (2..5).contains(&z) {
                    9.0 / 200.0
                } else {
                    0.0
                }
            );
        }
    }

    #[test]
    fn flat_full_layer() {
        let dims = Dims::new(16, 12, 20, true, true);
        let g = with_block(dims, [0; 3], [16, 12, 5]);
        let s = bed_stats(&g, 1);
        assert_eq!(s.surface_mean, 5.0);
        assert_eq!(s.surface_sq, 0.0);
        assert_eq!(s.bed_fraction, 1.0);
        assert_eq!(s.solid_voxels, 16 * 12 * 5);
        assert!(height_map(&g).iter().all(|&h| h == 5));
        let p = profile(&g);
        assert!(p[..5].iter().all(|&f| f == 1.0));
        assert!(p[5..].iter().all(|&f| f == 0.0));
        // Periodic: the bulk spans x and y fully; z from 1 to 5 - 1.
        let b = s.bulk.unwrap();
        assert_eq!((b.x, b.y, b.z), ([0, 16], [0, 12], [1, 4]));
        assert_eq!(b.voxels, 16 * 12 * 3);
        assert_eq!(b.fraction, 1.0);
    }

    #[test]
    fn roughness_of_two_heights() {
        // Half the columns at height 2, half at 4: mean 3, Sq 1.
        let dims = Dims::new(8, 4, 6, true, true);
        let mut g = with_block(dims, [0; 3], [8, 4, 2]);
        for z in 2..4 {
            for y in 0..4 {
                for x in 0..4 {
                    g.put(x, y, z, true);
                }
            }
        }
        let s = bed_stats(&g, 0);
        assert_eq!(s.surface_mean, 3.0);
        assert!((s.surface_sq - 1.0).abs() < 1e-12);
        // Layers 0..3: 32 + 32 + 16 solid of 96.
        assert_eq!(s.bed_fraction, 80.0 / 96.0);
    }

    #[test]
    fn walls_exclude_the_margin() {
        // Walls on x, periodic y; a full bed of height 10 with one void voxel
        // inside the margin next to the x wall.
        let dims = Dims::new(30, 20, 16, false, true);
        let mut g = with_block(dims, [0; 3], [30, 20, 10]);
        g.put(1, 5, 5, false);
        let s = bed_stats(&g, 3);
        let b = s.bulk.clone().unwrap();
        assert_eq!(b.x, [3, 27]);
        assert_eq!(b.y, [0, 20]);
        assert_eq!(b.z, [3, 7]);
        assert_eq!(b.voxels, 24 * 20 * 4);
        assert_eq!(b.fraction, 1.0);
        assert_eq!(s.solid_voxels, 30 * 20 * 10 - 1);
        // A void voxel inside the bulk counts.
        g.put(10, 5, 5, false);
        let b = bed_stats(&g, 3).bulk.unwrap();
        assert_eq!(b.fraction, (b.voxels - 1) as f64 / b.voxels as f64);
        // Walls on both axes.
        let g = with_block(Dims::new(30, 20, 16, false, false), [0; 3], [30, 20, 10]);
        let b = bed_stats(&g, 3).bulk.unwrap();
        assert_eq!((b.x, b.y, b.z), ([3, 27], [3, 17], [3, 7]));
    }

    #[test]
    fn empty_box_has_no_bulk() {
        let g = Grid::in_memory(Dims::new(10, 10, 10, false, false));
        let s = bed_stats(&g, 2);
        assert_eq!(s.solid_voxels, 0);
        assert_eq!(s.box_fraction, 0.0);
        assert_eq!(s.surface_mean, 0.0);
        assert_eq!(s.surface_sq, 0.0);
        assert_eq!(s.bed_fraction, 0.0);
        assert!(s.bulk.is_none());
        assert!(height_map(&g).iter().all(|&h| h == 0));
        // A margin larger than the box is no bulk either.
        let g = with_block(Dims::new(10, 10, 10, false, true), [0; 3], [10, 10, 8]);
        assert!(bed_stats(&g, 6).bulk.is_none());
        assert!(bed_stats(&g, 100).bulk.is_none());
    }

    #[test]
    fn row_padding_is_never_counted() {
        // nx = 70: two words per row, 58 padding bits in the second.
        let dims = Dims::new(70, 3, 4, true, true);
        let mut g = with_block(dims, [60, 0, 0], [70, 3, 2]);
        // Garbage in the padding must not count anywhere.
        for i in (1..dims.total_words()).step_by(2) {
            g.words_mut()[i] |= !0u64 << 6;
        }
        let s = bed_stats(&g, 0);
        assert_eq!(s.solid_voxels, 10 * 3 * 2);
        assert_eq!(profile(&g), vec![30.0 / 210.0, 30.0 / 210.0, 0.0, 0.0]);
        let h = height_map(&g);
        assert_eq!(h.len(), 210);
        for y in 0..3 {
            for x in 0..70 {
                assert_eq!(h[70 * y + x], if x >= 60 { 2 } else { 0 });
            }
        }
        assert_eq!(s.surface_mean, 60.0 / 210.0);
    }

    #[test]
    fn margin_from_scene_or_sprites() {
        let text = "[box]\nnx = 40\nny = 40\nnz = 40\n[[species]]\nshape = \"cuboid\"\nsize = [3, 5, 2]\ncount = 1\n";
        let mut scene = Scene::parse(text).unwrap();
        let dims = crate::engine::scene_dims(&scene);
        let sprites = [Sprite::new(&scene.shape_spec(0).unwrap().voxelise(), &dims)];
        assert_eq!(
            bulk_margin(&scene, sprites[0].extent.into_iter().max().unwrap()),
            2 * sprites[0].extent.into_iter().max().unwrap()
        );
        scene.output.bulk_margin = Some(7);
        assert_eq!(bulk_margin(&scene, 5), 7);
    }
}
