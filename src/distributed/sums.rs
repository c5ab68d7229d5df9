//! The box's CRC-32 at a checkpoint from the ranks' owned layers: each
//! rank checksums the layers it owns, in memory, per chunk of layers
//! ([`LayerSums`]), again only where particles moved since its last sum,
//! as one process does for the whole box (`engine/box_sums.rs`); rank 0
//! combines the ranks' sums in rank order, which is the order of their
//! layers in `box.bits`, into the checksum of the whole file, the value a
//! one-process run writes. No rank reads `box.bits` for it.

use crate::catalog::Catalog;
use crate::fsio::layer_sums::LayerSums;
use crate::grid::{Dims, Grid};
use crate::particle::Particle;

/// A rank's sums of the layers `[lo, hi)` it owns, and where each particle
/// was at the last sum (by id: orientation and anchor).
pub struct OwnedSums {
    lo: u32,
    hi: u32,
    layer_words: usize,
    sums: LayerSums,
    places: Vec<Option<(u32, [i32; 3])>>,
}

impl OwnedSums {
    /// Sums of the layers `owned` of a box of `dims`, none known yet.
    pub fn new(dims: Dims, (lo, hi): (u32, u32)) -> OwnedSums {
        OwnedSums {
            lo,
            hi,
            layer_words: dims.layer_words(),
            sums: LayerSums::new(dims.layer_words(), hi - lo),
            places: Vec::new(),
        }
    }

    /// The CRC-32 and the length in bytes of the owned layers of `grid` (a
    /// window holding them), the particles having moved to `particles`
    /// since the last call.
    pub fn crc(&mut self, grid: &Grid, particles: &[Particle], catalog: &Catalog) -> (u32, u64) {
        for p in particles {
            let id = p.id as usize;
            if id >= self.places.len() {
                self.places.resize(id + 1, None);
            }
            let now = (p.orient, p.pos);
            let (lo, hi) = catalog.reach(p.species);
            let base = self.lo as i64;
            match self.places[id] {
                Some(was) if was == now => continue,
                Some((_, pos)) => {
                    let z = pos[2] as i64 - base;
                    self.sums.forget_layers(z + lo, z + hi);
                }
                None => {}
            }
            let z = p.pos[2] as i64 - base;
            self.sums.forget_layers(z + lo, z + hi);
            self.places[id] = Some(now);
        }
        let from = (self.lo - grid.z0()) as usize * self.layer_words;
        let words = &grid.words()[from..from + (self.hi - self.lo) as usize * self.layer_words];
        (self.sums.crc(words), words.len() as u64 * 8)
    }
}

/// The CRC-32 of consecutive byte ranges whose CRC-32s and lengths are
/// `parts`, in order.
pub fn combine(parts: &[(u32, u64)]) -> u32 {
    let mut whole = crc32fast::Hasher::new();
    for &(crc, len) in parts {
        whole.combine(&crc32fast::Hasher::new_with_initial_len(crc, len));
    }
    whole.finalize()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::Engine;
    use crate::fsio::checksum::crc32_words;
    use crate::scene::Setup;

    /// Three ranks' sums of their layers, kept across steps while particles
    /// fall and settle, combine to the checksum of the whole box.
    #[test]
    fn owned_sums_combine_to_the_whole_box_checksum() {
        let setup = Setup::parse(
            "seed = 3\n[box]\nnx = 30\nny = 30\nnz = 90\n[insertion]\nper_event = 3\nevery = 2\n\
             [[species]]\nshape = \"sphere\"\ndiameter = 7\ncount = 40\n",
        )
        .unwrap();
        let mut engine = Engine::in_memory(setup).unwrap();
        let dims = engine.grid().dims();
        let owned = [(0, 20), (20, 61), (61, 90)];
        let mut sums: Vec<OwnedSums> = owned.iter().map(|&o| OwnedSums::new(dims, o)).collect();
        for step in 0..150 {
            engine.step_once();
            if step % 10 == 0 || step == 149 {
                let parts: Vec<(u32, u64)> = sums
                    .iter_mut()
                    .map(|s| s.crc(engine.grid(), engine.particles(), engine.catalog()))
                    .collect();
                let whole = crc32_words(engine.grid().words());
                assert_eq!(combine(&parts), whole, "step {step}");
            }
        }
        assert_eq!(combine(&[]), crate::fsio::checksum::crc32(&[]));
    }
}
