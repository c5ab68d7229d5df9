//! The leading shells the measures test against the box, per distinct
//! sprite of a packing, built once: the three face moves toward +x, +y and
//! +z (the contacts, [`super::touching`]) and the four downward moves of
//! the movement rule (settling, [`super::settling`]).
//!
//! A sprite with translation shells has them already; a turned sprite
//! (the cache's, without shells) gets them here from its footprint, once
//! per sprite rather than once per particle: a packing of a million
//! particles has a few hundred distinct sprites.

use super::packing::Packing;
use crate::grid::SegList;
use crate::sprite::{Sprite, direction_index};
use rayon::prelude::*;
use std::collections::HashMap;

/// The face moves toward +x, +y and +z: a contact shows in one of them
/// from one of its two particles.
pub const FACES: [[i64; 3]; 3] = [[1, 0, 0], [0, 1, 0], [0, 0, 1]];

/// The four downward moves of the movement rule (see
/// [`super::settling`]).
pub const DOWNWARD: [[i64; 3]; 4] = [[-1, -1, -1], [1, -1, -1], [-1, 1, -1], [1, 1, -1]];

/// The moves whose shells [`Shells`] holds: [`FACES`], then [`DOWNWARD`].
pub const MOVES: [[i64; 3]; 7] = [
    FACES[0],
    FACES[1],
    FACES[2],
    DOWNWARD[0],
    DOWNWARD[1],
    DOWNWARD[2],
    DOWNWARD[3],
];

/// Index of the first downward move in [`MOVES`].
pub const FIRST_DOWNWARD: usize = 3;

/// The distinct sprites of a packing's particles and the shells of each.
pub struct Shells<'a> {
    /// The slot of each particle, by index in the table.
    slot: Vec<u32>,
    /// The sprite of each slot.
    sprites: Vec<&'a Sprite>,
    /// Per slot, the shells of [`MOVES`] built from the footprint
    /// (relative to the moved anchor); empty for a sprite with shells.
    built: Vec<Vec<SegList>>,
}

impl<'a> Shells<'a> {
    /// The shells of `packing`'s sprites.
    pub fn new(packing: &Packing<'a>) -> Shells<'a> {
        let mut slots: HashMap<*const Sprite, u32> = HashMap::new();
        let mut sprites: Vec<&'a Sprite> = Vec::new();
        let slot = packing
            .particles
            .iter()
            .map(|p| {
                let s = packing.sprite(p);
                *slots.entry(s as *const Sprite).or_insert_with(|| {
                    sprites.push(s);
                    sprites.len() as u32 - 1
                })
            })
            .collect();
        let built = sprites
            .par_iter()
            .map(|s| {
                if s.has_shells() {
                    return Vec::new();
                }
                MOVES
                    .iter()
                    .map(|&m| {
                        let mut shell = SegList::default();
                        s.full.subtract_into(&s.full, m, &mut shell);
                        shell
                    })
                    .collect()
            })
            .collect();
        Shells {
            slot,
            sprites,
            built,
        }
    }

    /// The sprite of particle `i`.
    pub fn sprite(&self, i: usize) -> &'a Sprite {
        self.sprites[self.slot[i] as usize]
    }

    /// The slot of particle `i`: its sprite's index in [`Shells::distinct`].
    pub fn slot(&self, i: usize) -> usize {
        self.slot[i] as usize
    }

    /// The distinct sprites, in the order their particles first come.
    pub fn distinct(&self) -> &[&'a Sprite] {
        &self.sprites
    }

    /// The leading shell of particle `i` for move `k` of [`MOVES`], and
    /// where to place it: at the particle's anchor plus the offset given
    /// (0 for a sprite's own shell, the move for one built from the
    /// footprint, which lies relative to the moved anchor).
    pub fn lead(&self, i: usize, k: usize) -> (&SegList, [i64; 3]) {
        let slot = self.slot[i] as usize;
        match self.built[slot].get(k) {
            Some(shell) => (shell, MOVES[k]),
            None => (&self.sprites[slot].lead[direction_index(MOVES[k])], [0; 3]),
        }
    }

    /// Bytes held: the slots and the shells built.
    pub fn bytes(&self) -> u64 {
        let seg = std::mem::size_of::<crate::grid::Seg>() as u64;
        let built: u64 = self
            .built
            .iter()
            .flatten()
            .map(|l| l.segs.capacity() as u64 * seg)
            .sum();
        self.slot.capacity() as u64 * 4 + built
    }
}
