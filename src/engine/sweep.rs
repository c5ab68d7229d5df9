//! The sweep of one time step: every particle tries one move, slab by slab
//! in two parallel phases (see [`super::slabs`]), then serially those that
//! fit no slab.
//!
//! Only the orchestration of the phases: each slab is swept by the kernel
//! ([`super::kernel`]); with a team and enough slabs the two phases run
//! pipelined ([`super::pipeline`]).

use super::kernel::{SweepContext, sweep_slab};
use super::slabs::{self, SlabPlan};
use super::team::Team;
use super::{Engine, MoveCounts};
use crate::grid::GridView;
use crate::particle::Particle;

impl Engine {
    /// Every particle tries one move: phase A's slabs, phase B's slabs, then
    /// serially those that fit neither.
    pub(super) fn sweep(&mut self, team: Option<&Team>) {
        let dims = self.grid.dims();
        self.hints.grow(self.particles.len());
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
        let (effects, rule) = (self.effects(), self.rule_at(self.step));
        let cx = SweepContext::of(&self.catalog, &self.stamps, &self.hints, rule, self.step);
        let mut view = GridView::new(dims, 0, self.grid.words_mut());
        let mut counts = sweep_slab(effects, &mut view, &mut self.particles, &mut moved, cx);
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
        let (effects, rule) = (self.effects(), self.rule_at(self.step));
        let sizes: Vec<usize> = borders
            .windows(2)
            .map(|w| {
                let at = |b: u32| z0.partition_point(|&z| (z as i64) < b as i64);
                at(w[1]) - at(w[0])
            })
            .collect();
        let order = self.job_costs[0].longest_first(borders, &sizes);
        let cx = SweepContext::of(&self.catalog, &self.stamps, &self.hints, rule, self.step);
        let start = std::time::Instant::now();
        let (counts, seconds) = super::pipeline::sweep_pipelined(
            team,
            dims,
            effects,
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
        let (effects, rule) = (self.effects(), self.rule_at(self.step));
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
        let cx = SweepContext::of(&self.catalog, &self.stamps, &self.hints, rule, self.step);
        let run = |(mut view, ps, flags): (GridView, &mut [Particle], &mut [bool])| {
            sweep_slab(effects, &mut view, ps, flags, cx)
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
