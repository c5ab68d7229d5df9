//! Row segments, the grid's addressing unit: a [`Seg`] is up to 64 voxels
//! of one row, stored as a bit mask whose bit 0 is at x offset `x` from an
//! origin, with the row's word offset in the box precomputed, so that
//! testing or drawing it is one or two word operations; a [`SegList`] is a
//! set of them with the bounds they cover. [`GridView`](super::GridView)
//! tests, draws and erases lists; sprites ([`crate::sprite`]) are built of
//! them.

use super::Dims;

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
    pub(crate) fn build(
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
    pub(crate) fn order_farthest_ahead(&mut self, d: [i64; 3], e: [i64; 3]) {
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

/// Where each row of a [`SegList`] starts in its list, so that whether a
/// voxel is in the list is two lookups, not a search: the rows `(dy, dz)`
/// of the list's bounds, y fastest.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RowIndex {
    lo: [i64; 2],
    rows_y: i64,
    rows_z: i64,
    /// For row r, its segments are `starts[r]..starts[r + 1]` of the list.
    starts: Vec<u32>,
}

impl RowIndex {
    /// The index of `list`, whose segments are in (z, y) row order (as
    /// every list built here is).
    pub fn of(list: &SegList) -> RowIndex {
        let (lo, hi) = ([list.lo[1], list.lo[2]], [list.hi[1], list.hi[2]]);
        let (rows_y, rows_z) = ((hi[0] - lo[0]).max(0), (hi[1] - lo[1]).max(0));
        let rows = (rows_y * rows_z) as usize;
        let mut starts = vec![0u32; rows + 1];
        // Count each row's segments, then sum the counts into starts.
        for s in &list.segs {
            let r = (s.dz as i64 - lo[1]) * rows_y + (s.dy as i64 - lo[0]);
            starts[r as usize + 1] += 1;
        }
        for r in 0..rows {
            starts[r + 1] += starts[r];
        }
        RowIndex {
            lo,
            rows_y,
            rows_z,
            starts,
        }
    }

    /// Bytes the index holds.
    pub fn bytes(&self) -> usize {
        self.starts.len() * std::mem::size_of::<u32>()
    }

    /// Whether voxel `v` (from the anchor) is one of `list`'s, the list
    /// this index was made of.
    #[inline]
    pub fn covers(&self, list: &SegList, v: [i64; 3]) -> bool {
        let (y, z) = (v[1] - self.lo[0], v[2] - self.lo[1]);
        if !(0..self.rows_y).contains(&y) || !(0..self.rows_z).contains(&z) {
            return false;
        }
        let r = (z * self.rows_y + y) as usize;
        let (a, b) = (self.starts[r] as usize, self.starts[r + 1] as usize);
        list.segs[a..b].iter().any(|s| {
            let b = v[0] - s.x as i64;
            (0..64).contains(&b) && s.bits >> b & 1 == 1
        })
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
