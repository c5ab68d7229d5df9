//! Settled particles and particles still moving, told from the final box
//! alone (the run keeps no per-particle history).
//!
//! A move of the movement rule steps ±1 on x and on y and −1, 0 or +1 on z.
//! A particle is **settled** when none of its four downward moves
//! (±1, ±1, −1) would be accepted in the box as it is: each would overlap
//! another particle, cross a wall or go below the floor. It can then only
//! move sideways or up (and fall back), so it has come to rest in the bed.
//! It is **still moving** when at least one downward move is free: it can
//! still sink. The test is the engine's own acceptance test of a move (the
//! voxels the moved particle would newly cover, against the box), read
//! only; turns are not tried.

use super::packing::{Packing, for_each_row};
use super::shells::{FIRST_DOWNWARD, Shells};
use crate::engine::motion::moved_origin;
use crate::grid::{Grid, SegList};
use rayon::prelude::*;
use serde::Serialize;
use std::ops::ControlFlow;

/// What [`Settling`] counts, in words (also written to `summary.json`).
pub const DEFINITION: &str = "settled: none of the particle's four downward moves (+-1, +-1, -1) of the movement rule is free in the final box \
     (each would overlap another particle, a wall or the floor), so it cannot sink; still moving: at least one is free";

// The four downward moves of the movement rule, beside the other shells
// the measures test.
pub use super::shells::DOWNWARD;

/// Settled and moving particles.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Settling {
    pub definition: &'static str,
    /// Particles in the box.
    pub inserted: u64,
    pub settled: u64,
    /// Particles with a free downward move.
    pub still_moving: u64,
    /// Whether each particle can sink, by index in the table.
    #[serde(skip)]
    pub can_sink: Vec<bool>,
}

/// Whether any voxel of `segs` placed at `origin` (wrapped on periodic
/// axes) is solid in `grid`.
pub fn hits(grid: &Grid, segs: &SegList, origin: [i64; 3]) -> bool {
    let d = grid.dims();
    let words = grid.words();
    for_each_row(d, segs, origin, |y, z, x0, bits| {
        let idx = (z as usize * d.ny as usize + y as usize) * d.wpr + (x0 / 64) as usize;
        let sh = x0 % 64;
        if words[idx] & (bits << sh) != 0 {
            return ControlFlow::Break(());
        }
        let high = if sh == 0 { 0 } else { bits >> (64 - sh) };
        if high != 0 && words[idx + 1] & high != 0 {
            return ControlFlow::Break(());
        }
        ControlFlow::Continue(())
    })
    .is_break()
}

/// Whether particle `i` of `packing` has a free downward move, its shells
/// those of `shells`.
pub fn can_sink(packing: &Packing, shells: &Shells, i: usize) -> bool {
    let p = &packing.particles[i];
    let sprite = shells.sprite(i);
    let d = packing.dims();
    let origin = p.origin();
    DOWNWARD.iter().enumerate().any(|(k, &m)| {
        if moved_origin(&d, &sprite.full, origin, m).is_none() {
            return false;
        }
        // The leading shell: the sprite's own, relative to the old anchor,
        // or what the footprint newly covers, relative to the new one.
        let (shell, off) = shells.lead(i, FIRST_DOWNWARD + k);
        let at = [origin[0] + off[0], origin[1] + off[1], origin[2] + off[2]];
        !hits(packing.grid, shell, at)
    })
}

/// Settled and moving particles of `packing`.
pub fn settling(packing: &Packing) -> Settling {
    settling_with(packing, &Shells::new(packing))
}

/// Settled and moving particles of `packing`, whose shells are `shells`,
/// tested on every core.
pub fn settling_with(packing: &Packing, shells: &Shells) -> Settling {
    let can: Vec<bool> = (0..packing.particles.len())
        .into_par_iter()
        .with_min_len(256)
        .map(|i| can_sink(packing, shells, i))
        .collect();
    let moving = can.iter().filter(|&&c| c).count() as u64;
    Settling {
        definition: DEFINITION,
        inserted: can.len() as u64,
        settled: can.len() as u64 - moving,
        still_moving: moving,
        can_sink: can,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::Engine;
    use crate::engine::motion::try_naive_move;
    use crate::grid::GridView;
    use crate::scene::Setup;

    /// The read-only test agrees with the engine's own move: a particle can
    /// sink exactly when one of its downward moves, tried on a copy of the
    /// box, is accepted.
    #[test]
    fn agrees_with_trying_the_moves() {
        let text = "seed = 9\n[box]\nnx = 28\nny = 24\nnz = 40\ny = \"wall\"\n[stop]\nmax_steps = 120\n\
                    [[species]]\nshape = \"sphere\"\ndiameter = 6\ncount = 30\n\
                    [[species]]\nshape = \"cuboid\"\nsize = [8, 4, 3]\ncount = 30\n\
                    [species.rotation]\nstep = 30\ninitial = \"random\"\n";
        let mut engine = Engine::in_memory(Setup::parse(text).unwrap()).unwrap();
        engine.run(|_| {});
        let packing = Packing::of_engine(&engine);
        let s = settling(&packing);
        assert_eq!(s.inserted, engine.particles().len() as u64);
        assert!(s.settled > 0 && s.still_moving > 0, "{s:?}");
        let dims = engine.grid().dims();
        for (i, p) in engine.particles().iter().enumerate() {
            let sprite = engine.sprite(p);
            let mut free = false;
            for m in DOWNWARD {
                let mut words = engine.grid().words().to_vec();
                let mut view = GridView::new(dims, 0, &mut words);
                let mut q = *p;
                free |= try_naive_move(&mut view, sprite, &mut q, m);
            }
            assert_eq!(s.can_sink[i], free, "particle {}", p.id);
        }
    }
}
