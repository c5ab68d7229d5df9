//! The box's CRC-32 at a checkpoint from the ranks' owned blocks: each
//! rank checksums the layers it owns, in memory, per chunk of layers
//! ([`LayerSums`]), again only where particles moved since its last sum,
//! as one process does for the whole box (`engine/box_sums.rs`); a rank
//! that owns some rows of its layers sums them layer by layer
//! ([`RowSums`]), again only the layers where particles moved. The ranks'
//! sums, each with its offset in `box.bits`, are combined in file order
//! into the checksum of the whole file, the value a one-process run
//! writes. No rank reads `box.bits` for it.

use super::window::pieces;
use crate::catalog::Catalog;
use crate::engine::{Block, Places};
use crate::fsio::checksum::crc32_words;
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
    places: Places,
}

impl OwnedSums {
    /// Sums of the layers `owned` of a box of `dims`, none known yet.
    pub fn new(dims: Dims, (lo, hi): (u32, u32)) -> OwnedSums {
        OwnedSums {
            lo,
            hi,
            layer_words: dims.layer_words(),
            sums: LayerSums::new(dims.layer_words(), hi - lo),
            places: Places::default(),
        }
    }

    /// The CRC-32 and the length in bytes of the owned layers of `grid` (a
    /// window holding them), the particles having moved to `particles`
    /// since the last call.
    pub fn crc(&mut self, grid: &Grid, particles: &[Particle], catalog: &Catalog) -> (u32, u64) {
        let sums = &mut self.sums;
        self.places.moved(particles, catalog, self.lo, |z0, z1| {
            sums.forget_layers(z0, z1)
        });
        let from = (self.lo - grid.z0()) as usize * self.layer_words;
        let words = &grid.words()[from..from + (self.hi - self.lo) as usize * self.layer_words];
        (self.sums.crc(words), words.len() as u64 * 8)
    }
}

/// A checksummed piece of `box.bits`: its first byte, CRC-32 and length.
pub type Part = (u64, u32, u64);

/// A rank's sums of the block it owns: whole layers, or some rows of each.
pub enum BlockSums {
    Layers(OwnedSums),
    Rows(RowSums),
}

impl BlockSums {
    /// Sums of the block `owned` of a box of `dims`, none known yet.
    pub fn new(dims: Dims, owned: &Block) -> BlockSums {
        if owned.y == (0, dims.ny as i64) {
            BlockSums::Layers(OwnedSums::new(dims, owned.z))
        } else {
            BlockSums::Rows(RowSums::new(dims, owned))
        }
    }

    /// The pieces of the owned block of `grid` (a window holding it) with
    /// their sums, in file order, the particles having moved to
    /// `particles` since the last call.
    pub fn parts(&mut self, grid: &Grid, particles: &[Particle], catalog: &Catalog) -> Vec<Part> {
        match self {
            BlockSums::Layers(s) => {
                let (crc, len) = s.crc(grid, particles, catalog);
                vec![(s.lo as u64 * s.layer_words as u64 * 8, crc, len)]
            }
            BlockSums::Rows(s) => s.parts(grid, particles, catalog),
        }
    }
}

/// A rank's sums of some rows of the layers `[lo, hi)`, one per layer,
/// and where each particle was at the last sum (by id).
pub struct RowSums {
    lo: u32,
    /// Per owned layer: its first word in the box, its length in words.
    pieces: Vec<(usize, usize)>,
    sums: Vec<Option<u32>>,
    places: Places,
}

impl RowSums {
    /// Sums of the block `owned` (rows inside `0..ny`, not every row).
    pub fn new(dims: Dims, owned: &Block) -> RowSums {
        let pieces = pieces(dims, owned);
        debug_assert_eq!(pieces.len(), (owned.z.1 - owned.z.0) as usize);
        RowSums {
            lo: owned.z.0,
            sums: vec![None; pieces.len()],
            pieces,
            places: Places::default(),
        }
    }

    fn parts(&mut self, grid: &Grid, particles: &[Particle], catalog: &Catalog) -> Vec<Part> {
        let sums = &mut self.sums;
        self.places.moved(particles, catalog, self.lo, |z0, z1| {
            let n = sums.len() as i64;
            let (a, b) = (z0.clamp(0, n) as usize, z1.clamp(0, n) as usize);
            sums[a..b].fill(None);
        });
        let first = grid.z0() as usize * grid.dims().layer_words();
        let words = grid.words();
        self.pieces
            .iter()
            .zip(&mut self.sums)
            .map(|(&(at, len), sum)| {
                let crc =
                    *sum.get_or_insert_with(|| crc32_words(&words[at - first..at - first + len]));
                (at as u64 * 8, crc, len as u64 * 8)
            })
            .collect()
    }
}

/// The CRC-32 of the ranks' `parts`, in any order, that tile a file.
pub fn combine_parts(mut parts: Vec<Part>) -> u32 {
    parts.sort_unstable_by_key(|p| p.0);
    debug_assert!(parts.windows(2).all(|w| w[0].0 + w[0].2 == w[1].0));
    let crcs: Vec<(u32, u64)> = parts.iter().map(|&(_, crc, len)| (crc, len)).collect();
    combine(&crcs)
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

    /// A grid of 2 x 2 ranks' sums of their rows of their layers, kept
    /// across steps, combine to the checksum of the whole box.
    #[test]
    fn row_sums_of_a_grid_combine_to_the_whole_box_checksum() {
        let setup = Setup::parse(
            "seed = 4\n[box]\nnx = 70\nny = 30\nnz = 60\n[insertion]\nper_event = 3\nevery = 2\n\
             [[species]]\nshape = \"sphere\"\ndiameter = 7\ncount = 40\n",
        )
        .unwrap();
        let mut engine = Engine::in_memory(setup).unwrap();
        let dims = engine.grid().dims();
        let owned = [
            Block {
                z: (0, 25),
                y: (0, 13),
            },
            Block {
                z: (0, 25),
                y: (13, 30),
            },
            Block {
                z: (25, 60),
                y: (0, 13),
            },
            Block {
                z: (25, 60),
                y: (13, 30),
            },
        ];
        let mut sums: Vec<BlockSums> = owned.iter().map(|o| BlockSums::new(dims, o)).collect();
        assert!(sums.iter().all(|s| matches!(s, BlockSums::Rows(_))));
        for step in 0..120 {
            engine.step_once();
            if step % 10 == 0 || step == 119 {
                let parts: Vec<Part> = sums
                    .iter_mut()
                    .flat_map(|s| s.parts(engine.grid(), engine.particles(), engine.catalog()))
                    .collect();
                assert_eq!(parts.len(), 2 * 60);
                let whole = crc32_words(engine.grid().words());
                assert_eq!(combine_parts(parts), whole, "step {step}");
            }
        }
    }
}
