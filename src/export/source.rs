//! The values of a slab of the exported region, filled layer block by
//! layer block: occupancy or pore space unpacked from the box words, or
//! particle ids or
//! species re-drawn from the particle table into the slab (a label view of
//! the slab only, see [`crate::stats::labels`]).

use super::Data;
use crate::stats::labels::{self, ZIndex};
use crate::stats::{Packing, Region};

/// A value type of an export: `u8` or `u32`, written little-endian.
pub trait Value: Copy + Default + bytemuck::Pod + Send {
    /// The value with its bytes in big-endian order (for legacy VTK).
    fn to_be(self) -> Self;
    /// `v`, which fits.
    fn from_u32(v: u32) -> Self;
}

impl Value for u8 {
    fn to_be(self) -> u8 {
        self
    }
    fn from_u32(v: u32) -> u8 {
        v as u8
    }
}

impl Value for u32 {
    fn to_be(self) -> u32 {
        u32::to_be(self)
    }
    fn from_u32(v: u32) -> u32 {
        v
    }
}

/// Fills `slab` with the values of the layers `block.z` of the region
/// (x and y of `block` are the region's): x fastest, then y, then z.
pub fn fill<T: Value>(
    packing: &Packing,
    index: Option<&ZIndex>,
    data: Data,
    block: &Region,
    slab: &mut [T],
) {
    let cells = block.voxels() as usize;
    let slab = &mut slab[..cells];
    fill_layers(packing, index, data, block, slab);
}

/// [`fill`], where `solid[z]` says whether layer `z` may hold a solid
/// voxel ([`Packing::solid_layers`]): the runs of layers that hold none
/// (above the bed, in a wide box nearly all) get the value of void
/// without the box being read or a particle looked for.
pub fn fill_skipping<T: Value>(
    packing: &Packing,
    index: Option<&ZIndex>,
    data: Data,
    block: &Region,
    slab: &mut [T],
    solid: &[bool],
) {
    let layer = (block.x[1] - block.x[0]) as usize * (block.y[1] - block.y[0]) as usize;
    let void = T::from_u32((data == Data::Pores) as u32);
    let mut z = block.z[0];
    while z < block.z[1] {
        // The next run of layers alike.
        let kind = solid[z as usize];
        let mut end = z + 1;
        while end < block.z[1] && solid[end as usize] == kind {
            end += 1;
        }
        let from = (z - block.z[0]) as usize * layer;
        let part = &mut slab[from..from + (end - z) as usize * layer];
        if kind {
            let run = Region {
                x: block.x,
                y: block.y,
                z: [z, end],
            };
            fill_layers(packing, index, data, &run, part);
        } else {
            part.fill(void);
        }
        z = end;
    }
}

/// [`fill`] into `slab`, which holds exactly the block.
fn fill_layers<T: Value>(
    packing: &Packing,
    index: Option<&ZIndex>,
    data: Data,
    block: &Region,
    slab: &mut [T],
) {
    match data {
        Data::Occupancy | Data::Pores => {
            // A pore is a clear bit; fixed voxels are set bits, so solid.
            let pore = data == Data::Pores;
            let d = packing.dims();
            let words = packing.grid.words();
            let rx = (block.x[1] - block.x[0]) as usize;
            let mut i = 0;
            for z in block.z[0]..block.z[1] {
                for y in block.y[0]..block.y[1] {
                    let row = (z as usize * d.ny as usize + y as usize) * d.wpr;
                    let out = &mut slab[i..i + rx];
                    for (k, v) in out.iter_mut().enumerate() {
                        let x = block.x[0] as usize + k;
                        let bit = (words[row + x / 64] >> (x % 64) & 1) as u32;
                        *v = T::from_u32(bit ^ pore as u32);
                    }
                    i += rx;
                }
            }
            if !pore {
                // Fixed voxels (container, base) are 255, not 1.
                labels::draw_fixed(packing, block, slab, T::from_u32(labels::FIXED_U8));
            }
        }
        Data::Labels | Data::Species => {
            slab.fill(T::default());
            let index = index.expect("labels are drawn through a z index");
            if data == Data::Labels {
                labels::draw_fixed(packing, block, slab, T::from_u32(labels::FIXED_LABEL));
                labels::draw(packing, index, block, slab, |_, p| {
                    T::from_u32(p.id.saturating_add(1))
                });
            } else {
                labels::draw_fixed(packing, block, slab, T::from_u32(labels::FIXED_U8));
                // The scene's species, not its size classes.
                labels::draw(packing, index, block, slab, |_, p| {
                    T::from_u32(packing.scene_species(p.species) as u32 + 1)
                });
            }
        }
    }
}
