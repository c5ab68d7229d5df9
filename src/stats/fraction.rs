//! Packing fraction (solid fraction) and porosity: over the whole box, in
//! the bed below the mean surface, in a bulk region away from the floor,
//! the walls and the loose top, per layer along z (the profile), and per
//! species.
//!
//! Fractions count voxels, not nominal particle volumes: a digitised sphere
//! of small diameter holds noticeably more voxels than its ideal volume
//! (see [`nominal_volume`]). The box-wide counts work on the raw box words;
//! per-species counts walk each particle's rows of voxels.

use super::count::{count_layers, count_region, mask_below, mask_from};
use super::free::Columns;
use super::packing::{Packing, for_each_row};
use super::region::RegionSpec;
use crate::error::{Error, Result};
use crate::fixed::Fixed;
use crate::grid::{Dims, Grid};
use crate::scene::Scene;
use crate::shape::ShapeSpec;
use serde::Serialize;
use std::ops::ControlFlow;

/// What the fractions count.
pub const BASIS: &str =
    "voxels: solid voxels over voxels of the region (not nominal particle volumes)";

/// What the fractions count in a box with fixed voxels.
pub const BASIS_FREE: &str = "voxels: particle voxels over the voxels of the region that are not fixed \
     (container, base; not nominal particle volumes)";

/// The bulk region: away from the floor, the walls and the loose top. Each
/// range is half-open, `[lo, hi)`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Bulk {
    pub x: [u32; 2],
    pub y: [u32; 2],
    pub z: [u32; 2],
    /// Where each axis's bounds came from: `periodic` (a periodic axis,
    /// whole), `margin` (the margin rule) or `given` (`--bulk`).
    pub from: [&'static str; 3],
    /// Voxels in the region.
    pub voxels: u64,
    /// Solid voxels in the region.
    pub solid_voxels: u64,
    /// Solid voxels over voxels of the region.
    pub fraction: f64,
    /// 1 − fraction.
    pub porosity: f64,
    /// With a container: only columns within `radius` of its axis at
    /// `centre` (its radius less the margin) belong to the region.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub centre: Option<[f64; 2]>,
    /// With a base: in each column only the voxels at least this many
    /// voxels above the base belong to the region.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub above_base: Option<u32>,
}

impl Bulk {
    /// The region of `bounds` whose kept voxels (`cols`) number `voxels`,
    /// `solid` of them solid.
    fn new(
        [x, y, z]: [[u32; 2]; 3],
        from: [&'static str; 3],
        (solid, voxels): (u64, u64),
        cols: &Columns,
    ) -> Bulk {
        let fraction = solid as f64 / voxels as f64;
        Bulk {
            x,
            y,
            z,
            from,
            voxels,
            solid_voxels: solid,
            fraction,
            porosity: 1.0 - fraction,
            radius: cols.disc.map(|c| c.radius),
            centre: cols.disc.map(|c| c.centre),
            above_base: cols.above.map(|(_, m)| m),
        }
    }

    /// Whether the point `p` (in voxels) lies in the region; `fixed` are
    /// the fixed voxels of the box, if any.
    pub fn holds(&self, p: [f64; 3], fixed: Option<&Fixed>) -> bool {
        let inside = (0..3).all(|a| {
            let r = [self.x, self.y, self.z][a];
            p[a] >= r[0] as f64 && p[a] < r[1] as f64
        });
        inside && Columns::of_bulk(self, fixed).holds(p[0] as u32, p[1] as u32, p[2] as u32)
    }
}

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

/// How the bulk region is chosen: `margin` voxels away from the floor, a
/// wall and the mean surface height, except on the axes whose bounds are
/// given in `given`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct BulkChoice {
    pub margin: u32,
    pub given: RegionSpec,
}

impl BulkChoice {
    /// The margin rule alone.
    pub fn margin(margin: u32) -> BulkChoice {
        BulkChoice {
            margin,
            given: RegionSpec::default(),
        }
    }
}

/// The option that gives the bulk bounds, for errors.
pub const BULK_FLAG: &str = "--bulk";

/// The range `margin..n - margin` on a wall axis, `0..n` on a periodic one.
fn side_range(n: u32, periodic: bool, margin: u32) -> [u32; 2] {
    if periodic {
        [0, n]
    } else {
        [margin.min(n), n.saturating_sub(margin)]
    }
}

/// The bulk region's ranges on x, y, z and where each came from.
pub type BulkBounds = ([[u32; 2]; 3], [&'static str; 3]);

/// The bulk region's bounds in a box of `d` with a bed surface at
/// `surface_mean`, or `None` when it holds no voxel. Given bounds must lie
/// inside the box and hold a voxel; the error names [`BULK_FLAG`].
pub fn bulk_bounds(d: Dims, surface_mean: f64, choice: &BulkChoice) -> Result<Option<BulkBounds>> {
    let m = choice.margin;
    let top = (surface_mean - m as f64).floor().clamp(0.0, d.nz as f64) as u32;
    let default = [
        side_range(d.nx, d.periodic_x, m),
        side_range(d.ny, d.periodic_y, m),
        [m.min(d.nz), top],
    ];
    let n = [d.nx, d.ny, d.nz];
    let periodic = [d.periodic_x, d.periodic_y, false];
    let mut out = default;
    let mut from = ["margin"; 3];
    for a in 0..3 {
        if periodic[a] {
            from[a] = "periodic";
        }
        if !choice.given.given(a) {
            continue;
        }
        from[a] = "given";
        let b = choice.given.bounds[a];
        let lo = b[0].unwrap_or(default[a][0]);
        let hi = b[1].unwrap_or(default[a][1]);
        let name = ["x", "y", "z"][a];
        if hi > n[a] {
            return Err(Error::option(
                BULK_FLAG,
                format!(
                    "{name} range {lo}:{hi} ends past the box (n{name} = {}; ranges are half-open, lo:hi with hi <= n{name})",
                    n[a]
                ),
            ));
        }
        if lo >= hi {
            return Err(Error::option(
                BULK_FLAG,
                format!(
                    "{name} range {lo}:{hi} is empty (it needs lo < hi; a bound left out is the margin rule's: {}:{})",
                    default[a][0], default[a][1]
                ),
            ));
        }
        out[a] = [lo, hi];
    }
    Ok(out.iter().all(|r| r[0] < r[1]).then_some((out, from)))
}

/// Bed measures of `grid` with a bed surface at mean height `mean` and
/// roughness `sq`, `sq_plane`, and the bulk region of `choice`.
pub fn bed_stats_with(
    grid: &Grid,
    surface: (f64, f64, f64),
    choice: &BulkChoice,
) -> Result<BedStats> {
    bed_stats_fixed(grid, None, surface, choice)
}

/// [`bed_stats_with`] in a box that holds the voxels `fixed` besides the
/// particles: fractions over the free voxels, and a bulk region inside the
/// container (its radius less the margin) and, in each column, `margin`
/// above the base, unless given.
pub fn bed_stats_fixed(
    grid: &Grid,
    fixed: Option<&Fixed>,
    (mean, sq, sq_plane): (f64, f64, f64),
    choice: &BulkChoice,
) -> Result<BedStats> {
    if let Some(f) = fixed {
        return free_bed_stats(grid, f, (mean, sq, sq_plane), choice);
    }
    let d = grid.dims();
    let solid_voxels = count_layers(grid, 0, d.nz);
    let bed_top = (mean.round().max(0.0) as u32).min(d.nz);
    let bed_voxels = bed_top as u64 * d.nx as u64 * d.ny as u64;
    let bed_fraction = if bed_voxels == 0 {
        0.0
    } else {
        count_layers(grid, 0, bed_top) as f64 / bed_voxels as f64
    };
    let bulk = bulk_bounds(d, mean, choice)?.map(|([x, y, z], from)| {
        let voxels = (x[1] - x[0]) as u64 * (y[1] - y[0]) as u64 * (z[1] - z[0]) as u64;
        let solid = count_region(grid, x, y, z);
        Bulk::new([x, y, z], from, (solid, voxels), &Columns::default())
    });
    let box_fraction = solid_voxels as f64 / d.voxels() as f64;
    Ok(BedStats {
        basis: BASIS,
        solid_voxels,
        box_fraction,
        box_porosity: 1.0 - box_fraction,
        surface_mean: mean,
        surface_sq: sq,
        surface_sq_plane: sq_plane,
        bed_fraction,
        bulk_margin: choice.margin,
        bulk,
        fixed: None,
    })
}

/// Bed measures of a box with fixed voxels (see [`bed_stats_fixed`]).
fn free_bed_stats(
    grid: &Grid,
    f: &Fixed,
    (mean, sq, sq_plane): (f64, f64, f64),
    choice: &BulkChoice,
) -> Result<BedStats> {
    use super::free::free_counts;
    let d = grid.dims();
    let all = Columns::default();
    let whole = |z: [u32; 2]| free_counts(grid, f, [0, d.nx], [0, d.ny], z, &all);
    let (solid_voxels, free) = whole([0, d.nz]);
    let bed_top = (mean.round().max(0.0) as u32).min(d.nz);
    let (bed_solid, bed_free) = whole([0, bed_top]);
    let ratio = |a: u64, b: u64| if b == 0 { 0.0 } else { a as f64 / b as f64 };
    let m = choice.margin;
    let bulk = match bulk_bounds(d, mean, choice)? {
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
    let box_fraction = ratio(solid_voxels, free);
    Ok(BedStats {
        basis: BASIS_FREE,
        solid_voxels,
        box_fraction,
        box_porosity: 1.0 - box_fraction,
        surface_mean: mean,
        surface_sq: sq,
        surface_sq_plane: sq_plane,
        bed_fraction: ratio(bed_solid, bed_free),
        bulk_margin: m,
        bulk,
        fixed: None,
    })
}

/// Bed measures of `grid` from its height map `heights` (see
/// [`super::height_map`]), with a bulk region `margin` voxels away from the
/// floor, the walls and the mean surface.
pub fn bed_stats_from(grid: &Grid, heights: &[u32], margin: u32) -> BedStats {
    let s = super::surface::surface(heights, grid.dims().nx);
    bed_stats_with(
        grid,
        (s.mean, s.sq, s.sq_plane),
        &BulkChoice::margin(margin),
    )
    .expect("the margin rule alone always gives a valid region")
}

/// Bed measures of `grid` with a bulk region `margin` voxels away from the
/// floor, the walls and the mean surface.
pub fn bed_stats(grid: &Grid, margin: u32) -> BedStats {
    bed_stats_from(grid, &super::height_map(grid), margin)
}

/// The bulk margin of a scene: `output.bulk_margin` if set, else twice the
/// `largest_extent` of its particles' reference shapes.
pub fn bulk_margin(scene: &Scene, largest_extent: u32) -> u32 {
    scene.output.bulk_margin.unwrap_or(2 * largest_extent)
}

/// Solid fraction of each z layer, bottom first.
pub fn profile(grid: &Grid) -> Vec<f64> {
    let d = grid.dims();
    let per_layer = d.nx as f64 * d.ny as f64;
    (0..d.nz)
        .map(|z| count_layers(grid, z, z + 1) as f64 / per_layer)
        .collect()
}

/// Particle voxels over free voxels of each z layer, bottom first: the
/// [`profile`] with the fixed voxels (if any) left out; a layer with no
/// free voxel has 0.
pub fn profile_free(grid: &Grid, fixed: Option<&Fixed>) -> Vec<f64> {
    let Some(f) = fixed else {
        return profile(grid);
    };
    let d = grid.dims();
    let per_layer = d.nx as u64 * d.ny as u64;
    f.layers()
        .iter()
        .enumerate()
        .map(|(z, &fl)| {
            let z = z as u32;
            let free = per_layer - fl;
            if free == 0 {
                0.0
            } else {
                (count_layers(grid, z, z + 1) - fl) as f64 / free as f64
            }
        })
        .collect()
}

/// The volume of the analytic shape, in voxels (cubic voxel lengths).
pub fn nominal_volume(shape: &ShapeSpec) -> f64 {
    shape.nominal_volume()
}

/// The voxels of one species.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpeciesFraction {
    /// Particles of the species in the box.
    pub particles: u64,
    /// Their solid voxels.
    pub solid_voxels: u64,
    /// Their solid voxels over the voxels of the box.
    pub box_fraction: f64,
    /// Their solid voxels inside the bulk region.
    pub bulk_solid_voxels: u64,
    /// Those over the voxels of the bulk region; `null` without one.
    pub bulk_fraction: Option<f64>,
    /// Their solid voxels in each layer, bottom first.
    #[serde(skip)]
    pub layers: Vec<u64>,
}

/// Bits of `bits` (bit `i` is voxel `x0 + i`) whose voxel lies in `lo..hi`.
fn bits_within(x0: u32, bits: u64, lo: u32, hi: u32) -> u64 {
    if hi <= x0 || lo >= x0 + 64 || lo >= hi {
        return 0;
    }
    let a = lo.saturating_sub(x0);
    let b = (hi - x0).min(64);
    bits & mask_from(a) & mask_below(b)
}

/// Per-species voxels of `packing`: in the box, in the bulk region `bulk`
/// (when there is one) and per layer.
pub fn species_fractions(packing: &Packing, bulk: Option<&Bulk>) -> Vec<SpeciesFraction> {
    let d = packing.dims();
    let mut out: Vec<SpeciesFraction> = (0..packing.species)
        .map(|_| SpeciesFraction {
            particles: 0,
            solid_voxels: 0,
            box_fraction: 0.0,
            bulk_solid_voxels: 0,
            bulk_fraction: None,
            layers: vec![0; d.nz as usize],
        })
        .collect();
    for p in packing.particles {
        let s = &mut out[p.species as usize];
        s.particles += 1;
        let segs = &packing.sprite(p).full;
        let _ = for_each_row(d, segs, p.origin(), |y, z, x0, bits| {
            let n = bits.count_ones() as u64;
            s.solid_voxels += n;
            s.layers[z as usize] += n;
            if let Some(b) = bulk
                && (b.y[0]..b.y[1]).contains(&y)
                && (b.z[0]..b.z[1]).contains(&z)
            {
                let inside = bits_within(x0, bits, b.x[0], b.x[1]);
                let inside = Columns::of_bulk(b, packing.fixed).mask(y, z, x0, inside);
                s.bulk_solid_voxels += inside.count_ones() as u64;
            }
            ControlFlow::Continue(())
        });
    }
    // Fractions of the free voxels: the box less the fixed ones.
    let free = d.voxels() - packing.fixed.map_or(0, |f| f.voxels());
    for s in &mut out {
        s.box_fraction = s.solid_voxels as f64 / free.max(1) as f64;
        s.bulk_fraction = bulk.map(|b| s.bulk_solid_voxels as f64 / b.voxels as f64);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sprite::Sprite;
    use crate::stats::height_map;
    use std::f64::consts::PI;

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
        let s = bed_stats(&g, 0);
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
        let s = bed_stats(&g, 1);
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
    fn given_bulk_bounds_replace_the_margin_rule_per_axis() {
        let dims = Dims::new(30, 20, 16, false, true);
        let mut g = with_block(dims, [0; 3], [30, 20, 10]);
        g.put(0, 0, 0, false);
        let (m, sq, sqp) = (10.0, 0.0, 0.0);
        let choice = BulkChoice {
            margin: 3,
            given: RegionSpec::parse(BULK_FLAG, "0:30,,:10").unwrap(),
        };
        let b = bed_stats_with(&g, (m, sq, sqp), &choice)
            .unwrap()
            .bulk
            .unwrap();
        assert_eq!((b.x, b.y, b.z), ([0, 30], [0, 20], [3, 10]));
        assert_eq!(b.from, ["given", "periodic", "given"]);
        assert_eq!(b.solid_voxels, 30 * 20 * 7);
        let bad = BulkChoice {
            margin: 3,
            given: RegionSpec::parse(BULK_FLAG, ":,:,12:").unwrap(),
        };
        let e = bed_stats_with(&g, (m, sq, sqp), &bad)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("--bulk") && e.contains("z range 12:7 is empty"),
            "{e}"
        );
        let bad = BulkChoice {
            margin: 3,
            given: RegionSpec::parse(BULK_FLAG, ":,0:21,:").unwrap(),
        };
        let e = bed_stats_with(&g, (m, sq, sqp), &bad)
            .unwrap_err()
            .to_string();
        assert!(e.contains("y range 0:21 ends past the box (ny = 20"), "{e}");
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
        let setup = crate::scene::Setup::new(scene.clone()).unwrap();
        let sprites = [Sprite::new(&setup.class(0).reference, &setup.dims())];
        assert_eq!(
            bulk_margin(&scene, sprites[0].extent.into_iter().max().unwrap()),
            2 * sprites[0].extent.into_iter().max().unwrap()
        );
        scene.output.bulk_margin = Some(7);
        assert_eq!(bulk_margin(&scene, 5), 7);
    }

    #[test]
    fn nominal_volumes_and_the_voxel_excess_of_small_spheres() {
        assert!(
            (nominal_volume(&ShapeSpec::Cuboid {
                size: [2.0, 3.0, 4.0]
            }) - 24.0)
                .abs()
                < 1e-12
        );
        let sphere = ShapeSpec::Sphere { diameter: 12.0 };
        let v = sphere.voxelise().count() as f64;
        assert_eq!(v, 912.0);
        assert!((v / nominal_volume(&sphere) - 1.008).abs() < 0.001);
        let cyl = ShapeSpec::Cylinder {
            diameter: 2.0,
            length: 5.0,
        };
        assert!((nominal_volume(&cyl) - PI * 5.0).abs() < 1e-12);
    }

    #[test]
    fn bits_within_clips_to_the_range() {
        assert_eq!(bits_within(10, 0b1111, 11, 13), 0b0110);
        assert_eq!(bits_within(10, !0, 0, 100), !0);
        assert_eq!(bits_within(10, !0, 74, 100), 0);
        assert_eq!(bits_within(10, !0, 0, 10), 0);
        assert_eq!(bits_within(64, !0, 100, 128), !0 << 36);
    }
}
