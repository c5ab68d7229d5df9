//! The sweep of one time step: every particle tries one move, slab by slab
//! in two parallel phases (see [`crate::slabs`]), then serially those that
//! fit no slab.
//!
//! The per-particle kernel is compiled once for each combination of the
//! effects a scene can switch on ([`Kernel`]): turning, vibration kicks and
//! sleeping. A scene without them runs the reference rule and nothing else,
//! not a general kernel that tests each effect and finds it off.

use super::sleep::Stamps;
use super::team::Team;
use super::visit::visit_order;
use super::{Engine, MoveCounts};
use crate::catalog::Catalog;
use crate::grid::GridView;
use crate::motion::{
    MoveRule, try_naive_move, try_shell_move, try_turn_move, try_turn_move_redrawing,
};
use crate::particle::Particle;
use crate::rng::{entry_stream, stream};
use crate::slabs::{self, SlabPlan};
use std::sync::atomic::{AtomicU64, Ordering};

/// The effects the sweep kernel is compiled for ([`Engine::kernel`] gives
/// a scene's). `turn` must be set when any species turns: turned sprites
/// have no shells, and only the turning kernel knows it.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Kernel {
    /// Some species turns.
    pub turn: bool,
    /// Upward kicks may be drawn (the box shakes with `kick > 0`).
    pub kick: bool,
    /// Accepted moves stamp the sleeping grid.
    pub sleep: bool,
}

/// What one slab's sweep works on, besides its view and particles.
#[derive(Clone, Copy)]
pub struct SweepContext<'a> {
    pub catalog: &'a Catalog,
    pub rule: MoveRule,
    pub step: u64,
    /// The stamp grid, when sleeping is on.
    pub stamps: Option<&'a Stamps>,
    /// Per particle id, one bit: whether its last trial was accepted, a
    /// hint that picks the cheaper of two equivalent ways to try a turning
    /// particle's move. It never changes an outcome; ids beyond it count as
    /// settled. Bits, not bytes, so that the hints of a million particles
    /// stay in the cache.
    pub falling: &'a [AtomicU64],
}

impl<'a> SweepContext<'a> {
    /// The context of `step` (from the engine's fields, which the caller
    /// borrows apart from the box and the table it sweeps).
    fn of(
        catalog: &'a Catalog,
        stamps: &'a Option<Stamps>,
        falling: &'a [AtomicU64],
        rule: MoveRule,
        step: u64,
    ) -> Self {
        SweepContext {
            catalog,
            rule,
            step,
            stamps: stamps.as_ref(),
            falling,
        }
    }
}

impl Engine {
    /// Every particle tries one move: phase A's slabs, phase B's slabs, then
    /// serially those that fit neither.
    pub(super) fn sweep(&mut self, team: Option<&Team>) {
        let dims = self.grid.dims();
        // Particles enter falling.
        let words = self.particles.len().div_ceil(64);
        if self.falling.len() < words {
            self.falling.resize_with(words, || AtomicU64::new(!0));
        }
        let plan: SlabPlan = slabs::plan(&self.particles, &self.catalog, dims.nz, self.slab_limit);
        // Heights at the start of the step, sorted: they cut the particle
        // table into the slabs' ranges in both phases.
        // Buffers kept from step to step: fresh ones would cost page faults.
        let (mut z0, mut moved) = std::mem::take(&mut self.step_buffers);
        z0.clear();
        z0.extend(self.particles.iter().map(|p| p.pos[2]));
        moved.clear();
        moved.resize(self.particles.len(), false);
        // Sleepers are marked as done before the sweep: they make no trial.
        // A shaking box wakes everyone.
        if let Some(stamps) = &self.stamps
            && !self.shaking()
        {
            self.moves.slept +=
                stamps.mark_sleepers(&self.particles, &self.catalog, self.step, &mut moved, team);
        }
        if let Some(team) = team
            && plan.a.len() > 2
        {
            let counts = self.pipelined_phases(team, &plan, &z0, &mut moved);
            self.moves += counts;
        } else {
            for (phase, borders) in [&plan.a, &plan.b].into_iter().enumerate() {
                let counts = self.parallel_phase(team, phase, borders, &z0, &mut moved);
                self.moves += counts;
            }
        }
        let (kernel, rule) = (self.kernel(), self.rule_at(self.step));
        let cx = SweepContext::of(&self.catalog, &self.stamps, &self.falling, rule, self.step);
        let mut view = GridView::new(dims, 0, self.grid.words_mut());
        let mut counts = sweep_slab(kernel, &mut view, &mut self.particles, &mut moved, cx);
        counts.serial = counts.trials;
        self.moves += counts;
        self.step_buffers = (z0, moved);
    }

    /// Phases A (slabs between `borders`) and B (between their midpoints)
    /// with B slabs starting as their A neighbours finish (see
    /// [`super::pipeline`]); the same moves as [`Engine::parallel_phase`]
    /// for A, then for B.
    fn pipelined_phases(
        &mut self,
        team: &Team,
        plan: &SlabPlan,
        z0: &[i32],
        moved: &mut [bool],
    ) -> MoveCounts {
        let dims = self.grid.dims();
        let borders = &plan.a[..];
        let (kernel, rule) = (self.kernel(), self.rule_at(self.step));
        let sizes: Vec<usize> = borders
            .windows(2)
            .map(|w| {
                let at = |b: u32| z0.partition_point(|&z| (z as i64) < b as i64);
                at(w[1]) - at(w[0])
            })
            .collect();
        let order = self.job_costs[0].longest_first(borders, &sizes);
        let cx = SweepContext::of(&self.catalog, &self.stamps, &self.falling, rule, self.step);
        let start = std::time::Instant::now();
        let (counts, seconds) = super::pipeline::sweep_pipelined(
            team,
            dims,
            kernel,
            cx,
            self.grid.words_mut(),
            &mut self.particles,
            moved,
            borders,
            z0,
            &order,
        );
        self.timing.parallel += start.elapsed().as_secs_f64();
        self.timing.jobs += seconds.iter().flatten().sum::<f64>();
        self.job_costs[0].record(borders, &seconds[0]);
        self.job_costs[1].record(&plan.b, &seconds[1]);
        counts
    }

    /// Moves, slab by slab in parallel, the particles not yet `moved` whose
    /// reach lies inside one slab of `borders`; marks them moved. Each slab
    /// owns its layers' words and the range of the particle table whose
    /// step-start heights `z0` fall in it.
    fn parallel_phase(
        &mut self,
        team: Option<&Team>,
        phase: usize,
        borders: &[u32],
        z0: &[i32],
        moved: &mut [bool],
    ) -> MoveCounts {
        let dims = self.grid.dims();
        let (kernel, rule) = (self.kernel(), self.rule_at(self.step));
        let slab_count = borders.len() - 1;
        let mut jobs = Vec::with_capacity(slab_count);
        let (mut words, mut particles, mut flags) =
            (self.grid.words_mut(), &mut self.particles[..], moved);
        let mut first = 0;
        for k in 0..slab_count {
            let end = z0.partition_point(|&z| (z as i64) < borders[k + 1] as i64);
            let (w, w_rest) =
                words.split_at_mut((borders[k + 1] - borders[k]) as usize * dims.layer_words());
            let (p, p_rest) = particles.split_at_mut(end - first);
            let (f, f_rest) = flags.split_at_mut(end - first);
            (words, particles, flags, first) = (w_rest, p_rest, f_rest, end);
            jobs.push((GridView::new(dims, borders[k], w), p, f));
        }
        let cx = SweepContext::of(&self.catalog, &self.stamps, &self.falling, rule, self.step);
        let run = |(mut view, ps, flags): (GridView, &mut [Particle], &mut [bool])| {
            sweep_slab(kernel, &mut view, ps, flags, cx)
        };
        let start = std::time::Instant::now();
        let counts: Vec<MoveCounts> = match team {
            Some(team) if slab_count > 1 => {
                let sizes: Vec<usize> = jobs.iter().map(|j| j.1.len()).collect();
                let order = self.job_costs[phase].longest_first(borders, &sizes);
                let mut done = vec![(MoveCounts::default(), 0.0); slab_count];
                let mut work: Vec<_> = jobs.into_iter().zip(done.iter_mut()).map(Some).collect();
                // Each thread takes the next job, the longest expected first,
                // so that the phase ends with short jobs on every thread. The
                // order of the jobs does not change the result: their slabs
                // are disjoint.
                let queue: Vec<_> = order
                    .iter()
                    .map(|&k| work[k].take().expect("each job once"))
                    .collect();
                team.each(queue, |(job, slot)| {
                    let t = std::time::Instant::now();
                    *slot = (run(job), t.elapsed().as_secs_f64());
                });
                let seconds: Vec<f64> = done.iter().map(|d| d.1).collect();
                self.timing.jobs += seconds.iter().sum::<f64>();
                self.job_costs[phase].record(borders, &seconds);
                done.into_iter().map(|d| d.0).collect()
            }
            _ => jobs.into_iter().map(run).collect(),
        };
        let mut total = MoveCounts::default();
        for c in counts {
            total += c;
        }
        if slab_count > 1 {
            self.timing.parallel += start.elapsed().as_secs_f64();
        } else {
            total.serial = total.trials;
        }
        total
    }
}

/// One slab's share of a phase: each particle of `particles` that is not
/// yet `moved` and whose reach lies inside the view's layers, in visiting
/// order ([`super::visit`]), draws its move from its own stream and tries
/// it; it is marked moved. A turning particle draws its turn from the same
/// stream after the move.
pub fn sweep_slab(
    kernel: Kernel,
    view: &mut GridView,
    particles: &mut [Particle],
    moved: &mut [bool],
    cx: SweepContext,
) -> MoveCounts {
    let order = visit_order(particles, moved);
    let Kernel { turn, kick, sleep } = kernel;
    match (turn, kick, sleep) {
        (false, false, false) => {
            sweep_with::<false, false, false>(view, particles, moved, &order, cx)
        }
        (false, false, true) => {
            sweep_with::<false, false, true>(view, particles, moved, &order, cx)
        }
        (false, true, false) => {
            sweep_with::<false, true, false>(view, particles, moved, &order, cx)
        }
        (false, true, true) => sweep_with::<false, true, true>(view, particles, moved, &order, cx),
        (true, false, false) => {
            sweep_with::<true, false, false>(view, particles, moved, &order, cx)
        }
        (true, false, true) => sweep_with::<true, false, true>(view, particles, moved, &order, cx),
        (true, true, false) => sweep_with::<true, true, false>(view, particles, moved, &order, cx),
        (true, true, true) => sweep_with::<true, true, true>(view, particles, moved, &order, cx),
    }
}

/// [`sweep_slab`] compiled for one set of effects.
#[inline(never)]
fn sweep_with<const TURN: bool, const KICK: bool, const SLEEP: bool>(
    view: &mut GridView,
    particles: &mut [Particle],
    moved: &mut [bool],
    order: &[u32],
    cx: SweepContext,
) -> MoveCounts {
    let SweepContext {
        catalog,
        rule,
        step,
        stamps,
        falling,
    } = cx;
    let (z0, z1, nz) = (view.z0(), view.z1(), view.dims().nz);
    let mut counts = MoveCounts::default();
    for &i in order {
        let (p, done) = (&mut particles[i as usize], &mut moved[i as usize]);
        let (lo, hi) = slabs::reach(p, catalog, nz);
        if lo < z0 || hi > z1 {
            continue;
        }
        *done = true;
        let mut rng = stream(rule.seed, p.id as u64, step);
        let d = rule.draw_with::<KICK>(&mut rng);
        counts.trials += 1;
        let before = *p;
        let sprite = catalog.get(p.species, p.orient);
        let turning = if TURN { catalog.rule(p.species) } else { None };
        let accepted = match turning {
            None => try_shell_move(view, sprite, p, d),
            Some(turn) => {
                // Only limits need the entry orientation (and its trigonometry).
                let initial = if turn.is_limited() {
                    turn.initial_orientation(&mut entry_stream(rule.seed, p.id))
                } else {
                    p.orient
                };
                // Two ways to the same outcome: the cheaper one for a
                // particle that moved last time, the other for one that
                // did not (see `motion::try_turn_move_redrawing`).
                let (hint, bit) = (falling.get(p.id as usize / 64), 1u64 << (p.id % 64));
                let was_falling = hint.is_some_and(|h| h.load(Ordering::Relaxed) & bit != 0);
                let accepted = match turn.draw(p.orient, initial, &mut rng) {
                    Some(o) => {
                        let turned = catalog.get(p.species, o);
                        // An orientation at which the digitised shape
                        // vanishes is never taken: the particle is kept.
                        turned.voxels > 0
                            && if was_falling {
                                try_turn_move_redrawing(view, sprite, turned, p, d, o)
                            } else {
                                try_turn_move(view, sprite, turned, p, d, o)
                            }
                    }
                    None if was_falling => try_naive_move(view, sprite, p, d),
                    None => try_turn_move(view, sprite, sprite, p, d, p.orient),
                };
                // Another slab's particle may share the word: set or clear
                // the bit atomically, and only when it changes.
                if let Some(h) = hint
                    && accepted != was_falling
                {
                    if accepted {
                        h.fetch_or(bit, Ordering::Relaxed);
                    } else {
                        h.fetch_and(!bit, Ordering::Relaxed);
                    }
                }
                accepted
            }
        };
        counts.accepted += accepted as u64;
        if SLEEP
            && accepted
            && let Some(stamps) = stamps
        {
            stamps.mark_particle(&before, catalog, step);
            stamps.mark_particle(p, catalog, step);
        }
    }
    counts
}
