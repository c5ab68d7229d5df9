//! The sweep kernel: one slab's share of a step, every particle in it
//! trying one move ([`sweep_slab`]), and what it works on
//! ([`SweepContext`]).
//!
//! The per-particle loop is compiled once for each combination of the
//! effects a scene can switch on ([`Effects`]): turning, vibration kicks and
//! sleeping. A scene without them runs the reference rule and nothing else,
//! not a general loop that tests each effect and finds it off.
//!
//! A leaf of the engine's sweep: the phase orchestration ([`super::sweep`])
//! and the pipelined phases ([`super::pipeline`]) both call it, and it calls
//! neither.

use super::MoveCounts;
use super::hints::Hints;
use super::motion::{
    MoveRule, try_naive_move, try_shell_move_eager, try_shell_move_hinted, try_turn_move_hinted,
    try_turn_move_redrawing,
};
use super::slabs;
use super::sleep::Stamps;
use super::visit::visit_order;
use crate::catalog::Catalog;
use crate::grid::GridView;
use crate::particle::Particle;
use crate::rng::{TrialStream, entry_stream};

/// The effects the sweep kernel is compiled for, a set of flags
/// (`Engine::effects` gives a scene's). `turn` must be set when
/// any species turns: turned sprites have no shells, and only the turning
/// kernel knows it.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Effects {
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
    /// What the sweep remembers of each particle's last trials: hints that
    /// pick the cheaper of equivalent ways to try a move, never changing an
    /// outcome (see `super::hints`).
    pub hints: &'a Hints,
}

impl<'a> SweepContext<'a> {
    /// The context of `step` (from the engine's fields, which the caller
    /// borrows apart from the box and the table it sweeps).
    pub(super) fn of(
        catalog: &'a Catalog,
        stamps: &'a Option<Stamps>,
        hints: &'a Hints,
        rule: MoveRule,
        step: u64,
    ) -> Self {
        SweepContext {
            catalog,
            rule,
            step,
            stamps: stamps.as_ref(),
            hints,
        }
    }
}

/// One slab's share of a phase: each particle of `particles` that is not
/// yet `moved` and whose reach lies inside the view's layers, in visiting
/// order ([`super::visit`]), draws its move from its own stream and tries
/// it; it is marked moved. A turning particle draws its turn from the same
/// stream after the move.
pub fn sweep_slab(
    effects: Effects,
    view: &mut GridView,
    particles: &mut [Particle],
    moved: &mut [bool],
    cx: SweepContext,
) -> MoveCounts {
    let order = visit_order(particles, moved);
    let Effects { turn, kick, sleep } = effects;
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

/// How many particles ahead in the visiting order the sweep asks the
/// cache for a particle's hints ([`Hints::prefetch`]): far enough for the
/// lines to arrive from memory, near enough to be still there when read.
const HINTS_AHEAD: usize = 8;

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
        hints,
    } = cx;
    let (z0, z1, nz) = (view.z0(), view.z1(), view.dims().nz);
    let mut counts = MoveCounts::default();
    for (k, &i) in order.iter().enumerate() {
        if let Some(&ahead) = order.get(k + HINTS_AHEAD) {
            hints.prefetch(particles[ahead as usize].id);
        }
        let (p, done) = (&mut particles[i as usize], &mut moved[i as usize]);
        let (lo, hi) = slabs::reach(p, catalog, nz);
        if lo < z0 || hi > z1 {
            continue;
        }
        *done = true;
        let mut rng = TrialStream::new(rule.seed, p.id as u64, step);
        let d = rule.draw_with::<KICK>(&mut rng);
        counts.trials += 1;
        let before = *p;
        let sprite = catalog.get(p.species, p.orient);
        let turning = if TURN { catalog.rule(p.species) } else { None };
        // Two ways to the same outcome: the cheaper one for a particle
        // that moved last time, the other for one that did not.
        let was_falling = hints.was_falling(p.id);
        let accepted = match turning {
            None if was_falling => try_shell_move_eager(view, sprite, p, d),
            None => try_shell_move_hinted(view, sprite, p, d, hints),
            Some(turn) => {
                // Only limits need the entry orientation (and its trigonometry).
                let initial = if turn.is_limited() {
                    turn.initial_orientation(&mut entry_stream(rule.seed, p.id))
                } else {
                    p.orient
                };
                // See `super::motion::try_turn_move_redrawing`.
                match turn.draw(p.orient, initial, &mut rng) {
                    Some(o) => {
                        let turned = catalog.get(p.species, o);
                        // An orientation at which the digitised shape
                        // vanishes is never taken: the particle is kept.
                        turned.voxels > 0
                            && if was_falling {
                                try_turn_move_redrawing(view, sprite, turned, p, d, o)
                            } else {
                                try_turn_move_hinted(view, (sprite, turned), p, d, o, hints)
                            }
                    }
                    None if was_falling => try_naive_move(view, sprite, p, d),
                    None => try_turn_move_hinted(view, (sprite, sprite), p, d, p.orient, hints),
                }
            }
        };
        hints.set_falling(p.id, was_falling, accepted);
        counts.accepted += accepted as u64;
        if SLEEP
            && accepted
            && let Some(stamps) = stamps
        {
            stamps.moved(&before, p, catalog, step);
        }
    }
    counts
}
