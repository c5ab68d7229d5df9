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
use super::motion::{
    MoveRule, try_naive_move, try_shell_move, try_turn_move, try_turn_move_redrawing,
};
use super::slabs;
use super::sleep::Stamps;
use super::visit::visit_order;
use crate::catalog::Catalog;
use crate::grid::GridView;
use crate::particle::Particle;
use crate::rng::{entry_stream, stream};
use std::sync::atomic::{AtomicU64, Ordering};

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
    pub(super) fn of(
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
                // did not (see `super::motion::try_turn_move_redrawing`).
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
