//! `verify`'s pass over the box, within a memory budget and on every core:
//! the box is cut into blocks of whole rows (a few layers, all of their
//! rows or a band of them), and each block of `box.bits` is read, its bytes
//! checksummed, and compared with the same block re-drawn from the fixed
//! voxels and the particles that reach into it — never two whole boxes in
//! memory. The file's CRC-32 is the blocks' sums combined in file order
//! (the value of one pass over the file).
//!
//! The particles of each block are found once, before the pass: a
//! counting sort of the table's indices by the blocks their bounds touch
//! (4 bytes per particle and block it touches).

use crate::catalog::Catalog;
use crate::fixed::Fixed;
use crate::grid::{Dims, SegList};
use crate::particle::Particle;
use rayon::prelude::*;
use std::fs::File;
use std::io;
use std::os::unix::fs::FileExt;

/// Most layers a block holds when a layer does not fit whole: thin enough
/// that a band of rows is wide, thick enough that a particle is drawn into
/// few blocks.
const MAX_BAND_LAYERS: u32 = 16;

/// Bytes of a block at most, however large the budget: a block is read
/// and compared while the other threads do theirs.
const MAX_BLOCK_BYTES: u64 = 64 << 20;

/// How the box is cut: blocks of `layers` layers by `rows` rows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Blocks {
    dims: Dims,
    pub layers: u32,
    pub rows: u32,
}

impl Blocks {
    /// The cut of a box of `dims` for `threads` threads that each hold two
    /// blocks (the file's and the re-drawn) within `budget` bytes: whole
    /// layers where one fits, else bands of rows of up to
    /// [`MAX_BAND_LAYERS`] layers; at least one row.
    pub fn plan(dims: Dims, budget: u64, threads: usize) -> Blocks {
        let row_bytes = dims.wpr as u64 * 8;
        let block = (budget / (2 * threads.max(1) as u64)).min(MAX_BLOCK_BYTES);
        let rows_fit = (block / row_bytes).max(1);
        let (layers, rows) = if rows_fit >= dims.ny as u64 {
            let layers = (rows_fit / dims.ny as u64).min(dims.nz as u64) as u32;
            // At least one block per thread where the box allows.
            let spread = dims.nz.div_ceil(threads.max(1) as u32).max(1);
            (layers.min(spread).max(1), dims.ny)
        } else {
            let layers = (rows_fit / 256).clamp(1, MAX_BAND_LAYERS as u64) as u32;
            let layers = layers.min(dims.nz.max(1));
            let rows = (rows_fit / layers as u64).clamp(1, dims.ny as u64) as u32;
            (layers, rows)
        };
        Blocks { dims, layers, rows }
    }

    /// Blocks along z and along y.
    fn counts(&self) -> (usize, usize) {
        (
            self.dims.nz.div_ceil(self.layers) as usize,
            self.dims.ny.div_ceil(self.rows) as usize,
        )
    }

    /// Bytes one block holds at most.
    #[cfg(test)]
    fn block_bytes(&self) -> u64 {
        self.layers as u64 * self.rows as u64 * self.dims.wpr as u64 * 8
    }

    /// Layers `[z0, z1)` and rows `[y0, y1)` of block `b`.
    fn bounds(&self, b: usize) -> ([u32; 2], [u32; 2]) {
        let (_, nyb) = self.counts();
        let (bz, by) = ((b / nyb) as u32, (b % nyb) as u32);
        let z0 = bz * self.layers;
        let y0 = by * self.rows;
        (
            [z0, (z0 + self.layers).min(self.dims.nz)],
            [y0, (y0 + self.rows).min(self.dims.ny)],
        )
    }

    /// Calls `f(b)` for each block `b` that the bounds of `segs` at
    /// `origin` touch (rows wrapped on a periodic y), each once.
    fn touched(&self, segs: &SegList, origin: [i64; 3], mut f: impl FnMut(usize)) {
        let d = self.dims;
        let (nz, ny) = (d.nz as i64, d.ny as i64);
        let z0 = (origin[2] + segs.lo[2]).clamp(0, nz);
        let z1 = (origin[2] + segs.hi[2]).clamp(0, nz);
        if z0 >= z1 {
            return;
        }
        let (ylo, yhi) = (origin[1] + segs.lo[1], origin[1] + segs.hi[1]);
        // Up to two row ranges inside 0..ny.
        let mut ranges = [(0i64, 0i64); 2];
        if d.periodic_y && yhi - ylo >= ny {
            ranges[0] = (0, ny);
        } else if d.periodic_y {
            let a = ylo.rem_euclid(ny);
            let b = a + (yhi - ylo);
            ranges[0] = (a, b.min(ny));
            if b > ny {
                ranges[1] = (0, b - ny);
            }
        } else {
            ranges[0] = (ylo.clamp(0, ny), yhi.clamp(0, ny));
        }
        if ranges[0].0 >= ranges[0].1 {
            return;
        }
        let (_, nyb) = self.counts();
        let rows = self.rows as i64;
        let span = |(a, b): (i64, i64)| (a / rows, (b - 1) / rows);
        let first = span(ranges[0]);
        for bz in (z0 / self.layers as i64)..=((z1 - 1) / self.layers as i64) {
            for by in first.0..=first.1 {
                f(bz as usize * nyb + by as usize);
            }
            if ranges[1].0 < ranges[1].1 {
                // The wrapped rows; a block the first range holds is not
                // called twice.
                let (lo, hi) = span(ranges[1]);
                for by in (lo..=hi).filter(|by| !(first.0..=first.1).contains(by)) {
                    f(bz as usize * nyb + by as usize);
                }
            }
        }
    }
}

/// What to re-draw: the fixed voxels and the particles of the table.
pub struct Redraw<'a> {
    pub fixed: Option<&'a Fixed>,
    pub catalog: &'a Catalog,
    pub particles: &'a [Particle],
}

/// The first voxel where the file and the re-drawn box differ, and how
/// many do.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Difference {
    /// Voxels (bits) that differ.
    pub bits: u64,
    /// Index of the first word that differs, in the whole box.
    pub word: u64,
    /// Its lowest differing bit.
    pub bit: u32,
}

/// What the pass found.
#[derive(Debug, Clone, Default)]
pub struct Pass {
    /// CRC-32 of the box file (when a file was read).
    pub file_crc: Option<u32>,
    /// Solid voxels of the re-drawn box (when re-drawn).
    pub solid: u64,
    /// Where the file differs from the re-drawn box (both given).
    pub difference: Option<Difference>,
}

/// One block's findings.
struct BlockOut {
    /// The CRC-32 state of each of its layers' rows, bottom first.
    pieces: Vec<crc32fast::Hasher>,
    solid: u64,
    difference: Option<Difference>,
}

/// Reads `file` (the box file, of exactly `dims` words; `None`: none to
/// read) and re-draws `redraw` (`None`: nothing to draw) block by block,
/// cut as `blocks`, on the current rayon pool.
pub fn pass(
    dims: Dims,
    blocks: Blocks,
    file: Option<&File>,
    redraw: Option<&Redraw>,
) -> io::Result<Pass> {
    let (nzb, nyb) = blocks.counts();
    let count = nzb * nyb;
    // The particles of each block: a counting sort by block.
    let (starts, members) = match redraw {
        Some(r) => members_by_block(&blocks, r, count),
        None => (vec![0; count + 1], Vec::new()),
    };
    let outs: Vec<BlockOut> = (0..count)
        .into_par_iter()
        .map(|b| {
            let mine = &members[starts[b] as usize..starts[b + 1] as usize];
            one_block(dims, &blocks, b, file, redraw, mine)
        })
        .collect::<io::Result<_>>()?;
    let mut out = Pass::default();
    if file.is_some() {
        // File order: layer by layer, and in each layer its bands of rows.
        let mut whole = crc32fast::Hasher::new();
        for z in 0..dims.nz as usize {
            let (bz, k) = (z / blocks.layers as usize, z % blocks.layers as usize);
            for by in 0..nyb {
                whole.combine(&outs[bz * nyb + by].pieces[k]);
            }
        }
        out.file_crc = Some(whole.finalize());
    }
    for o in &outs {
        out.solid += o.solid;
        if let Some(d) = o.difference {
            out.difference = Some(match out.difference {
                None => d,
                Some(e) => Difference {
                    bits: e.bits + d.bits,
                    ..if d.word < e.word { d } else { e }
                },
            });
        }
    }
    Ok(out)
}

/// The table's indices grouped by the blocks their particles touch:
/// `members[starts[b]..starts[b + 1]]` are block `b`'s.
fn members_by_block(blocks: &Blocks, r: &Redraw, count: usize) -> (Vec<u32>, Vec<u32>) {
    let mut starts = vec![0u32; count + 1];
    for p in r.particles {
        let segs = &r.catalog.get(p.species, p.orient).full;
        blocks.touched(segs, p.origin(), |b| starts[b + 1] += 1);
    }
    for b in 0..count {
        starts[b + 1] += starts[b];
    }
    let mut fill = starts.clone();
    let mut members = vec![0u32; starts[count] as usize];
    for (i, p) in r.particles.iter().enumerate() {
        let segs = &r.catalog.get(p.species, p.orient).full;
        blocks.touched(segs, p.origin(), |b| {
            members[fill[b] as usize] = i as u32;
            fill[b] += 1;
        });
    }
    (starts, members)
}

/// Reads, re-draws and compares block `b`, whose particles are `mine`.
fn one_block(
    d: Dims,
    blocks: &Blocks,
    b: usize,
    file: Option<&File>,
    redraw: Option<&Redraw>,
    mine: &[u32],
) -> io::Result<BlockOut> {
    let ([z0, z1], [y0, y1]) = blocks.bounds(b);
    let (rows, wpr) = ((y1 - y0) as usize, d.wpr);
    let band = rows * wpr;
    let words = (z1 - z0) as usize * band;
    let mut out = BlockOut {
        pieces: Vec::new(),
        solid: 0,
        difference: None,
    };
    let mut drawn = vec![0u64; if redraw.is_some() { words } else { 0 }];
    if let Some(r) = redraw {
        if let Some(f) = r.fixed {
            draw_fixed(d, f, [z0, z1], [y0, y1], &mut drawn);
        }
        for &i in mine {
            let p = &r.particles[i as usize];
            let segs = &r.catalog.get(p.species, p.orient).full;
            draw_clipped(d, segs, p.origin(), [z0, z1], [y0, y1], &mut drawn);
        }
        out.solid = drawn.iter().map(|w| w.count_ones() as u64).sum();
    }
    let Some(file) = file else {
        return Ok(out);
    };
    let mut read = vec![0u64; words];
    for (k, z) in (z0..z1).enumerate() {
        let at = ((z as u64 * d.ny as u64 + y0 as u64) * wpr as u64) * 8;
        let part = &mut read[k * band..(k + 1) * band];
        let bytes: &mut [u8] = bytemuck::cast_slice_mut(part);
        file.read_exact_at(bytes, at)?;
        let mut h = crc32fast::Hasher::new();
        h.update(bytes);
        out.pieces.push(h);
    }
    if redraw.is_none() {
        return Ok(out);
    }
    let mut diff: Option<Difference> = None;
    for (i, (a, b)) in read.iter().zip(&drawn).enumerate() {
        let x = a ^ b;
        if x == 0 {
            continue;
        }
        let bits = x.count_ones() as u64;
        match &mut diff {
            Some(e) => e.bits += bits,
            None => {
                let (k, rest) = (i / band, i % band);
                let (row, w) = (rest / wpr, rest % wpr);
                let word = ((z0 as u64 + k as u64) * d.ny as u64 + y0 as u64 + row as u64)
                    * wpr as u64
                    + w as u64;
                diff = Some(Difference {
                    bits,
                    word,
                    bit: x.trailing_zeros(),
                });
            }
        }
    }
    out.difference = diff;
    Ok(out)
}

/// Sets the fixed voxels of layers `zs` and rows `ys` in `words`, which
/// hold those rows of those layers.
fn draw_fixed(d: Dims, f: &Fixed, zs: [u32; 2], ys: [u32; 2], words: &mut [u64]) {
    let (nx, wpr) = (d.nx as usize, d.wpr);
    let rows = (ys[1] - ys[0]) as usize;
    let tops = f.tops();
    for z in zs[0]..zs[1] {
        for y in ys[0]..ys[1] {
            let row = ((z - zs[0]) as usize * rows + (y - ys[0]) as usize) * wpr;
            let col = &tops[y as usize * nx..(y as usize + 1) * nx];
            for (w, chunk) in col.chunks(64).enumerate() {
                let mut bits = 0u64;
                for (b, &t) in chunk.iter().enumerate() {
                    bits |= ((t > z) as u64) << b;
                }
                words[row + w] |= bits;
            }
        }
    }
}

/// Draws the voxels of `segs` at `origin` that fall in layers `zs` and
/// rows `ys` into `words` (those rows of those layers), wrapping periodic
/// axes and leaving out what lies outside the box.
fn draw_clipped(
    d: Dims,
    segs: &SegList,
    origin: [i64; 3],
    zs: [u32; 2],
    ys: [u32; 2],
    words: &mut [u64],
) {
    let (nx, ny) = (d.nx as i64, d.ny as i64);
    let rows = (ys[1] - ys[0]) as usize;
    let wpr = d.wpr;
    for s in &segs.segs {
        let z = origin[2] + s.dz as i64;
        if z < zs[0] as i64 || z >= zs[1] as i64 {
            continue;
        }
        let mut y = origin[1] + s.dy as i64;
        if d.periodic_y {
            y = y.rem_euclid(ny);
        }
        if y < ys[0] as i64 || y >= ys[1] as i64 {
            continue;
        }
        let row = ((z - zs[0] as i64) as usize * rows + (y - ys[0] as i64) as usize) * wpr;
        let row = &mut words[row..row + wpr];
        let mut x = origin[0] + s.x as i64;
        let mut bits = s.bits;
        if d.periodic_x {
            x = x.rem_euclid(nx);
        } else if x < 0 {
            if -x >= 64 {
                continue;
            }
            bits >>= -x;
            x = 0;
        }
        // Runs that never pass nx: the rest wraps to x = 0 (periodic) or
        // lies outside the box.
        while bits != 0 && x < nx {
            let room = nx - x;
            let run = if room >= 64 {
                bits
            } else {
                bits & ((1u64 << room) - 1)
            };
            or_run(row, x as usize, run);
            if room >= 64 || !d.periodic_x {
                break;
            }
            bits >>= room;
            x = 0;
        }
    }
}

/// ORs `bits` (bit 0 at voxel `x`; none past the row's last voxel) into
/// the row.
#[inline]
fn or_run(row: &mut [u64], x: usize, bits: u64) {
    let (w, sh) = (x / 64, (x % 64) as u32);
    row[w] |= bits << sh;
    let hi = (bits >> 1) >> (63 - sh);
    if hi != 0 {
        row[w + 1] |= hi;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::Engine;
    use crate::fsio::checksum::crc32_words;
    use crate::scene::Setup;

    /// A packed periodic box with turned cuboids and spheres (rows wrap on
    /// x and y), cut every way from one row per block to whole layers:
    /// the pass finds the box's CRC, its solid voxels, no difference, and
    /// a flipped bit at its word.
    #[test]
    fn every_cut_finds_the_same_sum_and_the_flipped_bit() {
        let text = "seed = 4\n[box]\nnx = 70\nny = 23\nnz = 30\n[stop]\nmax_steps = 120\n\
                    [[species]]\nshape = \"sphere\"\ndiameter = 7\ncount = 30\n\
                    [[species]]\nshape = \"cuboid\"\nsize = [11, 3, 4]\ncount = 30\n\
                    [species.rotation]\nstep = 30\ninitial = \"random\"\n";
        let mut engine = Engine::in_memory(Setup::parse(text).unwrap()).unwrap();
        engine.run(|_| {});
        let d = engine.grid().dims();
        let mut words = engine.grid().words().to_vec();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("box");
        std::fs::write(&path, bytemuck::cast_slice::<u64, u8>(&words)).unwrap();
        let r = Redraw {
            fixed: None,
            catalog: engine.catalog(),
            particles: engine.particles(),
        };
        let solid: u64 = words.iter().map(|w| w.count_ones() as u64).sum();
        let row = d.wpr as u64 * 8;
        for budget in [0, 2 * row, 14 * row, 2 * 23 * row * 3, 1 << 30] {
            for threads in [1, 3] {
                let blocks = Blocks::plan(d, budget, threads);
                let file = File::open(&path).unwrap();
                let p = pass(d, blocks, Some(&file), Some(&r)).unwrap();
                assert_eq!(p.file_crc, Some(crc32_words(&words)), "{blocks:?}");
                assert_eq!(p.solid, solid, "{blocks:?}");
                assert_eq!(p.difference, None, "{blocks:?}");
            }
        }
        // One bit flipped at (x, y, z) = (65, 11, 9): found at its word.
        let (w, b) = d.locate(65, 11, 9);
        words[w] ^= 1 << b;
        std::fs::write(&path, bytemuck::cast_slice::<u64, u8>(&words)).unwrap();
        for budget in [0, 14 * row, 1 << 30] {
            let blocks = Blocks::plan(d, budget, 2);
            let file = File::open(&path).unwrap();
            let p = pass(d, blocks, Some(&file), Some(&r)).unwrap();
            let diff = p.difference.expect("the flipped bit");
            assert_eq!((diff.bits, diff.word, diff.bit), (1, w as u64, b));
            assert_eq!(p.file_crc, Some(crc32_words(&words)));
        }
    }

    #[test]
    fn a_small_budget_cuts_bands_of_rows_and_a_large_one_whole_layers() {
        let d = Dims::new(40_000, 40_000, 128, true, true);
        let small = Blocks::plan(d, 256 << 20, 2);
        assert!(small.rows < d.ny && small.layers <= MAX_BAND_LAYERS);
        assert!(2 * 2 * small.block_bytes() <= 256 << 20);
        let d = Dims::new(290, 290, 480, true, true);
        let large = Blocks::plan(d, 1 << 30, 2);
        assert_eq!(large.rows, d.ny);
        assert!(large.layers >= 1 && large.layers <= 240);
        let one = Blocks::plan(d, 0, 4);
        assert_eq!((one.layers, one.rows), (1, 1));
    }
}
