//! The height map's data file: `heightmap.csv` (one row per y, nx heights
//! each) while the box has at most [`CSV_COLUMNS`] columns; above that no
//! data file unless asked for ([`HeightMapFile`]), since text of every
//! column grows with the box's area (12.5 GB for 6.3 × 10^9 columns):
//! `heightmap.npy` (1 byte per column where nz < 256, 2 where nz < 65536,
//! else 4; numpy maps it without reading it whole) or the CSV.
//! `heightmap.png` is always drawn.

use std::io::{self, Write};

/// Most columns (nx × ny) whose heights `heightmap.csv` holds unasked:
/// 2^24, about 70 MB of text at most. The 10^6 scene's 2900 × 2900 is
/// below it, a box of 8192 × 8192 above.
pub const CSV_COLUMNS: u64 = 1 << 24;

/// Which height map data file the results hold.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum HeightMapFile {
    /// `heightmap.csv` up to [`CSV_COLUMNS`] columns, else none.
    #[default]
    Auto,
    /// `heightmap.csv` whatever the box's area.
    Csv,
    /// `heightmap.npy` whatever the box's area.
    Npy,
    /// None.
    Off,
}

/// The data file to write for a box of `nx × ny` columns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Chosen {
    Csv,
    Npy,
    /// None; `skipped` when only the column limit left it out.
    Nothing {
        skipped: bool,
    },
}

/// What `file` writes for a box of `nx × ny` columns.
pub fn choose(file: HeightMapFile, nx: u32, ny: u32) -> Chosen {
    match file {
        HeightMapFile::Auto if nx as u64 * ny as u64 <= CSV_COLUMNS => Chosen::Csv,
        HeightMapFile::Auto => Chosen::Nothing { skipped: true },
        HeightMapFile::Csv => Chosen::Csv,
        HeightMapFile::Npy => Chosen::Npy,
        HeightMapFile::Off => Chosen::Nothing { skipped: false },
    }
}

/// Bytes of one height in `heightmap.npy` for a box `nz` layers high (a
/// height is 0..=nz).
pub fn npy_width(nz: u32) -> usize {
    if nz <= u8::MAX as u32 {
        1
    } else if nz <= u16::MAX as u32 {
        2
    } else {
        4
    }
}

/// The note for a box of `nx × ny × nz` whose `heightmap.csv` the column
/// limit left out (`None` when it is written).
pub fn skipped_note(nx: u32, ny: u32, nz: u32) -> Option<String> {
    let columns = nx as u64 * ny as u64;
    // A height's digits and its comma, at most.
    let text = columns * (nz.to_string().len() as u64 + 1);
    (choose(HeightMapFile::Auto, nx, ny) == (Chosen::Nothing { skipped: true })).then(|| {
        format!(
            "heightmap.csv not written: the box has {columns} columns ({nx} x {ny}), more than {CSV_COLUMNS} \
             (up to {} MB of text); heightmap.png shows it, and `voxpack stats DIR --heightmap npy` writes \
             heightmap.npy ({} MB) or `--heightmap csv` the CSV",
            text / 1_000_000,
            columns * npy_width(nz) as u64 / 1_000_000
        )
    })
}

/// Writes the `ny × nx` heights (row y = 0 first) as a `.npy` file of the
/// narrowest unsigned integers that hold 0..=nz ([`npy_width`]),
/// little-endian.
pub fn write_npy(w: &mut impl Write, heights: &[u32], nx: u32, ny: u32, nz: u32) -> io::Result<()> {
    let width = npy_width(nz);
    let descr = match width {
        1 => "|u1",
        2 => "<u2",
        _ => "<u4",
    };
    let dict = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': ({ny}, {nx}), }}");
    // Magic, version 1.0, the header's length, the header padded with
    // spaces to a multiple of 64 bytes and ended by a newline.
    let unpadded = 10 + dict.len() + 1;
    let pad = unpadded.div_ceil(64) * 64 - unpadded;
    let mut head = b"\x93NUMPY\x01\x00".to_vec();
    head.extend_from_slice(&((dict.len() + pad + 1) as u16).to_le_bytes());
    head.extend_from_slice(dict.as_bytes());
    head.extend(std::iter::repeat_n(b' ', pad));
    head.push(b'\n');
    w.write_all(&head)?;
    let mut buf = Vec::with_capacity(1 << 20);
    for chunk in heights.chunks(1 << 18) {
        buf.clear();
        for &h in chunk {
            buf.extend_from_slice(&h.to_le_bytes()[..width]);
        }
        w.write_all(&buf)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_csv_is_written_up_to_the_column_limit_unless_asked() {
        assert_eq!(choose(HeightMapFile::Auto, 4096, 4096), Chosen::Csv);
        assert_eq!(
            choose(HeightMapFile::Auto, 4097, 4096),
            Chosen::Nothing { skipped: true }
        );
        assert_eq!(choose(HeightMapFile::Csv, 80_000, 80_000), Chosen::Csv);
        assert_eq!(choose(HeightMapFile::Npy, 3, 2), Chosen::Npy);
        assert_eq!(
            choose(HeightMapFile::Off, 3, 2),
            Chosen::Nothing { skipped: false }
        );
        assert!(skipped_note(4096, 4096, 160).is_none());
        let note = skipped_note(8192, 8192, 160).unwrap();
        assert!(
            note.contains(
                "67108864 columns (8192 x 8192), more than 16777216 (up to 268 MB of text)"
            ),
            "{note}"
        );
        assert!(note.contains("heightmap.npy (67 MB)"), "{note}");
        assert!(note.contains("--heightmap npy"), "{note}");
    }

    #[test]
    fn the_npy_header_is_aligned_and_the_values_follow_by_rows() {
        for (nz, width) in [(200u32, 1usize), (300, 2), (70_000, 4)] {
            let heights = [1u32, 2, 3, 4, 5, nz];
            let mut out = Vec::new();
            write_npy(&mut out, &heights, 3, 2, nz).unwrap();
            let len = u16::from_le_bytes([out[8], out[9]]) as usize;
            assert_eq!((10 + len) % 64, 0);
            let head = std::str::from_utf8(&out[10..10 + len]).unwrap();
            assert!(
                head.contains("'shape': (2, 3)") && head.ends_with('\n'),
                "{head}"
            );
            let data = &out[10 + len..];
            assert_eq!(data.len(), 6 * width);
            let last = &data[5 * width..];
            let mut word = [0u8; 4];
            word[..width].copy_from_slice(last);
            assert_eq!(u32::from_le_bytes(word), nz);
        }
    }
}
