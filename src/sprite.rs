//! Sprites: a voxel map as row segments for a given box, with the leading
//! and trailing shells of every one-voxel move precomputed.
//!
//! A sprite is made of the grid's row segments ([`crate::grid::Seg`]),
//! relative to the particle's origin (its bounding box's low corner).
//! For a move by `d`, the leading shell is the voxels of the moved particle
//! it did not cover before (the only ones that can collide), the trailing
//! shell the voxels it leaves; both are given relative to the *old* origin.

use crate::grid::{Dims, RowIndex, Seg, SegList};
use crate::shape::{PlacedMap, Run, VoxelMap};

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
    /// Where each row of `full` starts: whether a voxel is the sprite's in
    /// two lookups ([`Sprite::covers`]).
    pub rows: RowIndex,
    /// Leading shell per direction index (empty for the null move).
    pub lead: Vec<SegList>,
    /// Trailing shell per direction index.
    pub trail: Vec<SegList>,
    /// Both shells together per direction index: the voxels a move flips,
    /// void to solid (leading) and solid to void (trailing), so that an
    /// accepted move updates the box in one pass.
    pub change: Vec<SegList>,
    /// The change list per direction index again, each segment with its
    /// leading voxels beside it, so that one pass tests and flips a move
    /// (see [`StepList`]).
    pub step: Vec<StepList>,
}

/// One segment of a [`StepList`]: the voxels of one row that a move flips
/// (`change`), and the leading ones among them (`lead`, a subset), both as
/// masks whose bit 0 is at x offset `x` from the origin.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StepSeg {
    pub lead: u64,
    pub change: u64,
    /// Word offset of the row in a box without wrapping (as [`Seg::row_off`]).
    pub row_off: i64,
    pub x: i32,
    pub dy: i16,
    pub dz: i16,
}

/// The voxels one move flips, as segments that carry the leading voxels
/// they hold: the first `leading` segments hold some, farthest ahead in
/// the direction of the move first (where a trial collides, it most often
/// does so there); the rest hold trailing voxels only. A move is then one
/// pass: test a segment's leading voxels, flip its changed ones, next;
/// undone by flipping the ones passed again when a later one collides
/// (`crate::engine::motion::try_shell_move`).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct StepList {
    pub segs: Vec<StepSeg>,
    pub leading: usize,
}

impl StepList {
    /// The list of the move `d` of `map` (extent `e`), from its change list.
    fn build(change: &SegList, d: [i64; 3], e: [i64; 3], map: &VoxelMap) -> StepList {
        let lead_at =
            |i: i64, j: i64, k: i64| map.get(i - d[0], j - d[1], k - d[2]) && !map.get(i, j, k);
        let mut segs: Vec<StepSeg> = change
            .segs
            .iter()
            .map(|c| {
                let (j, k) = (c.dy as i64, c.dz as i64);
                let lead = (0..64)
                    .filter(|&b| c.bits >> b & 1 == 1 && lead_at(c.x as i64 + b, j, k))
                    .fold(0u64, |m, b| m | 1 << b);
                StepSeg {
                    lead,
                    change: c.bits,
                    row_off: c.row_off,
                    x: c.x,
                    dy: c.dy,
                    dz: c.dz,
                }
            })
            .collect();
        // Leading segments first, farthest ahead first (as `Seg`s of their
        // leading voxels: the order `SegList::order_farthest_ahead` gives).
        segs.sort_by_key(|s| (s.lead == 0, ahead_key(s, d, e)));
        let leading = segs.iter().filter(|s| s.lead != 0).count();
        StepList { segs, leading }
    }

    /// Voxels flipped (leading and trailing).
    pub fn voxels(&self) -> u64 {
        self.segs.iter().map(|s| s.change.count_ones() as u64).sum()
    }
}

/// How far behind the front of the move `d` the leading voxels of `s` lie
/// (twice the offset from the centre of a sprite of extent `e`, negated,
/// so that sorting by it puts the farthest ahead first); 0 for none.
fn ahead_key(s: &StepSeg, d: [i64; 3], e: [i64; 3]) -> i64 {
    if s.lead == 0 {
        return 0;
    }
    let x = s.x as i64
        + if d[0] > 0 {
            63 - s.lead.leading_zeros() as i64
        } else {
            s.lead.trailing_zeros() as i64
        };
    let off = [
        2 * x + 1 - e[0],
        2 * s.dy as i64 + 1 - e[1],
        2 * s.dz as i64 + 1 - e[2],
    ];
    -(d[0] * off[0] + d[1] * off[1] + d[2] * off[2])
}

impl Sprite {
    /// The sprite of `map` in a box of `dims`.
    pub fn new(map: &VoxelMap, dims: &Dims) -> Sprite {
        let e = map.extent().map(|v| v as i64);
        let full = SegList::build(dims, [0; 3], e, |i, j, k| map.get(i, j, k));
        let mut lead = Vec::with_capacity(27);
        let mut trail = Vec::with_capacity(27);
        let mut change = Vec::with_capacity(27);
        let mut step = Vec::with_capacity(27);
        for idx in 0..27i64 {
            let d = [idx / 9 - 1, idx / 3 % 3 - 1, idx % 3 - 1];
            if d == [0, 0, 0] {
                lead.push(SegList::default());
                trail.push(SegList::default());
                change.push(SegList::default());
                step.push(StepList::default());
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
            let flips = SegList::build(dims, lo, hi, |i, j, k| map.get(i, j, k) != moved(i, j, k));
            step.push(StepList::build(&flips, d, e, map));
            change.push(flips);
        }
        Sprite {
            extent: map.extent(),
            voxels: map.count(),
            centroid: map.centroid(),
            rows: RowIndex::of(&full),
            full,
            lead,
            trail,
            change,
            step,
        }
    }

    /// The sprite of a turned map placed at `placed.offset` from the anchor,
    /// without translation shells: a turning particle's moves test its whole
    /// footprint (see `crate::engine::motion::try_turn_move`).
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
            rows: RowIndex::of(&full),
            full,
            lead: Vec::new(),
            trail: Vec::new(),
            change: Vec::new(),
            step: Vec::new(),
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
            rows: RowIndex::of(&full),
            full,
            lead: Vec::new(),
            trail: Vec::new(),
            change: Vec::new(),
            step: Vec::new(),
        }
    }

    /// Whether voxel `v` (from the anchor) is one of the sprite's.
    #[inline]
    pub fn covers(&self, v: [i64; 3]) -> bool {
        self.rows.covers(&self.full, v)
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
        let steps: usize = self.step.iter().map(|l| l.segs.len()).sum();
        lists.map(|l| l.segs.len() * seg).sum::<usize>()
            + steps * std::mem::size_of::<StepSeg>()
            + self.rows.bytes()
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
                // The step list flips the change list's voxels and tests
                // exactly the leading shell's.
                let step = &s.step[idx];
                assert_eq!(step.voxels(), s.change[idx].voxels(), "{spec:?} {idx}");
                let lead: u64 = step.segs.iter().map(|g| g.lead.count_ones() as u64).sum();
                assert_eq!(lead, s.lead[idx].voxels(), "{spec:?} {idx}");
                assert!(step.segs.iter().all(|g| g.lead & !g.change == 0));
                assert!(step.segs[..step.leading].iter().all(|g| g.lead != 0));
                assert!(step.segs[step.leading..].iter().all(|g| g.lead == 0));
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
