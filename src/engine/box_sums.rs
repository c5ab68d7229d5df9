//! The checksum of the engine's box, recomputed at a checkpoint only for
//! the layers that changed since the last one (issue 22).
//!
//! The box's bits are the fixed voxels and the union of the particles'
//! sprites, so a layer can have changed only where a particle was or is:
//! a particle whose orientation or anchor differs from the last sum's, or
//! that entered since, wrote within its reach (every layer any orientation
//! can touch, one voxel of translation included) at both places. Finding
//! them is one pass over the table (16 bytes of memory per particle), no
//! work in the sweep; the layers are checksummed by
//! [`crate::fsio::layer_sums`]. The first sum of a new run reads only the
//! layers of its fixed voxels (the rest of a new box is zeros, whose sum
//! is known); the first after a resume, the whole box.

use crate::catalog::Catalog;
use crate::fsio::layer_sums::LayerSums;
use crate::grid::{Dims, Grid};
use crate::particle::Particle;
use std::ops::Range;

/// Where each particle was at the last sum, by id (orientation and
/// anchor): what tells the layers a move since then changed (the box's
/// sums here, a rank's of its block in `distributed/sums.rs`).
#[derive(Debug, Clone, Default)]
pub struct Places(Vec<Option<(u32, [i32; 3])>>);

impl Places {
    /// For each particle of `particles` that moved or turned since the
    /// last call (or is new), `forget(z0, z1)` of the layers within its
    /// reach at its last and at its present place, counted from layer
    /// `base`; then its present place is kept.
    pub fn moved(
        &mut self,
        particles: &[Particle],
        catalog: &Catalog,
        base: u32,
        mut forget: impl FnMut(i64, i64),
    ) {
        let base = base as i64;
        for p in particles {
            let id = p.id as usize;
            if id >= self.0.len() {
                self.0.resize(id + 1, None);
            }
            let now = (p.orient, p.pos);
            let (lo, hi) = catalog.reach(p.species);
            match self.0[id] {
                Some(was) if was == now => continue,
                Some((_, pos)) => {
                    let z = pos[2] as i64 - base;
                    forget(z + lo, z + hi);
                }
                None => {}
            }
            let z = p.pos[2] as i64 - base;
            forget(z + lo, z + hi);
            self.0[id] = Some(now);
        }
    }
}

/// The per-layer sums of a box and the particles' places they belong to.
#[derive(Debug, Clone)]
pub struct BoxSums {
    layers: LayerSums,
    places: Places,
    /// Byte ranges of the box the last sum read.
    last_read: Vec<Range<usize>>,
}

impl BoxSums {
    /// Sums of a box of `dims`, none known.
    pub fn new(dims: Dims) -> BoxSums {
        BoxSums::of_layers(LayerSums::new(dims.layer_words(), dims.nz))
    }

    /// Records that the box holds only zero words from layer `z0` up (a
    /// new box above its fixed voxels): the first sum reads none of them.
    pub fn know_zero_from(&mut self, z0: u32) {
        self.layers.know_zero_from(z0);
    }

    fn of_layers(layers: LayerSums) -> BoxSums {
        BoxSums {
            layers,
            places: Places::default(),
            last_read: Vec::new(),
        }
    }

    /// The CRC-32 of `grid` as `box.bits` holds it, after the particles
    /// moved to `particles` since the last call.
    pub fn crc(&mut self, grid: &Grid, particles: &[Particle], catalog: &Catalog) -> u32 {
        let layers = &mut self.layers;
        self.places
            .moved(particles, catalog, 0, |z0, z1| layers.forget_layers(z0, z1));
        self.last_read = self.layers.stale_ranges();
        self.layers.crc(grid.words())
    }

    /// Byte ranges of the box the last [`BoxSums::crc`] read, in order:
    /// every byte that changed since the sum before it lies in one.
    pub fn read_ranges(&self) -> &[Range<usize>] {
        &self.last_read
    }

    /// Forgets every sum: the next reads the whole box (after a checkpoint
    /// that failed, whose file may not hold what the sums say).
    pub fn forget(&mut self) {
        self.layers.forget_all();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::Engine;
    use crate::fsio::checksum::crc32_words;
    use crate::scene::Setup;

    /// Every sum equals a whole pass over the box, while particles enter,
    /// fall, turn (platelets on a lattice) and settle, and the sums after
    /// the first read less than the box.
    #[test]
    fn the_kept_sum_is_the_whole_box_checksum_at_every_step() {
        let setup = Setup::parse(
            "seed = 5\n[box]\nnx = 40\nny = 40\nnz = 300\n[insertion]\nper_event = 2\nevery = 3\n\
             [[species]]\nshape = \"sphere\"\ndiameter = 7\ncount = 40\n\
             [[species]]\nshape = \"cuboid\"\nsize = [9, 9, 2]\ncount = 20\n\
             [species.rotation]\nstep = 10\nmax_change = 10\ninitial = \"random\"\n",
        )
        .unwrap();
        let mut engine = Engine::in_memory(setup).unwrap();
        let dims = engine.grid().dims();
        // Chunks of 10 layers (this box is 320 bytes a layer), as a large
        // box has at the default size.
        let mut sums = BoxSums::of_layers(LayerSums::with_chunk_bytes(
            dims.layer_words(),
            dims.nz,
            3200,
        ));
        let mut partial = 0;
        for step in 0..400 {
            engine.step_once();
            if step % 7 == 0 || step > 390 {
                let crc = sums.crc(engine.grid(), engine.particles(), engine.catalog());
                assert_eq!(crc, crc32_words(engine.grid().words()), "step {step}");
                let read: usize = sums.read_ranges().iter().map(|r| r.len()).sum();
                partial += usize::from((read as u64) < dims.bytes());
            }
        }
        assert_eq!(engine.box_crc(), crc32_words(engine.grid().words()));
        assert!(engine.particles().len() == 60, "all in");
        assert!(partial > 40, "only {partial} sums read less than the box");
    }
}
