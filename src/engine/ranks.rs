//! The time step of one rank of a distributed run (`src/distributed/`), on
//! the engine's own decomposition and kernel, to the same bits as one
//! process.
//!
//! Every rank keeps the whole particle table, sorted alike, but holds only
//! a window of the box: some layers ([`Grid::window`]), and of them all
//! rows or some ([`Block`]; the words of the other rows are never read
//! and stay untouched, so they take no memory). A step is the engine's
//! step: insertion, the sort, the step's decomposition into phases of jobs
//! (slabs, or slabs x strips: [`super::cells::decompose`], the same on every rank
//! since the table is, gathered as [`Engine::decompose_step`] gathers it
//! for one process), then the serial remainder as one job of the whole box.
//! A job's movers (its particles, in the kernel's visiting order) are cut
//! into runs that each fit one rank's window in z and y; a run is swept by
//! [`sweep_slab`] on a view of only the layers its movers reach and the
//! job's rows, the job's other particles marked done for the call, which
//! gives the moves of the whole job's sweep in the same order (a particle
//! moves in a view exactly when its reach lies inside it, and the movers'
//! reaches span the view). Runs of different jobs of a phase touch
//! disjoint cells, so a rank's runs of a round share its window as atomic
//! words; the runs of one job follow each other in rounds. After each
//! round every rank's changed records go to all ([`Exchange::gather_all`])
//! and each rank erases and redraws them clipped to its window, so windows
//! stay exact without shipping layers. The top rank inserts and broadcasts
//! what it placed, or, when the ranks are cut in y, each insertion attempt
//! is tested by the rank that holds it and the first free one is agreed by
//! all; the stop rule reads the replicated table.

use super::cells::Job;
use super::kernel::{SweepContext, sweep_slab};
pub use super::rank_runs::{Block, PhaseCensus};
use super::rank_runs::{RankLayers, Rows, Run, census_of, cut_runs, holder, reach_rows};
use super::slabs::{self, reach};
use super::team::Team;
use super::visit::visit_order;
use super::{Engine, MoveCounts, entry_xy};
use crate::error::Result;
use crate::grid::{Grid, GridView, Seg, SegList};
use crate::particle::Particle;
use crate::rng::{INSERTION_STREAM, stream};
use std::borrow::Cow;

/// What a rank's step needs of the others: collective calls, made by every
/// rank in the same order.
pub trait Exchange {
    /// This rank's number, from 0.
    fn rank(&self) -> usize;
    /// The block each rank holds, by rank.
    fn windows(&self) -> &[Block];
    /// The block each rank owns, by rank: they tile the box, each inside
    /// its window.
    fn owned(&self) -> &[Block];
    /// Every rank's `mine`, by rank.
    fn gather_all(&mut self, mine: &[u8]) -> Vec<Vec<u8>>;
    /// Rank `root`'s `bytes`, on every rank.
    fn broadcast(&mut self, root: usize, bytes: &mut Vec<u8>);
}

/// Bytes of one changed record: its position in the gathered table and
/// the particle.
pub const RECORD_BYTES: usize = 4 + 4 + 2 + 4 + 12;

/// Bytes of a round's counts before its records.
const COUNTS_BYTES: usize = 16;

/// A run this rank sweeps in a round: a view of its layers and its job's
/// rows, its job's range of the gathered table (from position `start`),
/// where only its movers are not yet `done`.
struct RunWork<'a> {
    view: GridView<'a>,
    particles: &'a mut [Particle],
    done: Vec<bool>,
    start: usize,
    run: &'a Run,
}

/// What a run did: its counts and its changed records (table position,
/// new record).
type Swept = (MoveCounts, Vec<(usize, Particle)>);

impl Engine {
    /// Layers of halo a rank's window needs on each side of the layers it
    /// owns: the largest reach in z of any species, so that every move, and
    /// every insertion at the top, lies inside one rank's window.
    pub(crate) fn halo_layers(&self) -> u32 {
        slabs::min_thickness(&self.catalog) / 2
    }

    /// Gives `crc` as the next [`Engine::box_crc`], unread: the ranks'
    /// sums of their owned layers, combined (`distributed/sums.rs`).
    pub(crate) fn know_box_crc(&mut self, crc: u32) {
        self.known_box_crc = Some(crc);
    }

    /// Rows of halo a window cut in y needs on each side of the rows it
    /// owns: the largest reach in y of any species.
    pub(crate) fn halo_rows(&self) -> u32 {
        super::cells::min_width(&self.catalog) / 2
    }

    /// The middle row and layer of each particle's reach, in table order:
    /// where the work of the rank layout lies (`distributed/layout.rs`).
    pub(crate) fn reach_centres(&self) -> Vec<(u32, u32)> {
        let dims = self.grid.dims();
        let rows = Rows {
            ny: dims.ny as i64,
            periodic: dims.periodic_y,
        };
        self.particles
            .iter()
            .map(|p| {
                let (lo, hi) = reach(p, &self.catalog, dims.nz);
                let (yl, yh) = reach_rows(p, &self.catalog, rows);
                (rows.wrap((yl + yh) / 2) as u32, (lo + hi) / 2)
            })
            .collect()
    }

    /// The slabs and strips of grid A of the decomposition of this table
    /// as it is (`engine/cells.rs`), with their least thickness and width.
    pub(crate) fn room_now(&self) -> super::Room {
        let (d, _) = self.decomposition_now();
        super::Room {
            slabs: d.slabs,
            strips: d.strips,
            thickness: slabs::min_thickness(&self.catalog),
            width: super::cells::min_width(&self.catalog),
        }
    }

    /// The decomposition the next step would take ([`Engine::decompose_step`])
    /// and the table in its order, from a sorted copy of the table: the
    /// engine is not changed.
    fn decomposition_now(&self) -> (super::cells::Decomposition, Vec<Particle>) {
        let mut sorted = self.particles.clone();
        sorted.sort_by(Particle::sweep_order);
        let skip = vec![false; sorted.len()];
        let d = super::cells::decompose(
            &sorted,
            &skip,
            &self.catalog,
            self.grid.dims(),
            self.slab_limit,
            &mut Default::default(),
            None,
        );
        let table = d.order.iter().map(|&i| sorted[i as usize]).collect();
        (d, table)
    }

    /// The cap on slabs per phase (`None`: chosen from the state).
    pub(crate) fn slab_limit(&self) -> Option<usize> {
        self.slab_limit
    }

    /// The step limit and whether the settled rule is off.
    pub(crate) fn limits(&self) -> (u64, bool) {
        (self.max_steps, self.ignore_settled)
    }

    /// Sets what [`Engine::limits`] gives, leaving the stop as it is.
    pub(crate) fn set_limits(&mut self, max_steps: u64, ignore_settled: bool) {
        (self.max_steps, self.ignore_settled) = (max_steps, ignore_settled);
    }

    /// Puts the window `grid` (of the same box) in place of the engine's.
    pub(crate) fn set_window(&mut self, grid: Grid) {
        debug_assert_eq!(grid.dims(), self.grid.dims());
        self.grid = grid;
    }

    /// The same run, at the same step, over `grid` (the whole box, holding
    /// exactly what the ranks' windows hold): for checkpoints and results.
    pub(crate) fn with_grid(&self, grid: Grid) -> Result<Engine> {
        let mut e = Engine::resume(
            self.setup.clone(),
            grid,
            self.particles.clone(),
            self.state(),
        )?;
        e.max_steps = self.max_steps;
        e.ignore_settled = self.ignore_settled;
        e.stop = self.stop;
        e.last_creep = self.last_creep;
        e.slab_limit = self.slab_limit;
        e.timing = self.timing;
        // The table in this engine's order, as the sweep left it.
        e.particles.clone_from(&self.particles);
        Ok(e)
    }

    /// One time step of this rank, with the others through `net`: the
    /// same box, within this rank's window, and the same table as
    /// [`Engine::step_once`] on one process.
    pub(crate) fn step_on_ranks(&mut self, net: &mut dyn Exchange) {
        if self.stop.is_some() {
            return;
        }
        let start = std::time::Instant::now();
        let team = self.team.take();
        if self.step.is_multiple_of(self.setup.scene().insertion.every) && self.waiting() > 0 {
            self.insert_on_ranks(net);
        }
        self.sorter.sort(&mut self.particles, team.as_ref());
        self.sweep_on_ranks(team.as_ref(), net);
        self.team = team;
        self.step += 1;
        self.catalog.enforce_budget();
        self.update_stop();
        self.timing.total += start.elapsed().as_secs_f64();
    }

    /// The top rank inserts (its window holds the top layers) and the
    /// others take its new particles and draw them clipped to their
    /// windows; when no rank holds every row of the top layers, the ranks
    /// insert together ([`Engine::insert_together`]).
    fn insert_on_ranks(&mut self, net: &mut dyn Exchange) {
        let top = net.windows().len() - 1;
        let ny = self.grid.dims().ny as i64;
        let w = net.windows()[top].y;
        if w.1 - w.0 < ny {
            self.insert_together(net);
            return;
        }
        let first = self.particles.len();
        let mut bytes = Vec::new();
        if net.rank() == top {
            self.insert();
            bytes.extend(self.failed_events.to_le_bytes());
            for (i, p) in self.particles[first..].iter().enumerate() {
                put_record(&mut bytes, first + i, p);
            }
        }
        net.broadcast(top, &mut bytes);
        if net.rank() == top {
            return;
        }
        self.failed_events = u64::from_le_bytes(bytes[..8].try_into().expect("8 bytes"));
        let rows = net.windows()[net.rank()].y;
        let mut view = self.grid.view();
        for rec in bytes[8..].chunks_exact(RECORD_BYTES) {
            let (_, p) = get_record(rec);
            draw_clipped(
                &mut view,
                rows,
                &self.catalog.get(p.species, p.orient).full,
                &p,
            );
            self.particles.push(p);
        }
    }

    /// [`Engine::insert`] by ranks that each hold some rows of the top
    /// layers: every rank draws the same attempts, tests those whose
    /// voxels it is the one to sweep ([`holder`]) up to its first free
    /// one, and the first free attempt of all (a gather of every rank's
    /// first) is where the particle goes, as in one process.
    fn insert_together(&mut self, net: &mut dyn Exchange) {
        let (windows, owned) = (net.windows().to_vec(), net.owned().to_vec());
        let me = net.rank();
        let dims = self.grid.dims();
        let rows = Rows {
            ny: dims.ny as i64,
            periodic: dims.periodic_y,
        };
        let attempts = self.setup.scene().insertion.attempts;
        let mut rng = stream(self.rule.seed, INSERTION_STREAM, self.step);
        let mut placed = 0;
        for _ in 0..self.setup.scene().insertion.per_event {
            let Some((species, id, orient)) = self.next_entrant() else {
                break;
            };
            let sprite = self.catalog.get(species, orient);
            let (sx, sy, z) = self.entry_spans(sprite);
            let (lo, hi) = (sprite.full.lo, sprite.full.hi);
            let layers = (
                (z + lo[2]).max(0) as u32,
                (z + hi[2]).min(dims.nz as i64) as u32,
            );
            let before = rng.clone();
            let mut view = self.grid.view();
            let mut mine = u32::MAX;
            for k in 0..attempts {
                let (x, y) = entry_xy(&mut rng, sx, sy);
                let judge = holder(&windows, &owned, layers, (y + lo[1], y + hi[1]), rows);
                if judge == me && !view.hits(&sprite.full, [x, y, z]) {
                    mine = k;
                    break;
                }
            }
            let all = net.gather_all(&mine.to_le_bytes());
            let first = all
                .iter()
                .map(|m| u32::from_le_bytes(m[..4].try_into().expect("4 bytes")))
                .min()
                .unwrap_or(u32::MAX);
            if first == u32::MAX {
                break;
            }
            // The attempts again, to the agreed one.
            rng = before;
            let mut origin = [0; 3];
            for _ in 0..=first {
                let (x, y) = entry_xy(&mut rng, sx, sy);
                origin = [x, y, z];
            }
            let p = Particle {
                id,
                species,
                orient,
                pos: origin.map(|v| v as i32),
            };
            let mut view = self.grid.view();
            draw_clipped(&mut view, windows[me].y, &sprite.full, &p);
            self.particles.push(p);
            placed += 1;
        }
        self.failed_events = if placed == 0 {
            self.failed_events + 1
        } else {
            0
        };
    }

    /// [`Engine::sweep`] across the ranks: the same decomposition, its
    /// phases one after the other, then the remainder.
    fn sweep_on_ranks(&mut self, team: Option<&Team>, net: &mut dyn Exchange) {
        debug_assert!(self.stamps.is_none(), "a distributed run refuses sleeping");
        let dims = self.grid.dims();
        let mut b = std::mem::take(&mut self.step_buffers);
        let d = self.decompose_step(team, &mut b);
        let (windows, owned) = (net.windows().to_vec(), net.owned().to_vec());
        // The serial remainder is one job of the whole box.
        let remainder = [Job {
            z: 0..dims.nz,
            y: 0..dims.ny,
            particles: d.remainder.clone(),
            halves: (0..0, 0..0),
        }];
        let phases = d.phases.iter().map(|p| &p.jobs[..]);
        let parallel = d.phases.iter().any(|p| p.jobs.len() > 1);
        for (k, jobs) in phases.chain([&remainder[..]]).enumerate() {
            let start = std::time::Instant::now();
            let mut counts =
                self.phase_on_ranks(team, net, jobs, (&windows, &owned), &mut b.gathered);
            // As in one process: a phase of one job, and the remainder,
            // count as serial.
            if jobs.len() < 2 {
                counts.serial = counts.trials;
            }
            if parallel && k < d.phases.len() {
                self.timing.parallel += start.elapsed().as_secs_f64();
            }
            self.moves += counts;
        }
        self.available.record(&d, parallel);
        self.scatter(&d, &b);
        self.step_buffers = b;
    }

    /// One phase's `jobs` (over `table`, the table in the decomposition's
    /// order): each job's movers cut into runs, swept round by round.
    fn phase_on_ranks(
        &mut self,
        team: Option<&Team>,
        net: &mut dyn Exchange,
        jobs: &[Job],
        (windows, owned): RankLayers,
        table: &mut [Particle],
    ) -> MoveCounts {
        let runs = self.runs_of(jobs, (windows, owned), table);
        let rounds = runs.iter().map(Vec::len).max().unwrap_or(0);
        let mut total = MoveCounts::default();
        for t in 0..rounds {
            total += self.round_on_ranks(team, net, jobs, &runs, t, table);
        }
        total
    }

    /// Each of `jobs`' movers (over `table`) cut into runs, job by job.
    fn runs_of(&self, jobs: &[Job], layers: RankLayers, table: &[Particle]) -> Vec<Vec<Run>> {
        let dims = self.grid.dims();
        let rows = Rows {
            ny: dims.ny as i64,
            periodic: dims.periodic_y,
        };
        jobs.iter()
            .map(|job| {
                let ps = &table[job.particles.clone()];
                let order = visit_order(ps, &vec![false; ps.len()]);
                let movers = order.iter().map(|&i| {
                    let at = job.particles.start + i as usize;
                    let p = &table[at];
                    let layers = reach(p, &self.catalog, dims.nz);
                    (at, layers, reach_rows(p, &self.catalog, rows))
                });
                cut_runs(movers, layers, rows)
            })
            .collect()
    }

    /// How the next step's jobs would fall to the ranks of each of
    /// `layouts` (the blocks the ranks hold and own, as a layout of
    /// `distributed/layout.rs` gives them): per phase of its decomposition,
    /// then the serial remainder, the runs and trial moves each rank would
    /// sweep, the rounds and the moves on the critical path. A count, for
    /// choosing a layout and for reports (`benches/mpi_layout.rs`), on a
    /// sorted copy of the table: the engine is not changed.
    pub fn rank_census(&self, layouts: &[(&[Block], &[Block])]) -> Vec<Vec<PhaseCensus>> {
        let (d, table) = self.decomposition_now();
        let dims = self.grid.dims();
        let remainder = [Job {
            z: 0..dims.nz,
            y: 0..dims.ny,
            particles: d.remainder.clone(),
            halves: (0..0, 0..0),
        }];
        let phases: Vec<&[Job]> = d
            .phases
            .iter()
            .map(|p| &p.jobs[..])
            .chain([&remainder[..]])
            .filter(|jobs| jobs.iter().any(|j| !j.particles.is_empty()))
            .collect();
        layouts
            .iter()
            .map(|&(windows, owned)| {
                phases
                    .iter()
                    .map(|jobs| {
                        census_of(&self.runs_of(jobs, (windows, owned), &table), windows.len())
                    })
                    .collect()
            })
            .collect()
    }

    /// Round `t` of a phase: this rank sweeps its runs (on its team when it
    /// has several), then every rank's changes go to all and are drawn.
    fn round_on_ranks(
        &mut self,
        team: Option<&Team>,
        net: &mut dyn Exchange,
        jobs: &[Job],
        runs: &[Vec<Run>],
        t: usize,
        table: &mut [Particle],
    ) -> MoveCounts {
        let me = net.rank();
        let dims = self.grid.dims();
        let (effects, rule) = (self.effects(), self.rule_at(self.step));
        let cx = SweepContext::of(&self.catalog, &self.stamps, &self.hints, rule, self.step);
        let base = self.grid.z0();
        // The runs of a round lie in disjoint cells of the window.
        let words = crate::raw::atomic_words(self.grid.words_mut());
        // This rank's runs, in job order and so in table order: each gets
        // its layers and rows of the window and its job's range of the
        // table.
        let mine = jobs
            .iter()
            .zip(runs)
            .filter_map(|(j, rs)| rs.get(t).filter(|r| r.rank == me).map(|r| (j, r)));
        let mut rest = &mut table[..];
        let mut at_row = 0;
        let mut work = Vec::new();
        for (job, run) in mine {
            let range = job.particles.clone();
            let (ps, after) =
                std::mem::take(&mut rest)[range.start - at_row..].split_at_mut(range.len());
            (rest, at_row) = (after, range.end);
            let mut done = vec![true; range.len()];
            for &i in &run.movers {
                done[i - range.start] = false;
            }
            work.push(RunWork {
                view: GridView::shared_from(
                    dims,
                    base,
                    (run.lo, run.hi),
                    (job.y.start, job.y.end),
                    words,
                ),
                particles: ps,
                done,
                start: range.start,
                run,
            });
        }
        let mut results: Vec<Swept> = (0..work.len()).map(|_| Default::default()).collect();
        let sweep = |(mut w, slot): (RunWork, &mut Swept)| {
            let ps = w.particles;
            let before: Vec<Particle> = w.run.movers.iter().map(|&i| ps[i - w.start]).collect();
            slot.0 = sweep_slab(effects, &mut w.view, ps, &mut w.done, cx);
            for (&i, b) in w.run.movers.iter().zip(&before) {
                if ps[i - w.start] != *b {
                    slot.1.push((i, ps[i - w.start]));
                }
            }
        };
        let items: Vec<_> = work.into_iter().zip(results.iter_mut()).collect();
        let start = std::time::Instant::now();
        match team {
            Some(team) if items.len() > 1 => team.each(items, sweep),
            _ => items.into_iter().for_each(sweep),
        }
        // On ranks, `jobs` is the time this rank spent sweeping its runs.
        self.timing.jobs += start.elapsed().as_secs_f64();
        let mut mine = MoveCounts::default();
        let mut bytes = vec![0; COUNTS_BYTES];
        for (counts, changes) in &results {
            mine += *counts;
            for (i, p) in changes {
                put_record(&mut bytes, *i, p);
            }
        }
        bytes[..8].copy_from_slice(&mine.trials.to_le_bytes());
        bytes[8..16].copy_from_slice(&mine.accepted.to_le_bytes());
        let all = net.gather_all(&bytes);
        let mut total = MoveCounts::default();
        let mut changes = Vec::new();
        for (r, msg) in all.iter().enumerate() {
            let word = |k: usize| u64::from_le_bytes(msg[k..k + 8].try_into().expect("8 bytes"));
            total.trials += word(0);
            total.accepted += word(8);
            if r != me {
                changes.extend(
                    msg[COUNTS_BYTES..]
                        .chunks_exact(RECORD_BYTES)
                        .map(get_record),
                );
            }
        }
        self.apply_changes(&changes, table, net.windows()[me].y);
        total
    }

    /// Other ranks' moves of a round, clipped to this window (its layers
    /// and its `rows`): every old place erased first, then every new one
    /// drawn (a particle may have moved into another's old place).
    fn apply_changes(
        &mut self,
        changes: &[(usize, Particle)],
        table: &mut [Particle],
        rows: (i64, i64),
    ) {
        let mut view = self.grid.view();
        for (i, _) in changes {
            let old = table[*i];
            let segs = &self.catalog.get(old.species, old.orient).full;
            if let Some(s) = clipped(&view, rows, segs, &old) {
                view.erase(&s, old.origin());
            }
        }
        for (i, p) in changes {
            draw_clipped(
                &mut view,
                rows,
                &self.catalog.get(p.species, p.orient).full,
                p,
            );
            table[*i] = *p;
        }
    }
}

fn put_record(out: &mut Vec<u8>, at: usize, p: &Particle) {
    out.extend((at as u32).to_le_bytes());
    out.extend(p.id.to_le_bytes());
    out.extend(p.species.to_le_bytes());
    out.extend(p.orient.to_le_bytes());
    for v in p.pos {
        out.extend(v.to_le_bytes());
    }
}

fn get_record(b: &[u8]) -> (usize, Particle) {
    let u32_at = |k: usize| u32::from_le_bytes(b[k..k + 4].try_into().expect("4 bytes"));
    let i32_at = |k: usize| i32::from_le_bytes(b[k..k + 4].try_into().expect("4 bytes"));
    let p = Particle {
        id: u32_at(4),
        species: u16::from_le_bytes([b[8], b[9]]),
        orient: u32_at(10),
        pos: [i32_at(14), i32_at(18), i32_at(22)],
    };
    (u32_at(0) as usize, p)
}

/// The segments of `segs` at `p` that lie in the view's layers and in
/// the rows `rows` of this rank's window, if any.
fn clipped<'s>(
    view: &GridView,
    rows: (i64, i64),
    segs: &'s SegList,
    p: &Particle,
) -> Option<Cow<'s, SegList>> {
    let d = view.dims();
    let r = Rows {
        ny: d.ny as i64,
        periodic: d.periodic_y,
    };
    let (z0, z1, oz) = (view.z0() as i64, view.z1() as i64, p.pos[2] as i64);
    let (lo, hi) = (oz + segs.lo[2], oz + segs.hi[2]);
    let oy = p.pos[1] as i64;
    let ys = (oy + segs.lo[1], oy + segs.hi[1]);
    if hi <= z0 || lo >= z1 || !r.meet(ys, rows) {
        return None;
    }
    let all_rows = r.inside(ys, rows);
    if lo >= z0 && hi <= z1 && all_rows {
        return Some(Cow::Borrowed(segs));
    }
    let inside = |s: &&Seg| {
        (z0..z1).contains(&(oz + s.dz as i64)) && (all_rows || r.holds(oy + s.dy as i64, rows))
    };
    let kept: Vec<Seg> = segs.segs.iter().filter(inside).copied().collect();
    if kept.is_empty() {
        return None;
    }
    Some(Cow::Owned(SegList {
        segs: kept,
        lo: [segs.lo[0], segs.lo[1], segs.lo[2].max(z0 - oz)],
        hi: [segs.hi[0], segs.hi[1], segs.hi[2].min(z1 - oz)],
    }))
}

fn draw_clipped(view: &mut GridView, rows: (i64, i64), segs: &SegList, p: &Particle) {
    if let Some(s) = clipped(view, rows, segs, p) {
        view.draw(&s, p.origin());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_round_trip() {
        let p = Particle {
            id: 77,
            species: 3,
            orient: 123_456,
            pos: [-5, 1 << 20, 9],
        };
        let mut b = Vec::new();
        put_record(&mut b, 4242, &p);
        assert_eq!(b.len(), RECORD_BYTES);
        assert_eq!(get_record(&b), (4242, p));
    }
}
