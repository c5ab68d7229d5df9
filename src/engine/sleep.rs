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
//! Rattlers (`rattle = R > 0`): each particle has a home, the anchor and
//! orientation where its last real move ended (where it entered, to start
//! with). An accepted move that ends within `R` voxels of home's anchor on
//! every axis, not below it, turned or not, is a rattle: it stamps
//! nothing. Any other accepted move is real: it stamps the cells of home,
//! of where it started and of where it ended, and makes the new place
//! home. Only a particle at home's anchor (in any orientation) may sleep,
//! so a bed whose particles move up by the rebound and fall back sleeps,
//! each pinned where it is, until a real move near it wakes it. With
//! `R = 0` no accepted move is a rattle (every move changes x and y),
//! every particle is always at home, and the rule is the plain one above:
//! no homes are kept.
//!
//! Before the scan of its cells, cheap tests say a particle is awake: away
//! from home; its own last stamping move is recent (its place's cells bear
//! that stamp); the cell that found it awake at its last scan, unless it
//! moved since, is still recent. The last two are exact shortcuts, not
//! saved with a checkpoint.
//!
//! Determinism: who sleeps is decided for all particles before the sweep,
//! reading stamps and homes only; the sweep then writes stamps, and every
//! write of step `s` stores the same value, so the grid after a step is the
//! same whichever thread wrote first; a particle's home is written only by
//! its own trial. The stamps and the homes are part of a checkpoint.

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
    /// The rattle reach in voxels (0: no rattlers, no homes).
    rattle: i64,
    /// Per particle id, two words: its home's x and y, then z and
    /// orientation ([`pack`]); empty without rattlers.
    homes: Vec<AtomicU64>,
    /// Per particle id, the stamp its own last stamping move (or its
    /// entry) left, 0 if unknown: a particle whose stamp is recent is awake
    /// without the scan of its cells, since its place's cells bear that
    /// stamp or a later one. A shortcut, never a different answer, so not
    /// saved: after a resume the scan decides until each moves again.
    last: Vec<AtomicU32>,
    /// Per particle id, the cell whose stamp found it awake at its last
    /// scan ([`NO_CELL`]: none, or it moved since): still in its reach, and
    /// in a rattling bed mostly still recent, it is tested first. Cleared
    /// by the particle's every accepted move; a shortcut, not saved.
    wake: Vec<AtomicU32>,
}

/// No cell remembered in [`Stamps::wake`].
const NO_CELL: u32 = u32::MAX;

/// A particle's home: anchor and orientation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Home {
    pub pos: [i32; 3],
    pub orient: u32,
}

impl Home {
    /// Where `p` is now.
    #[inline]
    pub fn of(p: &Particle) -> Home {
        Home {
            pos: p.pos,
            orient: p.orient,
        }
    }
}

/// The two words of a home.
#[inline]
fn pack(h: Home) -> [u64; 2] {
    [
        h.pos[0] as u32 as u64 | (h.pos[1] as u32 as u64) << 32,
        h.pos[2] as u32 as u64 | (h.orient as u64) << 32,
    ]
}

/// The home of two words.
#[inline]
fn unpack(w: [u64; 2]) -> Home {
    Home {
        pos: [
            w[0] as u32 as i32,
            (w[0] >> 32) as u32 as i32,
            w[1] as u32 as i32,
        ],
        orient: (w[1] >> 32) as u32,
    }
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
            rattle: rule.rattle as i64,
            homes: Vec::new(),
            last: Vec::new(),
            wake: Vec::new(),
        }
    }

    /// The rattle reach in voxels (0: no rattlers).
    pub fn rattle(&self) -> u32 {
        self.rattle as u32
    }

    /// Records the entry of `p` at `step`: its voxels changed, and (with
    /// rattlers) its entry place is its home. Ids enter in order.
    pub fn enter(&mut self, p: &Particle, catalog: &Catalog, step: u64) {
        self.mark_particle(p, catalog, step);
        let id = p.id as usize;
        if self.last.len() <= id {
            self.last.resize_with(id + 1, || AtomicU32::new(0));
            self.wake.resize_with(id + 1, || AtomicU32::new(NO_CELL));
        }
        self.set_last(p.id, step);
        if self.rattle > 0 {
            let at = p.id as usize * 2;
            if self.homes.len() < at + 2 {
                self.homes.resize_with(at + 2, || AtomicU64::new(0));
            }
            self.set_home(p.id, Home::of(p));
        }
    }

    /// The home of particle `id` (`None` without rattlers, or for an id
    /// that never entered).
    #[inline]
    pub fn home(&self, id: u32) -> Option<Home> {
        let at = id as usize * 2;
        let w = self.homes.get(at..at + 2)?;
        Some(unpack([
            w[0].load(Ordering::Relaxed),
            w[1].load(Ordering::Relaxed),
        ]))
    }

    /// Records that `id`'s own move stamped its cells at `step` (only its
    /// own trial calls this).
    #[inline]
    fn set_last(&self, id: u32, step: u64) {
        if let Some(w) = self.last.get(id as usize) {
            w.store(stamp_of(step), Ordering::Relaxed);
        }
    }

    /// Makes `h` the home of `id` (only its own trial calls this).
    #[inline]
    fn set_home(&self, id: u32, h: Home) {
        let at = id as usize * 2;
        if let Some(w) = self.homes.get(at..at + 2) {
            let [a, b] = pack(h);
            w[0].store(a, Ordering::Relaxed);
            w[1].store(b, Ordering::Relaxed);
        }
    }

    /// The homes of ids `0..n`, for a checkpoint; empty without rattlers.
    pub fn homes(&self) -> Vec<Home> {
        (0..self.homes.len() as u32 / 2)
            .filter_map(|id| self.home(id))
            .collect()
    }

    /// Replaces the homes with `homes` (from a checkpoint, by id); false
    /// unless this grid keeps homes and there is one for each of the
    /// `particles` ids.
    pub fn restore_homes(&mut self, homes: &[Home], particles: usize) -> bool {
        if self.rattle == 0 || homes.len() != particles {
            return false;
        }
        self.homes = homes
            .iter()
            .flat_map(|&h| pack(h).map(AtomicU64::new))
            .collect();
        true
    }

    /// Whether the move of a particle from home `h` to `p` is a rattle:
    /// within the rattle reach of home's anchor on every axis (the shorter
    /// way round a periodic axis), not below it, in any orientation (with
    /// home's orientation alone, turning particles hardly sleep:
    /// runs/deep/sleeping.md).
    #[inline]
    fn is_rattle(&self, h: Home, p: &Particle) -> bool {
        let r = self.rattle;
        let near = |a: usize| {
            let d = (p.pos[a] as i64 - h.pos[a] as i64).abs();
            d <= r || (self.periodic[a] && self.len[a] - d <= r)
        };
        let up = p.pos[2] as i64 - h.pos[2] as i64;
        (0..=r).contains(&up) && near(0) && near(1)
    }

    /// Records the accepted move of a particle from `before` to `after` at
    /// `step`: both places stamped; with rattlers, nothing for a rattle,
    /// and for a real move home's cells too and the new place made home.
    #[inline]
    pub fn moved(&self, before: &Particle, after: &Particle, catalog: &Catalog, step: u64) {
        // Its reach changed: the remembered cell may lie outside it now.
        if let Some(w) = self.wake.get(after.id as usize) {
            w.store(NO_CELL, Ordering::Relaxed);
        }
        if self.rattle > 0
            && let Some(h) = self.home(after.id)
        {
            if self.is_rattle(h, after) {
                return;
            }
            self.set_home(after.id, Home::of(after));
            if h != Home::of(before) {
                let home = Particle {
                    pos: h.pos,
                    orient: h.orient,
                    ..*after
                };
                self.mark_particle(&home, catalog, step);
            }
        }
        self.mark_particle(before, catalog, step);
        self.mark_particle(after, catalog, step);
        self.set_last(after.id, step);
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

    /// Whether `p` sleeps at `step`: it is at home's anchor (always,
    /// without rattlers) and no cell its reach overlaps changed in the last `after`
    /// steps.
    #[inline]
    pub fn asleep(&self, p: &Particle, catalog: &Catalog, step: u64) -> bool {
        if step < self.after || step >= u32::MAX as u64 {
            return false;
        }
        // Two words by id before the scan of 8 to 27 cells: a rattler away
        // from home is awake.
        if self.rattle > 0 && self.home(p.id).map(|h| h.pos) != Some(p.pos) {
            return false;
        }
        let limit = (step - self.after + 1) as u32;
        // One word by id before the scan: a particle that moved (for real)
        // within `after` steps stamped the cells of where it is now.
        if self
            .last
            .get(p.id as usize)
            .is_some_and(|w| w.load(Ordering::Relaxed) >= limit)
        {
            return false;
        }
        // The cell that found it awake last time, if it has not moved.
        let wake = self.wake.get(p.id as usize);
        if let Some(w) = wake
            && let Some(c) = self.stamps.get(w.load(Ordering::Relaxed) as usize)
            && c.load(Ordering::Relaxed) >= limit
        {
            return false;
        }
        self.scan(p, catalog, limit, wake)
    }

    /// The scan of [`Stamps::asleep`]: whether every cell of `p`'s reach
    /// has a stamp below `limit`; the first that does not is remembered in
    /// `wake`.
    #[inline(never)]
    fn scan(&self, p: &Particle, catalog: &Catalog, limit: u32, wake: Option<&AtomicU32>) -> bool {
        let (lo, hi) = bounds(p, catalog);
        // Most particles of a bed that is still filling are awake: the
        // first cell that changed says so.
        self.each_cell(lo.map(|v| v - 1), hi.map(|v| v + 1), |i| {
            let quiet = self.stamps[i].load(Ordering::Relaxed) < limit;
            if !quiet && let Some(w) = wake {
                w.store(i as u32, Ordering::Relaxed);
            }
            quiet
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
                rattle: 0,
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
            let s = Stamps::new(
                dims,
                &Sleeping {
                    after: 1,
                    cell,
                    rattle: 0,
                },
            );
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
                rattle: 0,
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

    #[test]
    fn rattles_stamp_nothing_and_real_moves_stamp_home_and_move_it() {
        let text = "[box]\nnx = 64\nny = 48\nnz = 40\nx = \"periodic\"\ny = \"wall\"\n\
                    [[species]]\nshape = \"sphere\"\ndiameter = 5\ncount = 2\n";
        let setup = crate::scene::Setup::parse(text).unwrap();
        let catalog = Catalog::new(&setup, 1 << 20);
        let rule = Sleeping {
            after: 3,
            cell: 8,
            rattle: 1,
        };
        let mut s = Stamps::new(setup.dims(), &rule);
        let at = |pos: [i32; 3]| Particle {
            id: 1,
            species: 0,
            orient: 0,
            pos,
        };
        let home = at([20, 20, 20]);
        s.enter(
            &Particle {
                id: 0,
                ..at([0, 0, 0])
            },
            &catalog,
            0,
        );
        s.enter(&home, &catalog, 0);
        assert_eq!(s.home(1), Some(Home::of(&home)));
        let stamped = |s: &Stamps| s.values().iter().filter(|&&v| v == 5).count();
        // Up and aside by one, and back: rattles, nothing stamped.
        for (from, to) in [([20, 20, 20], [21, 19, 21]), ([21, 19, 21], [20, 20, 20])] {
            s.moved(&at(from), &at(to), &catalog, 4);
            assert_eq!(stamped(&s), 0);
            assert_eq!(s.home(1), Some(Home::of(&home)));
        }
        // At home and quiet for `after` steps: asleep; away: awake.
        assert!(s.asleep(&home, &catalog, 4));
        assert!(!s.asleep(&at([21, 21, 21]), &catalog, 4));
        // Below home, or beyond the reach, or turned: real.
        assert!(!s.is_rattle(Home::of(&home), &at([21, 21, 19])));
        assert!(!s.is_rattle(Home::of(&home), &at([22, 21, 20])));
        // A turn in place is a rattle, and the turned particle is at home.
        let turned = Particle { orient: 7, ..home };
        assert!(s.is_rattle(Home::of(&home), &turned));
        assert!(s.asleep(&turned, &catalog, 4));
        // Round the periodic x axis the shorter way: 63 is one from 0.
        let h0 = Home::of(&at([0, 20, 20]));
        assert!(s.is_rattle(h0, &at([63, 21, 20])));
        assert!(!s.is_rattle(
            Home {
                pos: [0, 47, 20],
                orient: 0
            },
            &at([0, 0, 20])
        ));
        // A real move from a rattle's place stamps home, where it was and
        // where it went, and makes the new place home.
        let expected = {
            let t = Stamps::new(setup.dims(), &rule);
            for p in [home, at([21, 21, 21]), at([22, 22, 20])] {
                t.mark_particle(&p, &catalog, 4);
            }
            t.values()
        };
        s.moved(&at([21, 21, 21]), &at([22, 22, 20]), &catalog, 4);
        assert_eq!(s.home(1), Some(Home::of(&at([22, 22, 20]))));
        let got: Vec<bool> = s.values().iter().map(|&v| v == 5).collect();
        assert_eq!(got, expected.iter().map(|&v| v == 5).collect::<Vec<_>>());
        assert!(!s.asleep(&at([22, 22, 20]), &catalog, 5));
        // The homes go to a checkpoint and back.
        let saved = s.homes();
        assert_eq!(saved.len(), 2);
        let mut back = Stamps::new(setup.dims(), &rule);
        assert!(!back.restore_homes(&saved[..1], 2));
        assert!(back.restore_homes(&saved, 2));
        assert_eq!(back.homes(), saved);
        // Restored, without the last stamps of each particle's own moves
        // (a shortcut, not saved), the same particles sleep.
        assert!(back.restore(&s.values()));
        for step in 3..12 {
            for p in [at([22, 22, 20]), at([22, 22, 21]), home] {
                let q = Particle { id: 0, ..p };
                for p in [p, q] {
                    assert_eq!(
                        back.asleep(&p, &catalog, step),
                        s.asleep(&p, &catalog, step)
                    );
                }
            }
        }
        // Without rattlers no homes are kept, and every move stamps.
        let mut plain = Stamps::new(setup.dims(), &Sleeping { rattle: 0, ..rule });
        plain.enter(&home, &catalog, 0);
        assert_eq!((plain.home(1), plain.homes().len()), (None, 0));
        assert!(!plain.restore_homes(&saved, 2));
        plain.moved(&home, &at([21, 19, 21]), &catalog, 4);
        assert!(stamped(&plain) > 0);
    }
}
