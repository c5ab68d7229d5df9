//! The top surface of the bed: the height map (1 + z of the highest solid
//! voxel of each column, 0 for an empty column) and its roughness, Sq (ISO
//! 25178: the RMS height deviation), about the mean height and about the
//! least-squares plane `h = a + b·(x - x̄) + c·(y - ȳ)` fitted to the map,
//! which takes out a tilt of the whole surface.
//!
//! Heights are in voxels; the column (x, y) sits at (x + ½, y + ½). The map
//! covers every column, empty ones (height 0, the floor) included.

use super::count::mask_below;
use crate::grid::Grid;
use serde::Serialize;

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

/// The least-squares plane through a height map.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Plane {
    /// Height of the plane over the centre of the box, in voxels (the mean
    /// height).
    pub height_at_centre: f64,
    /// Slope along x and along y: voxels of height per voxel.
    pub slope_x: f64,
    pub slope_y: f64,
    /// Angle between the plane and the horizontal, in degrees.
    pub tilt_deg: f64,
}

/// Height and roughness of the top surface.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Surface {
    /// Columns in the map (nx·ny).
    pub columns: u64,
    /// Columns without any solid voxel (height 0).
    pub empty_columns: u64,
    /// Mean height, in voxels.
    pub mean: f64,
    pub min: u32,
    pub max: u32,
    /// RMS of the height about its mean (ISO 25178 Sq), in voxels.
    pub sq: f64,
    /// RMS of the height about the fitted plane, in voxels.
    pub sq_plane: f64,
    pub plane: Plane,
}

/// Mean, extremes and roughness of the height map `heights` of a box of
/// `nx` columns along x (so `heights.len() / nx` along y).
pub fn surface(heights: &[u32], nx: u32) -> Surface {
    let n = heights.len();
    let nx = nx.max(1) as usize;
    let ny = n / nx;
    if n == 0 {
        return Surface {
            columns: 0,
            empty_columns: 0,
            mean: 0.0,
            min: 0,
            max: 0,
            sq: 0.0,
            sq_plane: 0.0,
            plane: Plane {
                height_at_centre: 0.0,
                slope_x: 0.0,
                slope_y: 0.0,
                tilt_deg: 0.0,
            },
        };
    }
    let count = n as f64;
    let mean = heights.iter().map(|&h| h as f64).sum::<f64>() / count;
    // Column centres about their mean: x + ½ - nx/2.
    let (cx, cy) = ((nx as f64 - 1.0) / 2.0, (ny as f64 - 1.0) / 2.0);
    let (mut sxh, mut syh, mut var) = (0.0, 0.0, 0.0);
    for (i, &h) in heights.iter().enumerate() {
        let dh = h as f64 - mean;
        sxh += ((i % nx) as f64 - cx) * dh;
        syh += ((i / nx) as f64 - cy) * dh;
        var += dh * dh;
    }
    // The column grid is a full rectangle, so x and y are uncorrelated and
    // the normal equations decouple: b = Σ(x - x̄)(h - h̄) / Σ(x - x̄)².
    // Σ(x - x̄)² over the grid is ny·nx·(nx² - 1)/12.
    let sxx = ny as f64 * nx as f64 * (nx as f64 * nx as f64 - 1.0) / 12.0;
    let syy = nx as f64 * ny as f64 * (ny as f64 * ny as f64 - 1.0) / 12.0;
    let b = if sxx > 0.0 { sxh / sxx } else { 0.0 };
    let c = if syy > 0.0 { syh / syy } else { 0.0 };
    let mut res = 0.0;
    for (i, &h) in heights.iter().enumerate() {
        let fit = mean + b * ((i % nx) as f64 - cx) + c * ((i / nx) as f64 - cy);
        res += (h as f64 - fit).powi(2);
    }
    Surface {
        columns: n as u64,
        empty_columns: heights.iter().filter(|&&h| h == 0).count() as u64,
        mean,
        min: heights.iter().copied().min().unwrap_or(0),
        max: heights.iter().copied().max().unwrap_or(0),
        sq: (var / count).sqrt(),
        sq_plane: (res / count).sqrt(),
        plane: Plane {
            height_at_centre: mean,
            slope_x: b,
            slope_y: c,
            tilt_deg: (b * b + c * c).sqrt().atan().to_degrees(),
        },
    }
}
