//! Reference voxel maps of particle shapes.
//!
//! One rule decides which voxels belong to an analytic shape: the shape is
//! centred in a bounding box of `ceil(extent)` voxels per axis, and voxel
//! `(i, j, k)` belongs to it when its centre `(i + ½, j + ½, k + ½)` lies
//! inside the shape or on its surface. Empty outer layers (possible for
//! fractional sizes) are trimmed, so every face of the map holds a voxel.

use serde::{Deserialize, Serialize};

/// An analytic shape with its size in voxels. Axes are those of the box.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum ShapeSpec {
    Sphere { diameter: f64 },
    /// Full axis lengths along x, y, z.
    Ellipsoid { size: [f64; 3] },
    /// Full edge lengths along x, y, z.
    Cuboid { size: [f64; 3] },
    /// Axis along z.
    Cylinder { diameter: f64, length: f64 },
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

    /// The shape's reference voxel map by the voxel-centre rule.
    pub fn voxelise(&self) -> VoxelMap {
        let n = self.extent().map(|e| (e.ceil().max(1.0)) as u32);
        let centre = n.map(|v| v as f64 / 2.0);
        let mut map = VoxelMap::empty(n);
        for k in 0..n[2] {
            for j in 0..n[1] {
                for i in 0..n[0] {
                    let p = [
                        i as f64 + 0.5 - centre[0],
                        j as f64 + 0.5 - centre[1],
                        k as f64 + 0.5 - centre[2],
                    ];
                    if self.contains(p) {
                        map.set(i, j, k);
                    }
                }
            }
        }
        map.trimmed()
    }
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

    /// The map with empty outer layers removed (an empty map stays as it is).
    pub fn trimmed(&self) -> VoxelMap {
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
            return self.clone();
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
        out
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
        assert_eq!(ShapeSpec::Sphere { diameter: 16.0 }.voxelise().count(), 2176);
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
        let map = ShapeSpec::Cuboid { size: [3.0, 5.0, 7.0] }.voxelise();
        assert_eq!(map.count(), 105);
        assert_eq!(map.extent(), [3, 5, 7]);
        // A fractional edge of 3.5 spans centres at distance 1.5 <= 1.75 of
        // the centre of a 4-voxel box: 4 voxels.
        let map = ShapeSpec::Cuboid { size: [3.5, 2.0, 1.0] }.voxelise();
        assert_eq!(map.count(), 8);
    }

    #[test]
    fn cylinder_count_is_disc_times_length() {
        let disc = ShapeSpec::Cylinder { diameter: 10.0, length: 1.0 }.voxelise().count();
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
        let map = ShapeSpec::Cylinder { diameter: 10.0, length: 6.0 }.voxelise();
        assert_eq!(map.count(), 6 * disc);
        assert_eq!(map.extent(), [10, 10, 6]);
    }

    #[test]
    fn ellipsoid_reduces_to_sphere_and_is_symmetric() {
        let e = ShapeSpec::Ellipsoid { size: [9.0, 9.0, 9.0] }.voxelise();
        let s = ShapeSpec::Sphere { diameter: 9.0 }.voxelise();
        assert_eq!(e, s);
        let e = ShapeSpec::Ellipsoid { size: [12.0, 8.0, 6.0] }.voxelise();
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
    fn tiny_fractional_shape_is_trimmed_to_its_voxels() {
        let map = ShapeSpec::Sphere { diameter: 1.5 }.voxelise();
        // Box of 2, centre 1: every voxel centre is at distance 0.866 > 0.75.
        assert_eq!(map.count(), 0);
        let map = ShapeSpec::Sphere { diameter: 1.8 }.voxelise();
        assert_eq!(map.count(), 8);
        assert_eq!(map.extent(), [2, 2, 2]);
    }
}
