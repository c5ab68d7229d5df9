//! Sprites: a voxel map as row segments for a given box, with the leading
//! and trailing shells of every one-voxel move precomputed.
//!
//! A segment is up to 64 voxels of one row, stored as a bit mask whose bit 0
//! is at x offset `x` from the particle's origin (its bounding box's low
//! corner). Testing or drawing a segment is one or two word operations.
//! For a move by `d`, the leading shell is the voxels of the moved particle
//! it did not cover before (the only ones that can collide), the trailing
//! shell the voxels it leaves; both are given relative to the *old* origin.

use crate::grid::Dims;
use crate::shape::VoxelMap;

/// Up to 64 voxels of one row of a sprite.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Seg {
    /// Voxels of the row; bit 0 is at offset `x`.
    pub bits: u64,
    /// Word offset of the row `(dy, dz)` in a box without wrapping:
    /// `(dz·ny + dy)·words_per_row`.
    pub row_off: i64,
    pub x: i32,
    pub dy: i16,
    pub dz: i16,
}

/// A list of segments with the bounds they cover relative to the origin
/// (`lo` inclusive, `hi` exclusive, per axis).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct SegList {
    pub segs: Vec<Seg>,
    pub lo: [i64; 3],
    pub hi: [i64; 3],
}

impl SegList {
    /// Segments of the voxels `(i, j, k)` in the given ranges for which
    /// `solid` holds, one row at a time.
    fn build(dims: &Dims, lo: [i64; 3], hi: [i64; 3], solid: impl Fn(i64, i64, i64) -> bool) -> SegList {
        let mut out = SegList {
            segs: Vec::new(),
            lo: [i64::MAX; 3],
            hi: [i64::MIN; 3],
        };
        for k in lo[2]..hi[2] {
            for j in lo[1]..hi[1] {
                let mut i = lo[0];
                while i < hi[0] {
                    if !solid(i, j, k) {
                        i += 1;
                        continue;
                    }
                    // A segment starts at the first solid voxel and spans 64.
                    let mut bits = 0u64;
                    for b in 0..64 {
                        if i + b < hi[0] && solid(i + b, j, k) {
                            bits |= 1 << b;
                        }
                    }
                    let width = 64 - bits.leading_zeros() as i64;
                    out.segs.push(Seg {
                        bits,
                        row_off: (k * dims.ny as i64 + j) * dims.wpr as i64,
                        x: i as i32,
                        dy: j as i16,
                        dz: k as i16,
                    });
                    for (a, (v0, v1)) in [(i, i + width), (j, j + 1), (k, k + 1)].into_iter().enumerate() {
                        out.lo[a] = out.lo[a].min(v0);
                        out.hi[a] = out.hi[a].max(v1);
                    }
                    i += 64;
                }
            }
        }
        if out.segs.is_empty() {
            out.lo = [0; 3];
            out.hi = [0; 3];
        }
        out
    }

    /// Number of voxels in the list.
    pub fn voxels(&self) -> u64 {
        self.segs.iter().map(|s| s.bits.count_ones() as u64).sum()
    }
}

/// Index of a one-voxel move `(dx, dy, dz)`, each in -1..=1.
pub fn direction_index(d: [i64; 3]) -> usize {
    ((d[0] + 1) * 9 + (d[1] + 1) * 3 + (d[2] + 1)) as usize
}

/// A particle shape ready to be tested and drawn in one box.
#[derive(Debug, Clone)]
pub struct Sprite {
    /// Bounding box extent along x, y, z.
    pub extent: [u32; 3],
    /// Solid voxels.
    pub voxels: u64,
    /// Centroid of the voxels relative to the origin.
    pub centroid: [f64; 3],
    /// All voxels.
    pub full: SegList,
    /// Leading shell per direction index (empty for the null move).
    pub lead: Vec<SegList>,
    /// Trailing shell per direction index.
    pub trail: Vec<SegList>,
}

impl Sprite {
    /// The sprite of `map` in a box of `dims`.
    pub fn new(map: &VoxelMap, dims: &Dims) -> Sprite {
        let e = map.extent().map(|v| v as i64);
        let full = SegList::build(dims, [0; 3], e, |i, j, k| map.get(i, j, k));
        let mut lead = Vec::with_capacity(27);
        let mut trail = Vec::with_capacity(27);
        for idx in 0..27i64 {
            let d = [idx / 9 - 1, idx / 3 % 3 - 1, idx % 3 - 1];
            if d == [0, 0, 0] {
                lead.push(SegList::default());
                trail.push(SegList::default());
                continue;
            }
            let (lo, hi) = ([-1; 3], [e[0] + 1, e[1] + 1, e[2] + 1]);
            let moved = |i: i64, j: i64, k: i64| map.get(i - d[0], j - d[1], k - d[2]);
            lead.push(SegList::build(dims, lo, hi, |i, j, k| moved(i, j, k) && !map.get(i, j, k)));
            trail.push(SegList::build(dims, lo, hi, |i, j, k| map.get(i, j, k) && !moved(i, j, k)));
        }
        Sprite {
            extent: map.extent(),
            voxels: map.count(),
            centroid: map.centroid(),
            full,
            lead,
            trail,
        }
    }

    /// Bytes held by the sprite's segment lists.
    pub fn bytes(&self) -> usize {
        let seg = std::mem::size_of::<Seg>();
        let lists = self.lead.iter().chain(&self.trail).chain(std::iter::once(&self.full));
        lists.map(|l| l.segs.len() * seg).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shape::ShapeSpec;

    #[test]
    fn full_list_holds_every_voxel_and_shells_balance() {
        let dims = Dims::new(200, 50, 50, true, true);
        for spec in [
            ShapeSpec::Sphere { diameter: 16.0 },
            ShapeSpec::Cuboid { size: [70.0, 3.0, 2.0] },
            ShapeSpec::Ellipsoid { size: [9.0, 5.0, 3.0] },
        ] {
            let map = spec.voxelise();
            let s = Sprite::new(&map, &dims);
            assert_eq!(s.full.voxels(), map.count());
            for idx in 0..27 {
                if idx == 13 {
                    continue;
                }
                // Moving adds as many voxels as it removes.
                assert_eq!(s.lead[idx].voxels(), s.trail[idx].voxels(), "{spec:?} {idx}");
                assert!(s.lead[idx].voxels() > 0);
            }
        }
    }

    #[test]
    fn sphere_diagonal_shell_is_smaller_than_the_sphere() {
        let dims = Dims::new(64, 64, 64, true, true);
        let s = Sprite::new(&ShapeSpec::Sphere { diameter: 16.0 }.voxelise(), &dims);
        assert_eq!(s.full.segs.len(), 208);
        let diag = direction_index([1, 1, -1]);
        assert!(s.lead[diag].segs.len() < s.full.segs.len());
    }
}
