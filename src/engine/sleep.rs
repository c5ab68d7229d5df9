//! Sleeping particles: a coarse grid of change stamps, and who
//! may skip a step.
//!
//! The box is cut into cubic cells; a cell's stamp is 1 + the last step in
//! which an accepted move (or an insertion) changed voxels inside the
//! cell's bounds, 0 if none did. A particle sleeps at step `s` when every
//! cell its reach (bounding box and one voxel around it) overlaps has a
//! stamp of at most `s - after`: nothing near it, itself included, has moved
//! for `after` steps, so its own trials have failed all that time. The first
//! move that touches one of those cells wakes it at the next step.
//!
//! Determinism: who sleeps is decided for all particles before the sweep,
//! reading stamps only; the sweep then writes stamps, and every write of
//! step `s` stores the same value, so the grid after a step is the same
//! whichever thread wrote first. The stamps are part of a checkpoint.

use super::team::Team;
use crate::catalog::Catalog;
use crate::grid::Dims;
use crate::particle::Particle;
use crate::scene::Sleeping;
use std::sync::atomic::AtomicU64;
use std::sync::atomic::{AtomicU32, Ordering};

/// The change-stamp grid of a run with sleeping on.
#[derive(Debug)]
pub struct Stamps {
    after: u64,
    cell: i64,
    /// log2 of `cell` when it is a power of two: a shift, not a division,
    /// finds a voxel's cell.
    shift: Option<u32>,
    /// Cells per axis.
    cells: [i64; 3],
    /// Voxels along x and y, where a periodic axis wraps.
    len: [i64; 2],
    periodic: [bool; 2],
    stamps: Vec<AtomicU32>,
}

impl Stamps {
    /// An empty grid (no cell ever changed) for a box of `dims`.
    pub fn new(dims: Dims, rule: &Sleeping) -> Stamps {
        let cell = rule.cell as i64;
        let cells = [dims.nx, dims.ny, dims.nz].map(|n| (n as u64).div_ceil(cell as u64) as i64);
        let count = (cells[0] * cells[1] * cells[2]) as usize;
        Stamps {
            after: rule.after,
            cell,
            shift: (cell as u64)
                .is_power_of_two()
                .then(|| cell.trailing_zeros()),
            cells,
            len: [dims.nx as i64, dims.ny as i64],
            periodic: [dims.periodic_x, dims.periodic_y],
            stamps: (0..count).map(|_| AtomicU32::new(0)).collect(),
        }
    }

    /// The cell side in voxels.
    pub fn cell(&self) -> u32 {
        self.cell as u32
    }

    /// Cells per axis.
    pub fn cells(&self) -> [u32; 3] {
        self.cells.map(|c| c as u32)
    }

    /// The stamps, x fastest, then y, then z.
    pub fn values(&self) -> Vec<u32> {
        self.stamps
            .iter()
            .map(|s| s.load(Ordering::Relaxed))
            .collect()
    }

    /// Replaces the stamps with `values` (from a checkpoint); false if the
    /// count does not match this grid's.
    pub fn restore(&mut self, values: &[u32]) -> bool {
        if values.len() != self.stamps.len() {
            return false;
        }
        for (s, &v) in self.stamps.iter_mut().zip(values) {
            *s.get_mut() = v;
        }
        true
    }

    /// The cell index ranges covering voxels `lo..hi` (exclusive) on each
    /// axis: wrapped on a periodic axis, clipped to the box on the others.
    #[inline]
    fn ranges(&self, lo: [i64; 3], hi: [i64; 3]) -> [(i64, i64); 3] {
        // Three calls, not `array::from_fn`, which was not inlined here.
        [
            self.range(0, lo[0], hi[0]),
            self.range(1, lo[1], hi[1]),
            self.range(2, lo[2], hi[2]),
        ]
    }

    /// [`Stamps::ranges`] on axis `a`.
    #[inline]
    fn range(&self, a: usize, lo: i64, hi: i64) -> (i64, i64) {
        let cell_of = |v: i64| match self.shift {
            Some(s) => v >> s,
            None => v.div_euclid(self.cell),
        };
        if a < 2 && self.periodic[a] {
            let (n, cells) = (self.len[a], self.cells[a]);
            if hi - lo >= n {
                return (0, cells - 1);
            }
            // Wrap the voxels, not the cells: where n is not a multiple of
            // the cell side, voxel n + v lies in v's cell, not in cell
            // (n + v) / side modulo the cell count.
            let (first, last) = if lo >= 0 && hi <= n {
                (lo, hi - 1)
            } else {
                (lo.rem_euclid(n), (hi - 1).rem_euclid(n))
            };
            let (c0, c1) = (cell_of(first), cell_of(last));
            if first <= last {
                (c0, c1)
            } else {
                // Across the seam: on to the last cell, then from cell 0
                // (`each_cell` wraps the index), at most every cell once.
                (c0, (c1 + cells).min(c0 + cells - 1))
            }
        } else {
            (cell_of(lo).max(0), cell_of(hi - 1).min(self.cells[a] - 1))
        }
    }

    /// Calls `f` with the index of every cell covering voxels `lo..hi`
    /// while it returns true; whether it always did. (Plain loops, and a
    /// wrap only on a periodic axis: the sleepers' test runs for every
    /// particle of every step.)
    #[inline]
    fn each_cell(&self, lo: [i64; 3], hi: [i64; 3], mut f: impl FnMut(usize) -> bool) -> bool {
        let [(x0, x1), (y0, y1), (z0, z1)] = self.ranges(lo, hi);
        let [cx, cy, _] = self.cells;
        let [px, py] = self.periodic;
        for z in z0..=z1 {
            for y in y0..=y1 {
                let y = if py { y.rem_euclid(cy) } else { y };
                let row = (z * cy + y) * cx;
                for x in x0..=x1 {
                    let x = if px { x.rem_euclid(cx) } else { x };
                    if !f((row + x) as usize) {
                        return false;
                    }
                }
            }
        }
        true
    }

    /// Records that voxels inside `lo..hi` changed at `step`.
    #[inline]
    pub fn mark(&self, lo: [i64; 3], hi: [i64; 3], step: u64) {
        let value = stamp_of(step);
        self.each_cell(lo, hi, |i| {
            self.stamps[i].store(value, Ordering::Relaxed);
            true
        });
    }

    /// Records the voxels of `p` (at its anchor) as changed at `step`.
    #[inline]
    pub fn mark_particle(&self, p: &Particle, catalog: &Catalog, step: u64) {
        let (lo, hi) = bounds(p, catalog);
        self.mark(lo, hi, step);
    }

    /// Whether `p` sleeps at `step`: no cell its reach overlaps changed in
    /// the last `after` steps.
    #[inline]
    pub fn asleep(&self, p: &Particle, catalog: &Catalog, step: u64) -> bool {
        if step < self.after || step >= u32::MAX as u64 {
            return false;
        }
        let (lo, hi) = bounds(p, catalog);
        let limit = (step - self.after + 1) as u32;
        // Most particles of a bed that is still filling are awake: the
        // first cell that changed says so.
        self.each_cell(lo.map(|v| v - 1), hi.map(|v| v + 1), |i| {
            self.stamps[i].load(Ordering::Relaxed) < limit
        })
    }

    /// Marks in `skip` the particles that sleep at `step` (on the threads of
    /// `team`, if given); returns how many.
    pub fn mark_sleepers(
        &self,
        particles: &[Particle],
        catalog: &Catalog,
        step: u64,
        skip: &mut [bool],
        team: Option<&Team>,
    ) -> u64 {
        const CHUNK: usize = 4096;
        let mark = |(ps, flags): (&[Particle], &mut [bool])| {
            let mut n = 0;
            for (p, f) in ps.iter().zip(flags.iter_mut()) {
                *f = self.asleep(p, catalog, step);
                n += *f as u64;
            }
            n
        };
        let chunks = particles.chunks(CHUNK).zip(skip.chunks_mut(CHUNK));
        match team {
            Some(team) => {
                let total = AtomicU64::new(0);
                team.each(chunks.collect(), |chunk| {
                    total.fetch_add(mark(chunk), Ordering::Relaxed);
                });
                total.into_inner()
            }
            None => chunks.map(mark).sum(),
        }
    }
}

/// The stamp a change at `step` leaves (saturating far beyond any run).
#[inline]
fn stamp_of(step: u64) -> u32 {
    (step + 1).min(u32::MAX as u64) as u32
}

/// The voxel bounds `lo..hi` of `p`'s current sprite.
#[inline]
fn bounds(p: &Particle, catalog: &Catalog) -> ([i64; 3], [i64; 3]) {
    let segs = &catalog.get(p.species, p.orient).full;
    let o = [p.pos[0] as i64, p.pos[1] as i64, p.pos[2] as i64];
    let (lo, hi) = (segs.lo, segs.hi);
    (
        [o[0] + lo[0], o[1] + lo[1], o[2] + lo[2]],
        [o[0] + hi[0], o[1] + hi[1], o[2] + hi[2]],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(periodic: bool) -> Stamps {
        let dims = Dims::new(64, 48, 40, periodic, periodic);
        Stamps::new(
            dims,
            &Sleeping {
                after: 10,
                cell: 16,
            },
        )
    }

    #[test]
    fn a_change_wakes_only_the_cells_it_touches() {
        let s = grid(false);
        assert_eq!(s.cells(), [4, 3, 3]);
        s.mark([17, 0, 0], [20, 3, 3], 5);
        let v = s.values();
        assert_eq!(v.iter().filter(|&&x| x != 0).count(), 1);
        assert_eq!(v[1], 6);
        // A box straddling cells touches each of them once.
        s.mark([15, 15, 15], [17, 17, 17], 7);
        assert_eq!(s.values().iter().filter(|&&x| x == 8).count(), 8);
    }

    #[test]
    fn every_cell_side_finds_the_cells_of_each_voxel() {
        // A power of two takes a shift, any other side a division.
        for (cell, periodic) in [(16, true), (12, true), (16, false), (12, false)] {
            let dims = Dims::new(64, 48, 40, periodic, periodic);
            let s = Stamps::new(dims, &Sleeping { after: 1, cell });
            let (lo, hi) = ([-2, 13, 25], [30, 14, 37]);
            s.mark(lo, hi, 0);
            let [cx, cy, cz] = s.cells().map(|c| c as i64);
            let c = cell as i64;
            let mut expected = vec![0u32; (cx * cy * cz) as usize];
            for z in lo[2]..hi[2] {
                for y in lo[1]..hi[1] {
                    for x in lo[0]..hi[0] {
                        let (x, y) = if periodic {
                            (x.rem_euclid(64), y.rem_euclid(48))
                        } else if x < 0 {
                            continue;
                        } else {
                            (x, y)
                        };
                        expected[((z / c * cy + y / c) * cx + x / c) as usize] = 1;
                    }
                }
            }
            assert_eq!(s.values(), expected, "cell {cell}, periodic {periodic}");
        }
    }

    #[test]
    fn periodic_axes_wrap_and_walls_clip() {
        let s = grid(true);
        s.mark([-2, 0, 0], [1, 1, 1], 0);
        let v = s.values();
        assert_eq!((v[0], v[3]), (1, 1), "x wraps to the last cell");
        let w = grid(false);
        w.mark([-2, 0, -5], [1, 1, 1], 0);
        let v = w.values();
        assert_eq!((v[0], v[3]), (1, 0), "a wall clips");
        // A side that does not divide the box: a voxel past the seam lies
        // in the cell of its wrapped position (64 = 5 x 12 + 4).
        let odd = Stamps::new(
            Dims::new(64, 48, 40, true, true),
            &Sleeping {
                after: 10,
                cell: 12,
            },
        );
        odd.mark([62, 0, 0], [67, 1, 1], 0);
        let v = odd.values();
        assert_eq!(
            &v[..6],
            &[1, 0, 0, 0, 0, 1],
            "x 62..67 is voxels 62, 63, 0, 1, 2"
        );
        odd.mark([-3, 13, 0], [-1, 14, 1], 5);
        let v = odd.values();
        assert_eq!((v[6 + 5], v[6 + 4]), (6, 0), "x -3..-1 is voxels 61, 62");
        // Wider than the box: every cell once, no index out of range.
        s.mark([-100, -100, 0], [200, 200, 1], 3);
        assert_eq!(s.values()[..12].iter().filter(|&&x| x == 4).count(), 12);
    }
}
