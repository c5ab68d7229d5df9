//! The sweep of one time step: every particle tries one move, slab by slab
//! in two parallel phases (see [`crate::slabs`]), then serially those that
//! fit no slab.

use super::{Engine, MoveCounts};
use crate::catalog::Catalog;
use crate::grid::GridView;
use crate::motion::{MoveRule, try_naive_move, try_shell_move, try_turn_move};
use crate::particle::Particle;
use crate::rng::{entry_stream, stream};
use crate::slabs::{self, SlabPlan};
use rayon::prelude::*;

impl Engine {
    /// Every particle tries one move: phase A's slabs, phase B's slabs, then
    /// serially those that fit neither.
    pub(super) fn sweep(&mut self, parallel: bool) {
        let dims = self.grid.dims();
        let plan: SlabPlan = slabs::plan(&self.particles, &self.catalog, dims.nz, self.slab_limit);
        // Heights at the start of the step, sorted: they cut the particle
        // table into the slabs' ranges in both phases.
        let z0: Vec<i32> = self.particles.iter().map(|p| p.pos[2]).collect();
        let mut moved = vec![false; self.particles.len()];
        for borders in [&plan.a, &plan.b] {
            let counts = self.parallel_phase(borders, &z0, &mut moved, parallel);
            self.moves += counts;
        }
        let rule = self.rule_at(self.step);
        let mut view = GridView::new(dims, 0, self.grid.words_mut());
        let mut counts = sweep_slab(
            &mut view,
            &mut self.particles,
            &mut moved,
            &self.catalog,
            rule,
            self.step,
        );
        counts.serial = counts.trials;
        self.moves += counts;
    }

    /// Moves, slab by slab in parallel, the particles not yet `moved` whose
    /// reach lies inside one slab of `borders`; marks them moved. Each slab
    /// owns its layers' words and the range of the particle table whose
    /// step-start heights `z0` fall in it.
    fn parallel_phase(
        &mut self,
        borders: &[u32],
        z0: &[i32],
        moved: &mut [bool],
        parallel: bool,
    ) -> MoveCounts {
        let dims = self.grid.dims();
        let rule = self.rule_at(self.step);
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
        let (catalog, step) = (&self.catalog, self.step);
        let run = |(mut view, ps, flags): (GridView, &mut [Particle], &mut [bool])| {
            sweep_slab(&mut view, ps, flags, catalog, rule, step)
        };
        let start = std::time::Instant::now();
        // Inside the pool (see `Engine::step_once`) rayon runs the jobs on
        // its workers.
        let counts: Vec<MoveCounts> = if parallel && slab_count > 1 {
            jobs.into_par_iter().map(run).collect()
        } else {
            jobs.into_iter().map(run).collect()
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

/// One slab's share of a phase: each particle of `particles` (in order)
/// that is not yet `moved` and whose reach lies inside the view's layers
/// draws its move from its own stream and tries it; it is marked moved. A
/// turning particle draws its turn from the same stream after the move.
pub fn sweep_slab(
    view: &mut GridView,
    particles: &mut [Particle],
    moved: &mut [bool],
    catalog: &Catalog,
    rule: MoveRule,
    step: u64,
) -> MoveCounts {
    let (z0, z1, nz) = (view.z0(), view.z1(), view.dims().nz);
    let mut counts = MoveCounts::default();
    for (p, done) in particles.iter_mut().zip(moved.iter_mut()) {
        if *done {
            continue;
        }
        let (lo, hi) = slabs::reach(p, catalog, nz);
        if lo < z0 || hi > z1 {
            continue;
        }
        *done = true;
        let mut rng = stream(rule.seed, p.id as u64, step);
        let d = rule.draw_from(&mut rng);
        counts.trials += 1;
        let sprite = catalog.get(p.species, p.orient);
        let accepted = match catalog.rule(p.species) {
            None => try_shell_move(view, sprite, p, d),
            Some(turn) => {
                // Only limits need the entry orientation (and its trigonometry).
                let initial = if turn.is_limited() {
                    turn.initial_orientation(&mut entry_stream(rule.seed, p.id))
                } else {
                    p.orient
                };
                match turn.draw(p.orient, initial, &mut rng) {
                    Some(o) => {
                        let turned = catalog.get(p.species, o);
                        // An orientation at which the digitised shape
                        // vanishes is never taken: the particle is kept.
                        turned.voxels > 0 && try_turn_move(view, sprite, turned, p, d, o)
                    }
                    None => try_naive_move(view, sprite, p, d),
                }
            }
        };
        counts.accepted += accepted as u64;
    }
    counts
}
