//! The top surface of the bed: the height map (1 + z of the highest solid
//! voxel of each column, 0 for an empty column) and its roughness, Sq (ISO
//! 25178: the RMS height deviation), about the mean height and about the
//! least-squares plane `h = a + b·(x - x̄) + c·(y - ȳ)` fitted to the map,
//! which takes out a tilt of the whole surface.
//!
//! Heights are in voxels; the column (x, y) sits at (x + ½, y + ½). The map
//! covers every column, empty ones (height 0, the floor) included.

pub use crate::grid::{height_map, height_map_over};
use serde::Serialize;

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
    finish(heights, mean, var, res, [b, c])
}

/// The [`Surface`] of the heights `hs` (not empty) with mean `mean`, sums
/// of squared deviations `var` about the mean and `res` about the plane of
/// slopes `slope`.
fn finish(hs: &[u32], mean: f64, var: f64, res: f64, slope: [f64; 2]) -> Surface {
    let count = hs.len() as f64;
    let [b, c] = slope;
    Surface {
        columns: hs.len() as u64,
        empty_columns: hs.iter().filter(|&&h| h == 0).count() as u64,
        mean,
        min: hs.iter().copied().min().unwrap_or(0),
        max: hs.iter().copied().max().unwrap_or(0),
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

/// The [`surface`] of the columns `keep` accepts (by index `nx·y + x`),
/// e.g. those inside a container, with a plane fitted to them alone.
pub fn surface_over(heights: &[u32], nx: u32, keep: impl Fn(usize) -> bool) -> Surface {
    let nx = nx.max(1) as usize;
    let kept: Vec<(f64, f64, f64)> = heights
        .iter()
        .enumerate()
        .filter(|&(i, _)| keep(i))
        .map(|(i, &h)| ((i % nx) as f64, (i / nx) as f64, h as f64))
        .collect();
    let n = kept.len() as f64;
    let base = surface(&[], 1);
    if kept.is_empty() {
        return base;
    }
    let mean3 = |f: &dyn Fn(&(f64, f64, f64)) -> f64| kept.iter().map(f).sum::<f64>() / n;
    let (mx, my, mh) = (mean3(&|p| p.0), mean3(&|p| p.1), mean3(&|p| p.2));
    // Normal equations of h - mh = b (x - mx) + c (y - my) over the kept
    // columns (not a full rectangle, so x and y may correlate).
    let (mut sxx, mut syy, mut sxy, mut sxh, mut syh, mut var) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for &(x, y, h) in &kept {
        let (dx, dy, dh) = (x - mx, y - my, h - mh);
        sxx += dx * dx;
        syy += dy * dy;
        sxy += dx * dy;
        sxh += dx * dh;
        syh += dy * dh;
        var += dh * dh;
    }
    let det = sxx * syy - sxy * sxy;
    let (b, c) = if det.abs() > 1e-12 {
        ((sxh * syy - syh * sxy) / det, (syh * sxx - sxh * sxy) / det)
    } else {
        (0.0, 0.0)
    };
    let res: f64 = kept
        .iter()
        .map(|&(x, y, h)| (h - mh - b * (x - mx) - c * (y - my)).powi(2))
        .sum();
    let hs: Vec<u32> = kept.iter().map(|p| p.2 as u32).collect();
    finish(&hs, mh, var, res, [b, c])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::{Dims, Grid};

    /// A box whose column (x, y) is solid up to height `h(x, y)`.
    fn with_heights(d: Dims, h: impl Fn(u32, u32) -> u32) -> Grid {
        let mut g = Grid::in_memory(d);
        for y in 0..d.ny {
            for x in 0..d.nx {
                for z in 0..h(x, y) {
                    g.put(x, y, z, true);
                }
            }
        }
        g
    }

    #[test]
    fn a_tilted_plane_is_smooth_once_the_plane_is_fitted() {
        // h = 3 + x + 2y: Sq about the mean is the spread of the plane
        // itself; about the fitted plane it is 0, with slopes 1 and 2.
        let d = Dims::new(12, 8, 40, false, false);
        let g = with_heights(d, |x, y| 3 + x + 2 * y);
        let h = height_map(&g);
        let s = surface(&h, d.nx);
        // Var(x) over 0..12 = (12² − 1)/12; Var(2y) over 0..8 = 4 (8² − 1)/12.
        let want_sq = ((143.0 + 4.0 * 63.0) / 12.0f64).sqrt();
        assert!((s.sq - want_sq).abs() < 1e-12, "{s:?}");
        assert!(s.sq_plane.abs() < 1e-9, "{s:?}");
        assert!((s.plane.slope_x - 1.0).abs() < 1e-12);
        assert!((s.plane.slope_y - 2.0).abs() < 1e-12);
        assert!((s.plane.tilt_deg - 5f64.sqrt().atan().to_degrees()).abs() < 1e-9);
        assert_eq!(s.mean, 3.0 + 5.5 + 7.0);
        assert_eq!((s.min, s.max), (3, 3 + 11 + 14));
        assert_eq!(s.empty_columns, 0);
    }

    #[test]
    fn roughness_on_a_tilted_plane_is_the_roughness_of_the_bumps() {
        // h = 10 + x/2 (whole voxels: a staircase) plus a checkerboard of
        // ±1: the fitted plane takes out the tilt, not the bumps.
        let d = Dims::new(16, 16, 40, true, true);
        let g = with_heights(d, |x, y| 10 + x / 2 + if (x + y) % 2 == 0 { 1 } else { 0 });
        let s = surface(&height_map(&g), d.nx);
        assert!(s.sq > s.sq_plane);
        // Residual of the staircase about its line, and of the ±½ bumps.
        let h: Vec<f64> = (0..16)
            .flat_map(|y| {
                (0..16).map(move |x| (10 + x / 2) as f64 + if (x + y) % 2 == 0 { 1.0 } else { 0.0 })
            })
            .collect();
        let (n, xs) = (256.0, (0..256).map(|i| (i % 16) as f64).collect::<Vec<_>>());
        let mx = xs.iter().sum::<f64>() / n;
        let mh = h.iter().sum::<f64>() / n;
        let b = xs
            .iter()
            .zip(&h)
            .map(|(x, h)| (x - mx) * (h - mh))
            .sum::<f64>()
            / xs.iter().map(|x| (x - mx).powi(2)).sum::<f64>();
        let res = (xs
            .iter()
            .zip(&h)
            .map(|(x, h)| (h - mh - b * (x - mx)).powi(2))
            .sum::<f64>()
            / n)
            .sqrt();
        assert!((s.sq_plane - res).abs() < 1e-9, "{} vs {res}", s.sq_plane);
        assert!((s.plane.slope_x - b).abs() < 1e-12);
        assert!(s.plane.slope_y.abs() < 1e-12);
    }

    #[test]
    fn a_surface_over_all_columns_is_the_surface() {
        let d = Dims::new(12, 8, 40, false, false);
        let g = with_heights(d, |x, y| 3 + x + 2 * y + (x * y) % 3);
        let h = height_map(&g);
        let (a, b) = (surface(&h, d.nx), surface_over(&h, d.nx, |_| true));
        assert_eq!(a.mean, b.mean);
        assert!((a.sq - b.sq).abs() < 1e-9 && (a.sq_plane - b.sq_plane).abs() < 1e-9);
        // A plane over a disc of columns fits exactly.
        let disc =
            |i: usize| ((i % 12) as f64 - 5.5).powi(2) + ((i / 12) as f64 - 3.5).powi(2) < 12.0;
        let g = with_heights(d, |x, y| 3 + x + 2 * y);
        let s = surface_over(&height_map(&g), d.nx, disc);
        assert!(
            s.sq_plane.abs() < 1e-9 && (s.plane.slope_y - 2.0).abs() < 1e-9,
            "{s:?}"
        );
        assert!(s.columns < 96);
    }

    #[test]
    fn an_empty_map_and_empty_columns() {
        let s = surface(&[], 4);
        assert_eq!((s.columns, s.mean, s.sq, s.sq_plane), (0, 0.0, 0.0, 0.0));
        let s = surface(&[0, 0, 4, 4], 2);
        assert_eq!(s.empty_columns, 2);
        assert_eq!(s.mean, 2.0);
        assert_eq!(s.sq, 2.0);
        // A step along y is a plane in a 2 x 2 map.
        assert!(s.sq_plane.abs() < 1e-12);
        assert_eq!(s.plane.slope_y, 4.0);
    }
}
