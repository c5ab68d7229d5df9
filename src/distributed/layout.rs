//! Which block of the box each rank owns and holds: a grid of `ry` x `rz`
//! ranks, the box cut in z into `rz` ranges of layers and in y into `ry`
//! ranges of rows (every z range cut at the same rows), each range
//! balanced between the particles and the layers (or rows); each block
//! held with a halo of the particles' reach on every side (in z clipped
//! to the box, in y clipped at walls and wrapped on a periodic y), so
//! that every move and every attempt of the insertion at the top lies
//! inside some rank's window.
//!
//! The grid's shape follows the step decomposition (`engine/cells.rs`):
//! the driver counts how the next step's jobs would fall to the ranks of
//! each shape ([`shapes`]) and takes the fastest (`distributed/driver.rs`);
//! before any particle is in, the rule [`shape_for`] guesses from the bed
//! the scene expects: ranks along z are useful up to its slabs, ranks
//! along y up to its strips.
//!
//! The layout is a function of collective inputs only (the box, the rank
//! count, the halos and the replicated particle table), so every rank
//! computes the same one; which rank sweeps which moves never changes the
//! bits (`engine/ranks.rs`), so neither does the layout.

use crate::engine::{Block, Room};
use crate::error::{Error, Result};
use crate::grid::Dims;

/// The ranks' blocks, rank `iz·ry + iy` at z range `iz`, y range `iy`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Layout {
    /// Ranks along y and along z.
    pub grid: (usize, usize),
    /// The block each rank owns and writes into `box.bits`: these tile
    /// the box.
    pub owned: Vec<Block>,
    /// The block each rank holds in memory: owned plus halo.
    pub windows: Vec<Block>,
}

impl Layout {
    /// The grid of `ry` x `rz` ranks over the box `dims`, `halo` rows and
    /// layers of halo, each axis's ranges balanced over `centres` (the
    /// middle row and layer of each particle's reach; none: even ranges).
    pub fn of_grid(
        dims: Dims,
        (ry, rz): (usize, usize),
        (halo_y, halo_z): (u32, u32),
        centres: &[(u32, u32)],
    ) -> Result<Layout> {
        if ry == 0 || rz == 0 {
            return Err(Error::value("ranks", "no MPI ranks"));
        }
        if rz as u64 > dims.nz as u64 {
            return Err(Error::value(
                "box.nz",
                format!(
                    "{} layers for {rz} MPI ranks along z; each rank owns at least one layer",
                    dims.nz
                ),
            ));
        }
        if ry as u64 > dims.ny as u64 {
            return Err(Error::value(
                "box.ny",
                format!(
                    "{} rows for {ry} MPI ranks along y; each rank owns at least one row",
                    dims.ny
                ),
            ));
        }
        let zs = borders(dims.nz, rz, centres.iter().map(|c| c.1));
        let ys = borders(dims.ny, ry, centres.iter().map(|c| c.0));
        let (mut owned, mut windows) = (Vec::new(), Vec::new());
        let ny = dims.ny as i64;
        for z in zs.windows(2) {
            for y in ys.windows(2) {
                let block = Block {
                    z: (z[0], z[1]),
                    y: (y[0] as i64, y[1] as i64),
                };
                let (lo, hi) = (y[0] as i64 - halo_y as i64, y[1] as i64 + halo_y as i64);
                let rows = if ry == 1 || hi - lo >= ny {
                    (0, ny)
                } else if dims.periodic_y {
                    (lo, hi)
                } else {
                    (lo.max(0), hi.min(ny))
                };
                windows.push(Block {
                    z: (
                        z[0].saturating_sub(halo_z),
                        z[1].saturating_add(halo_z).min(dims.nz),
                    ),
                    y: rows,
                });
                owned.push(block);
            }
        }
        Ok(Layout {
            grid: (ry, rz),
            owned,
            windows,
        })
    }

    /// The layout of `ranks` ranks for a bed whose decomposition has the
    /// `room` of slabs and strips, over `centres` as in
    /// [`Layout::of_grid`]; `grid` forces the shape (ry, rz).
    pub fn chosen(
        dims: Dims,
        ranks: usize,
        halos: (u32, u32),
        centres: &[(u32, u32)],
        room: Room,
        grid: Option<(usize, usize)>,
    ) -> Result<Layout> {
        let grid = match grid {
            Some((ry, rz)) if ry * rz == ranks => (ry, rz),
            Some((ry, rz)) => {
                return Err(Error::option(
                    "VOXPACK_MPI_GRID",
                    format!("{ry}x{rz} is {} ranks, the job has {ranks}", ry * rz),
                ));
            }
            None => shape_for(dims, ranks, room),
        };
        Layout::of_grid(dims, grid, halos, centres)
    }

    /// Whether the ranks are cut in y (some rank holds not every row).
    pub fn cut_in_y(&self) -> bool {
        self.grid.0 > 1
    }
}

/// The grid shapes (ry, rz) of `ranks` ranks with at least one row and
/// one layer per rank, fewest cuts in y first; cut in y only with `strips`
/// (the decomposition has strips: a job of whole rows cut in y would be
/// swept a rank after the other). Never empty: (1, ranks) at least, which
/// [`Layout::of_grid`] refuses in a box of fewer layers than ranks.
pub fn shapes(dims: Dims, ranks: usize, strips: bool) -> Vec<(usize, usize)> {
    let mut out: Vec<(usize, usize)> = (1..=ranks)
        .filter(|ry| ranks.is_multiple_of(*ry))
        .map(|ry| (ry, ranks / ry))
        .filter(|&(ry, rz)| {
            rz as u64 <= dims.nz as u64 && ry as u64 <= dims.ny as u64 && (ry == 1 || strips)
        })
        .collect();
    if out.is_empty() {
        out.push((1, ranks));
    }
    out
}

/// The grid shape (ry, rz) for `ranks` ranks in a box of `dims` whose bed
/// has `room`: of the factorisations with at least one row and layer per
/// rank, and cut in y only where the bed has strips, the one whose ranks
/// lie least beyond the jobs the room gives each axis (slabs along z,
/// strips along y), the fewest cuts in y among equals.
pub fn shape_for(dims: Dims, ranks: usize, room: Room) -> (usize, usize) {
    let beyond = |ranks: usize, jobs: usize| (ranks as f64 / jobs.max(1) as f64).max(1.0);
    (1..=ranks)
        .filter(|ry| ranks.is_multiple_of(*ry))
        .map(|ry| (ry, ranks / ry))
        .filter(|&(ry, rz)| {
            rz as u64 <= dims.nz as u64
                && ry as u64 <= dims.ny as u64
                && (ry == 1 || room.strips > 1)
        })
        .min_by(|a, b| {
            let idle =
                |&(ry, rz): &(usize, usize)| beyond(rz, room.slabs) * beyond(ry, room.strips);
            idle(a).total_cmp(&idle(b)).then(a.0.cmp(&b.0))
        })
        .unwrap_or((1, ranks))
}

/// `parts` ranges tiling `0..n`, each about an equal share of the work
/// and of the length: the borders split evenly the sum, coordinate by
/// coordinate, of its share of the particles (by the coordinate of each
/// one's centre, `centres`) and its share of the length, half each. So no
/// range holds more than about twice its even share of either; where the
/// particles lie in part of the axis, those ranges are shorter. With no
/// particles, even ranges. `parts <= n`.
fn borders(n: u32, parts: usize, centres: impl Iterator<Item = u32>) -> Vec<u32> {
    let mut per = vec![0u64; n as usize];
    let mut count = 0u64;
    for c in centres {
        per[c.min(n - 1) as usize] += 1;
        count += 1;
    }
    // Even ranges: part r from r·n/parts.
    let even = |r: usize| (r as u64 * n as u64 / parts as u64) as u32;
    if count == 0 {
        return (0..parts).map(even).chain([n]).collect();
    }
    // Weights in integers: coordinate v weighs count(v)·n + count (both
    // halves sum to count·n).
    let weight = |v: usize| per[v] * n as u64 + count;
    let total: u128 = (0..n as usize).map(|v| weight(v) as u128).sum();
    let mut out = vec![0u32];
    let mut sum: u128 = 0;
    for v in 0..n as usize {
        sum += weight(v) as u128;
        let k = out.len();
        // Coordinate v closes range k-1 once its share is reached, leaving
        // at least one coordinate to each range above.
        let left = n as usize - (v + 1);
        if k < parts
            && left >= parts - k
            && (sum * parts as u128 >= total * k as u128 || left == parts - k)
        {
            out.push(v as u32 + 1);
        }
    }
    out.push(n);
    debug_assert_eq!(out.len(), parts + 1);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `ranks` ranks in z only over `nz` layers, even ranges.
    fn even(nz: u32, ranks: usize, halo: u32) -> Result<Layout> {
        Layout::of_grid(Dims::new(64, 1, nz, true, true), (1, ranks), (0, halo), &[])
    }

    fn z_only(nz: u32, ranks: usize, halo: u32, centres: &[u32]) -> Layout {
        let dims = Dims::new(64, 8, nz, true, true);
        let c: Vec<(u32, u32)> = centres.iter().map(|&z| (0, z)).collect();
        Layout::of_grid(dims, (1, ranks), (0, halo), &c).unwrap()
    }

    fn layers(blocks: &[Block]) -> Vec<(u32, u32)> {
        blocks.iter().map(|b| b.z).collect()
    }

    #[test]
    fn owned_ranges_tile_the_box_and_windows_add_the_halo() {
        let l = even(100, 3, 8).unwrap();
        assert_eq!(layers(&l.owned), vec![(0, 33), (33, 66), (66, 100)]);
        assert_eq!(layers(&l.windows), vec![(0, 41), (25, 74), (58, 100)]);
        assert_eq!(layers(&even(7, 1, 50).unwrap().windows), vec![(0, 7)]);
        assert_eq!(even(4, 4, 1).unwrap().owned.len(), 4);
        let e = even(2, 3, 1).unwrap_err().to_string();
        assert!(e.contains("3 MPI ranks"), "{e}");
    }

    #[test]
    fn a_low_bed_gives_the_low_ranks_fewer_fuller_layers() {
        // 1,000 particles evenly in layers 0..100 of a box of 400.
        let centres: Vec<u32> = (0..1000u32).map(|i| i / 10).collect();
        let l = z_only(400, 2, 10, &centres);
        // Half the weight: (count + n/nz per layer) reaches half of 2n at
        // z = 80 (80 % of the particles, 20 % of the layers).
        assert_eq!(layers(&l.owned), vec![(0, 80), (80, 400)]);
        let l4 = layers(&z_only(400, 4, 10, &centres).owned);
        let counts: Vec<u32> = l4.iter().map(|&(a, b)| b - a).collect();
        assert_eq!(l4[0].0, 0);
        assert_eq!(l4[3].1, 400);
        for w in l4.windows(2) {
            assert_eq!(w[0].1, w[1].0, "contiguous: {l4:?}");
        }
        // No rank owns more than about twice its even share of layers.
        assert!(counts.iter().all(|&c| c <= 200 + 1), "{counts:?}");
        assert!(counts[0] < 100 && counts[3] > 100, "{counts:?}");
    }

    #[test]
    fn every_rank_owns_a_layer_however_the_particles_lie() {
        // All particles in the top layer, as many ranks as layers.
        let l = z_only(5, 5, 2, &[4; 50]);
        assert_eq!(
            layers(&l.owned),
            vec![(0, 1), (1, 2), (2, 3), (3, 4), (4, 5)]
        );
        // All in the bottom layer: each rank above still has one.
        let l = z_only(6, 3, 2, &[0; 50]);
        assert!(l.owned.iter().all(|b| b.z.1 > b.z.0), "{:?}", l.owned);
        assert_eq!(l.owned[2].z.1, 6);
        // Centres past the top count in the top layer.
        assert_eq!(z_only(10, 2, 1, &[50, 50, 50]).owned[1].z.1, 10);
    }

    #[test]
    fn a_grid_tiles_the_box_and_wraps_its_halo_on_a_periodic_y() {
        let dims = Dims::new(100, 60, 40, true, true);
        let l = Layout::of_grid(dims, (3, 2), (5, 4), &[]).unwrap();
        assert_eq!(l.owned.len(), 6);
        // Rank iz·ry + iy: y fastest.
        assert_eq!(
            l.owned[1],
            Block {
                z: (0, 20),
                y: (20, 40)
            }
        );
        assert_eq!(
            l.owned[5],
            Block {
                z: (20, 40),
                y: (40, 60)
            }
        );
        let mut voxels = 0u64;
        for b in &l.owned {
            voxels += (b.z.1 - b.z.0) as u64 * (b.y.1 - b.y.0) as u64;
        }
        assert_eq!(voxels, 60 * 40);
        // The halo wraps past row 0 and row 60.
        assert_eq!(
            l.windows[0],
            Block {
                z: (0, 24),
                y: (-5, 25)
            }
        );
        assert_eq!(
            l.windows[5],
            Block {
                z: (16, 40),
                y: (35, 65)
            }
        );
        // Walls clip it; a halo that would hold every row holds them all.
        let walled = Dims::new(100, 60, 40, true, false);
        let l = Layout::of_grid(walled, (3, 1), (5, 4), &[]).unwrap();
        assert_eq!(l.windows[0].y, (0, 25));
        assert_eq!(l.windows[2].y, (35, 60));
        let l = Layout::of_grid(dims, (2, 1), (30, 4), &[]).unwrap();
        assert_eq!(l.windows[0].y, (0, 60));
        let e = Layout::of_grid(dims, (61, 1), (1, 1), &[]).unwrap_err();
        assert!(e.to_string().contains("61 MPI ranks along y"), "{e}");
    }

    #[test]
    fn the_shape_follows_the_slabs_and_strips_of_the_bed() {
        let dims = Dims::new(8192, 8192, 160, true, true);
        let room = |slabs, strips| Room {
            slabs,
            strips,
            thickness: 20,
            width: 20,
        };
        // A tall bed of many slabs keeps whole layers.
        assert_eq!(shape_for(dims, 2, room(15, 9)), (1, 2));
        assert_eq!(shape_for(dims, 16, room(20, 6)), (1, 16));
        // A monolayer (one slab) is cut in y only.
        assert_eq!(shape_for(dims, 2, room(1, 60)), (2, 1));
        assert_eq!(shape_for(dims, 64, room(1, 125)), (64, 1));
        // A bed of a few slabs: ranks along z up to its slabs.
        assert_eq!(shape_for(dims, 16, room(6, 21)), (4, 4));
        // No strips (a narrow box): z only, even beyond the slabs.
        assert_eq!(shape_for(dims, 4, room(1, 1)), (1, 4));
        assert_eq!(shapes(dims, 4, false), vec![(1, 4)]);
        assert_eq!(shapes(dims, 4, true), vec![(1, 4), (2, 2), (4, 1)]);
        assert_eq!(
            shapes(Dims::new(64, 3, 2, true, true), 7, true),
            vec![(1, 7)]
        );
        // At least a layer and a row per rank.
        let thin = Dims::new(64, 3, 2, true, true);
        assert_eq!(shape_for(thin, 6, room(1, 3)), (3, 2));
        let forced = Layout::chosen(dims, 6, (5, 5), &[], room(1, 1), Some((3, 2))).unwrap();
        assert_eq!(forced.grid, (3, 2));
        let e = Layout::chosen(dims, 6, (5, 5), &[], room(1, 1), Some((2, 2))).unwrap_err();
        assert!(e.to_string().contains("2x2 is 4 ranks"), "{e}");
    }
}
