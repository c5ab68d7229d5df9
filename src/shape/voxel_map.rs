//! A dense voxel map: the reference form of every shape, and the form of a
//! shape read from a voxel file. One `bool` per voxel, x fastest, then y,
//! then z, as in the box.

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

    /// A map of the given extent from its voxels, x fastest; `None` when
    /// their number is not the product of the extent.
    pub fn from_voxels(extent: [u32; 3], voxels: Vec<bool>) -> Option<VoxelMap> {
        let len: u64 = extent.iter().map(|&e| e as u64).product();
        (voxels.len() as u64 == len).then_some(VoxelMap { extent, voxels })
    }

    /// The voxels, x fastest, then y, then z.
    pub fn voxels(&self) -> &[bool] {
        &self.voxels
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
