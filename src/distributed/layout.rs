//! Which layers of the box each rank owns and holds: contiguous, equal
//! ranges of z-layers, each held with a halo of the particles' reach on
//! both sides (clipped to the box), so that every move and the insertion
//! at the top lie inside one rank's window.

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
    /// `ranks` ranks over `nz` layers with `halo` layers of halo.
    pub fn new(nz: u32, ranks: usize, halo: u32) -> Result<Layout> {
        if ranks as u64 > nz as u64 {
            return Err(Error::value(
                "box.nz",
                format!("{nz} layers for {ranks} MPI ranks; each rank owns at least one layer"),
            ));
        }
        let at = |r: usize| (r as u64 * nz as u64 / ranks as u64) as u32;
        let owned: Vec<(u32, u32)> = (0..ranks).map(|r| (at(r), at(r + 1))).collect();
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
        let e = Layout::new(2, 3, 1).unwrap_err().to_string();
        assert!(e.contains("3 MPI ranks"), "{e}");
    }
}
