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
use crate::shape::{PlacedMap, Run, VoxelMap};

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
    fn build(
        dims: &Dims,
        lo: [i64; 3],
        hi: [i64; 3],
        solid: impl Fn(i64, i64, i64) -> bool,
    ) -> SegList {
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
                    for (a, (v0, v1)) in [(i, i + width), (j, j + 1), (k, k + 1)]
                        .into_iter()
                        .enumerate()
                    {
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

    /// Orders the segments of a leading shell for the move `d` of a sprite
    /// of extent `e` so that those farthest ahead in the direction of the
    /// move come first: where a trial collides, it most often does so there,
    /// and a hit test stops at the first collision. (A hit test, a draw and
    /// an erase do not depend on the order: the segments are disjoint.)
    fn order_farthest_ahead(&mut self, d: [i64; 3], e: [i64; 3]) {
        self.segs.sort_by_key(|s| {
            let width = 64 - s.bits.leading_zeros() as i64;
            // The segment's voxel farthest along x in the direction of the move.
            let x = if d[0] > 0 {
                s.x as i64 + width - 1
            } else {
                s.x as i64
            };
            // Twice the offset from the sprite's centre, to stay in integers.
            let off = [
                2 * x + 1 - e[0],
                2 * s.dy as i64 + 1 - e[1],
                2 * s.dz as i64 + 1 - e[2],
            ];
            -(d[0] * off[0] + d[1] * off[1] + d[2] * off[2])
        });
    }

    /// A walker over `self`'s segments, in order, that gives each one's
    /// bits less those covered by `other` placed `d` away (its anchor at
    /// `-d` from ours): what a particle turning from `other` to `self` while
    /// moving by `d` newly occupies. Both lists are in (z, y, x) order, so
    /// one merge-walk finds each row's partner.
    pub fn uncovered<'a>(&self, other: &'a SegList, d: [i64; 3]) -> Uncovered<'a> {
        Uncovered {
            other,
            d,
            row_start: 0,
        }
    }

    /// Fills `out` with the segments of `self` less what `other`, placed
    /// `d` away, covers (see [`SegList::uncovered`]).
    pub fn subtract_into(&self, other: &SegList, d: [i64; 3], out: &mut SegList) {
        out.segs.clear();
        out.lo = self.lo;
        out.hi = self.hi;
        let mut walk = self.uncovered(other, d);
        for s in &self.segs {
            let bits = walk.bits(s);
            if bits != 0 {
                out.segs.push(Seg { bits, ..*s });
            }
        }
    }

    /// Number of voxels in the list.
    pub fn voxels(&self) -> u64 {
        self.segs.iter().map(|s| s.bits.count_ones() as u64).sum()
    }
}

/// The state of a merge-walk of [`SegList::uncovered`].
pub struct Uncovered<'a> {
    other: &'a SegList,
    d: [i64; 3],
    row_start: usize,
}

impl Uncovered<'_> {
    /// The bits of `s` not covered; call for the segments in list order.
    #[inline]
    pub fn bits(&mut self, s: &Seg) -> u64 {
        let (d, segs) = (self.d, &self.other.segs);
        // Rows (z, y) as one ordered number; other's rows in our frame.
        let row = |z: i64, y: i64| (z << 32) + (y + (1 << 31));
        let want = row(s.dz as i64, s.dy as i64);
        let key = |o: &Seg| row(o.dz as i64 - d[2], o.dy as i64 - d[1]);
        while self.row_start < segs.len() && key(&segs[self.row_start]) < want {
            self.row_start += 1;
        }
        let mut own = 0u64;
        for o in segs[self.row_start..].iter().take_while(|o| key(o) == want) {
            // Bit b of ours is voxel s.x + b; of theirs, o.x - d[0] + b.
            let shift = o.x as i64 - d[0] - s.x as i64;
            own |= match shift {
                0..=63 => o.bits << shift,
                -63..=-1 => o.bits >> -shift,
                _ => 0,
            };
        }
        s.bits & !own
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
    /// Both shells together per direction index: the voxels a move flips,
    /// void to solid (leading) and solid to void (trailing), so that an
    /// accepted move updates the box in one pass.
    pub change: Vec<SegList>,
}

impl Sprite {
    /// The sprite of `map` in a box of `dims`.
    pub fn new(map: &VoxelMap, dims: &Dims) -> Sprite {
        let e = map.extent().map(|v| v as i64);
        let full = SegList::build(dims, [0; 3], e, |i, j, k| map.get(i, j, k));
        let mut lead = Vec::with_capacity(27);
        let mut trail = Vec::with_capacity(27);
        let mut change = Vec::with_capacity(27);
        for idx in 0..27i64 {
            let d = [idx / 9 - 1, idx / 3 % 3 - 1, idx % 3 - 1];
            if d == [0, 0, 0] {
                lead.push(SegList::default());
                trail.push(SegList::default());
                change.push(SegList::default());
                continue;
            }
            let (lo, hi) = ([-1; 3], [e[0] + 1, e[1] + 1, e[2] + 1]);
            let moved = |i: i64, j: i64, k: i64| map.get(i - d[0], j - d[1], k - d[2]);
            let mut shell =
                SegList::build(dims, lo, hi, |i, j, k| moved(i, j, k) && !map.get(i, j, k));
            shell.order_farthest_ahead(d, e);
            lead.push(shell);
            trail.push(SegList::build(dims, lo, hi, |i, j, k| {
                map.get(i, j, k) && !moved(i, j, k)
            }));
            change.push(SegList::build(dims, lo, hi, |i, j, k| {
                map.get(i, j, k) != moved(i, j, k)
            }));
        }
        Sprite {
            extent: map.extent(),
            voxels: map.count(),
            centroid: map.centroid(),
            full,
            lead,
            trail,
            change,
        }
    }

    /// The sprite of a turned map placed at `placed.offset` from the anchor,
    /// without translation shells: a turning particle's moves test its whole
    /// footprint (see `motion::try_turn_move`).
    pub fn footprint(placed: &PlacedMap, dims: &Dims) -> Sprite {
        let (map, o) = (&placed.map, placed.offset);
        let e = map.extent().map(|v| v as i64);
        let hi = [o[0] + e[0], o[1] + e[1], o[2] + e[2]];
        let full = SegList::build(dims, o, hi, |i, j, k| map.get(i - o[0], j - o[1], k - o[2]));
        let c = map.centroid();
        Sprite {
            extent: map.extent(),
            voxels: map.count(),
            centroid: std::array::from_fn(|a| c[a] + o[a] as f64),
            full,
            lead: Vec::new(),
            trail: Vec::new(),
            change: Vec::new(),
        }
    }

    /// The sprite of `runs` (rows of voxels from the anchor, in (z, y)
    /// order), without translation shells; equal to [`Sprite::footprint`]
    /// of the same voxels, in time proportional to the rows.
    pub fn from_runs(runs: &[Run], dims: &Dims) -> Sprite {
        let mut full = SegList {
            segs: Vec::new(),
            lo: [i64::MAX; 3],
            hi: [i64::MIN; 3],
        };
        let (mut sum, mut voxels) = ([0.0f64; 3], 0u64);
        for run in runs {
            let mut x = run.x0;
            while x < run.x1 {
                let width = (run.x1 - x).min(64);
                full.segs.push(Seg {
                    bits: if width == 64 { !0 } else { (1u64 << width) - 1 },
                    row_off: (run.z * dims.ny as i64 + run.y) * dims.wpr as i64,
                    x: x as i32,
                    dy: run.y as i16,
                    dz: run.z as i16,
                });
                x += width;
            }
            let len = (run.x1 - run.x0) as f64;
            sum[0] += len * (run.x0 + run.x1) as f64 / 2.0;
            sum[1] += len * (run.y as f64 + 0.5);
            sum[2] += len * (run.z as f64 + 0.5);
            voxels += (run.x1 - run.x0) as u64;
            for (a, (v0, v1)) in [(run.x0, run.x1), (run.y, run.y + 1), (run.z, run.z + 1)]
                .into_iter()
                .enumerate()
            {
                full.lo[a] = full.lo[a].min(v0);
                full.hi[a] = full.hi[a].max(v1);
            }
        }
        if runs.is_empty() {
            full.lo = [0; 3];
            full.hi = [0; 3];
        }
        Sprite {
            extent: std::array::from_fn(|a| (full.hi[a] - full.lo[a]) as u32),
            voxels,
            centroid: sum.map(|s| if voxels == 0 { 0.0 } else { s / voxels as f64 }),
            full,
            lead: Vec::new(),
            trail: Vec::new(),
            change: Vec::new(),
        }
    }

    /// Whether the sprite carries translation shells.
    pub fn has_shells(&self) -> bool {
        !self.lead.is_empty()
    }

    /// Bytes held by the sprite's segment lists.
    pub fn bytes(&self) -> usize {
        let seg = std::mem::size_of::<Seg>();
        let lists = self
            .lead
            .iter()
            .chain(&self.trail)
            .chain(&self.change)
            .chain(std::iter::once(&self.full));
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
            ShapeSpec::Cuboid {
                size: [70.0, 3.0, 2.0],
            },
            ShapeSpec::Ellipsoid {
                size: [9.0, 5.0, 3.0],
            },
        ] {
            let map = spec.voxelise();
            let s = Sprite::new(&map, &dims);
            assert_eq!(s.full.voxels(), map.count());
            for idx in 0..27 {
                if idx == 13 {
                    continue;
                }
                // Moving adds as many voxels as it removes.
                assert_eq!(
                    s.lead[idx].voxels(),
                    s.trail[idx].voxels(),
                    "{spec:?} {idx}"
                );
                assert!(s.lead[idx].voxels() > 0);
                assert_eq!(
                    s.change[idx].voxels(),
                    2 * s.lead[idx].voxels(),
                    "{spec:?} {idx}"
                );
            }
        }
    }

    #[test]
    fn sprites_from_runs_equal_sprites_from_dense_maps() {
        let dims = Dims::new(300, 90, 90, true, true);
        let lat = crate::orient::Lattice::new(30).unwrap();
        for spec in [
            ShapeSpec::Cuboid {
                size: [70.0, 3.0, 2.0],
            },
            ShapeSpec::Ellipsoid {
                size: [12.0, 8.0, 6.0],
            },
            ShapeSpec::Cylinder {
                diameter: 5.0,
                length: 9.0,
            },
        ] {
            for index in lat.all().step_by(13) {
                let r = lat.matrix(index);
                let a = Sprite::from_runs(&spec.runs_rotated(&r), &dims);
                let b = Sprite::footprint(&spec.voxelise_rotated(&r), &dims);
                assert_eq!(a.voxels, b.voxels);
                assert_eq!(
                    (a.full.lo, a.full.hi, a.extent),
                    (b.full.lo, b.full.hi, b.extent)
                );
                for i in 0..3 {
                    assert!((a.centroid[i] - b.centroid[i]).abs() < 1e-9);
                }
                // Same voxels: draw both and compare.
                let mut ga = crate::grid::Grid::in_memory(dims);
                let mut gb = crate::grid::Grid::in_memory(dims);
                ga.view().draw(&a.full, [150, 45, 45]);
                gb.view().draw(&b.full, [150, 45, 45]);
                assert!(ga.words() == gb.words(), "{spec:?} {index}");
            }
        }
    }

    #[test]
    fn subtraction_leaves_exactly_the_newly_covered_voxels() {
        let dims = Dims::new(200, 90, 90, true, true);
        let lat = crate::orient::Lattice::new(15).unwrap();
        let spec = ShapeSpec::Cuboid {
            size: [70.0, 5.0, 3.0],
        };
        let mut out = SegList::default();
        for (from, to) in [
            (0, 1),
            (lat.index([1, 2, 3]), lat.index([1, 3, 3])),
            (lat.index([2, 0, 1]), lat.index([2, 0, 1])),
        ] {
            let old = Sprite::from_runs(&spec.runs_rotated(&lat.matrix(from)), &dims);
            let new = Sprite::from_runs(&spec.runs_rotated(&lat.matrix(to)), &dims);
            for d in [[1, -1, 0], [-1, 1, 1], [1, 1, -1]] {
                new.full.subtract_into(&old.full, d, &mut out);
                let anchor = [100, 45, 45];
                let moved = [anchor[0] + d[0], anchor[1] + d[1], anchor[2] + d[2]];
                let mut g_old = crate::grid::Grid::in_memory(dims);
                g_old.view().draw(&old.full, anchor);
                let mut g_new = crate::grid::Grid::in_memory(dims);
                g_new.view().draw(&new.full, moved);
                let mut g_out = crate::grid::Grid::in_memory(dims);
                g_out.view().draw(&out, moved);
                let expect: Vec<u64> = g_new
                    .words()
                    .iter()
                    .zip(g_old.words())
                    .map(|(n, o)| n & !o)
                    .collect();
                assert_eq!(g_out.words(), &expect[..], "{from} -> {to} by {d:?}");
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
