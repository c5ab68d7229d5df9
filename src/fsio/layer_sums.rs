//! The CRC-32 of a box kept per chunk of whole layers, so that a checkpoint
//! checksums only the layers written since the last one (issue 22).
//!
//! The box is `nz` layers of `layer_words` words; a chunk is a run of
//! whole layers of about [`TARGET_CHUNK_BYTES`]. Each chunk keeps the
//! CRC-32 state of its bytes, or none when it must be recomputed; the
//! box's CRC is the chunks' states combined in order, the same value as one
//! pass over the whole box (`crc32fast::Hasher::combine`). Who wrote which
//! layers is the caller's to say ([`LayerSums::forget_layers`]): a chunk
//! that is not forgotten is trusted.

use super::checksum::crc32_words;
use rayon::prelude::*;
use std::ops::Range;

/// Bytes of a chunk, rounded to whole layers (at least one): small enough
/// that a shallow region of change costs little, large enough that the
/// combine of the chunks (a few microseconds each) stays negligible.
const TARGET_CHUNK_BYTES: usize = 1 << 20;

/// The per-chunk CRC-32 states of a box.
#[derive(Debug, Clone)]
pub struct LayerSums {
    layer_words: usize,
    layers_per_chunk: usize,
    nz: usize,
    chunks: Vec<Option<crc32fast::Hasher>>,
}

impl LayerSums {
    /// Sums of a box of `nz` layers of `layer_words` words, none known yet.
    pub fn new(layer_words: usize, nz: u32) -> LayerSums {
        LayerSums::with_chunk_bytes(layer_words, nz, TARGET_CHUNK_BYTES)
    }

    /// As [`LayerSums::new`], with chunks of about `chunk_bytes` (whole
    /// layers, at least one).
    pub fn with_chunk_bytes(layer_words: usize, nz: u32, chunk_bytes: usize) -> LayerSums {
        let layer_bytes = (layer_words * 8).max(1);
        let layers_per_chunk = (chunk_bytes / layer_bytes).max(1);
        let nz = nz as usize;
        LayerSums {
            layer_words,
            layers_per_chunk,
            nz,
            chunks: vec![None; nz.div_ceil(layers_per_chunk)],
        }
    }

    /// Marks layers `z0..z1` (clipped to the box) as written: their chunks
    /// are checksummed again by the next [`LayerSums::crc`].
    pub fn forget_layers(&mut self, z0: i64, z1: i64) {
        let z0 = z0.clamp(0, self.nz as i64) as usize;
        let z1 = z1.clamp(0, self.nz as i64) as usize;
        if z0 >= z1 {
            return;
        }
        let first = z0 / self.layers_per_chunk;
        let last = (z1 - 1) / self.layers_per_chunk;
        for chunk in &mut self.chunks[first..=last] {
            *chunk = None;
        }
    }

    /// Records that layers `z0..` hold only zero words (a new box above
    /// its fixed voxels): the chunks wholly within them get the sum of
    /// their length of zero bytes, which costs a few combines and reads
    /// nothing, so a new run's first checkpoint does not read its empty box.
    pub fn know_zero_from(&mut self, z0: u32) {
        let z0 = z0 as usize;
        let first = z0.div_ceil(self.layers_per_chunk);
        let chunk_bytes = (self.layers_per_chunk * self.layer_words * 8) as u64;
        let full = zero_bytes(chunk_bytes);
        let box_layers = self.nz;
        let per = self.layers_per_chunk;
        let layer_bytes = (self.layer_words * 8) as u64;
        for (i, chunk) in self.chunks.iter_mut().enumerate().skip(first) {
            let layers = ((i + 1) * per).min(box_layers) - i * per;
            *chunk = Some(if layers == per {
                full.clone()
            } else {
                zero_bytes(layers as u64 * layer_bytes)
            });
        }
    }

    /// Marks the whole box as written.
    pub fn forget_all(&mut self) {
        self.chunks.iter_mut().for_each(|c| *c = None);
    }

    /// Byte ranges of the box the next [`LayerSums::crc`] will read: the
    /// chunks not known, adjacent ones joined, in order.
    pub fn stale_ranges(&self) -> Vec<Range<usize>> {
        let chunk_bytes = self.layers_per_chunk * self.layer_words * 8;
        let box_bytes = self.nz * self.layer_words * 8;
        let mut ranges: Vec<Range<usize>> = Vec::new();
        for (i, _) in self.chunks.iter().enumerate().filter(|(_, c)| c.is_none()) {
            let r = i * chunk_bytes..((i + 1) * chunk_bytes).min(box_bytes);
            match ranges.last_mut() {
                Some(last) if last.end == r.start => last.end = r.end,
                _ => ranges.push(r),
            }
        }
        ranges
    }

    /// Bytes the next [`LayerSums::crc`] will read (the tests' measure).
    #[cfg(test)]
    fn stale_bytes(&self) -> u64 {
        self.stale_ranges().iter().map(|r| r.len() as u64).sum()
    }

    /// The CRC-32 of `words`, the box these sums belong to, recomputing
    /// the chunks not known (on every core) and combining all in order.
    pub fn crc(&mut self, words: &[u64]) -> u32 {
        assert_eq!(
            words.len(),
            self.layer_words * self.nz,
            "the sums belong to a box of another size"
        );
        let chunk_words = self.layers_per_chunk * self.layer_words;
        let stale: Vec<(usize, crc32fast::Hasher)> = self
            .chunks
            .iter()
            .enumerate()
            .filter(|(_, c)| c.is_none())
            .map(|(i, _)| i)
            .collect::<Vec<_>>()
            .into_par_iter()
            .map(|i| {
                let end = ((i + 1) * chunk_words).min(words.len());
                let part = &words[i * chunk_words..end];
                (i, hasher_of(part))
            })
            .collect();
        for (i, h) in stale {
            self.chunks[i] = Some(h);
        }
        let mut whole = crc32fast::Hasher::new();
        for chunk in self.chunks.iter().flatten() {
            whole.combine(chunk);
        }
        whole.finalize()
    }
}

/// The CRC-32 state of `n` zero bytes, built by doubling one zero byte
/// (O(log n) combines, nothing read).
fn zero_bytes(mut n: u64) -> crc32fast::Hasher {
    let mut out = crc32fast::Hasher::new();
    let mut block = crc32fast::Hasher::new();
    block.update(&[0]);
    while n > 0 {
        if n & 1 == 1 {
            out.combine(&block);
        }
        let twice = block.clone();
        block.combine(&twice);
        n >>= 1;
    }
    out
}

/// A CRC-32 state of `words` as the box file holds them, ready to combine.
fn hasher_of(words: &[u64]) -> crc32fast::Hasher {
    // crc32_words checksums a large chunk on every core; its value seeds a
    // state of the chunk's length.
    crc32fast::Hasher::new_with_initial_len(crc32_words(words), words.len() as u64 * 8)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fsio::checksum::crc32;

    fn words(n: usize, salt: u64) -> Vec<u64> {
        (0..n as u64)
            .map(|i| (i ^ salt).wrapping_mul(0x9E37_79B9_7F4A_7C15))
            .collect()
    }

    #[test]
    fn the_combined_sum_is_the_one_pass_checksum_and_follows_forgotten_layers() {
        // 300 layers of 1000 words: 131 layers per chunk, the last chunk short.
        let (layer_words, nz) = (1000, 300);
        let mut box_words = words(layer_words * nz, 1);
        let mut sums = LayerSums::new(layer_words, nz as u32);
        assert_eq!(sums.stale_bytes(), (layer_words * nz * 8) as u64);
        assert_eq!(
            sums.crc(&box_words),
            crc32(bytemuck::cast_slice(&box_words))
        );
        assert_eq!(sums.stale_bytes(), 0);

        // A write in layer 140 (the second chunk), told: the sum follows.
        box_words[140 * layer_words + 7] ^= 1 << 40;
        sums.forget_layers(140, 141);
        assert_eq!(sums.stale_bytes(), (131 * layer_words * 8) as u64);
        let chunk = 131 * layer_words * 8;
        assert_eq!(sums.stale_ranges(), vec![chunk..2 * chunk]);
        assert_eq!(
            sums.crc(&box_words),
            crc32(bytemuck::cast_slice(&box_words))
        );

        // A write in the short last chunk, told with a range past the top.
        box_words[299 * layer_words] ^= 1;
        sums.forget_layers(290, 400);
        sums.forget_layers(0, 1);
        let box_bytes = layer_words * nz * 8;
        assert_eq!(sums.stale_ranges(), vec![0..chunk, 2 * chunk..box_bytes]);
        assert_eq!(
            sums.crc(&box_words),
            crc32(bytemuck::cast_slice(&box_words))
        );

        // A write not told is not seen: the chunk is trusted.
        let told = sums.crc(&box_words);
        box_words[3] ^= 1;
        assert_eq!(sums.crc(&box_words), told);
        sums.forget_all();
        assert_eq!(
            sums.crc(&box_words),
            crc32(bytemuck::cast_slice(&box_words))
        );
    }

    #[test]
    fn sums_of_zeros_need_no_reading() {
        for n in [0u64, 1, 2, 7, 64, 1000, 4096 + 3] {
            let mut h = crc32fast::Hasher::new();
            h.update(&vec![0u8; n as usize]);
            assert_eq!(zero_bytes(n).finalize(), h.finalize(), "{n}");
        }
        // 10 layers of 3 words in chunks of 4 layers (the last of 2),
        // zero from layer 4. Known zero from layer 5, the chunk of layers
        // 4..8 begins below it and is read with that of 0..4; from layer
        // 4, only 0..4 is read.
        let mut w = words(30, 3);
        w[12..].iter_mut().for_each(|v| *v = 0);
        let mut sums = LayerSums::with_chunk_bytes(3, 10, 4 * 24);
        sums.know_zero_from(5);
        assert_eq!(sums.stale_bytes(), 2 * 4 * 24);
        assert_eq!(sums.crc(&w), crc32_words(&w));
        let mut sums = LayerSums::with_chunk_bytes(3, 10, 4 * 24);
        sums.know_zero_from(4);
        assert_eq!(sums.stale_bytes(), 4 * 24);
        assert_eq!(sums.crc(&w), crc32_words(&w));
        let mut all = LayerSums::with_chunk_bytes(3, 10, 4 * 24);
        all.know_zero_from(0);
        assert_eq!(all.stale_bytes(), 0);
        assert_eq!(all.crc(&[0; 30]), crc32_words(&[0; 30]));
    }

    #[test]
    fn empty_and_reversed_ranges_forget_nothing() {
        let mut sums = LayerSums::new(4, 10);
        let w = words(40, 2);
        sums.crc(&w);
        sums.forget_layers(5, 5);
        sums.forget_layers(7, 3);
        sums.forget_layers(-10, 0);
        sums.forget_layers(10, 20);
        assert_eq!(sums.stale_bytes(), 0);
    }
}
