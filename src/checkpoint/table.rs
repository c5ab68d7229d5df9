//! `particles.bin`: the particle table of a checkpoint, everything needed to
//! re-draw the box (identities live outside the bit box: docs/design.md, §1).
//!
//! Little-endian throughout. A 32-byte header, then one 24-byte record per
//! particle, by id, then (version 2, runs with sleeping) the change stamps,
//! and (version 3, runs with sleeping rattlers) the homes after them:
//!
//! | offset | bytes | field |
//! |---|---|---|
//! | 0 | 8 | magic `VOXPTBL\0` |
//! | 8 | 4 | format version, `u32` (3 with homes, else 2; version 1 files are read too) |
//! | 12 | 4 | record size in bytes, `u32` (24) |
//! | 16 | 8 | particle count, `u64` |
//! | 24 | 4 | CRC-32 of everything after the header, `u32` |
//! | 28 | 4 | bytes of the stamp section (homes included) after the records, `u32` (0: none; always 0 in version 1) |
//!
//! A record: `id: u32`, `species: u16`, 2 reserved bytes (0), `orient: u32`,
//! `x, y, z: i32` (the anchor, see [`Particle`]; negative where a turned
//! sprite's voxels lie above its anchor near the floor or a wall).
//!
//! The stamp section: `cell: u32` (side in voxels), `cells: u32 × 3` (per
//! axis), then one `u32` per cell, x fastest: the sleeping grid of the
//! engine (see `engine::Stamps`), which a resumed run needs to sleep and
//! wake exactly as the uninterrupted one. In version 3 the homes follow:
//! `count: u64` (one per particle), then per id `x, y, z: i32` and
//! `orient: u32`, the anchor and orientation where its last real move
//! ended (see `engine::Home`). A table without homes is written as version
//! 2, byte for byte what a build without rattlers writes.

use crate::engine::Home;
use crate::error::{Error, Result};
use crate::fsio::checksum::crc32;
use crate::particle::Particle;
use std::path::Path;

/// First bytes of every particle table.
pub const MAGIC: [u8; 8] = *b"VOXPTBL\0";
/// The table format this build writes with homes (it reads 1 and 2 too,
/// and writes 2 without homes).
pub const VERSION: u32 = 3;
/// The version of a table without homes.
pub const VERSION_NO_HOMES: u32 = 2;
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
    /// The homes by id, with sleeping rattlers; empty without.
    pub homes: Vec<Home>,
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
        if !st.homes.is_empty() {
            records.extend_from_slice(&(st.homes.len() as u64).to_le_bytes());
            for h in &st.homes {
                for v in h.pos {
                    records.extend_from_slice(&v.to_le_bytes());
                }
                records.extend_from_slice(&h.orient.to_le_bytes());
            }
        }
    }
    let section = (records.len() - section_start) as u32;
    let version = match stamps {
        Some(st) if !st.homes.is_empty() => VERSION,
        _ => VERSION_NO_HOMES,
    };
    let mut out = Vec::with_capacity(HEADER_BYTES + records.len());
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&version.to_le_bytes());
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
    if !(1..=VERSION).contains(&version) {
        return Err(Error::corrupt(
            path,
            format!(
                "particle table format version {version}; this voxpack reads versions 1 to {VERSION}"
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
        _ => Some(decode_stamps(path, section, version)?),
    };
    Ok(Table { particles, stamps })
}

/// The stamp section `section` of a table of `version` (3: homes follow
/// the stamps).
fn decode_stamps(path: &Path, section: &[u8], version: u32) -> Result<StampSection> {
    let words: Vec<u32> = section
        .chunks_exact(4)
        .map(|w| u32::from_le_bytes(w.try_into().expect("4 bytes")))
        .collect();
    let (cell, cells) = (words[0], [words[1], words[2], words[3]]);
    let count = cells.iter().map(|&c| c as u64).product::<u64>();
    let rest = words.len() as u64 - 4;
    let fits = if version < VERSION {
        count == rest
    } else {
        count < rest
    };
    if !fits {
        return Err(Error::corrupt(
            path,
            format!("a stamp grid of {cells:?} cells holding {rest} values"),
        ));
    }
    let values = words[4..4 + count as usize].to_vec();
    let mut homes = Vec::new();
    if version >= VERSION {
        let tail = &section[16 + 4 * count as usize..];
        let n = match tail.get(..8) {
            Some(b) => u64::from_le_bytes(b.try_into().expect("8 bytes")),
            None => {
                return Err(Error::corrupt(
                    path,
                    format!(
                        "a home section of {} bytes, shorter than its 8-byte count",
                        tail.len()
                    ),
                ));
            }
        };
        let body = &tail[8..];
        if n == 0 || n.checked_mul(16) != Some(body.len() as u64) {
            return Err(Error::corrupt(
                path,
                format!(
                    "a home section of {} bytes for a count of {n} homes (16 bytes each, at least one)",
                    body.len()
                ),
            ));
        }
        homes = body
            .chunks_exact(16)
            .map(|r| {
                let at = |o: usize| r[o..o + 4].try_into().expect("4 bytes");
                Home {
                    pos: [0, 4, 8].map(|o| i32::from_le_bytes(at(o))),
                    orient: u32::from_le_bytes(at(12)),
                }
            })
            .collect();
    }
    Ok(StampSection {
        cell,
        cells,
        values,
        homes,
    })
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
            homes: Vec::new(),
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
    fn homes_round_trip_as_version_3_and_a_table_without_is_version_2() {
        let homes: Vec<Home> = (0..5)
            .map(|i| Home {
                pos: [i, -3 - i, 1000 + i],
                orient: 70_000 + i as u32,
            })
            .collect();
        let st = StampSection {
            cell: 8,
            cells: [1, 2, 3],
            values: vec![7; 6],
            homes: homes.clone(),
        };
        let bytes = encode_with(&sample(), Some(&st));
        assert_eq!(u32::from_le_bytes(bytes[8..12].try_into().unwrap()), 3);
        let back = decode_table(Path::new("t"), &bytes).unwrap();
        assert_eq!(back.stamps.as_ref(), Some(&st));
        let plain = StampSection {
            homes: Vec::new(),
            ..st.clone()
        };
        let v2 = encode_with(&sample(), Some(&plain));
        assert_eq!(u32::from_le_bytes(v2[8..12].try_into().unwrap()), 2);
        assert_eq!(v2.len() + 8 + 5 * 16, bytes.len());
        // A home section cut short, with its CRC and length fixed up.
        let mut cut = bytes[..bytes.len() - 16].to_vec();
        let section = u32::from_le_bytes(cut[28..32].try_into().unwrap()) - 16;
        cut[28..32].copy_from_slice(&section.to_le_bytes());
        let crc = crc32(&cut[HEADER_BYTES..]);
        cut[24..28].copy_from_slice(&crc.to_le_bytes());
        assert!(
            message(&cut).contains("a home section of 64 bytes for a count of 5 homes"),
            "{}",
            message(&cut)
        );
        // Version 2 with homes appended is not read as stamps.
        let mut mislabeled = bytes.clone();
        mislabeled[8..12].copy_from_slice(&2u32.to_le_bytes());
        assert!(message(&mislabeled).contains("a stamp grid of [1, 2, 3] cells holding 28 values"));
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
        assert!(message(&v).contains("format version 9; this voxpack reads versions 1 to 3"));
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
