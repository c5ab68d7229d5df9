//! `particles.bin`: the particle table of a checkpoint, everything needed to
//! re-draw the box (DESIGN §1: identities live outside the bit box).
//!
//! Little-endian throughout. A 32-byte header, then one 24-byte record per
//! particle, by id:
//!
//! | offset | bytes | field |
//! |---|---|---|
//! | 0 | 8 | magic `VOXPTBL\0` |
//! | 8 | 4 | format version, `u32` (1) |
//! | 12 | 4 | record size in bytes, `u32` (24) |
//! | 16 | 8 | particle count, `u64` |
//! | 24 | 4 | CRC-32 of the records, `u32` |
//! | 28 | 4 | reserved, 0 |
//!
//! A record: `id: u32`, `species: u16`, 2 reserved bytes (0), `orient: u32`,
//! `x, y, z: i32` (the anchor, see [`Particle`]; negative where a turned
//! sprite's voxels lie above its anchor near the floor or a wall).

use super::atomic::bad_file;
use super::checksum::crc32;
use crate::error::Result;
use crate::particle::Particle;
use std::path::Path;

/// First bytes of every particle table.
pub const MAGIC: [u8; 8] = *b"VOXPTBL\0";
/// The table format this build writes and reads.
pub const VERSION: u32 = 1;
/// Bytes before the first record.
pub const HEADER_BYTES: usize = 32;
/// Bytes of one record.
pub const RECORD_BYTES: usize = 24;

/// The table of `particles` (in any order; written by id).
pub fn encode(particles: &[Particle]) -> Vec<u8> {
    let mut sorted = particles.to_vec();
    sorted.sort_unstable_by_key(|p| p.id);
    let mut records = Vec::with_capacity(sorted.len() * RECORD_BYTES);
    for p in &sorted {
        records.extend_from_slice(&p.id.to_le_bytes());
        records.extend_from_slice(&p.species.to_le_bytes());
        records.extend_from_slice(&0u16.to_le_bytes());
        records.extend_from_slice(&p.orient.to_le_bytes());
        for v in p.pos {
            records.extend_from_slice(&v.to_le_bytes());
        }
    }
    let mut out = Vec::with_capacity(HEADER_BYTES + records.len());
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(&(RECORD_BYTES as u32).to_le_bytes());
    out.extend_from_slice(&(sorted.len() as u64).to_le_bytes());
    out.extend_from_slice(&crc32(&records).to_le_bytes());
    out.extend_from_slice(&0u32.to_le_bytes());
    out.extend_from_slice(&records);
    out
}

/// The particles of the table `bytes`, read from `path` (named in every
/// error): a short, foreign, wrong-version or corrupted table is an error
/// that says which.
pub fn decode(path: &Path, bytes: &[u8]) -> Result<Vec<Particle>> {
    if bytes.len() < HEADER_BYTES {
        if !bytes.starts_with(&MAGIC[..bytes.len().min(8)]) {
            return Err(bad_file(
                path,
                "not a voxpack particle table (no `VOXPTBL` magic at its start)",
            ));
        }
        return Err(bad_file(
            path,
            format!(
                "truncated: {} bytes, shorter than its {HEADER_BYTES}-byte header",
                bytes.len()
            ),
        ));
    }
    if bytes[..8] != MAGIC {
        return Err(bad_file(
            path,
            "not a voxpack particle table (no `VOXPTBL` magic at its start)",
        ));
    }
    let u32_at = |o: usize| u32::from_le_bytes(bytes[o..o + 4].try_into().expect("4 bytes"));
    let version = u32_at(8);
    if version != VERSION {
        return Err(bad_file(
            path,
            format!(
                "particle table format version {version}; this voxpack reads version {VERSION}"
            ),
        ));
    }
    let record = u32_at(12);
    if record as usize != RECORD_BYTES {
        return Err(bad_file(
            path,
            format!("records of {record} bytes; version {VERSION} has {RECORD_BYTES}"),
        ));
    }
    let count = u64::from_le_bytes(bytes[16..24].try_into().expect("8 bytes"));
    let expected = count
        .checked_mul(RECORD_BYTES as u64)
        .and_then(|b| b.checked_add(HEADER_BYTES as u64))
        .ok_or_else(|| {
            bad_file(
                path,
                format!("corrupt header: a count of {count} particles"),
            )
        })?;
    let len = bytes.len() as u64;
    if len < expected {
        return Err(bad_file(
            path,
            format!(
                "truncated: {len} bytes, but its header promises {count} particles ({expected} bytes)"
            ),
        ));
    }
    if len > expected {
        return Err(bad_file(
            path,
            format!(
                "{} bytes after the last of its {count} particles (corrupt or appended to)",
                len - expected
            ),
        ));
    }
    let records = &bytes[HEADER_BYTES..];
    let (stored, actual) = (u32_at(24), crc32(records));
    if stored != actual {
        return Err(bad_file(
            path,
            format!("corrupt: the records' CRC-32 is {actual:08x}, its header says {stored:08x}"),
        ));
    }
    let particles = records
        .chunks_exact(RECORD_BYTES)
        .map(|r| {
            let u32_at = |o: usize| u32::from_le_bytes(r[o..o + 4].try_into().expect("4 bytes"));
            let u16_at = |o: usize| u16::from_le_bytes(r[o..o + 2].try_into().expect("2 bytes"));
            Particle {
                id: u32_at(0),
                species: u16_at(4),
                orient: u32_at(8),
                pos: [12, 16, 20]
                    .map(|o| i32::from_le_bytes(r[o..o + 4].try_into().expect("4 bytes"))),
            }
        })
        .collect();
    Ok(particles)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Vec<Particle> {
        (0..5u32)
            .rev()
            .map(|i| Particle {
                id: i,
                species: (i % 2) as u16,
                orient: i * 3 + 70_000,
                pos: [i as i32, 1000 + i as i32, -1 - i as i32],
            })
            .collect()
    }

    fn message(bytes: &[u8]) -> String {
        decode(Path::new("run/particles.bin"), bytes)
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn round_trip_by_id() {
        let bytes = encode(&sample());
        assert_eq!(bytes.len(), HEADER_BYTES + 5 * RECORD_BYTES);
        let back = decode(Path::new("t"), &bytes).unwrap();
        let mut expected = sample();
        expected.sort_by_key(|p| p.id);
        assert_eq!(back, expected);
        assert_eq!(decode(Path::new("t"), &encode(&[])).unwrap(), vec![]);
    }

    #[test]
    fn bad_tables_say_what_is_wrong() {
        let good = encode(&sample());
        let m = message(&good[..good.len() - 7]);
        assert!(
            m.starts_with("run/particles.bin: truncated: 145 bytes") && m.contains("5 particles"),
            "{m}"
        );
        assert!(message(&good[..10]).contains("shorter than its 32-byte header"));
        assert!(
            message(b"hello, world, this is not a table at all")
                .contains("not a voxpack particle table")
        );
        let mut v = good.clone();
        v[8] = 9;
        assert!(message(&v).contains("format version 9; this voxpack reads version 1"));
        let mut v = good.clone();
        v[HEADER_BYTES + 3] ^= 0x10;
        assert!(message(&v).contains("corrupt: the records' CRC-32"));
        let mut v = good.clone();
        v.push(0);
        assert!(message(&v).contains("1 bytes after the last"));
        let mut v = good;
        v[16..24].copy_from_slice(&u64::MAX.to_le_bytes());
        assert!(message(&v).contains("corrupt header"));
    }
}
