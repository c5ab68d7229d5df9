//! The voxels of each species: in the box, in the bulk region and per
//! layer, counted along each particle's rows of voxels.

use super::bulk::Bulk;
use super::count::{mask_below, mask_from};
use super::free::Columns;
use super::packing::{Packing, for_each_row};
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
/// (when there is one) and per layer.
pub fn species_fractions(packing: &Packing, bulk: Option<&Bulk>) -> Vec<SpeciesFraction> {
    let d = packing.dims();
    let mut out: Vec<SpeciesFraction> = (0..packing.species)
        .map(|_| SpeciesFraction {
            particles: 0,
            solid_voxels: 0,
            box_fraction: 0.0,
            bulk_solid_voxels: 0,
            bulk_fraction: None,
            layers: vec![0; d.nz as usize],
        })
        .collect();
    for p in packing.particles {
        let s = &mut out[p.species as usize];
        s.particles += 1;
        let segs = &packing.sprite(p).full;
        let _ = for_each_row(d, segs, p.origin(), |y, z, x0, bits| {
            let n = bits.count_ones() as u64;
            s.solid_voxels += n;
            s.layers[z as usize] += n;
            if let Some(b) = bulk
                && (b.y[0]..b.y[1]).contains(&y)
                && (b.z[0]..b.z[1]).contains(&z)
            {
                let inside = bits_within(x0, bits, b.x[0], b.x[1]);
                let inside = Columns::of_bulk(b, packing.fixed).mask(y, z, x0, inside);
                s.bulk_solid_voxels += inside.count_ones() as u64;
            }
            ControlFlow::Continue(())
        });
    }
    // Fractions of the free voxels: the box less the fixed ones.
    let free = d.voxels() - packing.fixed.map_or(0, |f| f.voxels());
    for s in &mut out {
        s.box_fraction = s.solid_voxels as f64 / free.max(1) as f64;
        s.bulk_fraction = bulk.map(|b| s.bulk_solid_voxels as f64 / b.voxels as f64);
    }
    out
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
