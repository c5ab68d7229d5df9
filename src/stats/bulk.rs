//! The bulk region of a bed: away from the floor, the walls and the loose
//! top, by a margin rule or by bounds given per axis, and its choice from a
//! scene.

use super::free::Columns;
use super::region::RegionSpec;
use crate::error::{Error, Result, Setting};
use crate::fixed::Fixed;
use crate::grid::Dims;
use crate::scene::Scene;
use serde::Serialize;

/// The bulk region: away from the floor, the walls and the loose top. Each
/// range is half-open, `[lo, hi)`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Bulk {
    pub x: [u32; 2],
    pub y: [u32; 2],
    pub z: [u32; 2],
    /// Where each axis's bounds came from: `periodic` (a periodic axis,
    /// whole), `margin` (the margin rule) or `given` (bounds given by the caller).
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
    pub(super) fn new(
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
/// inside the box and hold a voxel, else the error is an
/// [`Error::Setting`] of the bulk region.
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
            return Err(Error::setting(
                Setting::BulkRegion,
                format!(
                    "{name} range {lo}:{hi} ends past the box (n{name} = {}; ranges are half-open, lo:hi with hi <= n{name})",
                    n[a]
                ),
            ));
        }
        if lo >= hi {
            return Err(Error::setting(
                Setting::BulkRegion,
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

/// The bulk margin of a scene: `output.bulk_margin` if set, else twice the
/// `largest_extent` of its particles' reference shapes.
pub fn bulk_margin(scene: &Scene, largest_extent: u32) -> u32 {
    scene.output.bulk_margin.unwrap_or(2 * largest_extent)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sprite::Sprite;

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
}
