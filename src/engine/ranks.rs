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
use super::slabs::{self, reach};
use super::team::Team;
use super::visit::visit_order;
use super::{Engine, MoveCounts};
use crate::error::Result;
use crate::grid::{Grid, GridView, Seg, SegList};
use crate::particle::Particle;
use crate::rng::{INSERTION_STREAM, below, entry_stream, stream};
use std::borrow::Cow;

/// A block of the box: layers `z.0..z.1` and rows `y.0..y.1`. The rows of
/// a window may pass 0 or ny on a periodic y (they wrap there); `(0, ny)`
/// is every row.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Block {
    pub z: (u32, u32),
    pub y: (i64, i64),
}

/// Rows `[lo, hi)` of a box of `ny` rows, on a periodic y or not
/// (`periodic`).
#[derive(Debug, Clone, Copy)]
struct Rows {
    ny: i64,
    periodic: bool,
}

impl Rows {
    /// Whether rows `[lo, hi)` lie inside `w` (a block's rows).
    fn inside(self, (lo, hi): (i64, i64), w: (i64, i64)) -> bool {
        w.1 - w.0 >= self.ny || self.shifts().any(|k| w.0 <= lo + k && hi + k <= w.1)
    }

    /// Whether rows `[lo, hi)` share a row with `w`.
    fn meet(self, (lo, hi): (i64, i64), w: (i64, i64)) -> bool {
        w.1 - w.0 >= self.ny || self.shifts().any(|k| lo + k < w.1 && w.0 < hi + k)
    }

    /// Whether row `y` lies in `w`.
    fn holds(self, y: i64, w: (i64, i64)) -> bool {
        self.inside((y, y + 1), w)
    }

    /// `[lo, hi)` moved by whole boxes on a periodic y to lie nearest to
    /// `[at_lo, at_hi)`.
    fn near(self, (lo, hi): (i64, i64), (at_lo, at_hi): (i64, i64)) -> (i64, i64) {
        let gap = |k: i64| (lo + hi + 2 * k - at_lo - at_hi).abs();
        let k = self.shifts().min_by_key(|&k| gap(k)).expect("a shift");
        (lo + k, hi + k)
    }

    /// The shifts of a row that name the same row (no allocation: this is
    /// asked for every mover of every step).
    fn shifts(self) -> impl Iterator<Item = i64> {
        let n = if self.periodic { 3 } else { 1 };
        [0, -self.ny, self.ny].into_iter().take(n)
    }

    /// Row `y` in `0..ny`.
    fn wrap(self, y: i64) -> i64 {
        y.rem_euclid(self.ny)
    }
}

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

/// How one phase's jobs fall to the ranks ([`Engine::rank_census`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PhaseCensus {
    /// Jobs of the phase (1 for the serial remainder).
    pub jobs: usize,
    /// Rounds of runs: the most runs any one job is cut into.
    pub rounds: usize,
    /// Runs (shares of a job) each rank sweeps, by rank.
    pub runs: Vec<usize>,
    /// Trial moves each rank sweeps, by rank.
    pub moves: Vec<usize>,
    /// Trial moves on the critical path: for each round, those of the
    /// rank that sweeps the most in it (the ranks sweep a round at once,
    /// the rounds one after the other).
    pub path: usize,
}

/// The census of one phase's `runs` (job by job) over `ranks` ranks.
fn census_of(runs: &[Vec<Run>], ranks: usize) -> PhaseCensus {
    let rounds = runs.iter().map(Vec::len).max().unwrap_or(0);
    let mut c = PhaseCensus {
        jobs: runs.len(),
        rounds,
        runs: vec![0; ranks],
        moves: vec![0; ranks],
        path: 0,
    };
    for run in runs.iter().flatten() {
        c.runs[run.rank] += 1;
        c.moves[run.rank] += run.movers.len();
    }
    let mut round = vec![0; ranks];
    for t in 0..rounds {
        round.fill(0);
        for run in runs.iter().filter_map(|rs| rs.get(t)) {
            round[run.rank] += run.movers.len();
        }
        c.path += round.iter().max().unwrap_or(&0);
    }
    c
}

/// Bytes of one changed record: its position in the gathered table and
/// the particle.
pub const RECORD_BYTES: usize = 4 + 4 + 2 + 4 + 12;

/// Bytes of a round's counts before its records.
const COUNTS_BYTES: usize = 16;

/// One rank's share of a job: the table positions of its movers in
/// visiting order, the layers `[lo, hi)` they reach and their rows
/// `rows` (unwrapped), the rank that sweeps it.
struct Run {
    rank: usize,
    movers: Vec<usize>,
    lo: u32,
    hi: u32,
    rows: (i64, i64),
}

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

/// The blocks each rank holds and owns, by rank ([`Exchange::windows`],
/// [`Exchange::owned`]).
type RankLayers<'a> = (&'a [Block], &'a [Block]);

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
            let Some(&species) = self.schedule.get(self.particles.len()) else {
                break;
            };
            let id = self.particles.len() as u32;
            let orient = self.catalog.rule(species).map_or(0, |r| {
                r.initial_orientation(&mut entry_stream(self.rule.seed, id))
            });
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
                let x = sx.0 + below(&mut rng, sx.1) as i64;
                let y = sy.0 + below(&mut rng, sy.1) as i64;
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
                let x = sx.0 + below(&mut rng, sx.1) as i64;
                let y = sy.0 + below(&mut rng, sy.1) as i64;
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

/// Cuts a job's movers (table position, layers and rows of their reach,
/// in visiting order) into runs that each fit one rank's window: a run
/// grows while some window holds all its reaches, and goes to the rank
/// that owns the middle of its block if that rank's window holds it, else
/// to the holder whose window is most centred on it ([`holder`]).
fn cut_runs(
    movers: impl Iterator<Item = (usize, (u32, u32), (i64, i64))>,
    (windows, owned): RankLayers,
    rows: Rows,
) -> Vec<Run> {
    let holds = |lo: u32, hi: u32, ys: (i64, i64)| {
        windows
            .iter()
            .any(|w| w.z.0 <= lo && hi <= w.z.1 && rows.inside(ys, w.y))
    };
    let mut runs: Vec<Run> = Vec::new();
    let mut cur: Option<Run> = None;
    for (i, (lo, hi), ys) in movers {
        if let Some(run) = &mut cur {
            let ys = rows.near(ys, run.rows);
            let (l, h) = (run.lo.min(lo), run.hi.max(hi));
            let span = (run.rows.0.min(ys.0), run.rows.1.max(ys.1));
            if span.1 - span.0 <= rows.ny && holds(l, h, span) {
                (run.lo, run.hi, run.rows) = (l, h, span);
                run.movers.push(i);
                continue;
            }
            runs.push(cur.take().expect("a run"));
        }
        cur = Some(Run {
            rank: 0,
            movers: vec![i],
            lo,
            hi,
            rows: ys,
        });
    }
    runs.extend(cur);
    for run in &mut runs {
        run.rank = holder(windows, owned, (run.lo, run.hi), run.rows, rows);
    }
    runs
}

/// The rank to sweep layers `[lo, hi)` of rows `ys`: the owner of their
/// middle if its window holds them, else, of the ranks whose window holds
/// them, the one whose window is most centred on them (in z, then in y),
/// the lowest on a tie.
fn holder(
    windows: &[Block],
    owned: &[Block],
    (lo, hi): (u32, u32),
    ys: (i64, i64),
    rows: Rows,
) -> usize {
    let middle = (lo + hi.max(lo + 1) - 1) / 2;
    let row = rows.wrap((ys.0 + ys.1.max(ys.0 + 1) - 1).div_euclid(2));
    let holds = |w: &Block| w.z.0 <= lo && hi <= w.z.1 && rows.inside(ys, w.y);
    let owner = owned
        .iter()
        .position(|o| o.z.0 <= middle && middle < o.z.1 && rows.holds(row, o.y));
    if let Some(r) = owner
        && holds(&windows[r])
    {
        return r;
    }
    let mid = lo as i64 + hi as i64;
    let off_y = |w: &Block| {
        if w.y.1 - w.y.0 >= rows.ny {
            return 0;
        }
        let near = rows.near(ys, w.y);
        (w.y.0 + w.y.1 - (near.0 + near.1)).abs()
    };
    (0..windows.len())
        .filter(|&r| holds(&windows[r]))
        .min_by_key(|&r| {
            let w = &windows[r];
            ((w.z.0 as i64 + w.z.1 as i64 - mid).abs(), off_y(w))
        })
        .expect("every reach lies in some rank's window")
}

/// The rows `[lo, hi)` a particle can touch this step, as
/// `engine/cells.rs` counts them: clipped to the box at walls; on a
/// periodic y they may pass 0 or ny.
fn reach_rows(p: &Particle, catalog: &crate::catalog::Catalog, rows: Rows) -> (i64, i64) {
    let (lo, hi) = catalog.reach_y(p.species);
    let y = p.pos[1] as i64;
    if rows.periodic {
        (y + lo, y + hi)
    } else {
        ((y + lo).max(0), (y + hi).min(rows.ny))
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

    fn z_blocks(ranges: &[(u32, u32)]) -> Vec<Block> {
        ranges.iter().map(|&z| Block { z, y: (0, 100) }).collect()
    }

    const ROWS: Rows = Rows {
        ny: 100,
        periodic: true,
    };

    #[test]
    fn runs_fit_a_window_and_keep_the_order() {
        let windows = z_blocks(&[(0, 30), (10, 50), (30, 60)]);
        let owned = z_blocks(&[(0, 20), (20, 40), (40, 60)]);
        let all = (0, 100);
        let movers = [
            (0, (2, 8), all),
            (1, (5, 25), all),
            (2, (20, 40), all),
            (3, (35, 45), all),
            (4, (44, 58), all),
        ];
        let runs = cut_runs(movers.into_iter(), (&windows, &owned), ROWS);
        let order: Vec<usize> = runs.iter().flat_map(|r| r.movers.clone()).collect();
        assert_eq!(order, vec![0, 1, 2, 3, 4]);
        for r in &runs {
            let w = windows[r.rank].z;
            assert!(w.0 <= r.lo && r.hi <= w.1, "{:?}", (r.lo, r.hi, w));
        }
        assert_eq!(runs.len(), 3);
        let h = |w: &[Block], o: &[Block], lo, hi| holder(w, o, (lo, hi), all, ROWS);
        assert_eq!(h(&windows, &owned, 0, 8), 0);
        // The owner of the middle sweeps what its window holds, however
        // off-centre its window is.
        assert_eq!(h(&windows, &owned, 22, 28), 1);
        let (w2, o2) = (
            z_blocks(&[(0, 10), (0, 100)]),
            z_blocks(&[(0, 5), (5, 100)]),
        );
        assert_eq!(h(&w2, &o2, 4, 9), 1);
        // Else the most centred holder.
        assert_eq!(h(&windows, &owned, 12, 30), 1);
        assert_eq!(h(&windows, &owned, 35, 58), 2);
    }

    #[test]
    fn runs_cut_in_y_wrap_a_periodic_seam() {
        // Two ranks of rows 0..50 and 50..100 with 10 rows of halo.
        let z = (0, 40);
        let owned = [Block { z, y: (0, 50) }, Block { z, y: (50, 100) }];
        let windows = [Block { z, y: (-10, 60) }, Block { z, y: (40, 110) }];
        // A particle across the seam (rows -4..6, or 96..106) lies in both
        // windows; the owner of its middle row (1, in rank 0) sweeps it.
        assert_eq!(holder(&windows, &owned, (0, 10), (-4, 6), ROWS), 0);
        assert_eq!(holder(&windows, &owned, (0, 10), (96, 106), ROWS), 0);
        assert_eq!(holder(&windows, &owned, (0, 10), (92, 102), ROWS), 1);
        let movers = [
            (0, (0, 10), (96, 106)),
            (1, (0, 10), (2, 12)),
            (2, (0, 10), (30, 40)),
            (3, (0, 10), (52, 62)),
            (4, (0, 10), (70, 80)),
            (5, (0, 10), (5, 15)),
        ];
        let runs = cut_runs(movers.into_iter(), (&windows, &owned), ROWS);
        let cut: Vec<(usize, Vec<usize>)> =
            runs.iter().map(|r| (r.rank, r.movers.clone())).collect();
        assert_eq!(cut, vec![(0, vec![0, 1, 2]), (1, vec![3, 4]), (0, vec![5])]);
        // On walls rows never wrap.
        let walls = Rows {
            ny: 100,
            periodic: false,
        };
        assert!(!walls.inside((95, 100), (-10, 60)));
        assert!(walls.inside((45, 55), (40, 110)));
        assert!(ROWS.meet((95, 105), (0, 10)) && !walls.meet((95, 100), (0, 10)));
    }
}
