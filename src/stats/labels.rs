//! Label views: which particle owns each voxel of a block of the box,
//! re-drawn from the particle table into a buffer the size of that block
//! only (a slab of layers, one slice), never a whole-box array.
//!
//! A [`ZIndex`] sorts the particles by the lowest layer they cover, so the
//! particles that reach into a slab are found by a binary search; each is
//! drawn row by row (see [`super::packing::for_each_row`]), clipped to the
//! block. The label of particle `i` of the table is what the caller's
//! `value` gives; the usual one is `id + 1`, with 0 for void.

use super::packing::{Packing, for_each_row};
use super::region::Region;
use crate::particle::Particle;
use std::ops::ControlFlow;

/// The particles ordered by the lowest layer they cover: 8 bytes a
/// particle.
#[derive(Debug, Clone)]
pub struct ZIndex {
    /// (lowest layer covered, index into the particle table), sorted.
    keyed: Vec<(i32, u32)>,
    /// The most layers any particle covers.
    tallest: i64,
    /// One above the highest layer any particle covers (0 without any).
    top: i64,
}

impl ZIndex {
    /// Bytes an index of `particles` particles holds.
    pub fn bytes_for(particles: usize) -> u64 {
        particles as u64 * std::mem::size_of::<(i32, u32)>() as u64
    }

    /// The index of `packing`'s particles.
    pub fn new(packing: &Packing) -> ZIndex {
        let mut keyed: Vec<(i32, u32)> = Vec::with_capacity(packing.particles.len());
        let (mut tallest, mut top) = (0, 0);
        for (i, p) in packing.particles.iter().enumerate() {
            let segs = &packing.sprite(p).full;
            let lo = p.pos[2] as i64 + segs.lo[2];
            tallest = tallest.max(segs.hi[2] - segs.lo[2]);
            top = top.max(p.pos[2] as i64 + segs.hi[2]);
            keyed.push((lo.clamp(i32::MIN as i64, i32::MAX as i64) as i32, i as u32));
        }
        keyed.sort_unstable();
        ZIndex {
            keyed,
            tallest,
            top,
        }
    }

    /// One above the highest layer any particle covers (0 without
    /// particles): the layers from it up hold no particle voxel.
    pub fn top(&self) -> i64 {
        self.top
    }

    /// Bytes the index holds (it lives as long as a whole pass).
    pub fn bytes(&self) -> usize {
        self.keyed.capacity() * std::mem::size_of::<(i32, u32)>()
    }

    /// Indices (into the table) of the particles that may cover a layer of
    /// `z0..z1`: those whose lowest layer lies within `tallest` below.
    pub fn near(&self, z0: u32, z1: u32) -> impl Iterator<Item = usize> + '_ {
        let from = z0 as i64 - self.tallest;
        let start = self.keyed.partition_point(|&(lo, _)| (lo as i64) < from);
        self.keyed[start..]
            .iter()
            .take_while(move |(lo, _)| (*lo as i64) < z1 as i64)
            .map(|&(_, i)| i as usize)
    }
}

/// Draws into `buf` the particles covering `block`, each voxel set to
/// `value(i, particle)` for particle `i` of the table; `buf` holds the block with x fastest, then y, then z
/// (`((z - z0)·ny + (y - y0))·nx + (x - x0)` for the block's sizes), and is
/// not cleared first. Returns how many voxels were drawn.
///
/// # Panics
/// If `buf` is smaller than the block.
pub fn draw<T: Copy>(
    packing: &Packing,
    index: &ZIndex,
    block: &Region,
    buf: &mut [T],
    value: impl Fn(usize, &Particle) -> T,
) -> u64 {
    let [sx, sy, _] = block.size().map(|n| n as usize);
    assert!(
        buf.len() as u64 >= block.voxels(),
        "a label buffer smaller than its block"
    );
    let d = packing.dims();
    let mut drawn = 0u64;
    for i in index.near(block.z[0], block.z[1]) {
        let p = &packing.particles[i];
        let segs = &packing.sprite(p).full;
        let (zlo, zhi) = (p.pos[2] as i64 + segs.lo[2], p.pos[2] as i64 + segs.hi[2]);
        if zhi <= block.z[0] as i64 || zlo >= block.z[1] as i64 {
            continue;
        }
        // A band of rows (a slice's) meets few of the particles of its
        // layers.
        let ylo = p.pos[1] as i64 + segs.lo[1];
        if !meets(ylo, segs.hi[1] - segs.lo[1], block.y, d.ny, d.periodic_y) {
            continue;
        }
        let v = value(i, p);
        let _ = for_each_row(d, segs, p.origin(), |y, z, x0, bits| {
            if !(block.z[0]..block.z[1]).contains(&z) || !(block.y[0]..block.y[1]).contains(&y) {
                return ControlFlow::Continue(());
            }
            let base = ((z - block.z[0]) as usize * sy + (y - block.y[0]) as usize) * sx;
            let mut bits = bits;
            while bits != 0 {
                let x = x0 + bits.trailing_zeros();
                bits &= bits - 1;
                if (block.x[0]..block.x[1]).contains(&x) {
                    buf[base + (x - block.x[0]) as usize] = v;
                    drawn += 1;
                }
            }
            ControlFlow::Continue(())
        });
    }
    drawn
}

/// Whether the rows `lo..lo + len` (wrapped on a periodic axis of `n`)
/// meet the rows `r[0]..r[1]` of the box.
fn meets(lo: i64, len: i64, r: [u32; 2], n: u32, periodic: bool) -> bool {
    let (r0, r1, n) = (r[0] as i64, r[1] as i64, n as i64);
    if !periodic {
        return lo < r1 && r0 < lo + len;
    }
    if len >= n {
        return true;
    }
    let l = lo.rem_euclid(n);
    let turn = |v: i64| if v < 0 { v + n } else { v };
    turn(r0 - l) < len || turn(l - r0) < r1 - r0
}

/// Label of a fixed voxel (container, base) in a `u32` label export.
pub const FIXED_LABEL: u32 = u32::MAX;
/// Value of a fixed voxel in a `u8` species or occupancy export.
pub const FIXED_U8: u32 = 255;

/// Sets every fixed voxel of `packing` inside `block` to `value` in `buf`
/// (laid out as for [`draw`]); returns how many. Nothing without fixed
/// voxels.
pub fn draw_fixed<T: Copy>(packing: &Packing, block: &Region, buf: &mut [T], value: T) -> u64 {
    let Some(f) = packing.fixed else {
        return 0;
    };
    let [sx, sy, _] = block.size().map(|n| n as usize);
    let mut n = 0;
    for y in block.y[0]..block.y[1] {
        for x in block.x[0]..block.x[1] {
            let top = f.top(x, y).min(block.z[1]);
            for z in block.z[0]..top {
                let i = ((z - block.z[0]) as usize * sy + (y - block.y[0]) as usize) * sx
                    + (x - block.x[0]) as usize;
                buf[i] = value;
                n += 1;
            }
        }
    }
    n
}

/// The label of a particle in a `u32` view: its id + 1 (0 is void).
pub fn id_label(_: usize, p: &Particle) -> u32 {
    p.id.saturating_add(1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::{Engine, redraw};
    use crate::scene::Setup;

    /// Labels of the whole box drawn slab by slab agree with the box: a
    /// voxel is labelled exactly when it is solid, and every particle's
    /// voxels carry its label.
    #[test]
    fn slabs_of_labels_match_the_box() {
        let text = "seed = 2\n[box]\nnx = 30\nny = 26\nnz = 40\nx = \"wall\"\n[stop]\nmax_steps = 150\n\
                    [[species]]\nshape = \"sphere\"\ndiameter = 7\ncount = 25\n\
                    [[species]]\nshape = \"cuboid\"\nsize = [9, 3, 4]\ncount = 25\n\
                    [species.rotation]\nstep = 30\ninitial = \"random\"\n";
        let mut engine = Engine::in_memory(Setup::parse(text).unwrap()).unwrap();
        engine.run(|_| {});
        let packing = Packing::of_engine(&engine);
        let index = ZIndex::new(&packing);
        let d = packing.dims();
        let g = engine.grid();
        let mut per_particle = vec![0u64; engine.particles().len()];
        for z0 in (0..d.nz).step_by(7) {
            let block = Region {
                x: [0, d.nx],
                y: [0, d.ny],
                z: [z0, (z0 + 7).min(d.nz)],
            };
            let mut buf = vec![0u32; block.voxels() as usize];
            draw(&packing, &index, &block, &mut buf, id_label);
            for z in block.z[0]..block.z[1] {
                for y in 0..d.ny {
                    for x in 0..d.nx {
                        let l = buf[(((z - z0) * d.ny + y) * d.nx + x) as usize];
                        assert_eq!(l != 0, g.get(x, y, z), "({x}, {y}, {z})");
                        if l != 0 {
                            per_particle[(l - 1) as usize] += 1;
                        }
                    }
                }
            }
        }
        for p in engine.particles() {
            assert_eq!(per_particle[p.id as usize], engine.sprite(p).voxels);
        }
        // A sub-block (a slice at y = 5, x 3..20) agrees with the full view.
        let block = Region {
            x: [3, 20],
            y: [5, 6],
            z: [0, d.nz],
        };
        let mut buf = vec![0u32; block.voxels() as usize];
        draw(&packing, &index, &block, &mut buf, id_label);
        let again = redraw(d, engine.catalog(), engine.particles());
        for z in 0..d.nz {
            for x in 3..20 {
                assert_eq!(buf[(z * 17 + x - 3) as usize] != 0, again.get(x, 5, z));
            }
        }
    }
}
