//! Packing fraction (solid fraction) and porosity of a bed: over the whole
//! box, in the bed below the mean surface and in the bulk region
//! ([`super::bulk`]); over all voxels, or over those that are not fixed
//! (container, base) when the box has fixed voxels.
//!
//! Fractions count voxels, not nominal particle volumes: a digitised sphere
//! of small diameter holds noticeably more voxels than its ideal volume
//! (see [`crate::ShapeSpec::nominal_volume`]). The counts work on the raw
//! box words.

use super::bulk::{Bulk, BulkBounds, BulkChoice, bulk_bounds};
use super::count::{count_layers_over, count_region};
use super::free::{Columns, free_counts};
use super::surface::Surface;
use crate::error::Result;
use crate::fixed::Fixed;
use crate::grid::Grid;
use serde::Serialize;

/// What the fractions count.
pub const BASIS: &str =
    "voxels: solid voxels over voxels of the region (not nominal particle volumes)";

/// What the fractions count in a box with fixed voxels.
pub const BASIS_FREE: &str = "voxels: particle voxels over the voxels of the region that are not fixed \
     (container, base; not nominal particle volumes)";

/// Packing measures of a bed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BedStats {
    /// What the fractions count.
    pub basis: &'static str,
    /// Solid voxels in the box.
    pub solid_voxels: u64,
    /// Solid voxels over all voxels of the box.
    pub box_fraction: f64,
    /// 1 − box_fraction.
    pub box_porosity: f64,
    /// Mean of the height map, in voxels.
    pub surface_mean: f64,
    /// RMS of the height map about its mean (ISO 25178 Sq), in voxels.
    pub surface_sq: f64,
    /// RMS of the height map about its least-squares plane, in voxels.
    pub surface_sq_plane: f64,
    /// Solid fraction of the layers below `round(surface_mean)`; 0 when
    /// there are none.
    pub bed_fraction: f64,
    /// The margin of the bulk region's default bounds, in voxels.
    pub bulk_margin: u32,
    /// The bulk region, or `None` when the margin leaves nothing.
    pub bulk: Option<Bulk>,
    /// The fixed voxels (container, base), when the scene has them; then
    /// every fraction counts particle voxels over the voxels not fixed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fixed: Option<super::free::FixedStats>,
}

/// Bed measures of `grid`, whose fixed voxels (container, base) are
/// `fixed`, under the top surface `surface`, with the bulk region of
/// `choice`. With fixed voxels, the fractions count particle voxels over
/// the voxels not fixed, and the bulk region lies inside the container (its
/// radius less the margin) and, in each column, `margin` above the base,
/// on the axes whose bounds are not given.
pub fn bed_stats(
    grid: &Grid,
    fixed: Option<&Fixed>,
    surface: &Surface,
    choice: &BulkChoice,
) -> Result<BedStats> {
    bed_stats_over(
        grid,
        fixed,
        surface,
        choice,
        &vec![true; grid.dims().nz as usize],
    )
}

/// [`bed_stats`] of a box that holds solid voxels only in the layers where
/// `layers` is true ([`super::Packing::solid_layers`]): the box's solid
/// voxels and the bed's are counted in those only.
pub fn bed_stats_over(
    grid: &Grid,
    fixed: Option<&Fixed>,
    surface: &Surface,
    choice: &BulkChoice,
    layers: &[bool],
) -> Result<BedStats> {
    let d = grid.dims();
    let bounds = bulk_bounds(d, surface.mean, choice)?;
    let bed_top = (surface.mean.round().max(0.0) as u32).min(d.nz);
    let c = match fixed {
        None => open_counts(grid, bed_top, bounds, layers),
        Some(f) => fixed_counts(grid, f, bed_top, bounds, choice),
    };
    Ok(BedStats {
        basis: c.basis,
        solid_voxels: c.solid_voxels,
        box_fraction: c.box_fraction,
        box_porosity: 1.0 - c.box_fraction,
        surface_mean: surface.mean,
        surface_sq: surface.sq,
        surface_sq_plane: surface.sq_plane,
        bed_fraction: c.bed_fraction,
        bulk_margin: choice.margin,
        bulk: c.bulk,
        fixed: None,
    })
}

/// What the two kinds of box count differently.
struct Counts {
    basis: &'static str,
    solid_voxels: u64,
    box_fraction: f64,
    bed_fraction: f64,
    bulk: Option<Bulk>,
}

/// The counts of a box without fixed voxels, its bed `bed_top` layers
/// high, solid only in the layers where `layers` is true.
fn open_counts(grid: &Grid, bed_top: u32, bounds: Option<BulkBounds>, layers: &[bool]) -> Counts {
    let d = grid.dims();
    let solid_voxels = count_layers_over(grid, layers, 0, d.nz);
    let bed_voxels = bed_top as u64 * d.nx as u64 * d.ny as u64;
    let bed_fraction = if bed_voxels == 0 {
        0.0
    } else {
        count_layers_over(grid, layers, 0, bed_top) as f64 / bed_voxels as f64
    };
    let bulk = bounds.map(|([x, y, z], from)| {
        let voxels = (x[1] - x[0]) as u64 * (y[1] - y[0]) as u64 * (z[1] - z[0]) as u64;
        let solid = count_region(grid, x, y, z);
        Bulk::new([x, y, z], from, (solid, voxels), &Columns::default())
    });
    Counts {
        basis: BASIS,
        solid_voxels,
        box_fraction: solid_voxels as f64 / d.voxels() as f64,
        bed_fraction,
        bulk,
    }
}

/// The counts of a box with the fixed voxels `f`, over its free voxels.
fn fixed_counts(
    grid: &Grid,
    f: &Fixed,
    bed_top: u32,
    bounds: Option<BulkBounds>,
    choice: &BulkChoice,
) -> Counts {
    let d = grid.dims();
    let all = Columns::default();
    let whole = |z: [u32; 2]| free_counts(grid, f, [0, d.nx], [0, d.ny], z, &all);
    let (solid_voxels, free) = whole([0, d.nz]);
    let (bed_solid, bed_free) = whole([0, bed_top]);
    let ratio = |a: u64, b: u64| if b == 0 { 0.0 } else { a as f64 / b as f64 };
    let m = choice.margin;
    let bulk = match bounds {
        None => None,
        Some(([mut x, mut y, z], from)) => {
            let mut cols = all;
            if f.has_base() && !choice.given.given(2) {
                cols.above = Some((f, m));
            }
            if let Some(c) = f.cylinder()
                && !(choice.given.given(0) && choice.given.given(1))
            {
                let inner = crate::fixed::Cylinder {
                    centre: c.centre,
                    radius: c.radius - m as f64,
                };
                for (a, r) in [&mut x, &mut y].into_iter().enumerate() {
                    if !choice.given.given(a) {
                        let s = inner.span(a);
                        *r = [r[0].max(s[0]), r[1].min(s[1])];
                    }
                }
                cols.disc = (inner.radius > 0.0).then_some(inner);
                if cols.disc.is_none() {
                    x[1] = x[0];
                }
            }
            let (solid, voxels) = if [x, y, z].iter().all(|r| r[0] < r[1]) {
                free_counts(grid, f, x, y, z, &cols)
            } else {
                (0, 0)
            };
            (voxels > 0).then(|| Bulk::new([x, y, z], from, (solid, voxels), &cols))
        }
    };
    Counts {
        basis: BASIS_FREE,
        solid_voxels,
        box_fraction: ratio(solid_voxels, free),
        bed_fraction: ratio(bed_solid, bed_free),
        bulk,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Dims;
    use crate::stats::bulk::BulkChoice;
    use crate::stats::height_map;
    use crate::stats::profile::profile;
    use crate::stats::region::RegionSpec;
    use crate::stats::surface::surface;

    /// Bed measures of `grid` with a bulk region `margin` voxels away from
    /// the floor, the walls and the mean surface.
    fn bed_stats_of(grid: &Grid, margin: u32) -> BedStats {
        let s = surface(&height_map(grid), grid.dims().nx);
        bed_stats(grid, None, &s, &BulkChoice::margin(margin)).unwrap()
    }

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
    fn single_cube_in_a_box() {
        let dims = Dims::new(20, 10, 8, true, true);
        let g = with_block(dims, [3, 4, 2], [6, 7, 5]);
        let s = bed_stats_of(&g, 0);
        assert_eq!(s.solid_voxels, 27);
        assert_eq!(s.box_fraction, 27.0 / 1600.0);
        assert_eq!(s.box_porosity, 1.0 - 27.0 / 1600.0);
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
        let s = bed_stats_of(&g, 1);
        assert_eq!(s.surface_mean, 5.0);
        assert_eq!(s.surface_sq, 0.0);
        assert_eq!(s.surface_sq_plane, 0.0);
        assert_eq!(s.bed_fraction, 1.0);
        assert_eq!(s.solid_voxels, 16 * 12 * 5);
        assert!(height_map(&g).iter().all(|&h| h == 5));
        let p = profile(&g);
        assert!(p[..5].iter().all(|&f| f == 1.0));
        assert!(p[5..].iter().all(|&f| f == 0.0));
        // Periodic: the bulk spans x and y fully; z from 1 to 5 - 1.
        let b = s.bulk.unwrap();
        assert_eq!((b.x, b.y, b.z), ([0, 16], [0, 12], [1, 4]));
        assert_eq!(b.from, ["periodic", "periodic", "margin"]);
        assert_eq!(b.voxels, 16 * 12 * 3);
        assert_eq!(b.fraction, 1.0);
        assert_eq!(b.porosity, 0.0);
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
        let s = bed_stats_of(&g, 0);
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
        let s = bed_stats_of(&g, 3);
        let b = s.bulk.clone().unwrap();
        assert_eq!(b.x, [3, 27]);
        assert_eq!(b.y, [0, 20]);
        assert_eq!(b.z, [3, 7]);
        assert_eq!(b.voxels, 24 * 20 * 4);
        assert_eq!(b.fraction, 1.0);
        assert_eq!(s.solid_voxels, 30 * 20 * 10 - 1);
        // A void voxel inside the bulk counts.
        g.put(10, 5, 5, false);
        let b = bed_stats_of(&g, 3).bulk.unwrap();
        assert_eq!(b.fraction, (b.voxels - 1) as f64 / b.voxels as f64);
        // Walls on both axes.
        let g = with_block(Dims::new(30, 20, 16, false, false), [0; 3], [30, 20, 10]);
        let b = bed_stats_of(&g, 3).bulk.unwrap();
        assert_eq!((b.x, b.y, b.z), ([3, 27], [3, 17], [3, 7]));
    }

    #[test]
    fn given_bulk_bounds_replace_the_margin_rule_per_axis() {
        let dims = Dims::new(30, 20, 16, false, true);
        let mut g = with_block(dims, [0; 3], [30, 20, 10]);
        g.put(0, 0, 0, false);
        // Every column 10 high (the void voxel is at the floor).
        let s = surface(&height_map(&g), 30);
        assert_eq!((s.mean, s.sq, s.sq_plane), (10.0, 0.0, 0.0));
        let choice = BulkChoice {
            margin: 3,
            given: RegionSpec::parse("bulk", "0:30,,:10").unwrap(),
        };
        let b = bed_stats(&g, None, &s, &choice).unwrap().bulk.unwrap();
        assert_eq!((b.x, b.y, b.z), ([0, 30], [0, 20], [3, 10]));
        assert_eq!(b.from, ["given", "periodic", "given"]);
        assert_eq!(b.solid_voxels, 30 * 20 * 7);
        let bad = BulkChoice {
            margin: 3,
            given: RegionSpec::parse("bulk", ":,:,12:").unwrap(),
        };
        let e = bed_stats(&g, None, &s, &bad).unwrap_err().to_string();
        assert!(
            e.starts_with("bulk region: ") && e.contains("z range 12:7 is empty"),
            "{e}"
        );
        let bad = BulkChoice {
            margin: 3,
            given: RegionSpec::parse("bulk", ":,0:21,:").unwrap(),
        };
        let e = bed_stats(&g, None, &s, &bad).unwrap_err().to_string();
        assert!(e.contains("y range 0:21 ends past the box (ny = 20"), "{e}");
    }

    #[test]
    fn empty_box_has_no_bulk() {
        let g = Grid::in_memory(Dims::new(10, 10, 10, false, false));
        let s = bed_stats_of(&g, 2);
        assert_eq!(s.solid_voxels, 0);
        assert_eq!(s.box_fraction, 0.0);
        assert_eq!(s.surface_mean, 0.0);
        assert_eq!(s.surface_sq, 0.0);
        assert_eq!(s.bed_fraction, 0.0);
        assert!(s.bulk.is_none());
        assert!(height_map(&g).iter().all(|&h| h == 0));
        // A margin larger than the box is no bulk either.
        let g = with_block(Dims::new(10, 10, 10, false, true), [0; 3], [10, 10, 8]);
        assert!(bed_stats_of(&g, 6).bulk.is_none());
        assert!(bed_stats_of(&g, 100).bulk.is_none());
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
        let s = bed_stats_of(&g, 0);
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
    fn small_spheres_hold_more_voxels_than_their_nominal_volume() {
        use crate::shape::ShapeSpec;
        let cuboid = ShapeSpec::Cuboid {
            size: [2.0, 3.0, 4.0],
        };
        assert!((cuboid.nominal_volume() - 24.0).abs() < 1e-12);
        let sphere = ShapeSpec::Sphere { diameter: 12.0 };
        let v = sphere.voxelise().count() as f64;
        assert_eq!(v, 912.0);
        assert!((v / sphere.nominal_volume() - 1.008).abs() < 0.001);
        let cyl = ShapeSpec::Cylinder {
            diameter: 2.0,
            length: 5.0,
        };
        assert!((cyl.nominal_volume() - std::f64::consts::PI * 5.0).abs() < 1e-12);
    }
}
