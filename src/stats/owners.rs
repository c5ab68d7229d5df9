//! Which particle owns a voxel, found from the particle table without a
//! label array: the particles' bounding boxes in a grid of cells at least
//! as large as the largest box, so that the particles whose box may reach
//! a place lie in at most three cells per axis; a voxel's owner is the one
//! of those whose box holds it and whose sprite has the voxel (a binary
//! search of the sprite's rows, which also gives the owner's other voxels
//! of that row). The index holds about 32 bytes per
//! particle and 4 per cell, whatever the size of the box.

use super::packing::Packing;
use super::shells::Shells;
use crate::grid::SegList;

/// A particle's bounding box in the box: its lowest corner (wrapped into
/// the box on periodic axes) and its extent.
#[derive(Debug, Clone, Copy)]
pub struct Entry {
    pub lo: [i32; 3],
    pub ext: [u32; 3],
    /// Index in the table.
    pub index: u32,
    /// Its sprite's slot in [`Shells::distinct`].
    pub slot: u32,
}

/// The cell index of a packing's particles.
pub struct Owners {
    /// The box's sizes along x, y, z.
    size: [i64; 3],
    periodic: [bool; 3],
    /// The largest extent of a particle along each axis.
    reach: [i64; 3],
    /// Voxels per cell along each axis (at least `reach`), and cells.
    cell: [i64; 3],
    cells: [usize; 3],
    /// Entries of cell `c` are `entries[start[c]..start[c + 1]]`.
    start: Vec<u32>,
    entries: Vec<Entry>,
}

impl Owners {
    /// Whether the index can serve `packing`: no particle is wider than
    /// the box along a periodic axis (then a voxel would lie at two places
    /// of its bounding box), and every sprite's rows are in order.
    pub fn fits(packing: &Packing, shells: &Shells) -> bool {
        let d = packing.dims();
        let periodic = [(d.periodic_x, d.nx), (d.periodic_y, d.ny)];
        shells.distinct().iter().all(|s| {
            let f = &s.full;
            in_row_order(f)
                && periodic
                    .iter()
                    .enumerate()
                    .all(|(a, &(p, n))| !p || f.hi[a] - f.lo[a] <= n as i64)
        })
    }

    /// The cells of a packing, as (voxels per cell, cells) per axis: at
    /// least the largest extent, doubled until there are at most about two
    /// cells per particle.
    fn layout(packing: &Packing, reach: [i64; 3], size: [i64; 3]) -> ([i64; 3], [usize; 3]) {
        let most = 2 * packing.particles.len() as u64 + 64;
        let mut cell = reach.map(|r| r.max(1));
        loop {
            let cells: [usize; 3] =
                std::array::from_fn(|a| (size[a].max(1) as u64).div_ceil(cell[a] as u64) as usize);
            let total = cells.iter().map(|&c| c as u64).product::<u64>();
            if total <= most {
                return (cell, cells);
            }
            cell = cell.map(|c| c * 2);
        }
    }

    /// Bytes the index of `packing` takes.
    pub fn bytes_for(packing: &Packing, shells: &Shells) -> u64 {
        let d = packing.dims();
        let size = [d.nx as i64, d.ny as i64, d.nz as i64];
        let (_, cells) = Owners::layout(packing, reach(shells), size);
        let n = packing.particles.len() as u64;
        (cells.iter().product::<usize>() as u64 + 1) * 4 + n * std::mem::size_of::<Entry>() as u64
    }

    /// The index of `packing`'s particles.
    pub fn new(packing: &Packing, shells: &Shells) -> Owners {
        let d = packing.dims();
        let size = [d.nx as i64, d.ny as i64, d.nz as i64];
        let periodic = [d.periodic_x, d.periodic_y, false];
        let reach = reach(shells);
        let (cell, cells) = Owners::layout(packing, reach, size);
        let mut o = Owners {
            size,
            periodic,
            reach,
            cell,
            cells,
            start: Vec::new(),
            entries: Vec::new(),
        };
        let keyed: Vec<(usize, Entry)> = packing
            .particles
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let full = &shells.sprite(i).full;
                let origin = p.origin();
                let lo: [i32; 3] =
                    std::array::from_fn(|a| o.wrap(a, origin[a] + full.lo[a]) as i32);
                let ext: [u32; 3] = std::array::from_fn(|a| (full.hi[a] - full.lo[a]) as u32);
                let c = o.cell_of(lo.map(|v| v as i64));
                (
                    c,
                    Entry {
                        lo,
                        ext,
                        index: i as u32,
                        slot: shells.slot(i) as u32,
                    },
                )
            })
            .collect();
        let total = cells.iter().product::<usize>();
        let mut start = vec![0u32; total + 1];
        for (c, _) in &keyed {
            start[c + 1] += 1;
        }
        for c in 0..total {
            start[c + 1] += start[c];
        }
        let mut fill = start.clone();
        let mut entries = vec![
            Entry {
                lo: [0; 3],
                ext: [0; 3],
                index: 0,
                slot: 0,
            };
            keyed.len()
        ];
        for (c, e) in keyed {
            entries[fill[c] as usize] = e;
            fill[c] += 1;
        }
        o.start = start;
        o.entries = entries;
        o
    }

    /// Every particle's entry, cell by cell (z, then y, then x): particles
    /// next to each other here lie near each other in the box.
    pub fn entries(&self) -> &[Entry] {
        &self.entries
    }

    /// `v` wrapped into the box on a periodic axis `a`.
    fn wrap(&self, a: usize, v: i64) -> i64 {
        if self.periodic[a] {
            v.rem_euclid(self.size[a])
        } else {
            v
        }
    }

    /// The cell index along axis `a` of the place `v` (clamped into the
    /// box on a wall axis).
    fn cell_on(&self, a: usize, v: i64) -> usize {
        (self.wrap(a, v).max(0) / self.cell[a]).min(self.cells[a] as i64 - 1) as usize
    }

    fn cell_of(&self, lo: [i64; 3]) -> usize {
        let c: [usize; 3] = std::array::from_fn(|a| self.cell_on(a, lo[a]));
        (c[2] * self.cells[1] + c[1]) * self.cells[0] + c[0]
    }

    /// The cells along axis `a` that may hold the lowest corner of a box
    /// reaching into `lo..hi`, into `out`.
    fn cells_along(&self, a: usize, lo: i64, hi: i64, out: &mut Vec<usize>) {
        out.clear();
        let (first, last) = (lo - self.reach[a] + 1, hi - 1);
        let n = self.cells[a];
        if self.periodic[a] && last - first + 1 + self.cell[a] >= self.size[a] {
            out.extend(0..n);
            return;
        }
        let (c0, c1) = (self.cell_on(a, first), self.cell_on(a, last));
        let mut c = c0;
        loop {
            out.push(c);
            if c == c1 || out.len() == n {
                break;
            }
            c = (c + 1) % n;
        }
    }

    /// Whether `e`'s box meets `lo..lo + len` along axis `a`, `lo` wrapped
    /// into the box on a periodic axis.
    fn meets(&self, a: usize, e: &Entry, lo: i64, len: i64) -> bool {
        let (b, lb) = (e.lo[a] as i64, e.ext[a] as i64);
        if self.periodic[a] {
            // Both lie in the box: one turn at most.
            let n = self.size[a];
            let turn = |v: i64| if v < 0 { v + n } else { v };
            turn(b - lo) < len || turn(lo - b) < lb
        } else {
            b < lo + len && lo < b + lb
        }
    }

    /// Fills `out` with the entries whose box meets the box `lo..hi` (in
    /// box coordinates, unwrapped), `cells` being scratch.
    pub fn near(
        &self,
        lo: [i64; 3],
        hi: [i64; 3],
        cells: &mut [Vec<usize>; 3],
        out: &mut Vec<Entry>,
    ) {
        out.clear();
        for a in 0..3 {
            let (l, h) = (lo[a], hi[a]);
            let mut v = std::mem::take(&mut cells[a]);
            self.cells_along(a, l, h, &mut v);
            cells[a] = v;
        }
        let at: [i64; 3] = std::array::from_fn(|a| self.wrap(a, lo[a]));
        let len: [i64; 3] = std::array::from_fn(|a| hi[a] - lo[a]);
        for &cz in &cells[2] {
            for &cy in &cells[1] {
                for &cx in &cells[0] {
                    let c = (cz * self.cells[1] + cy) * self.cells[0] + cx;
                    let (s, t) = (self.start[c] as usize, self.start[c + 1] as usize);
                    for e in &self.entries[s..t] {
                        if (0..3).all(|a| self.meets(a, e, at[a], len[a])) {
                            out.push(*e);
                        }
                    }
                }
            }
        }
    }

    /// The offset of the voxel `u` (in the box) from `e`'s lowest corner,
    /// if `e`'s box holds it.
    pub fn offset_in(&self, e: &Entry, u: [i64; 3]) -> Option<[i64; 3]> {
        let mut o = [0; 3];
        for a in 0..3 {
            // Both lie in the box on a periodic axis: one turn at most.
            let mut v = u[a] - e.lo[a] as i64;
            if self.periodic[a] && v < 0 {
                v += self.size[a];
            }
            if !(0..e.ext[a] as i64).contains(&v) {
                return None;
            }
            o[a] = v;
        }
        Some(o)
    }
}

/// The largest extent of a particle of `packing` along each axis.
fn reach(shells: &Shells) -> [i64; 3] {
    let mut r = [1i64; 3];
    for s in shells.distinct() {
        for (a, r) in r.iter_mut().enumerate() {
            *r = (*r).max(s.full.hi[a] - s.full.lo[a]);
        }
    }
    r
}

/// The voxels of `segs` (in (z, y, x) order) in the row of `v` from `v`
/// on, relative to their origin: bit `t` is the voxel `v + t` along x.
pub fn row_from(segs: &SegList, v: [i64; 3]) -> u64 {
    let row = (v[2], v[1]);
    let first = segs
        .segs
        .partition_point(|s| ((s.dz as i64), (s.dy as i64)) < row);
    let mut mask = 0u64;
    for s in &segs.segs[first..] {
        if (s.dz as i64, s.dy as i64) != row {
            break;
        }
        let shift = s.x as i64 - v[0];
        if shift >= 64 {
            break;
        }
        mask |= match shift {
            0.. => s.bits << shift,
            -63..=-1 => s.bits >> -shift,
            _ => 0,
        };
    }
    mask
}

/// Whether the segments of `segs` are in (z, y, x) order, which
/// [`holds`] needs.
pub fn in_row_order(segs: &SegList) -> bool {
    segs.segs
        .windows(2)
        .all(|w| (w[0].dz, w[0].dy, w[0].x) < (w[1].dz, w[1].dy, w[1].x))
}
