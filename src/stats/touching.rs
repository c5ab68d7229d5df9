//! The contacts of a packing found from its particles, on every core: each
//! particle's leading shells toward +x, +y and +z ([`super::shells`]) are
//! tested against the box, and each solid voxel they meet is given its
//! owner ([`super::owners`]). Two particles share a face exactly when one's
//! shell toward +x, +y or +z meets the other, so this finds the pairs the
//! label slabs of [`super::contacts`] find, reading only the box around the
//! particles (never the empty space above a bed) and holding no label
//! array. The pairs are sorted at the end, so they do not depend on the
//! order in which the threads find them.

use super::owners::{Entry, Owners, row_from};
use super::packing::{Packing, for_each_row};
use super::shells::{FACES, Shells};
use rayon::prelude::*;
use std::ops::ControlFlow;

/// Particles per task.
const CHUNK: usize = 2048;

/// What the shells find: the touching pairs as keys `(a + 1) << 32 | (b +
/// 1)` of table indices `a < b`, sorted and unique, and whether each
/// particle has a voxel on the floor and against a wall.
pub struct Found {
    pub keys: Vec<u64>,
    pub floor: Vec<bool>,
    pub wall: Vec<bool>,
}

/// The contacts of `packing` from its shells and the index `owners`.
pub fn find(packing: &Packing, shells: &Shells, owners: &Owners) -> Found {
    let n = packing.particles.len();
    // Particles in the order of the index's cells, so that a task's
    // particles, and the box and the entries they read, lie together.
    let parts: Vec<Vec<u64>> = owners
        .entries()
        .par_chunks(CHUNK)
        .map(|chunk| {
            let mut scratch = Scratch::default();
            let mut keys = Vec::new();
            for e in chunk {
                touching(
                    packing,
                    shells,
                    owners,
                    e.index as usize,
                    &mut scratch,
                    &mut keys,
                );
            }
            keys
        })
        .collect();
    let mut keys = Vec::with_capacity(parts.iter().map(|p| p.len()).sum());
    for k in parts {
        keys.extend_from_slice(&k);
    }
    keys.par_sort_unstable();
    keys.dedup();
    let (floor, wall) = (0..n)
        .into_par_iter()
        .with_min_len(1024)
        .map(|i| edges(packing, shells, i))
        .unzip();
    Found { keys, floor, wall }
}

/// What one task reuses from particle to particle.
#[derive(Default)]
struct Scratch {
    cells: [Vec<usize>; 3],
    near: Vec<Entry>,
    /// The neighbours found of the particle at hand.
    found: Vec<u32>,
}

/// Pushes onto `keys` the pairs of particle `i` with the particles its
/// shells toward +x, +y and +z meet.
fn touching(
    packing: &Packing,
    shells: &Shells,
    owners: &Owners,
    i: usize,
    s: &mut Scratch,
    keys: &mut Vec<u64>,
) {
    let d = packing.dims();
    let grid = packing.grid;
    let words = grid.words();
    let p = &packing.particles[i];
    let full = &shells.sprite(i).full;
    let origin = p.origin();
    let lo: [i64; 3] = std::array::from_fn(|a| origin[a] + full.lo[a]);
    let hi: [i64; 3] = std::array::from_fn(|a| origin[a] + full.hi[a] + 1);
    owners.near(lo, hi, &mut s.cells, &mut s.near);
    s.near.retain(|e| e.index as usize != i);
    s.found.clear();
    if s.near.is_empty() {
        return;
    }
    let (near, found) = (&mut s.near, &mut s.found);
    for k in 0..FACES.len() {
        let (shell, off) = shells.lead(i, k);
        let at = [origin[0] + off[0], origin[1] + off[1], origin[2] + off[2]];
        let _ = for_each_row(d, shell, at, |y, z, x0, bits| {
            let idx = (z as usize * d.ny as usize + y as usize) * d.wpr + (x0 / 64) as usize;
            let sh = x0 % 64;
            let mut hit = (words[idx] >> sh) & bits;
            if sh > 0 && bits >> (64 - sh) != 0 {
                hit |= (words[idx + 1] << (64 - sh)) & bits;
            }
            // Each neighbour met takes all the voxels of the row it owns
            // at once.
            while hit != 0 {
                let b = hit.trailing_zeros();
                let u = [(x0 + b) as i64, y as i64, z as i64];
                match owner(shells, owners, near, u) {
                    Some((j, mask)) => {
                        hit &= !(mask << b);
                        if !found.contains(&j) {
                            found.push(j);
                        }
                    }
                    None => hit &= hit - 1,
                }
            }
            ControlFlow::Continue(())
        });
    }
    for &j in found.iter() {
        let (a, b) = ((i as u32).min(j) as u64, (i as u32).max(j) as u64);
        keys.push(((a + 1) << 32) | (b + 1));
    }
}

/// The particle among `near` that owns the voxel `u`, if any (a fixed
/// voxel has none), and its voxels of `u`'s row from `u` on (bit `t` is
/// the voxel `t` past `u` along x, unwrapped). The one found is moved to
/// the front, since the next rows of a shell most often meet it again.
fn owner(shells: &Shells, owners: &Owners, near: &mut [Entry], u: [i64; 3]) -> Option<(u32, u64)> {
    for k in 0..near.len() {
        let e = near[k];
        let Some(o) = owners.offset_in(&e, u) else {
            continue;
        };
        let full = &shells.distinct()[e.slot as usize].full;
        let v = [full.lo[0] + o[0], full.lo[1] + o[1], full.lo[2] + o[2]];
        let mask = row_from(full, v);
        if mask & 1 == 1 {
            near.swap(0, k);
            return Some((e.index, mask));
        }
    }
    None
}

/// Whether particle `i` has a voxel on the floor (z = 0), and one against
/// a wall (x or y at the box's edge on a wall axis).
fn edges(packing: &Packing, shells: &Shells, i: usize) -> (bool, bool) {
    let d = packing.dims();
    let full = &shells.sprite(i).full;
    let origin = packing.particles[i].origin();
    let lo: [i64; 3] = std::array::from_fn(|a| origin[a] + full.lo[a]);
    let hi: [i64; 3] = std::array::from_fn(|a| origin[a] + full.hi[a]);
    let (nx, ny) = (d.nx as i64, d.ny as i64);
    let near_wall = (!d.periodic_x && (lo[0] <= 0 || hi[0] >= nx))
        || (!d.periodic_y && (lo[1] <= 0 || hi[1] >= ny));
    if lo[2] > 0 && !near_wall {
        return (false, false);
    }
    let (mut floor, mut wall) = (false, false);
    let last = |x0: u32, bits: u64| x0 + 63 - bits.leading_zeros();
    let _ = for_each_row(d, full, origin, |y, z, x0, bits| {
        floor |= z == 0;
        wall |= !d.periodic_y && (y == 0 || y == d.ny - 1);
        wall |= !d.periodic_x && ((x0 == 0 && bits & 1 == 1) || last(x0, bits) == d.nx - 1);
        if floor && wall {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    });
    (floor, wall)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::Engine;
    use crate::scene::Setup;
    use crate::stats::contacts::{self, count};
    use crate::stats::labels::ZIndex;

    /// The shells find the pairs, floor and wall flags the label slabs
    /// find: periodic and walled boxes, turning platelets (sprites without
    /// shells), a container's fixed voxels, still falling and settled, and
    /// a periodic box narrower than a particle (which takes the labels).
    #[test]
    fn shells_find_what_label_slabs_find() {
        let scenes = [
            ("x = \"wall\"\ny = \"periodic\"", "", 40),
            ("x = \"periodic\"\ny = \"wall\"", "", 40),
            ("", "[container]\nshape = \"cylinder\"\ndiameter = 30\n", 40),
            ("x = \"wall\"\ny = \"wall\"", "", 40),
        ];
        for (axes, extra, side) in scenes {
            let text = format!(
                "seed = 4\n[box]\nnx = {side}\nny = 34\nnz = 50\n{axes}\n{extra}\
                 [insertion]\nper_event = 8\nevery = 3\n[stop]\nmax_steps = 400\n\
                 [[species]]\nshape = \"sphere\"\ndiameter = 6\ncount = 60\n\
                 [[species]]\nshape = \"cuboid\"\nsize = [9, 9, 2]\ncount = 40\n\
                 [species.rotation]\nstep = 15\ninitial = \"random\"\n"
            );
            let mut engine = Engine::in_memory(Setup::parse(&text).unwrap()).unwrap();
            for steps in [30, 400] {
                engine.extend_to(steps, true);
                engine.run(|_| {});
                let packing = Packing::of_engine(&engine);
                let shells = Shells::new(&packing);
                let labels = contacts::contacts(&packing, &ZIndex::new(&packing), 1 << 24).unwrap();
                let found = count(&packing, &shells, 1 << 24).unwrap();
                assert_eq!(found.slab_layers, 0, "{axes} {extra}: the shells' way");
                assert!(labels.pairs > 10 || steps == 30, "{} pairs", labels.pairs);
                assert_eq!(
                    found.pair_list, labels.pair_list,
                    "{axes} {extra} step {steps}"
                );
                assert_eq!(found.floor, labels.floor, "{axes} {extra} step {steps}");
                assert_eq!(found.wall, labels.wall, "{axes} {extra} step {steps}");
                assert_eq!(found.coordination, labels.coordination);
                // A budget below the index takes the labels (at least
                // three rows of two layers), with the same result.
                let index = Owners::bytes_for(&packing, &shells);
                let budget = (index - 1).max(24 * side as u64);
                let small = count(&packing, &shells, budget).unwrap();
                assert_eq!(small.slab_layers > 0, budget < index);
                assert_eq!(small.pair_list, labels.pair_list);
            }
        }
    }
}
