//! CRC-32 checksums (the IEEE polynomial of zlib and PNG, via `crc32fast`)
//! of the files of a run folder, so that a changed, truncated or foreign
//! file is told apart from the one a checkpoint wrote.

use rayon::prelude::*;
use std::fs::File;
use std::io::{self, Read};
use std::path::Path;

/// Bytes each thread checksums at a time when a box is checksummed in
/// parallel; boxes up to twice this are checksummed on the calling thread.
const PARALLEL_CHUNK: usize = 8 << 20;

/// The CRC-32 of `bytes`.
pub fn crc32(bytes: &[u8]) -> u32 {
    crc32fast::hash(bytes)
}

/// The CRC-32 of box words as they lie in `box.bits`: little-endian `u64`
/// (the in-memory layout on the little-endian machines voxpack runs on).
/// A large box is checksummed in chunks on every core (rayon), and the
/// chunks' CRCs combined in order: the same value as one pass.
pub fn crc32_words(words: &[u64]) -> u32 {
    let bytes: &[u8] = bytemuck::cast_slice(words);
    if bytes.len() <= 2 * PARALLEL_CHUNK {
        return crc32(bytes);
    }
    let parts: Vec<crc32fast::Hasher> = bytes
        .par_chunks(PARALLEL_CHUNK)
        .map(|chunk| {
            let mut h = crc32fast::Hasher::new();
            h.update(chunk);
            h
        })
        .collect();
    let mut whole = crc32fast::Hasher::new();
    for part in &parts {
        whole.combine(part);
    }
    whole.finalize()
}

/// The length and CRC-32 of the file `path`, read in chunks.
pub fn crc32_file(path: &Path) -> io::Result<(u64, u32)> {
    let mut file = File::open(path)?;
    let mut hasher = crc32fast::Hasher::new();
    let mut buf = vec![0u8; 1 << 20];
    let mut len = 0u64;
    loop {
        let n = file.read(&mut buf)?;
        if n == 0 {
            break;
        }
        hasher.update(&buf[..n]);
        len += n as u64;
    }
    Ok((len, hasher.finalize()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_parallel_checksum_of_a_large_box_is_the_one_pass_checksum() {
        // Not a whole number of chunks, so the last chunk is short.
        let words: Vec<u64> = (0..(5 * PARALLEL_CHUNK / 8 + 12_345) as u64)
            .map(|i| i.wrapping_mul(0x9E37_79B9_7F4A_7C15))
            .collect();
        let one_pass = crc32(bytemuck::cast_slice(&words));
        assert_eq!(crc32_words(&words), one_pass);
        assert_eq!(
            crc32_words(&words[..100]),
            crc32(bytemuck::cast_slice(&words[..100]))
        );
    }

    #[test]
    fn known_value_and_words_match_bytes() {
        // The check value of CRC-32/ISO-HDLC.
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        let words = [1u64, 0x0102_0304_0506_0708];
        let mut bytes = Vec::new();
        for w in words {
            bytes.extend_from_slice(&w.to_le_bytes());
        }
        assert_eq!(crc32_words(&words), crc32(&bytes));
    }

    #[test]
    fn file_checksum_equals_memory_checksum() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("f");
        let data: Vec<u8> = (0..3_000_000u32).map(|i| (i * 7 % 251) as u8).collect();
        std::fs::write(&path, &data).unwrap();
        assert_eq!(
            crc32_file(&path).unwrap(),
            (data.len() as u64, crc32(&data))
        );
    }
}
