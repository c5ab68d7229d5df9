//! Contacts and coordination numbers. Two particles touch when a voxel of
//! one is face-adjacent to a voxel of the other (they share a voxel face;
//! edge and corner neighbours do not count), across periodic boundaries
//! too. The coordination number of a particle is how many other particles
//! it touches; the floor and the walls are counted apart, not as contacts.
//!
//! The owners of the voxels are re-drawn from the particle table into a
//! label slab of whole layers ([`super::labels`]), one slab at a time, with
//! one layer more on top for the contacts across the slab's upper face: the
//! memory is the slab's, bounded by the budget given, whatever the box.

use super::count;
use super::labels::{self, ZIndex};
use super::packing::Packing;
use super::region::Region;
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
    /// Layers per label slab, and the bytes of that slab.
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

/// Counts the contacts of `packing`, with label slabs of at most
/// `budget_bytes` (at least two layers of `u32` labels, else an
/// [`Error::Setting`] of the memory budget).
pub fn contacts(packing: &Packing, index: &ZIndex, budget_bytes: u64) -> Result<Contacts> {
    let d = packing.dims();
    let n = packing.particles.len();
    if n >= u32::MAX as usize {
        return Err(Error::value(
            "particles",
            format!("{n} particles; labels hold at most {}", u32::MAX - 1),
        ));
    }
    let (nx, ny, nz) = (d.nx as usize, d.ny as usize, d.nz as usize);
    let layer = nx * ny;
    let layer_bytes = layer as u64 * 4;
    let fit = budget_bytes / layer_bytes;
    if fit < 2 {
        return Err(Error::setting(
            Setting::MemoryBudget,
            format!(
                "{:.1} MiB is too small: counting contacts needs two layers of u32 labels, {:.1} MiB for a box of {} x {} voxels per layer",
                budget_bytes as f64 / (1 << 20) as f64,
                (2 * layer_bytes) as f64 / (1 << 20) as f64,
                d.nx,
                d.ny
            ),
        ));
    }
    // Layers per slab, plus one on top.
    let k = ((fit - 1) as usize).min(nz).max(1);
    let held = (k + 1).min(nz);
    let mut buf = vec![0u32; held * layer];
    let mut floor = vec![false; n];
    let mut wall = vec![false; n];
    let mut keys: Vec<u64> = Vec::new();
    let walls = [!d.periodic_x, !d.periodic_y];
    // No particle reaches the layers at and above `top`: no contact there.
    let top_layer = index.top().clamp(0, nz as i64) as usize;
    for z0 in (0..top_layer).step_by(k) {
        let z1 = (z0 + k).min(nz);
        let top = (z1 + 1).min(nz);
        let cells = (top - z0) * layer;
        let slab = &mut buf[..cells];
        slab.fill(0);
        let block = Region {
            x: [0, d.nx],
            y: [0, d.ny],
            z: [z0 as u32, top as u32],
        };
        labels::draw(packing, index, &block, slab, |i, _| i as u32 + 1);
        let slab = &buf[..cells];
        let grid = packing.grid;
        // The layers of a slab are scanned on every core, each on its own
        // list; the lists are joined in layer order.
        let found: Vec<LayerContacts> = (0..z1 - z0)
            .into_par_iter()
            .map(|zl| scan_layer(grid, slab, zl, z0, top, walls))
            .collect();
        for f in found {
            keys.extend_from_slice(&f.keys);
            f.floor.iter().for_each(|&i| floor[i as usize] = true);
            f.wall.iter().for_each(|&i| wall[i as usize] = true);
        }
        keys.sort_unstable();
        keys.dedup();
    }
    let pairs = keys;
    // Sorted and unique: the keys order as the pairs do.
    let pair_list: Vec<(u32, u32)> = pairs
        .iter()
        .map(|&k| ((k >> 32) as u32 - 1, (k & 0xffff_ffff) as u32 - 1))
        .collect();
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
    Ok(Contacts {
        definition: DEFINITION,
        particles: n as u64,
        pairs: pair_list.len() as u64,
        mean: (n > 0).then(|| 2.0 * pair_list.len() as f64 / n as f64),
        max,
        distribution,
        touching_floor: floor.iter().filter(|&&f| f).count() as u64,
        touching_wall: wall.iter().filter(|&&f| f).count() as u64,
        slab_layers: k as u32,
        slab_bytes: (held * layer * 4) as u64,
        coordination,
        floor,
        wall,
        pair_list,
    })
}

/// What one layer of a label slab shows: touching pairs (as keys
/// `min << 32 | max` of labels), and the table indices of the particles on
/// the floor and against a wall, each possibly more than once.
struct LayerContacts {
    keys: Vec<u64>,
    floor: Vec<u32>,
    wall: Vec<u32>,
}

/// The contacts of layer `zl` of `slab` (the labels of layers `z0..top` of
/// the box, x fastest) with its neighbours at +x, +y and +z, periodic axes
/// wrapping; `walls` says whether x and y have walls. Only the voxels set
/// in the box are visited: a label is drawn only where a particle's voxel
/// is.
fn scan_layer(
    grid: &crate::grid::Grid,
    slab: &[u32],
    zl: usize,
    z0: usize,
    top: usize,
    walls: [bool; 2],
) -> LayerContacts {
    let d = grid.dims();
    let (nx, ny) = (d.nx as usize, d.ny as usize);
    let layer = nx * ny;
    let [wall_x, wall_y] = walls;
    let z = z0 + zl;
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
    for y in 0..ny {
        let row = (zl * ny + y) * nx;
        let next_row = if y + 1 < ny {
            Some(row + nx)
        } else if !wall_y && ny > 1 {
            Some(zl * ny * nx)
        } else {
            None
        };
        let edge_y = wall_y && (y == 0 || y == ny - 1);
        for (wi, &word) in count::row(grid, y as u32, z as u32).iter().enumerate() {
            let mut bits = word;
            while bits != 0 {
                let x = wi * 64 + bits.trailing_zeros() as usize;
                bits &= bits - 1;
                let a = slab[row + x];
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
                    add(&mut out.keys, a, slab[row + x + 1]);
                } else if !wall_x && nx > 1 {
                    add(&mut out.keys, a, slab[row]);
                }
                if let Some(r) = next_row {
                    add(&mut out.keys, a, slab[r + x]);
                }
                if z + 1 < top {
                    add(&mut out.keys, a, slab[row + layer + x]);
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
