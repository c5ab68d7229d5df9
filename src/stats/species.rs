//! The voxels of each species: in the box, in the bulk region and per
//! layer, counted along each particle's rows of voxels.

use super::bulk::Bulk;
use super::count::{mask_below, mask_from};
use super::free::Columns;
use super::packing::{Packing, for_each_row};
use super::shells::Shells;
use crate::particle::Particle;
use crate::sprite::Sprite;
use rayon::prelude::*;
use serde::Serialize;
use std::ops::ControlFlow;

/// The voxels of one species.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpeciesFraction {
    /// Particles of the species in the box.
    pub particles: u64,
    /// Their solid voxels.
    pub solid_voxels: u64,
    /// Their solid voxels over the voxels of the box.
    pub box_fraction: f64,
    /// Their solid voxels inside the bulk region.
    pub bulk_solid_voxels: u64,
    /// Those over the voxels of the bulk region; `null` without one.
    pub bulk_fraction: Option<f64>,
    /// Their solid voxels in each layer, bottom first.
    #[serde(skip)]
    pub layers: Vec<u64>,
}

/// Bits of `bits` (bit `i` is voxel `x0 + i`) whose voxel lies in `lo..hi`.
fn bits_within(x0: u32, bits: u64, lo: u32, hi: u32) -> u64 {
    if hi <= x0 || lo >= x0 + 64 || lo >= hi {
        return 0;
    }
    let a = lo.saturating_sub(x0);
    let b = (hi - x0).min(64);
    bits & mask_from(a) & mask_below(b)
}

/// Per-species voxels of `packing`: in the box, in the bulk region `bulk`
/// (when there is one) and per layer, counted on every core (sums of
/// integers, the same in any order).
pub fn species_fractions(packing: &Packing, bulk: Option<&Bulk>) -> Vec<SpeciesFraction> {
    species_fractions_with(packing, &Shells::new(packing), bulk)
}

/// [`species_fractions`] of `packing`, whose distinct sprites are those
/// of `shells`: a particle that lies whole in the box, and whole inside or
/// outside the bulk region, is counted from its sprite's voxels per layer,
/// the others row by row.
pub fn species_fractions_with(
    packing: &Packing,
    shells: &Shells,
    bulk: Option<&Bulk>,
) -> Vec<SpeciesFraction> {
    let d = packing.dims();
    let per_layer: Vec<Vec<u64>> = shells.distinct().iter().map(|s| layer_counts(s)).collect();
    let empty = || -> Vec<SpeciesFraction> {
        (0..packing.species)
            .map(|_| SpeciesFraction {
                particles: 0,
                solid_voxels: 0,
                box_fraction: 0.0,
                bulk_solid_voxels: 0,
                bulk_fraction: None,
                layers: vec![0; d.nz as usize],
            })
            .collect()
    };
    let mut out = (0..packing.particles.len())
        .into_par_iter()
        .with_min_len(1024)
        .fold(empty, |mut out, i| {
            let p = &packing.particles[i];
            let s = &mut out[p.species as usize];
            let sprite = shells.sprite(i);
            match place(packing, sprite, p, bulk) {
                Some((z0, inside)) => {
                    s.particles += 1;
                    s.solid_voxels += sprite.voxels;
                    for (k, &n) in per_layer[shells.slot(i)].iter().enumerate() {
                        s.layers[z0 + k] += n;
                    }
                    s.bulk_solid_voxels += match inside {
                        Some(true) => sprite.voxels,
                        Some(false) => 0,
                        None => bulk_voxels(packing, bulk, p),
                    };
                }
                None => add(packing, bulk, p, s),
            }
            out
        })
        .reduce(empty, |mut a, b| {
            for (s, t) in a.iter_mut().zip(b) {
                s.particles += t.particles;
                s.solid_voxels += t.solid_voxels;
                s.bulk_solid_voxels += t.bulk_solid_voxels;
                for (l, m) in s.layers.iter_mut().zip(t.layers) {
                    *l += m;
                }
            }
            a
        });
    // Fractions of the free voxels: the box less the fixed ones.
    let free = d.voxels() - packing.fixed.map_or(0, |f| f.voxels());
    for s in &mut out {
        s.box_fraction = s.solid_voxels as f64 / free.max(1) as f64;
        s.bulk_fraction = bulk.map(|b| s.bulk_solid_voxels as f64 / b.voxels as f64);
    }
    out
}

/// Voxels of `sprite` per layer, from its lowest.
fn layer_counts(sprite: &Sprite) -> Vec<u64> {
    let f = &sprite.full;
    let mut n = vec![0u64; (f.hi[2] - f.lo[2]).max(0) as usize];
    for s in &f.segs {
        n[(s.dz as i64 - f.lo[2]) as usize] += s.bits.count_ones() as u64;
    }
    n
}

/// Where particle `p` (of sprite `sprite`) lies, when all its voxels lie
/// in the box: its lowest layer, and whether it lies whole inside the
/// bulk region (`Some(true)`), whole outside it or without one
/// (`Some(false)`), or neither or beside fixed voxels (`None`).
fn place(
    packing: &Packing,
    sprite: &Sprite,
    p: &Particle,
    bulk: Option<&Bulk>,
) -> Option<(usize, Option<bool>)> {
    let d = packing.dims();
    let f = &sprite.full;
    let o = p.origin();
    let lo: [i64; 3] = std::array::from_fn(|a| o[a] + f.lo[a]);
    let hi: [i64; 3] = std::array::from_fn(|a| o[a] + f.hi[a]);
    let size = [d.nx as i64, d.ny as i64, d.nz as i64];
    let periodic = [d.periodic_x, d.periodic_y, false];
    if (0..3).any(|a| !periodic[a] && (lo[a] < 0 || hi[a] > size[a])) {
        return None;
    }
    let Some(b) = bulk else {
        return Some((lo[2] as usize, Some(false)));
    };
    let bounds = [b.x, b.y, b.z].map(|r| [r[0] as i64, r[1] as i64]);
    // Per axis: Some(true) inside, Some(false) outside, None across.
    let mut side = [None; 3];
    for a in 0..3 {
        let [b0, b1] = bounds[a];
        let (mut l, mut h) = (lo[a], hi[a]);
        if periodic[a] {
            if b0 == 0 && b1 == size[a] {
                side[a] = Some(true);
                continue;
            }
            l = l.rem_euclid(size[a]);
            h = l + (hi[a] - lo[a]);
            if h > size[a] {
                continue;
            }
        }
        if l >= b0 && h <= b1 {
            side[a] = Some(true);
        } else if h <= b0 || l >= b1 {
            side[a] = Some(false);
        }
    }
    let inside = if side.contains(&Some(false)) {
        Some(false)
    } else if side.iter().all(|&s| s == Some(true)) && packing.fixed.is_none() {
        Some(true)
    } else {
        None
    };
    Some((lo[2] as usize, inside))
}

/// The voxels of particle `p` inside the bulk region `bulk`, row by row.
fn bulk_voxels(packing: &Packing, bulk: Option<&Bulk>, p: &Particle) -> u64 {
    let Some(b) = bulk else {
        return 0;
    };
    let mut n = 0;
    let segs = &packing.sprite(p).full;
    let _ = for_each_row(packing.dims(), segs, p.origin(), |y, z, x0, bits| {
        n += in_bulk(packing, b, y, z, x0, bits);
        ControlFlow::Continue(())
    });
    n
}

/// Adds the voxels of particle `p` to `s`, its species'.
fn add(packing: &Packing, bulk: Option<&Bulk>, p: &Particle, s: &mut SpeciesFraction) {
    let d = packing.dims();
    s.particles += 1;
    let segs = &packing.sprite(p).full;
    let _ = for_each_row(d, segs, p.origin(), |y, z, x0, bits| {
        let n = bits.count_ones() as u64;
        s.solid_voxels += n;
        s.layers[z as usize] += n;
        if let Some(b) = bulk {
            s.bulk_solid_voxels += in_bulk(packing, b, y, z, x0, bits);
        }
        ControlFlow::Continue(())
    });
}

/// The voxels of a row `bits` from `x0` (in row `y` of layer `z`) inside
/// the bulk region `b`.
fn in_bulk(packing: &Packing, b: &Bulk, y: u32, z: u32, x0: u32, bits: u64) -> u64 {
    if !(b.y[0]..b.y[1]).contains(&y) || !(b.z[0]..b.z[1]).contains(&z) {
        return 0;
    }
    let inside = bits_within(x0, bits, b.x[0], b.x[1]);
    let inside = Columns::of_bulk(b, packing.fixed).mask(y, z, x0, inside);
    inside.count_ones() as u64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bits_within_clips_to_the_range() {
        assert_eq!(bits_within(10, 0b1111, 11, 13), 0b0110);
        assert_eq!(bits_within(10, !0, 0, 100), !0);
        assert_eq!(bits_within(10, !0, 74, 100), 0);
        assert_eq!(bits_within(10, !0, 0, 10), 0);
        assert_eq!(bits_within(64, !0, 100, 128), !0 << 36);
    }
}
