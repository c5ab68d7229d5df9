//! Reference voxel maps of particle shapes.
//!
//! One rule decides which voxels belong to a shape: the shape is centred in
//! a bounding box of `ceil(extent)` voxels per axis, and voxel `(i, j, k)`
//! belongs to it when its centre `(i + ½, j + ½, k + ½)` lies inside the
//! shape or on its surface. Empty outer layers (possible for fractional
//! sizes) are trimmed, so every face of the map holds a voxel.
//!
//! A rotated shape is voxelised afresh by the same rule, always from its
//! reference (the analytic shape, the triangle mesh or the voxel file),
//! never from another rotated map: voxel centres are taken back through the
//! inverse rotation and tested against the shape, which turns about the
//! centre of its reference bounding box. So a shape neither erodes nor grows
//! however often it turns. A voxel file is sampled at the nearest voxel.

mod analytic;
mod chord;
pub mod measure;
pub mod mesh;
pub mod npy;
pub mod nrrd;
pub mod stl;
mod voxel_map;

pub use mesh::Mesh;
pub use voxel_map::VoxelMap;

use std::sync::Arc;

/// A shape with its size in voxels. Axes are those of the box.
#[derive(Debug, Clone, PartialEq)]
pub enum ShapeSpec {
    Sphere {
        diameter: f64,
    },
    /// Full axis lengths along x, y, z.
    Ellipsoid {
        size: [f64; 3],
    },
    /// Full edge lengths along x, y, z.
    Cuboid {
        size: [f64; 3],
    },
    /// Axis along z.
    Cylinder {
        diameter: f64,
        length: f64,
    },
    /// Barr's superellipsoid of full axis lengths `size`:
    /// `(|x/a|^(2/e2) + |y/b|^(2/e2))^(e2/e1) + |z/c|^(2/e1) <= 1` with
    /// `exponents = [e1, e2]`; below 1 blocky (towards a cuboid), 1 an
    /// ellipsoid, 2 an octahedron, above 2 spiky (concave).
    Superellipsoid {
        size: [f64; 3],
        exponents: [f64; 2],
    },
    /// Three edges of length `edge` meeting at `angle` degrees each (calcite's
    /// cleavage rhombohedron: 101.9°), the threefold axis along z.
    Rhombohedron {
        edge: f64,
        angle: f64,
    },
    /// Every point inside any of the parts. Part centres are given relative
    /// to the centre of the union's bounding box.
    Union {
        parts: Arc<[Part]>,
    },
    /// A closed triangle mesh, `scale` voxels per mesh unit, centred on its
    /// bounding box.
    Mesh {
        mesh: Arc<Mesh>,
        scale: f64,
    },
    /// A voxel map from a file, each of its voxels `scale` voxels wide.
    Voxels {
        map: Arc<VoxelMap>,
        scale: f64,
    },
}

/// One analytic shape of a union, its centre at `at`.
#[derive(Debug, Clone, PartialEq)]
pub struct Part {
    pub shape: ShapeSpec,
    pub at: [f64; 3],
}

/// Which voxels of a row (in body coordinates along `start + t·dir`) a
/// shape can hold.
enum Rows {
    /// Intervals of `t` that bracket the solid voxels; the exact test decides.
    Bracket(Vec<(f64, f64)>),
    /// Any voxel of the row may be solid.
    Whole,
}

impl ShapeSpec {
    /// The union of `parts`, re-centred on its bounding box.
    pub fn union(parts: Vec<Part>) -> ShapeSpec {
        let (lo, hi) = parts_box(&parts);
        let mid: [f64; 3] = std::array::from_fn(|a| (lo[a] + hi[a]) / 2.0);
        let parts = parts
            .into_iter()
            .map(|p| Part {
                at: std::array::from_fn(|a| p.at[a] - mid[a]),
                shape: p.shape,
            })
            .collect();
        ShapeSpec::Union { parts }
    }

    /// The short name of the shape's kind, as in the scene.
    pub fn kind(&self) -> &'static str {
        match self {
            ShapeSpec::Sphere { .. } => "sphere",
            ShapeSpec::Ellipsoid { .. } => "ellipsoid",
            ShapeSpec::Cuboid { .. } => "cuboid",
            ShapeSpec::Cylinder { .. } => "cylinder",
            ShapeSpec::Superellipsoid { .. } => "superellipsoid",
            ShapeSpec::Rhombohedron { .. } => "rhombohedron",
            ShapeSpec::Union { .. } => "union",
            ShapeSpec::Mesh { .. } => "stl",
            ShapeSpec::Voxels { .. } => "voxels",
        }
    }

    /// The extent of the shape's bounding box along x, y, z.
    pub fn extent(&self) -> [f64; 3] {
        match self {
            ShapeSpec::Sphere { diameter: d } => [*d, *d, *d],
            ShapeSpec::Ellipsoid { size }
            | ShapeSpec::Cuboid { size }
            | ShapeSpec::Superellipsoid { size, .. } => *size,
            ShapeSpec::Cylinder { diameter, length } => [*diameter, *diameter, *length],
            ShapeSpec::Rhombohedron { edge, angle } => analytic::rhombohedron_extent(*edge, *angle),
            ShapeSpec::Union { parts } => {
                let (lo, hi) = parts_box(parts);
                std::array::from_fn(|a| hi[a] - lo[a])
            }
            ShapeSpec::Mesh { mesh, scale } => mesh.extent().map(|e| e * scale),
            ShapeSpec::Voxels { map, scale } => map.extent().map(|e| e as f64 * scale),
        }
    }

    /// The same shape `factor` times as large along every axis.
    pub fn scaled(&self, factor: f64) -> ShapeSpec {
        let f = factor;
        match self {
            ShapeSpec::Sphere { diameter } => ShapeSpec::Sphere {
                diameter: diameter * f,
            },
            ShapeSpec::Ellipsoid { size } => ShapeSpec::Ellipsoid {
                size: size.map(|s| s * f),
            },
            ShapeSpec::Cuboid { size } => ShapeSpec::Cuboid {
                size: size.map(|s| s * f),
            },
            ShapeSpec::Cylinder { diameter, length } => ShapeSpec::Cylinder {
                diameter: diameter * f,
                length: length * f,
            },
            ShapeSpec::Superellipsoid { size, exponents } => ShapeSpec::Superellipsoid {
                size: size.map(|s| s * f),
                exponents: *exponents,
            },
            ShapeSpec::Rhombohedron { edge, angle } => ShapeSpec::Rhombohedron {
                edge: edge * f,
                angle: *angle,
            },
            ShapeSpec::Union { parts } => ShapeSpec::Union {
                parts: parts
                    .iter()
                    .map(|p| Part {
                        shape: p.shape.scaled(f),
                        at: p.at.map(|v| v * f),
                    })
                    .collect(),
            },
            ShapeSpec::Mesh { mesh, scale } => ShapeSpec::Mesh {
                mesh: mesh.clone(),
                scale: scale * f,
            },
            ShapeSpec::Voxels { map, scale } => ShapeSpec::Voxels {
                map: map.clone(),
                scale: scale * f,
            },
        }
    }

    /// The volume of the ideal shape in cubic voxels: exact, except for a
    /// union, whose overlaps are measured on a fine grid (about 10^6 points).
    pub fn nominal_volume(&self) -> f64 {
        use std::f64::consts::PI;
        match self {
            ShapeSpec::Sphere { diameter } => PI * diameter.powi(3) / 6.0,
            ShapeSpec::Ellipsoid { size } => PI * size[0] * size[1] * size[2] / 6.0,
            ShapeSpec::Cuboid { size } => size[0] * size[1] * size[2],
            ShapeSpec::Cylinder { diameter, length } => PI * diameter * diameter / 4.0 * length,
            ShapeSpec::Superellipsoid { size, exponents } => {
                analytic::superellipsoid_volume(*size, *exponents)
            }
            ShapeSpec::Rhombohedron { edge, angle } => analytic::rhombohedron_volume(*edge, *angle),
            ShapeSpec::Union { .. } => {
                let e = self.extent();
                let longest = e.iter().fold(0.0f64, |a, &b| a.max(b));
                // A grid 100 points along the longest side.
                let factor = 100.0 / longest;
                self.scaled(factor).voxelise().count() as f64 / factor.powi(3)
            }
            ShapeSpec::Mesh { mesh, scale } => mesh.volume() * scale.powi(3),
            ShapeSpec::Voxels { map, scale } => map.count() as f64 * scale.powi(3),
        }
    }

    /// The radius of the sphere about the centre of the reference bounding
    /// box that holds the shape in every orientation: half the box's
    /// diagonal.
    pub fn bounding_radius(&self) -> f64 {
        self.extent().iter().map(|e| e * e).sum::<f64>().sqrt() / 2.0
    }

    /// Which of the angles `(a, b, c)` of `R = Rx(a)·Ry(b)·Rz(c)` change the
    /// shape at voxel level; `None` when no rotation does (a sphere). The
    /// body turns about its own z first, so a body symmetric about its z
    /// axis ignores `c`.
    pub fn active_angles(&self) -> Option<[bool; 3]> {
        match self {
            ShapeSpec::Sphere { .. } => None,
            ShapeSpec::Cylinder { .. } => Some([true, true, false]),
            ShapeSpec::Ellipsoid { size } if size[0] == size[1] => Some([true, true, false]),
            ShapeSpec::Superellipsoid { size, exponents }
                if size[0] == size[1] && exponents[1] == 1.0 =>
            {
                Some([true, true, false])
            }
            _ => Some([true; 3]),
        }
    }

    /// The diameter of the sphere of the shape's nominal volume.
    pub fn equivalent_diameter(&self) -> f64 {
        (6.0 * self.nominal_volume() / std::f64::consts::PI).cbrt()
    }

    /// Whether a point given relative to the shape's centre lies inside or
    /// on the surface.
    pub fn contains(&self, p: [f64; 3]) -> bool {
        let [x, y, z] = p;
        match self {
            ShapeSpec::Sphere { diameter } => {
                let r = diameter / 2.0;
                x * x + y * y + z * z <= r * r
            }
            ShapeSpec::Ellipsoid { size } => {
                let [a, b, c] = size.map(|s| s / 2.0);
                (x / a).powi(2) + (y / b).powi(2) + (z / c).powi(2) <= 1.0
            }
            ShapeSpec::Cuboid { size } => {
                let [a, b, c] = size.map(|s| s / 2.0);
                x.abs() <= a && y.abs() <= b && z.abs() <= c
            }
            ShapeSpec::Cylinder { diameter, length } => {
                let r = diameter / 2.0;
                x * x + y * y <= r * r && z.abs() <= length / 2.0
            }
            ShapeSpec::Superellipsoid { size, exponents } => {
                analytic::superellipsoid_contains(*size, *exponents, p)
            }
            ShapeSpec::Rhombohedron { edge, angle } => {
                let u = analytic::rhombohedron_inverse(*edge, *angle);
                (0..3).all(|i| (u[i][0] * x + u[i][1] * y + u[i][2] * z).abs() <= 0.5)
            }
            ShapeSpec::Union { parts } => parts
                .iter()
                .any(|q| q.shape.contains(std::array::from_fn(|a| p[a] - q.at[a]))),
            ShapeSpec::Mesh { mesh, scale } => {
                let c = mesh.centre();
                mesh.contains(std::array::from_fn(|a| p[a] / scale + c[a]))
            }
            ShapeSpec::Voxels { map, scale } => {
                let e = map.extent();
                let q: [i64; 3] =
                    std::array::from_fn(|a| (p[a] / scale + e[a] as f64 / 2.0).floor() as i64);
                map.get(q[0], q[1], q[2])
            }
        }
    }

    /// The shape turned by `r` (body to box), voxelised by the centre rule.
    /// The map's low corner lies at `offset` from the anchor, the low corner
    /// of the reference bounding box; the shape's centre stays at the
    /// reference box's centre.
    pub fn voxelise_rotated(&self, r: &crate::orient::Matrix) -> PlacedMap {
        let runs = self.runs_rotated(r);
        if runs.is_empty() {
            return PlacedMap {
                map: VoxelMap::empty([0; 3]),
                offset: [0; 3],
            };
        }
        let mut lo = [i64::MAX; 3];
        let mut hi = [i64::MIN; 3];
        for run in &runs {
            for (a, (v0, v1)) in [(run.x0, run.x1), (run.y, run.y + 1), (run.z, run.z + 1)]
                .into_iter()
                .enumerate()
            {
                lo[a] = lo[a].min(v0);
                hi[a] = hi[a].max(v1);
            }
        }
        let mut map = VoxelMap::empty(std::array::from_fn(|a| (hi[a] - lo[a]) as u32));
        for run in &runs {
            for x in run.x0..run.x1 {
                map.set(
                    (x - lo[0]) as u32,
                    (run.y - lo[1]) as u32,
                    (run.z - lo[2]) as u32,
                );
            }
        }
        PlacedMap { map, offset: lo }
    }

    /// The voxels of the shape turned by `r` as runs along x, rows in
    /// (z, y) order, in coordinates from the anchor: the voxel-centre rule
    /// without a dense map, so a sprite can be built in time proportional to
    /// its rows (or, for a non-convex analytic shape or a voxel file, to its
    /// turned bounding box).
    pub fn runs_rotated(&self, r: &crate::orient::Matrix) -> Vec<Run> {
        VOXELISATIONS.with(|n| n.set(n.get() + 1));
        let n = self.extent().map(|e| (e.ceil().max(1.0)) as u32);
        let centre = n.map(|v| v as f64 / 2.0);
        let radius = self.bounding_radius();
        // Rows outside the turned body's bounding box cannot meet the shape.
        let half = self.extent().map(|e| e / 2.0);
        let reach: [f64; 3] = std::array::from_fn(|a| {
            (0..3)
                .map(|b| r[a][b].abs() * half[b])
                .sum::<f64>()
                .min(radius)
        });
        let lo: [i64; 3] = std::array::from_fn(|a| (centre[a] - reach[a]).floor() as i64 - 1);
        let hi: [i64; 3] = std::array::from_fn(|a| (centre[a] + reach[a]).ceil() as i64 + 1);
        if let ShapeSpec::Mesh { mesh, scale } = self {
            // Crossings of each row with the turned triangles decide exactly.
            return mesh.runs(*scale, r, centre, [lo[1], lo[2]], [hi[1], hi[2]]);
        }
        // Body coordinates (the transpose is the inverse) of a box point.
        let body = |p: [f64; 3]| -> [f64; 3] {
            std::array::from_fn(|a| r[0][a] * p[0] + r[1][a] * p[1] + r[2][a] * p[2])
        };
        let centre_of = |x: i64, y: i64, z: i64| {
            body([
                x as f64 + 0.5 - centre[0],
                y as f64 + 0.5 - centre[1],
                z as f64 + 0.5 - centre[2],
            ])
        };
        let step = body([1.0, 0.0, 0.0]);
        let width = hi[0] - lo[0];
        let mut runs = Vec::new();
        let mut spans: Vec<(i64, i64)> = Vec::new();
        for z in lo[2]..hi[2] {
            for y in lo[1]..hi[1] {
                // The analytic intervals, widened by a voxel, bracket the
                // voxels that the exact test then decides.
                spans.clear();
                match self.rows(centre_of(lo[0], y, z), step) {
                    Rows::Whole => spans.push((0, width - 1)),
                    Rows::Bracket(list) => {
                        for (t0, t1) in list {
                            let first = (t0.floor() as i64 - 1).max(0);
                            let last = (t1.ceil() as i64 + 1).min(width - 1);
                            if first <= last {
                                spans.push((first, last));
                            }
                        }
                    }
                }
                spans.sort_unstable();
                let mut merged: Vec<(i64, i64)> = Vec::with_capacity(spans.len());
                for &(a, b) in spans.iter() {
                    match merged.last_mut() {
                        Some(m) if a <= m.1 + 1 => m.1 = m.1.max(b),
                        _ => merged.push((a, b)),
                    }
                }
                for (first, last) in merged {
                    let (first, last) = (lo[0] + first, lo[0] + last);
                    let mut open: Option<i64> = None;
                    for x in first..=last + 1 {
                        // The same arithmetic for every voxel, whatever bracketed it.
                        let inside = x <= last && self.contains(centre_of(x, y, z));
                        match (open, inside) {
                            (None, true) => open = Some(x),
                            (Some(x0), false) => {
                                runs.push(Run { y, z, x0, x1: x });
                                open = None;
                            }
                            _ => {}
                        }
                    }
                }
            }
        }
        runs
    }

    /// What bounds the solid voxels of the row `start + t·dir` (body
    /// coordinates relative to the centre).
    fn rows(&self, start: [f64; 3], dir: [f64; 3]) -> Rows {
        match self {
            ShapeSpec::Union { parts } => {
                let mut all = Vec::new();
                for p in parts.iter() {
                    let s = std::array::from_fn(|a| start[a] - p.at[a]);
                    match p.shape.rows(s, dir) {
                        Rows::Whole => return Rows::Whole,
                        Rows::Bracket(list) => all.extend(list),
                    }
                }
                Rows::Bracket(all)
            }
            ShapeSpec::Superellipsoid { .. }
            | ShapeSpec::Mesh { .. }
            | ShapeSpec::Voxels { .. } => Rows::Whole,
            convex => Rows::Bracket(chord::chord(convex, start, dir).into_iter().collect()),
        }
    }

    /// An error message unless the shape's reference map stays within the
    /// hard limits: at most [`MAX_PARTICLE_EXTENT`](crate::limits) voxels a
    /// side and [`MAX_MAP_VOXELS`](crate::limits) in its bounding box.
    /// Checked before anything is voxelised: a map past it would take
    /// minutes or more than memory before any other check could refuse it.
    pub fn check_map_size(&self) -> std::result::Result<(), String> {
        use crate::limits::{MAX_MAP_VOXELS, MAX_PARTICLE_EXTENT};
        let e = self.extent().map(f64::ceil);
        let side = MAX_PARTICLE_EXTENT as f64;
        if e.iter().all(|&v| v.is_finite() && v <= side)
            && e.iter().product::<f64>() <= MAX_MAP_VOXELS
        {
            return Ok(());
        }
        Err(format!(
            "the shape is {:.0} x {:.0} x {:.0} voxels; at most {side} a side and {MAX_MAP_VOXELS:e} in its bounding box",
            e[0], e[1], e[2]
        ))
    }

    /// The shape's reference voxel map by the voxel-centre rule.
    pub fn voxelise(&self) -> VoxelMap {
        self.voxelise_rotated(&crate::orient::IDENTITY).map
    }
}

thread_local! {
    /// Shapes voxelised on this thread (every voxelisation goes through
    /// [`ShapeSpec::runs_rotated`]).
    static VOXELISATIONS: std::cell::Cell<u64> = const { std::cell::Cell::new(0) };
}

/// How many times a shape was voxelised on the calling thread so far, at
/// any orientation: a test's count that each shape is voxelised once per
/// orientation a run needs.
pub fn voxelisations() -> u64 {
    VOXELISATIONS.with(|n| n.get())
}

/// The bounding box of the parts of a union about their common origin.
fn parts_box(parts: &[Part]) -> ([f64; 3], [f64; 3]) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in parts {
        let e = p.shape.extent();
        for a in 0..3 {
            lo[a] = lo[a].min(p.at[a] - e[a] / 2.0);
            hi[a] = hi[a].max(p.at[a] + e[a] / 2.0);
        }
    }
    if parts.is_empty() {
        return ([0.0; 3], [0.0; 3]);
    }
    (lo, hi)
}

/// Solid voxels `x0..x1` of the row `(y, z)`, relative to the anchor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Run {
    pub y: i64,
    pub z: i64,
    pub x0: i64,
    pub x1: i64,
}

/// A voxel map placed relative to a particle's anchor.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PlacedMap {
    pub map: VoxelMap,
    /// Position of the map's low corner relative to the anchor.
    pub offset: [i64; 3],
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Counts lattice points of a sphere by an independent route: per (j, k)
    /// row, the number of x centres within the chord, from a square root.
    fn sphere_count_by_chords(d: f64) -> u64 {
        let n = d.ceil() as i64;
        let c = n as f64 / 2.0;
        let r2 = (d / 2.0).powi(2);
        let mut total = 0u64;
        for k in 0..n {
            for j in 0..n {
                let dy = j as f64 + 0.5 - c;
                let dz = k as f64 + 0.5 - c;
                let rest = r2 - dy * dy - dz * dz;
                if rest < 0.0 {
                    continue;
                }
                let half = rest.sqrt();
                // x centres i + 0.5 in [c - half, c + half]
                let lo = (c - half - 0.5).ceil() as i64;
                let hi = (c + half - 0.5).floor() as i64;
                total += (hi.min(n - 1) - lo.max(0) + 1).max(0) as u64;
            }
        }
        total
    }

    #[test]
    fn sphere_counts_match_chord_counts_and_known_values() {
        // d = 16 is the sphere of the design's measured probe: 2,176 voxels.
        assert_eq!(
            ShapeSpec::Sphere { diameter: 16.0 }.voxelise().count(),
            2176
        );
        assert_eq!(ShapeSpec::Sphere { diameter: 1.0 }.voxelise().count(), 1);
        assert_eq!(ShapeSpec::Sphere { diameter: 2.0 }.voxelise().count(), 8);
        assert_eq!(ShapeSpec::Sphere { diameter: 3.0 }.voxelise().count(), 19);
        for d in [4.0, 5.5, 7.25, 8.0, 12.0, 16.0, 23.7, 32.0] {
            let map = ShapeSpec::Sphere { diameter: d }.voxelise();
            assert_eq!(map.count(), sphere_count_by_chords(d), "d = {d}");
        }
    }

    #[test]
    fn cuboid_counts_are_products() {
        let map = ShapeSpec::Cuboid {
            size: [3.0, 5.0, 7.0],
        }
        .voxelise();
        assert_eq!(map.count(), 105);
        assert_eq!(map.extent(), [3, 5, 7]);
        // A fractional edge of 3.5 spans centres at distance 1.5 <= 1.75 of
        // the centre of a 4-voxel box: 4 voxels.
        let map = ShapeSpec::Cuboid {
            size: [3.5, 2.0, 1.0],
        }
        .voxelise();
        assert_eq!(map.count(), 8);
    }

    #[test]
    fn cylinder_count_is_disc_times_length() {
        let disc = ShapeSpec::Cylinder {
            diameter: 10.0,
            length: 1.0,
        }
        .voxelise()
        .count();
        // Disc of diameter 10 by the centre rule: 4 · Σ over quadrant rows.
        let mut quadrant = 0;
        for j in 0..5 {
            for i in 0..5 {
                let (x, y) = (i as f64 + 0.5, j as f64 + 0.5);
                if x * x + y * y <= 25.0 {
                    quadrant += 1;
                }
            }
        }
        assert_eq!(disc, 4 * quadrant);
        let map = ShapeSpec::Cylinder {
            diameter: 10.0,
            length: 6.0,
        }
        .voxelise();
        assert_eq!(map.count(), 6 * disc);
        assert_eq!(map.extent(), [10, 10, 6]);
    }

    #[test]
    fn ellipsoid_reduces_to_sphere_and_is_symmetric() {
        let e = ShapeSpec::Ellipsoid {
            size: [9.0, 9.0, 9.0],
        }
        .voxelise();
        let s = ShapeSpec::Sphere { diameter: 9.0 }.voxelise();
        assert_eq!(e, s);
        let e = ShapeSpec::Ellipsoid {
            size: [12.0, 8.0, 6.0],
        }
        .voxelise();
        assert_eq!(e.extent(), [12, 8, 6]);
        let [nx, ny, nz] = e.extent().map(|v| v as i64);
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    assert_eq!(e.get(i, j, k), e.get(nx - 1 - i, j, k));
                    assert_eq!(e.get(i, j, k), e.get(i, j, nz - 1 - k));
                }
            }
        }
    }

    #[test]
    fn identity_rotation_reproduces_the_reference_map() {
        let id = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        for spec in [
            ShapeSpec::Sphere { diameter: 7.5 },
            ShapeSpec::Ellipsoid {
                size: [12.0, 8.0, 6.0],
            },
            ShapeSpec::Cuboid {
                size: [3.5, 5.0, 2.0],
            },
            ShapeSpec::Cylinder {
                diameter: 6.0,
                length: 9.0,
            },
        ] {
            let placed = spec.voxelise_rotated(&id);
            // The reference map by the rule applied directly, unrotated.
            let n = spec.extent().map(|e| e.ceil() as u32);
            let mut direct = VoxelMap::empty(n);
            for k in 0..n[2] {
                for j in 0..n[1] {
                    for i in 0..n[0] {
                        let p = [i, j, k].map(|v| v as f64 + 0.5);
                        if spec.contains(std::array::from_fn(|a| p[a] - n[a] as f64 / 2.0)) {
                            direct.set(i, j, k);
                        }
                    }
                }
            }
            let (reference, shift) = direct.trimmed_with_shift();
            assert_eq!(placed.map, reference, "{spec:?}");
            assert_eq!(placed.offset, shift.map(|v| v as i64));
            let untrimmed = spec.extent().map(|e| e.ceil() as u32);
            assert!(
                placed
                    .offset
                    .iter()
                    .zip(untrimmed)
                    .all(|(&o, n)| o >= 0 && o < n as i64)
            );
        }
    }

    /// The voxel-centre rule applied to every voxel of the scan box, the
    /// slow way, for comparison with the row-interval voxeliser.
    fn brute_force(spec: &ShapeSpec, r: &crate::orient::Matrix) -> PlacedMap {
        let n = spec.extent().map(|e| (e.ceil().max(1.0)) as u32);
        let centre = n.map(|v| v as f64 / 2.0);
        let radius = spec.bounding_radius();
        let lo = centre.map(|c| (c - radius).floor() as i64 - 1);
        let hi = centre.map(|c| (c + radius).ceil() as i64 + 1);
        let size: [u32; 3] = std::array::from_fn(|a| (hi[a] - lo[a]) as u32);
        let mut map = VoxelMap::empty(size);
        for k in 0..size[2] {
            for j in 0..size[1] {
                for i in 0..size[0] {
                    let p: [f64; 3] = std::array::from_fn(|a| {
                        (lo[a] + [i, j, k][a] as i64) as f64 + 0.5 - centre[a]
                    });
                    let q: [f64; 3] =
                        std::array::from_fn(|a| r[0][a] * p[0] + r[1][a] * p[1] + r[2][a] * p[2]);
                    // (the voxeliser's `body` closure does exactly this)
                    if spec.contains(q) {
                        map.set(i, j, k);
                    }
                }
            }
        }
        let (map, shift) = map.trimmed_with_shift();
        if map.count() == 0 {
            return PlacedMap {
                map,
                offset: [0; 3],
            };
        }
        PlacedMap {
            map,
            offset: std::array::from_fn(|a| lo[a] + shift[a] as i64),
        }
    }

    #[test]
    fn row_intervals_give_exactly_the_voxel_centre_rule() {
        let lat = crate::orient::Lattice::new(15).unwrap();
        for spec in [
            ShapeSpec::Sphere { diameter: 9.0 },
            ShapeSpec::Sphere { diameter: 16.0 },
            ShapeSpec::Ellipsoid {
                size: [20.0, 1.5, 1.0],
            },
            ShapeSpec::Ellipsoid {
                size: [12.0, 8.0, 6.0],
            },
            ShapeSpec::Cuboid {
                size: [2.0, 2.0, 30.0],
            },
            ShapeSpec::Cuboid {
                size: [16.0, 16.0, 3.0],
            },
            ShapeSpec::Cylinder {
                diameter: 6.0,
                length: 9.0,
            },
            ShapeSpec::Cylinder {
                diameter: 10.0,
                length: 2.0,
            },
            ShapeSpec::Superellipsoid {
                size: [10.0, 8.0, 6.0],
                exponents: [0.3, 0.5],
            },
            ShapeSpec::Superellipsoid {
                size: [12.0, 12.0, 12.0],
                exponents: [3.0, 3.0],
            },
            ShapeSpec::Rhombohedron {
                edge: 8.0,
                angle: 101.9,
            },
            dumbbell(),
            ShapeSpec::Voxels {
                map: std::sync::Arc::new(
                    ShapeSpec::Cuboid {
                        size: [7.0, 3.0, 2.0],
                    }
                    .voxelise(),
                ),
                scale: 1.5,
            },
        ] {
            for index in lat.all().step_by(97) {
                let r = lat.matrix(index);
                assert_eq!(
                    spec.voxelise_rotated(&r),
                    brute_force(&spec, &r),
                    "{spec:?} at {:?}",
                    lat.degrees(index)
                );
            }
        }
    }

    /// Two spheres on a rod along z.
    fn dumbbell() -> ShapeSpec {
        ShapeSpec::union(vec![
            Part {
                shape: ShapeSpec::Sphere { diameter: 6.0 },
                at: [0.0, 0.0, -5.0],
            },
            Part {
                shape: ShapeSpec::Sphere { diameter: 6.0 },
                at: [0.0, 0.0, 5.0],
            },
            Part {
                shape: ShapeSpec::Cylinder {
                    diameter: 2.5,
                    length: 10.0,
                },
                at: [0.0, 0.0, 0.0],
            },
        ])
    }

    #[test]
    fn a_dumbbell_has_its_waist_and_a_voxel_file_reads_back_at_scale_one() {
        let map = dumbbell().voxelise();
        assert_eq!(map.extent(), [6, 6, 16]);
        // The waist at mid height holds only the rod.
        let waist = (0..6)
            .flat_map(|j| (0..6).map(move |i| (i, j)))
            .filter(|&(i, j)| map.get(i, j, 8))
            .count();
        assert!(waist > 0 && waist <= 8, "{waist}");
        let file = ShapeSpec::Voxels {
            map: std::sync::Arc::new(map.clone()),
            scale: 1.0,
        };
        assert_eq!(file.voxelise(), map);
    }

    #[test]
    fn a_quarter_turn_transposes_a_cuboid_exactly() {
        let spec = ShapeSpec::Cuboid {
            size: [6.0, 4.0, 2.0],
        };
        let lat = crate::orient::Lattice::new(90).unwrap();
        let turned = spec.voxelise_rotated(&lat.matrix(lat.index([0, 0, 1])));
        assert_eq!(turned.map.extent(), [4, 6, 2]);
        assert_eq!(turned.map.count(), 48);
        // Centre (3, 2, 1) stays: the 4-wide x span is 1..5, y span -1..5.
        assert_eq!(turned.offset, [1, -1, 0]);
    }

    #[test]
    fn connectivity_sees_holes_and_gaps() {
        let mut map = VoxelMap::empty([3, 3, 1]);
        map.set(0, 0, 0);
        map.set(1, 1, 0);
        assert!(map.is_connected(false));
        assert!(!map.is_connected(true));
        map.set(2, 2, 0);
        map.set(0, 2, 0);
        assert!(map.is_connected(false));
        let mut apart = VoxelMap::empty([4, 1, 1]);
        apart.set(0, 0, 0);
        apart.set(3, 0, 0);
        assert!(!apart.is_connected(false));
    }

    #[test]
    fn tiny_fractional_shape_is_trimmed_to_its_voxels() {
        let map = ShapeSpec::Sphere { diameter: 1.5 }.voxelise();
        // Box of 2, centre 1: every voxel centre is at distance 0.866 > 0.75.
        assert_eq!(map.count(), 0);
        let map = ShapeSpec::Sphere { diameter: 1.8 }.voxelise();
        assert_eq!(map.count(), 8);
        assert_eq!(map.extent(), [2, 2, 2]);
    }
}
