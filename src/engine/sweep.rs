//! The sweep of one time step: every particle tries one move, job by job in
//! the phases of the step's decomposition (see [`super::cells`]), then
//! serially those that fit no job.
//!
//! Only the orchestration: the decomposition says which particle moves in
//! which job; the table is gathered in that order so that each job owns a
//! range of it, the phases run pipelined ([`super::pipeline`]), each job
//! swept by the kernel ([`super::kernel`]), and the table is put back in
//! sweep order.

use super::available::Available;
use super::cells::{self, Cut, Decomposition};
use super::kernel::{SweepContext, sweep_slab};
use super::team::{Team, fill_split};
use super::{Engine, MoveCounts};
use crate::grid::GridView;
use crate::particle::Particle;

/// The sweep's buffers, kept from step to step: fresh ones would cost page
/// faults.
#[derive(Debug, Default)]
pub struct StepBuffers {
    /// Per table position: asleep this step.
    skip: Vec<bool>,
    scratch: cells::Scratch,
    /// The table in the decomposition's order, and the moved flags.
    pub(super) gathered: Vec<Particle>,
    pub(super) moved: Vec<bool>,
}

impl Engine {
    /// Every particle tries one move: the decomposition's phases, then
    /// serially those that fit no job.
    pub(super) fn sweep(&mut self, team: Option<&Team>) {
        let dims = self.grid.dims();
        let mut b = std::mem::take(&mut self.step_buffers);
        let t0 = std::time::Instant::now();
        let d = self.decompose_step(team, &mut b);
        self.timing.decompose += t0.elapsed().as_secs_f64();
        let jobs = d.remainder.start;
        let counts = self.phases(team, &d, &mut b.gathered[..jobs], &mut b.moved[..jobs]);
        self.moves += counts;
        let t1 = std::time::Instant::now();
        let (effects, rule) = (self.effects(), self.rule_at(self.step));
        let cx = SweepContext::of(&self.catalog, &self.stamps, &self.hints, rule, self.step);
        let mut view = GridView::new(dims, 0, self.grid.words_mut());
        let rest = d.remainder.clone();
        let mut counts = sweep_slab(
            effects,
            &mut view,
            &mut b.gathered[rest.clone()],
            &mut b.moved[rest],
            cx,
        );
        counts.serial = counts.trials;
        self.moves += counts;
        self.scatter(&d, &b);
        self.step_buffers = b;
        self.timing.after += t1.elapsed().as_secs_f64();
    }

    /// The step's decomposition, with the table gathered in its order into
    /// `b.gathered` and `b.moved` all clear (a distributed rank's step,
    /// `engine/ranks.rs`, starts the same way).
    pub(super) fn decompose_step(
        &mut self,
        team: Option<&Team>,
        b: &mut StepBuffers,
    ) -> Decomposition {
        // Particles enter falling.
        self.hints.grow(self.particles.len());
        b.skip.clear();
        b.skip.resize(self.particles.len(), false);
        // Sleepers make no trial. A shaking box wakes everyone.
        if let Some(stamps) = &self.stamps
            && !self.shaking()
        {
            self.moves.slept +=
                stamps.mark_sleepers(&self.particles, &self.catalog, self.step, &mut b.skip, team);
        }
        let d = cells::decompose(
            &self.particles,
            &b.skip,
            &self.catalog,
            self.grid.dims(),
            self.slab_limit,
            &mut b.scratch,
            team,
        );
        // Every slot is written by the gather: sized, not cleared.
        if let Some(&p) = self.particles.first() {
            b.gathered.resize(d.order.len(), p);
        }
        b.gathered.truncate(d.order.len());
        let (order, table) = (&d.order, &self.particles);
        fill_split(team, &mut b.gathered, |k| table[order[k] as usize]);
        b.moved.clear();
        b.moved.resize(d.order.len(), false);
        d
    }

    /// Puts the swept particles of `b.gathered` back in their places of
    /// the table.
    pub(super) fn scatter(&mut self, d: &Decomposition, b: &StepBuffers) {
        for (&i, p) in d.order.iter().zip(&b.gathered) {
            self.particles[i as usize] = *p;
        }
    }

    /// The phases of `d` on `team` (or this thread), pipelined; the moves
    /// of phases with a single job count as serial.
    fn phases(
        &mut self,
        team: Option<&Team>,
        d: &Decomposition,
        particles: &mut [Particle],
        moved: &mut [bool],
    ) -> MoveCounts {
        let Some(phase0) = d.phases.first() else {
            return MoveCounts::default();
        };
        let dims = self.grid.dims();
        let (effects, rule) = (self.effects(), self.rule_at(self.step));
        // Slabs start longest expected first from the last step's seconds
        // per layer; strips by particle count.
        let slabs_only = phase0.cuts == (Cut::A, Cut::Whole);
        let borders: Vec<u32> = d.z_halves.iter().step_by(2).copied().collect();
        let first = if slabs_only && borders.len() == phase0.jobs.len() + 1 {
            let sizes: Vec<usize> = phase0.jobs.iter().map(|j| j.particles.len()).collect();
            self.job_costs[0].longest_first(&borders, &sizes)
        } else {
            let mut order: Vec<usize> = (0..phase0.jobs.len()).collect();
            order.sort_by_key(|&j| std::cmp::Reverse(phase0.jobs[j].particles.len()));
            order
        };
        let cx = SweepContext::of(&self.catalog, &self.stamps, &self.hints, rule, self.step);
        let start = std::time::Instant::now();
        let swept = super::pipeline::sweep_phases(
            team,
            dims,
            effects,
            cx,
            self.grid.words_mut(),
            d,
            particles,
            moved,
            &first,
        );
        let wall = start.elapsed().as_secs_f64();
        let parallel = d.phases.iter().any(|p| p.jobs.len() > 1);
        if parallel {
            self.timing.parallel += wall;
            if team.is_some() {
                self.timing.jobs += swept.seconds.iter().flatten().sum::<f64>();
            }
        }
        if slabs_only && borders.len() == phase0.jobs.len() + 1 {
            self.job_costs[0].record(&borders, &swept.seconds[0]);
        }
        self.available.record(d, parallel);
        let mut total = MoveCounts::default();
        for (phase, mut c) in d.phases.iter().zip(swept.counts) {
            if phase.jobs.len() < 2 {
                c.serial = c.trials;
            }
            total += c;
        }
        total
    }

    /// The parallelism the decompositions of the run so far offered.
    pub fn available(&self) -> Available {
        self.available
    }
}
