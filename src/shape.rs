//! Reference voxel maps of particle shapes.
//!
//! One rule decides which voxels belong to an analytic shape: the shape is
//! centred in a bounding box of `ceil(extent)` voxels per axis, and voxel
//! `(i, j, k)` belongs to it when its centre `(i + ½, j + ½, k + ½)` lies
//! inside the shape or on its surface. Empty outer layers (possible for
//! fractional sizes) are trimmed, so every face of the map holds a voxel.
//!
//! A rotated shape is voxelised afresh by the same rule, always from the
//! analytic reference, never from another voxel map: voxel centres are taken
//! back through the inverse rotation and tested against the shape, which
//! turns about the centre of its reference bounding box. So a shape neither
//! erodes nor grows however often it turns.

use serde::{Deserialize, Serialize};

/// An analytic shape with its size in voxels. Axes are those of the box.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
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
}

impl ShapeSpec {
    /// The extent of the shape's bounding box along x, y, z.
    pub fn extent(&self) -> [f64; 3] {
        match *self {
            ShapeSpec::Sphere { diameter: d } => [d, d, d],
            ShapeSpec::Ellipsoid { size } | ShapeSpec::Cuboid { size } => size,
            ShapeSpec::Cylinder { diameter, length } => [diameter, diameter, length],
        }
    }

    /// Whether a point given relative to the shape's centre lies inside or
    /// on the surface.
    pub fn contains(&self, p: [f64; 3]) -> bool {
        let [x, y, z] = p;
        match *self {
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
    /// its rows.
    pub fn runs_rotated(&self, r: &crate::orient::Matrix) -> Vec<Run> {
        let n = self.extent().map(|e| (e.ceil().max(1.0)) as u32);
        let centre = n.map(|v| v as f64 / 2.0);
        let radius = self.extent().iter().map(|e| e * e).sum::<f64>().sqrt() / 2.0;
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
        let mut runs = Vec::new();
        for z in lo[2]..hi[2] {
            for y in lo[1]..hi[1] {
                // The shape is convex, so a row meets it in one interval; the
                // analytic interval, widened by a voxel, brackets the voxels
                // that the exact test then decides.
                let Some((t0, t1)) = self.chord(centre_of(lo[0], y, z), step) else {
                    continue;
                };
                let first = lo[0] + (t0.floor() as i64 - 1).max(0);
                let last = lo[0] + (t1.ceil() as i64 + 1).min(hi[0] - lo[0] - 1);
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
        runs
    }

    /// The parameters `t` for which `start + t·dir` (body coordinates)
    /// lies inside, as an interval, or `None` when the line misses the
    /// shape by more than rounding. Only brackets the exact answer.
    fn chord(&self, start: [f64; 3], dir: [f64; 3]) -> Option<(f64, f64)> {
        // t with a·t² + b·t + c <= 0, a > 0; a near-tangent line counts.
        let quadratic = |a: f64, b: f64, c: f64| -> Option<(f64, f64)> {
            let disc = b * b - 4.0 * a * c;
            if disc < -1e-9 * (b * b + (4.0 * a * c).abs()).max(1e-300) {
                return None;
            }
            let root = disc.max(0.0).sqrt();
            Some(((-b - root) / (2.0 * a), (-b + root) / (2.0 * a)))
        };
        // t with |start[axis] + t·dir[axis]| <= half.
        let slab = |axis: usize, half: f64| -> Option<(f64, f64)> {
            if dir[axis].abs() < 1e-12 {
                return (start[axis].abs() <= half + 1e-9)
                    .then_some((f64::NEG_INFINITY, f64::INFINITY));
            }
            let (u, v) = (
                (-half - start[axis]) / dir[axis],
                (half - start[axis]) / dir[axis],
            );
            Some((u.min(v), u.max(v)))
        };
        let meet = |a: (f64, f64), b: (f64, f64)| -> Option<(f64, f64)> {
            let (lo, hi) = (a.0.max(b.0), a.1.min(b.1));
            (lo <= hi + 1e-9).then_some((lo, hi.max(lo)))
        };
        match *self {
            ShapeSpec::Sphere { diameter } => {
                let size = [diameter; 3];
                ShapeSpec::Ellipsoid { size }.chord(start, dir)
            }
            ShapeSpec::Ellipsoid { size } => {
                let h = size.map(|s| s / 2.0);
                let a: f64 = (0..3).map(|i| (dir[i] / h[i]).powi(2)).sum();
                let b: f64 = (0..3)
                    .map(|i| 2.0 * start[i] * dir[i] / (h[i] * h[i]))
                    .sum();
                let c: f64 = (0..3).map(|i| (start[i] / h[i]).powi(2)).sum::<f64>() - 1.0;
                quadratic(a, b, c)
            }
            ShapeSpec::Cuboid { size } => {
                let x = slab(0, size[0] / 2.0)?;
                let y = meet(x, slab(1, size[1] / 2.0)?)?;
                meet(y, slab(2, size[2] / 2.0)?)
            }
            ShapeSpec::Cylinder { diameter, length } => {
                let r = diameter / 2.0;
                let a = dir[0] * dir[0] + dir[1] * dir[1];
                let radial = if a < 1e-12 {
                    let inside = start[0] * start[0] + start[1] * start[1] <= r * r + 1e-9;
                    inside.then_some((f64::NEG_INFINITY, f64::INFINITY))?
                } else {
                    let b = 2.0 * (start[0] * dir[0] + start[1] * dir[1]);
                    let c = start[0] * start[0] + start[1] * start[1] - r * r;
                    quadratic(a, b, c)?
                };
                meet(radial, slab(2, length / 2.0)?)
            }
        }
    }

    /// The shape's reference voxel map by the voxel-centre rule.
    pub fn voxelise(&self) -> VoxelMap {
        self.voxelise_rotated(&crate::orient::IDENTITY).map
    }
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

/// A dense voxel map: `extent[0] × extent[1] × extent[2]` voxels, x fastest.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct VoxelMap {
    extent: [u32; 3],
    voxels: Vec<bool>,
}

impl VoxelMap {
    /// An empty map of the given extent.
    pub fn empty(extent: [u32; 3]) -> VoxelMap {
        let len = extent.iter().map(|&e| e as usize).product();
        VoxelMap {
            extent,
            voxels: vec![false; len],
        }
    }

    /// Size of the map along x, y, z.
    pub fn extent(&self) -> [u32; 3] {
        self.extent
    }

    fn index(&self, i: u32, j: u32, k: u32) -> usize {
        (k as usize * self.extent[1] as usize + j as usize) * self.extent[0] as usize + i as usize
    }

    /// Whether voxel (i, j, k) is solid; false outside the map.
    pub fn get(&self, i: i64, j: i64, k: i64) -> bool {
        let e = self.extent.map(|v| v as i64);
        if i < 0 || j < 0 || k < 0 || i >= e[0] || j >= e[1] || k >= e[2] {
            return false;
        }
        self.voxels[self.index(i as u32, j as u32, k as u32)]
    }

    /// Marks voxel (i, j, k) solid.
    pub fn set(&mut self, i: u32, j: u32, k: u32) {
        let idx = self.index(i, j, k);
        self.voxels[idx] = true;
    }

    /// Number of solid voxels.
    pub fn count(&self) -> u64 {
        self.voxels.iter().filter(|&&v| v).count() as u64
    }

    /// Mean position of the solid voxels' centres, in map coordinates.
    pub fn centroid(&self) -> [f64; 3] {
        let mut sum = [0.0f64; 3];
        let mut n = 0u64;
        for k in 0..self.extent[2] {
            for j in 0..self.extent[1] {
                for i in 0..self.extent[0] {
                    if self.voxels[self.index(i, j, k)] {
                        sum[0] += i as f64 + 0.5;
                        sum[1] += j as f64 + 0.5;
                        sum[2] += k as f64 + 0.5;
                        n += 1;
                    }
                }
            }
        }
        sum.map(|s| if n == 0 { 0.0 } else { s / n as f64 })
    }

    /// The map with empty outer layers removed (an empty map becomes the
    /// map of extent 0).
    pub fn trimmed(&self) -> VoxelMap {
        self.trimmed_with_shift().0
    }

    /// The trimmed map and the position of its low corner in this map.
    pub fn trimmed_with_shift(&self) -> (VoxelMap, [u32; 3]) {
        let mut lo = self.extent;
        let mut hi = [0u32; 3];
        for k in 0..self.extent[2] {
            for j in 0..self.extent[1] {
                for i in 0..self.extent[0] {
                    if self.voxels[self.index(i, j, k)] {
                        for (a, v) in [i, j, k].into_iter().enumerate() {
                            lo[a] = lo[a].min(v);
                            hi[a] = hi[a].max(v + 1);
                        }
                    }
                }
            }
        }
        if hi[0] == 0 {
            return (VoxelMap::empty([0; 3]), [0; 3]);
        }
        let mut out = VoxelMap::empty([hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]]);
        for k in lo[2]..hi[2] {
            for j in lo[1]..hi[1] {
                for i in lo[0]..hi[0] {
                    if self.voxels[self.index(i, j, k)] {
                        out.set(i - lo[0], j - lo[1], k - lo[2]);
                    }
                }
            }
        }
        (out, lo)
    }

    /// Whether the solid voxels form one piece, face-adjacent voxels
    /// (6-neighbourhood) connected when `faces_only`, else any touching
    /// voxels (26-neighbourhood).
    pub fn is_connected(&self, faces_only: bool) -> bool {
        let e = self.extent.map(|v| v as i64);
        let Some(start) = self.voxels.iter().position(|&v| v) else {
            return true;
        };
        let mut seen = vec![false; self.voxels.len()];
        let mut stack = vec![start];
        seen[start] = true;
        let mut reached = 1u64;
        while let Some(idx) = stack.pop() {
            let (i, j, k) = (
                idx as i64 % e[0],
                idx as i64 / e[0] % e[1],
                idx as i64 / (e[0] * e[1]),
            );
            for dz in -1..=1i64 {
                for dy in -1..=1i64 {
                    for dx in -1..=1i64 {
                        let steps = dx.abs() + dy.abs() + dz.abs();
                        if steps == 0 || (faces_only && steps > 1) {
                            continue;
                        }
                        let (x, y, z) = (i + dx, j + dy, k + dz);
                        if self.get(x, y, z) {
                            let n = self.index(x as u32, y as u32, z as u32);
                            if !seen[n] {
                                seen[n] = true;
                                reached += 1;
                                stack.push(n);
                            }
                        }
                    }
                }
            }
        }
        reached == self.count()
    }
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
        let radius = spec.extent().iter().map(|e| e * e).sum::<f64>().sqrt() / 2.0;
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
