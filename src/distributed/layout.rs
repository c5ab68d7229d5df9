//! Which layers of the box each rank owns and holds: contiguous ranges of
//! z-layers, balanced between the particles and the layers, each held
//! with a halo of the particles' reach on both sides (clipped to the box),
//! so that every move and the insertion at the top lie inside one rank's
//! window.
//!
//! The layout is a function of collective inputs only (the box, the rank
//! count, the halo and the replicated particle table), so every rank
//! computes the same one; which rank sweeps which moves never changes the
//! bits (`engine/ranks.rs`), so neither does the layout.

use crate::error::{Error, Result};

/// The ranks' layers.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Layout {
    /// Layers `[lo, hi)` each rank owns and writes into `box.bits`.
    pub owned: Vec<(u32, u32)>,
    /// Layers `[lo, hi)` each rank holds in memory: owned plus halo.
    pub windows: Vec<(u32, u32)>,
}

impl Layout {
    /// `ranks` ranks over `nz` layers with `halo` layers of halo, owning
    /// equal ranges of layers.
    pub fn new(nz: u32, ranks: usize, halo: u32) -> Result<Layout> {
        Layout::balanced(nz, ranks, halo, std::iter::empty())
    }

    /// `ranks` ranks over `nz` layers with `halo` layers of halo, each
    /// owning about an equal share of the work and of the memory: the
    /// borders split evenly the sum, layer by layer, of the layer's share
    /// of the particles (by the layer of each one's centre, `centres`)
    /// and its share of the layers, half each. So no rank owns more than
    /// about twice its even share of either; in a bed lower than the box
    /// the low ranks own fewer, fuller layers. With no particles, even
    /// ranges of layers.
    pub fn balanced(
        nz: u32,
        ranks: usize,
        halo: u32,
        centres: impl Iterator<Item = u32>,
    ) -> Result<Layout> {
        if ranks as u64 > nz as u64 {
            return Err(Error::value(
                "box.nz",
                format!("{nz} layers for {ranks} MPI ranks; each rank owns at least one layer"),
            ));
        }
        if ranks == 0 {
            return Err(Error::value("ranks", "no MPI ranks"));
        }
        let mut per_layer = vec![0u64; nz as usize];
        let mut n = 0u64;
        for z in centres {
            per_layer[z.min(nz - 1) as usize] += 1;
            n += 1;
        }
        // Weights in integers: layer z weighs count(z)·nz + n (both halves
        // sum to n·nz); with no particles, 1 each.
        let weight = |z: usize| {
            if n == 0 {
                1
            } else {
                per_layer[z] * nz as u64 + n
            }
        };
        let total: u128 = (0..nz as usize).map(|z| weight(z) as u128).sum();
        // Even ranges: rank r from r·nz/R.
        let even = |r: usize| (r as u64 * nz as u64 / ranks as u64) as u32;
        let mut borders = vec![0u32];
        if n == 0 {
            borders = (0..ranks).map(even).collect();
        }
        let mut sum: u128 = 0;
        for z in (0..nz as usize).take_while(|_| n > 0) {
            sum += weight(z) as u128;
            let k = borders.len();
            // Layer z closes rank k-1's range once its share is reached,
            // leaving at least one layer to each rank above.
            let left = nz as usize - (z + 1);
            if k < ranks
                && left >= ranks - k
                && (sum * ranks as u128 >= total * k as u128 || left == ranks - k)
            {
                borders.push(z as u32 + 1);
            }
        }
        borders.push(nz);
        let owned: Vec<(u32, u32)> = borders.windows(2).map(|b| (b[0], b[1])).collect();
        debug_assert_eq!(owned.len(), ranks);
        let windows = owned
            .iter()
            .map(|&(lo, hi)| (lo.saturating_sub(halo), hi.saturating_add(halo).min(nz)))
            .collect();
        Ok(Layout { owned, windows })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn owned_ranges_tile_the_box_and_windows_add_the_halo() {
        let l = Layout::new(100, 3, 8).unwrap();
        assert_eq!(l.owned, vec![(0, 33), (33, 66), (66, 100)]);
        assert_eq!(l.windows, vec![(0, 41), (25, 74), (58, 100)]);
        assert_eq!(Layout::new(7, 1, 50).unwrap().windows, vec![(0, 7)]);
        assert_eq!(Layout::new(4, 4, 1).unwrap().owned.len(), 4);
        let e = Layout::new(2, 3, 1).unwrap_err().to_string();
        assert!(e.contains("3 MPI ranks"), "{e}");
    }

    #[test]
    fn a_low_bed_gives_the_low_ranks_fewer_fuller_layers() {
        // 1,000 particles evenly in layers 0..100 of a box of 400.
        let centres = (0..1000u32).map(|i| i / 10);
        let l = Layout::balanced(400, 2, 10, centres.clone()).unwrap();
        // Half the weight: (count + n/nz per layer) reaches half of 2n at
        // z = 80 (80 % of the particles, 20 % of the layers).
        assert_eq!(l.owned, vec![(0, 80), (80, 400)]);
        let l4 = Layout::balanced(400, 4, 10, centres).unwrap();
        let counts: Vec<u32> = l4.owned.iter().map(|&(a, b)| b - a).collect();
        assert_eq!(l4.owned[0].0, 0);
        assert_eq!(l4.owned[3].1, 400);
        for w in l4.owned.windows(2) {
            assert_eq!(w[0].1, w[1].0, "contiguous: {:?}", l4.owned);
        }
        // No rank owns more than about twice its even share of layers.
        assert!(counts.iter().all(|&c| c <= 200 + 1), "{counts:?}");
        assert!(counts[0] < 100 && counts[3] > 100, "{counts:?}");
    }

    #[test]
    fn every_rank_owns_a_layer_however_the_particles_lie() {
        // All particles in the top layer, as many ranks as layers.
        let l = Layout::balanced(5, 5, 2, std::iter::repeat_n(4, 50)).unwrap();
        assert_eq!(l.owned, vec![(0, 1), (1, 2), (2, 3), (3, 4), (4, 5)]);
        // All in the bottom layer: each rank above still has one.
        let l = Layout::balanced(6, 3, 2, std::iter::repeat_n(0, 50)).unwrap();
        assert!(l.owned.iter().all(|&(a, b)| b > a), "{:?}", l.owned);
        assert_eq!(l.owned[2].1, 6);
        // Centres past the top count in the top layer.
        let l = Layout::balanced(10, 2, 1, [50, 50, 50].into_iter()).unwrap();
        assert_eq!(l.owned[1].1, 10);
    }
}
