//! `particles.bin`: the particle table of a checkpoint, everything needed to
//! re-draw the box (identities live outside the bit box: docs/design.md, §1).
//!
//! Little-endian throughout. A 32-byte header, then one 24-byte record per
//! particle, by id, then (version 2, runs with sleeping) the change stamps:
//!
//! | offset | bytes | field |
//! |---|---|---|
//! | 0 | 8 | magic `VOXPTBL\0` |
//! | 8 | 4 | format version, `u32` (2; version 1 files are read too) |
//! | 12 | 4 | record size in bytes, `u32` (24) |
//! | 16 | 8 | particle count, `u64` |
//! | 24 | 4 | CRC-32 of everything after the header, `u32` |
//! | 28 | 4 | bytes of the stamp section after the records, `u32` (0: none; always 0 in version 1) |
//!
//! A record: `id: u32`, `species: u16`, 2 reserved bytes (0), `orient: u32`,
//! `x, y, z: i32` (the anchor, see [`Particle`]; negative where a turned
//! sprite's voxels lie above its anchor near the floor or a wall).
//!
//! The stamp section: `cell: u32` (side in voxels), `cells: u32 × 3` (per
//! axis), then one `u32` per cell, x fastest: the sleeping grid of the
//! engine (see `engine::Stamps`), which a resumed run needs to sleep and
//! wake exactly as the uninterrupted one.

use crate::error::{Error, Result};
use crate::fsio::checksum::crc32;
use crate::particle::Particle;
use std::path::Path;

/// First bytes of every particle table.
pub const MAGIC: [u8; 8] = *b"VOXPTBL\0";
/// The table format this build writes (it reads 1 too).
pub const VERSION: u32 = 2;
/// Bytes before the first record.
pub const HEADER_BYTES: usize = 32;
/// Bytes of one record.
pub const RECORD_BYTES: usize = 24;

/// The change stamps saved with a table.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StampSection {
    pub cell: u32,
    pub cells: [u32; 3],
    pub values: Vec<u32>,
}

/// A decoded table.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Table {
    pub particles: Vec<Particle>,
    pub stamps: Option<StampSection>,
}

/// The table of `particles` (in any order; written by id).
pub fn encode(particles: &[Particle]) -> Vec<u8> {
    encode_with(particles, None)
}

/// The table of `particles` and, for a run with sleeping, its stamps.
pub fn encode_with(particles: &[Particle], stamps: Option<&StampSection>) -> Vec<u8> {
    let mut records = vec![0u8; particles.len() * RECORD_BYTES];
    // A run's ids are 0..n without gaps, so each record goes straight to
    // its place (a million in a few milliseconds, no sorted copy); any
    // other set of ids is sorted.
    let n = particles.len();
    let mut seen = vec![false; n];
    let dense = particles.iter().all(|p| {
        let i = p.id as usize;
        i < n && !std::mem::replace(&mut seen[i], true)
    });
    drop(seen);
    let mut put = |slot: usize, p: &Particle| {
        let r = &mut records[slot * RECORD_BYTES..(slot + 1) * RECORD_BYTES];
        r[0..4].copy_from_slice(&p.id.to_le_bytes());
        r[4..6].copy_from_slice(&p.species.to_le_bytes());
        r[8..12].copy_from_slice(&p.orient.to_le_bytes());
        for (k, v) in p.pos.iter().enumerate() {
            r[12 + 4 * k..16 + 4 * k].copy_from_slice(&v.to_le_bytes());
        }
    };
    if dense {
        for p in particles {
            put(p.id as usize, p);
        }
    } else {
        let mut sorted = particles.to_vec();
        sorted.sort_unstable_by_key(|p| p.id);
        for (i, p) in sorted.iter().enumerate() {
            put(i, p);
        }
    }
    let section_start = records.len();
    if let Some(st) = stamps {
        for v in [st.cell, st.cells[0], st.cells[1], st.cells[2]] {
            records.extend_from_slice(&v.to_le_bytes());
        }
        records.extend_from_slice(bytemuck::cast_slice(&to_le(&st.values)));
    }
    let section = (records.len() - section_start) as u32;
    let mut out = Vec::with_capacity(HEADER_BYTES + records.len());
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(&(RECORD_BYTES as u32).to_le_bytes());
    out.extend_from_slice(&(n as u64).to_le_bytes());
    out.extend_from_slice(&crc32(&records).to_le_bytes());
    out.extend_from_slice(&section.to_le_bytes());
    out.extend_from_slice(&records);
    out
}

/// `values` as little-endian words.
fn to_le(values: &[u32]) -> Vec<u32> {
    values.iter().map(|v| v.to_le()).collect()
}

/// The particles of the table `bytes` (see [`decode_table`]).
pub fn decode(path: &Path, bytes: &[u8]) -> Result<Vec<Particle>> {
    Ok(decode_table(path, bytes)?.particles)
}

/// The table `bytes`, read from `path` (named in every error): a short,
/// foreign, wrong-version or corrupted table is an error that says which.
pub fn decode_table(path: &Path, bytes: &[u8]) -> Result<Table> {
    if bytes.len() < HEADER_BYTES {
        if !bytes.starts_with(&MAGIC[..bytes.len().min(8)]) {
            return Err(Error::corrupt(
                path,
                "not a voxpack particle table (no `VOXPTBL` magic at its start)",
            ));
        }
        return Err(Error::corrupt(
            path,
            format!(
                "truncated: {} bytes, shorter than its {HEADER_BYTES}-byte header",
                bytes.len()
            ),
        ));
    }
    if bytes[..8] != MAGIC {
        return Err(Error::corrupt(
            path,
            "not a voxpack particle table (no `VOXPTBL` magic at its start)",
        ));
    }
    let u32_at = |o: usize| u32::from_le_bytes(bytes[o..o + 4].try_into().expect("4 bytes"));
    let version = u32_at(8);
    if version != VERSION && version != 1 {
        return Err(Error::corrupt(
            path,
            format!(
                "particle table format version {version}; this voxpack reads versions 1 and {VERSION}"
            ),
        ));
    }
    let record = u32_at(12);
    if record as usize != RECORD_BYTES {
        return Err(Error::corrupt(
            path,
            format!("records of {record} bytes; version {VERSION} has {RECORD_BYTES}"),
        ));
    }
    let count = u64::from_le_bytes(bytes[16..24].try_into().expect("8 bytes"));
    let section = if version == 1 { 0 } else { u32_at(28) as u64 };
    let expected = count
        .checked_mul(RECORD_BYTES as u64)
        .and_then(|b| b.checked_add(HEADER_BYTES as u64 + section))
        .ok_or_else(|| {
            Error::corrupt(
                path,
                format!("corrupt header: a count of {count} particles"),
            )
        })?;
    let len = bytes.len() as u64;
    if len < expected {
        return Err(Error::corrupt(
            path,
            format!(
                "truncated: {len} bytes, but its header promises {count} particles{} ({expected} bytes)",
                if section > 0 {
                    format!(" and {section} bytes of change stamps")
                } else {
                    String::new()
                }
            ),
        ));
    }
    if len > expected {
        return Err(Error::corrupt(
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
        return Err(Error::corrupt(
            path,
            format!("corrupt: the records' CRC-32 is {actual:08x}, its header says {stored:08x}"),
        ));
    }
    let (records, section) = records.split_at(count as usize * RECORD_BYTES);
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
    let stamps = match section.len() {
        0 => None,
        n if n < 16 || n % 4 != 0 => {
            return Err(Error::corrupt(
                path,
                format!(
                    "a stamp section of {n} bytes; it needs a 16-byte head and whole u32 words"
                ),
            ));
        }
        _ => {
            let words: Vec<u32> = section
                .chunks_exact(4)
                .map(|w| u32::from_le_bytes(w.try_into().expect("4 bytes")))
                .collect();
            let (cell, cells) = (words[0], [words[1], words[2], words[3]]);
            let values = words[4..].to_vec();
            if cells.iter().map(|&c| c as u64).product::<u64>() != values.len() as u64 {
                return Err(Error::corrupt(
                    path,
                    format!(
                        "a stamp grid of {cells:?} cells holding {} values",
                        values.len()
                    ),
                ));
            }
            Some(StampSection {
                cell,
                cells,
                values,
            })
        }
    };
    Ok(Table { particles, stamps })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_table_in_any_order_encodes_by_id() {
        let mut particles = sample();
        let by_id = encode(&particles);
        particles.reverse();
        assert_eq!(encode(&particles), by_id);
        // Ids with gaps are sorted, not placed.
        for (i, p) in particles.iter_mut().enumerate() {
            p.id = 10 * i as u32 + 3;
        }
        let t = decode(Path::new("t"), &encode(&particles)).unwrap();
        let ids: Vec<u32> = t.iter().map(|p| p.id).collect();
        let mut want: Vec<u32> = particles.iter().map(|p| p.id).collect();
        want.sort();
        assert_eq!(ids, want);
    }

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
    fn stamps_round_trip_and_version_1_still_reads() {
        let st = StampSection {
            cell: 16,
            cells: [2, 3, 1],
            values: vec![0, 1, 2, 3, 4, u32::MAX],
        };
        let bytes = encode_with(&sample(), Some(&st));
        let back = decode_table(Path::new("t"), &bytes).unwrap();
        assert_eq!(back.stamps.as_ref(), Some(&st));
        assert_eq!(back.particles.len(), 5);
        // A version 1 table: no stamps, reserved field 0.
        let mut v1 = encode(&sample());
        v1[8..12].copy_from_slice(&1u32.to_le_bytes());
        assert_eq!(decode_table(Path::new("t"), &v1).unwrap().stamps, None);
        // A stamp grid that does not match its values.
        let mut bad = bytes.clone();
        let at = HEADER_BYTES + 5 * RECORD_BYTES + 4;
        bad[at] = 9;
        let crc = crc32(&bad[HEADER_BYTES..]);
        bad[24..28].copy_from_slice(&crc.to_le_bytes());
        assert!(message(&bad).contains("a stamp grid of [9, 3, 1] cells holding 6 values"));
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
        assert!(message(&v).contains("format version 9; this voxpack reads versions 1 and 2"));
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
