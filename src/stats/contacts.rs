//! Contacts and coordination numbers. Two particles touch when a voxel of
//! one is face-adjacent to a voxel of the other (they share a voxel face;
//! edge and corner neighbours do not count), across periodic boundaries
//! too. The coordination number of a particle is how many other particles
//! it touches; the floor and the walls are counted apart, not as contacts.
//!
//! [`count`] finds them from the particles' shells on every core
//! ([`super::touching`]), with an index of a few bytes per particle
//! ([`super::owners`]); where that index does not fit the memory budget, or
//! a particle is wider than a periodic box, from label slabs ([`contacts`]):
//! the owners of the voxels re-drawn from the particle table into a label
//! slab of whole layers ([`super::labels`]), one slab at a time, with one
//! layer more on top for the contacts across the slab's upper face, the
//! memory the slab's, bounded by the budget given, whatever the box. Both
//! give the same contacts.

use super::count;
use super::labels::{self, ZIndex};
use super::owners::Owners;
use super::packing::Packing;
use super::region::Region;
use super::shells::Shells;
use crate::error::{Error, Result, Setting};
use rayon::prelude::*;
use serde::Serialize;

/// What [`Contacts`] counts, in words (also written to `summary.json`).
pub const DEFINITION: &str = "particles touch when a voxel of one shares a face with a voxel of the other (periodic boundaries included); \
     a particle's coordination number is how many others it touches; floor and walls are not counted as contacts";

/// The contacts of a packing.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Contacts {
    pub definition: &'static str,
    /// Particles measured.
    pub particles: u64,
    /// Touching pairs of particles.
    pub pairs: u64,
    /// Mean coordination number (2·pairs / particles); `null` without
    /// particles.
    pub mean: Option<f64>,
    /// The largest coordination number.
    pub max: u32,
    /// Particles with coordination number k, at index k.
    pub distribution: Vec<u64>,
    /// Particles with a voxel on the floor (z = 0).
    pub touching_floor: u64,
    /// Particles with a voxel against a wall (x or y at the box's edge on a
    /// wall axis).
    pub touching_wall: u64,
    /// Layers per label slab, and the bytes of that slab; 0 layers when
    /// the contacts were found from the particles' shells, with the bytes
    /// of the index of their owners.
    pub slab_layers: u32,
    pub slab_bytes: u64,
    /// Coordination number of each particle, by index in the table.
    #[serde(skip)]
    pub coordination: Vec<u32>,
    /// Whether each particle touches the floor, by index in the table.
    #[serde(skip)]
    pub floor: Vec<bool>,
    /// Whether each particle touches a wall, by index in the table.
    #[serde(skip)]
    pub wall: Vec<bool>,
    /// The touching pairs as indices into the table, `(a, b)` with
    /// `a < b`, sorted.
    #[serde(skip)]
    pub pair_list: Vec<(u32, u32)>,
}

/// Counts the contacts of `packing` within `budget_bytes`: from the
/// particles' shells (`shells`) when the index of their owners fits the
/// budget and every particle is narrower than the box on a periodic axis,
/// else from label slabs ([`contacts`]). The result does not depend on the
/// way.
pub fn count(packing: &Packing, shells: &Shells, budget_bytes: u64) -> Result<Contacts> {
    let n = packing.particles.len();
    check_labels(n)?;
    let bytes = Owners::bytes_for(packing, shells);
    if bytes > budget_bytes || !Owners::fits(packing, shells) {
        return contacts(packing, &ZIndex::new(packing), budget_bytes);
    }
    let owners = Owners::new(packing, shells);
    let found = super::touching::find(packing, shells, &owners);
    Ok(finish(n, found.keys, found.floor, found.wall, 0, bytes))
}

/// Labels hold table indices + 1 in a `u32`.
fn check_labels(n: usize) -> Result<()> {
    if n >= u32::MAX as usize {
        return Err(Error::value(
            "particles",
            format!("{n} particles; labels hold at most {}", u32::MAX - 1),
        ));
    }
    Ok(())
}

/// Counts the contacts of `packing`, with label blocks of at most
/// `budget_bytes`: slabs of whole layers when two layers of `u32` labels
/// fit, else bands of rows of one layer (and the one above), at least two
/// rows of two layers, else an [`Error::Setting`] of the memory budget.
/// The result does not depend on the budget.
pub fn contacts(packing: &Packing, index: &ZIndex, budget_bytes: u64) -> Result<Contacts> {
    let d = packing.dims();
    let n = packing.particles.len();
    check_labels(n)?;
    let (nx, ny, nz) = (d.nx as usize, d.ny as usize, d.nz as usize);
    let row_bytes = nx as u64 * 4;
    let layer_bytes = row_bytes * ny as u64;
    let fit = budget_bytes / layer_bytes;
    // Layers per slab (plus one on top) and rows per band (plus one, and
    // row 0 again for a periodic y when the band does not hold it).
    let (k, band) = if fit >= 2 {
        (((fit - 1) as usize).min(nz).max(1), ny)
    } else {
        let rows = (budget_bytes / (2 * row_bytes)).saturating_sub(2) as usize;
        if rows < 1 {
            return Err(Error::setting(
                Setting::MemoryBudget,
                format!(
                    "{:.1} MiB is too small: counting contacts needs two layers of u32 labels ({:.1} MiB for a box of {} x {} voxels per layer), or three rows of two of them ({:.3} MiB)",
                    budget_bytes as f64 / (1 << 20) as f64,
                    (2 * layer_bytes) as f64 / (1 << 20) as f64,
                    d.nx,
                    d.ny,
                    (6 * row_bytes) as f64 / (1 << 20) as f64,
                ),
            ));
        }
        (1, rows.min(ny))
    };
    let held = (k + 1).min(nz);
    let held_rows = if band == ny { ny } else { band + 1 };
    let wrap_rows = usize::from(band < ny && d.periodic_y);
    let mut buf = vec![0u32; held * held_rows * nx];
    let mut wrap = vec![0u32; held * wrap_rows * nx];
    let mut floor = vec![false; n];
    let mut wall = vec![false; n];
    let mut keys: Vec<u64> = Vec::new();
    let walls = [!d.periodic_x, !d.periodic_y];
    // No particle reaches the layers at and above `top`: no contact there.
    let top_layer = index.top().clamp(0, nz as i64) as usize;
    for z0 in (0..top_layer).step_by(k) {
        let z1 = (z0 + k).min(nz);
        let top = (z1 + 1).min(nz);
        // A slab that no particle may cover holds no contact: its labels
        // are not cleared, drawn nor scanned (in a wide box whose
        // particles are still high up, most of it).
        if index.near(z0 as u32, top as u32).next().is_none() {
            continue;
        }
        for y0 in (0..ny).step_by(band) {
            let y1 = (y0 + band).min(ny);
            let rows = if band == ny {
                ny
            } else {
                (y1 + 1).min(ny) - y0
            };
            let cells = (top - z0) * rows * nx;
            let labels_of = |buf: &mut [u32], y: [usize; 2]| {
                buf.fill(0);
                let block = Region {
                    x: [0, d.nx],
                    y: [y[0] as u32, y[1] as u32],
                    z: [z0 as u32, top as u32],
                };
                labels::draw(packing, index, &block, buf, |i, _| i as u32 + 1);
            };
            labels_of(&mut buf[..cells], [y0, y0 + rows]);
            // Row 0, the +y neighbour of the last row on a periodic axis.
            let wrapped = (y1 == ny && y0 > 0 && wrap_rows > 0).then(|| {
                let cells = (top - z0) * nx;
                labels_of(&mut wrap[..cells], [0, 1]);
                &wrap[..cells]
            });
            let block = Block {
                labels: &buf[..cells],
                wrap: wrapped,
                z0,
                top,
                y0,
                rows,
            };
            let grid = packing.grid;
            // Runs of rows are scanned on every core, each on its own
            // list; the lists are joined in order.
            let tasks: Vec<(usize, usize)> = (0..z1 - z0)
                .flat_map(|zl| (y0..y1).step_by(SCAN_ROWS).map(move |y| (zl, y)))
                .collect();
            let found: Vec<LayerContacts> = tasks
                .into_par_iter()
                .map(|(zl, y)| scan_rows(grid, &block, zl, [y, (y + SCAN_ROWS).min(y1)], walls))
                .collect();
            // Each block's pairs are made unique on their own (a pair shows
            // once per face it shares), the whole list once at the end.
            let mut block_keys: Vec<u64> = Vec::new();
            for f in found {
                block_keys.extend_from_slice(&f.keys);
                f.floor.iter().for_each(|&i| floor[i as usize] = true);
                f.wall.iter().for_each(|&i| wall[i as usize] = true);
            }
            block_keys.sort_unstable();
            block_keys.dedup();
            keys.append(&mut block_keys);
        }
    }
    keys.sort_unstable();
    keys.dedup();
    let slab_bytes = ((buf.len() + wrap.len()) * 4) as u64;
    Ok(finish(n, keys, floor, wall, k as u32, slab_bytes))
}

/// The [`Contacts`] of `n` particles from their touching pairs `keys`
/// (sorted, unique, `(a + 1) << 32 | (b + 1)` for table indices `a < b`)
/// and whether each is on the floor and against a wall.
fn finish(
    n: usize,
    keys: Vec<u64>,
    floor: Vec<bool>,
    wall: Vec<bool>,
    slab_layers: u32,
    slab_bytes: u64,
) -> Contacts {
    // Sorted and unique: the keys order as the pairs do.
    let pair_list: Vec<(u32, u32)> = keys
        .iter()
        .map(|&k| ((k >> 32) as u32 - 1, (k & 0xffff_ffff) as u32 - 1))
        .collect();
    drop(keys);
    let mut coordination = vec![0u32; n];
    for &(a, b) in &pair_list {
        coordination[a as usize] += 1;
        coordination[b as usize] += 1;
    }
    let max = coordination.iter().copied().max().unwrap_or(0);
    let mut distribution = vec![0u64; max as usize + 1];
    for &c in &coordination {
        distribution[c as usize] += 1;
    }
    if n == 0 {
        distribution.clear();
    }
    Contacts {
        definition: DEFINITION,
        particles: n as u64,
        pairs: pair_list.len() as u64,
        mean: (n > 0).then(|| 2.0 * pair_list.len() as f64 / n as f64),
        max,
        distribution,
        touching_floor: floor.iter().filter(|&&f| f).count() as u64,
        touching_wall: wall.iter().filter(|&&f| f).count() as u64,
        slab_layers,
        slab_bytes,
        coordination,
        floor,
        wall,
        pair_list,
    }
}

/// What rows of a label block show: touching pairs (as keys
/// `min << 32 | max` of labels), and the table indices of the particles on
/// the floor and against a wall, each possibly more than once.
struct LayerContacts {
    keys: Vec<u64>,
    floor: Vec<u32>,
    wall: Vec<u32>,
}

/// Rows scanned by one task.
const SCAN_ROWS: usize = 64;

/// A block of labels: layers `z0..top` of the box, rows `y0..y0 + rows`,
/// all of x (x fastest), and, when the block is a band that does not hold
/// row 0 of a periodic y, that row of the same layers.
struct Block<'a> {
    labels: &'a [u32],
    wrap: Option<&'a [u32]>,
    z0: usize,
    top: usize,
    y0: usize,
    rows: usize,
}

/// The contacts of rows `y[0]..y[1]` of layer `z0 + zl` of `block` with
/// their neighbours at +x, +y and +z, periodic axes wrapping; `walls` says
/// whether x and y have walls. Only the voxels set in the box are visited:
/// a label is drawn only where a particle's voxel is.
fn scan_rows(
    grid: &crate::grid::Grid,
    block: &Block,
    zl: usize,
    y: [usize; 2],
    walls: [bool; 2],
) -> LayerContacts {
    let d = grid.dims();
    let (nx, ny) = (d.nx as usize, d.ny as usize);
    let labels = block.labels;
    let layer = block.rows * nx;
    let [wall_x, wall_y] = walls;
    let z = block.z0 + zl;
    let mut out = LayerContacts {
        keys: Vec::new(),
        floor: Vec::new(),
        wall: Vec::new(),
    };
    let mut last = u64::MAX;
    let mut add = |keys: &mut Vec<u64>, a: u32, b: u32| {
        if b != 0 && b != a {
            let key = ((a.min(b) as u64) << 32) | a.max(b) as u64;
            if key != last {
                keys.push(key);
                last = key;
            }
        }
    };
    for y in y[0]..y[1] {
        let row = (zl * block.rows + (y - block.y0)) * nx;
        // The labels of the +y neighbour row, if it is not a wall.
        let next_row: Option<&[u32]> = if y + 1 < ny {
            Some(&labels[row + nx..row + 2 * nx])
        } else if !wall_y && ny > 1 {
            match block.wrap {
                Some(w) => Some(&w[zl * nx..(zl + 1) * nx]),
                None => {
                    let r0 = zl * block.rows * nx;
                    Some(&labels[r0..r0 + nx])
                }
            }
        } else {
            None
        };
        let edge_y = wall_y && (y == 0 || y == ny - 1);
        for (wi, &word) in count::row(grid, y as u32, z as u32).iter().enumerate() {
            let mut bits = word;
            while bits != 0 {
                let x = wi * 64 + bits.trailing_zeros() as usize;
                bits &= bits - 1;
                let a = labels[row + x];
                if a == 0 {
                    continue;
                }
                let ai = a - 1;
                if z == 0 {
                    out.floor.push(ai);
                }
                if edge_y || (wall_x && (x == 0 || x == nx - 1)) {
                    out.wall.push(ai);
                }
                if x + 1 < nx {
                    add(&mut out.keys, a, labels[row + x + 1]);
                } else if !wall_x && nx > 1 {
                    add(&mut out.keys, a, labels[row]);
                }
                if let Some(r) = next_row {
                    add(&mut out.keys, a, r[x]);
                }
                if z + 1 < block.top {
                    add(&mut out.keys, a, labels[row + layer + x]);
                }
            }
        }
    }
    out
}

/// Mean coordination number of the particles for which `select` holds,
/// with their count; `None` for the mean when there are none.
pub fn mean_of(c: &Contacts, select: impl Fn(usize) -> bool) -> (u64, Option<f64>) {
    let (mut n, mut sum) = (0u64, 0u64);
    for (i, &k) in c.coordination.iter().enumerate() {
        if select(i) {
            n += 1;
            sum += k as u64;
        }
    }
    (n, (n > 0).then(|| sum as f64 / n as f64))
}
/// Per species and in the bulk region, particles per coordination number.
pub fn coordination_counts(packing: &Packing, m: &super::Measures) -> (Vec<Vec<u64>>, Vec<u64>) {
    let k = m.contacts.max as usize + 1;
    let mut species = vec![vec![0u64; k]; packing.species];
    let mut bulk = vec![0u64; k];
    for (i, p) in packing.particles.iter().enumerate() {
        let c = m.contacts.coordination[i] as usize;
        species[p.species as usize][c] += 1;
        if m.in_bulk[i] {
            bulk[c] += 1;
        }
    }
    (species, bulk)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::Engine;
    use crate::scene::Setup;

    /// Bands of rows find the contacts whole layers find, across the
    /// periodic y border too, in a settled bed (walls on x, periodic y).
    #[test]
    fn bands_of_rows_find_what_whole_layers_find() {
        let setup = Setup::parse(
            "seed = 3\n[box]\nnx = 48\nny = 40\nnz = 40\nx = \"wall\"\ny = \"periodic\"\n\
             [insertion]\nper_event = 8\nevery = 2\n\
             [[species]]\nshape = \"sphere\"\ndiameter = 7\ncount = 150\n\
             [stop]\nmax_steps = 600\n",
        )
        .unwrap();
        let mut engine = Engine::in_memory(setup).unwrap();
        engine.run(|_| {});
        let packing = Packing::of_engine(&engine);
        let index = ZIndex::new(&packing);
        let whole = contacts(&packing, &index, 1 << 24).unwrap();
        assert!(whole.pairs > 30, "{} pairs", whole.pairs);
        let row = 48 * 4;
        for rows in [1, 2, 3, 7, 39] {
            // Two layers of the band, its extra row and row 0 again.
            let budget = 2 * (rows + 2) * row;
            let c = contacts(&packing, &index, budget as u64).unwrap();
            assert_eq!(c.slab_layers, 1);
            assert!(c.slab_bytes <= budget as u64);
            assert_eq!(c.pair_list, whole.pair_list, "{rows} rows");
            assert_eq!(c.floor, whole.floor, "{rows} rows");
            assert_eq!(c.wall, whole.wall, "{rows} rows");
        }
    }
}
