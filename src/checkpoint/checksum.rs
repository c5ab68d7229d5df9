//! CRC-32 checksums (the IEEE polynomial of zlib and PNG, via `crc32fast`)
//! of the files of a run folder, so that a changed, truncated or foreign
//! file is told apart from the one a checkpoint wrote.

use std::fs::File;
use std::io::{self, Read};
use std::path::Path;

/// The CRC-32 of `bytes`.
pub fn crc32(bytes: &[u8]) -> u32 {
    crc32fast::hash(bytes)
}

/// The CRC-32 of box words as they lie in `box.bits`: little-endian `u64`
/// (the in-memory layout on the little-endian machines voxpack runs on).
pub fn crc32_words(words: &[u64]) -> u32 {
    crc32(bytemuck::cast_slice(words))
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
