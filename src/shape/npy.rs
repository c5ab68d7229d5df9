//! Voxel maps as NumPy `.npy` files: a 3-D array of `bool` (`|b1`) or
//! `uint8` (`|u1`), any nonzero value solid. The array is `a[z, y, x]` in C
//! order (x fastest), as `voxpack export` writes volumes; a Fortran-order
//! array is read with the same meaning of its indices.

use super::VoxelMap;
use super::mesh::bad_mesh as bad_file;
use crate::error::{Error, Result};
use std::path::Path;

const MAGIC: &[u8; 6] = b"\x93NUMPY";

/// Reads the voxel map of the `.npy` file `path`.
pub fn read(path: &Path) -> Result<VoxelMap> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse(&bytes, path)
}

/// The voxel map of `.npy` bytes read from `path` (named in errors).
pub fn parse(bytes: &[u8], path: &Path) -> Result<VoxelMap> {
    let bad = |m: String| bad_file(path, m);
    if bytes.len() < 10 || &bytes[..6] != MAGIC {
        return Err(bad("not a NumPy .npy file (no \\x93NUMPY magic)".into()));
    }
    let (len, start) = match bytes[6] {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        2 | 3 if bytes.len() >= 12 => (
            u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
            12,
        ),
        v => {
            return Err(bad(format!(
                ".npy format version {v} is not supported (1, 2 or 3)"
            )));
        }
    };
    let header = bytes
        .get(start..start + len)
        .and_then(|h| std::str::from_utf8(h).ok())
        .ok_or_else(|| bad("the .npy header is cut short or not text".into()))?;
    // Shown escaped and quoted: the header ends with a newline and may
    // hold any other, and an error is one line.
    let shown = || format!("{:?}", header.trim_end());
    let descr = quoted_value(header, "descr")
        .ok_or_else(|| bad(format!("the .npy header has no 'descr': {}", shown())))?;
    if !matches!(descr, "|b1" | "|u1" | "<u1" | ">u1" | "u1" | "b1" | "?") {
        return Err(bad(format!(
            "element type '{descr}'; a voxel map must be bool ('|b1') or uint8 ('|u1')"
        )));
    }
    let fortran = header
        .split("'fortran_order':")
        .nth(1)
        .map(|rest| rest.trim_start().starts_with("True"))
        .ok_or_else(|| bad("the .npy header has no 'fortran_order'".into()))?;
    let shape = shape_value(header)
        .ok_or_else(|| bad(format!("the .npy header has no 'shape': {}", shown())))?;
    let [nz, ny, nx] = match shape[..] {
        [a, b, c] => [a, b, c],
        _ => {
            return Err(bad(format!(
                "an array of {} dimensions; a voxel map has 3 (z, y, x)",
                shape.len()
            )));
        }
    };
    // The sides first: their product is then far inside a u64.
    let limit = crate::limits::MAX_PARTICLE_EXTENT as u64;
    if [nx, ny, nz].iter().any(|&n| n == 0 || n > limit) {
        return Err(bad(format!(
            "shape ({nz}, {ny}, {nx}); each side must be 1..={limit} voxels"
        )));
    }
    let voxels = nx * ny * nz;
    let data = &bytes[start + len..];
    if (data.len() as u64) < voxels {
        return Err(bad(format!(
            "the header's shape ({nz}, {ny}, {nx}) needs {voxels} bytes of data, the file holds {}",
            data.len()
        )));
    }
    let (nx, ny, nz) = (nx as usize, ny as usize, nz as usize);
    let mut solid = vec![false; nx * ny * nz];
    for z in 0..nz {
        for y in 0..ny {
            for x in 0..nx {
                let at = if fortran {
                    z + nz * (y + ny * x)
                } else {
                    (z * ny + y) * nx + x
                };
                solid[(z * ny + y) * nx + x] = data[at] != 0;
            }
        }
    }
    Ok(VoxelMap::from_voxels([nx as u32, ny as u32, nz as u32], solid).expect("sized above"))
}

/// The text between quotes after `'key':` in a header dict.
fn quoted_value<'a>(header: &'a str, key: &str) -> Option<&'a str> {
    let rest = header.split(&format!("'{key}':")).nth(1)?.trim_start();
    // The value must be quoted: any other first character (of any width)
    // is no quoted value.
    let q = rest.chars().next().filter(|&c| c == '\'' || c == '"')?;
    let rest = &rest[q.len_utf8()..];
    Some(&rest[..rest.find(q)?])
}

/// The integers of the `'shape': (…)` tuple.
fn shape_value(header: &str) -> Option<Vec<u64>> {
    let rest = header
        .split("'shape':")
        .nth(1)?
        .trim_start()
        .strip_prefix('(')?;
    let inner = &rest[..rest.find(')')?];
    inner
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.trim_end_matches('L').parse().ok())
        .collect()
}

/// The `.npy` bytes of `map` as `uint8` 0/1, `a[z, y, x]`.
pub fn to_bytes(map: &VoxelMap) -> Vec<u8> {
    let [nx, ny, nz] = map.extent();
    let dict = format!("{{'descr': '|u1', 'fortran_order': False, 'shape': ({nz}, {ny}, {nx}), }}");
    let pad = (64 - (10 + dict.len() + 1) % 64) % 64;
    let mut out = Vec::new();
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&[1, 0]);
    out.extend_from_slice(&((dict.len() + pad + 1) as u16).to_le_bytes());
    out.extend_from_slice(dict.as_bytes());
    out.extend(std::iter::repeat_n(b' ', pad));
    out.push(b'\n');
    out.extend(map.voxels().iter().map(|&v| v as u8));
    out
}

/// Writes `map` to the `.npy` file `path`.
pub fn write(map: &VoxelMap, path: &Path) -> Result<()> {
    use std::io::Write as _;
    crate::fsio::atomic::write_atomic(path, |w| w.write_all(&to_bytes(map)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A version 1 file of header `dict` and `data`.
    fn npy(dict: &str, data: &[u8]) -> Vec<u8> {
        let mut bytes = MAGIC.to_vec();
        bytes.extend_from_slice(&[1, 0]);
        bytes.extend_from_slice(&(dict.len() as u16).to_le_bytes());
        bytes.extend_from_slice(dict.as_bytes());
        bytes.extend_from_slice(data);
        bytes
    }

    #[test]
    fn a_non_ascii_character_in_the_header_is_refused_not_sliced() {
        let dict = "{'descr': é|u1', 'fortran_order': False, 'shape': (1, 1, 1), }\n";
        let bytes = npy(dict, &[1]);
        let e = parse(&bytes, Path::new("bad.npy")).unwrap_err();
        assert!(
            matches!(e, Error::Io { ref cause, .. } if cause.kind() == std::io::ErrorKind::InvalidData),
            "{e}"
        );
        assert!(e.to_string().contains("descr"), "{e}");
    }

    #[test]
    fn a_header_without_its_keys_is_named_on_one_line() {
        // Fuzz finding (suite::fuzz::at_length, seed 1: 18 of 20,000
        // mutants): the header, newline and all, was copied into the error.
        for dict in [
            "{'deskr': '|u1', 'fortran_order': False, 'shape': (7, 7, 7), }   \n",
            "{'descr': '|u1', 'fortran_order': False, 'shaxe': (7,\n7, 7), }\n",
        ] {
            let bytes = npy(dict, &[1; 343]);
            let e = parse(&bytes, Path::new("bad.npy")).unwrap_err().to_string();
            assert_eq!(e.lines().count(), 1, "{e}");
            assert!(e.contains("has no '"), "{e}");
        }
    }

    #[test]
    fn sides_past_any_integer_are_refused_not_multiplied() {
        // Fuzz finding (suite::fuzz::at_length, seed 2, mutant 10004, in
        // tests/fuzz/regressions/): the product of the shape's sides
        // overflowed a u128 before the sides were checked.
        let dict = "{'descr': '|u1', 'fortran_order': False, \
                    'shape': (18446744073709551615, 7, 9223372036854775808), }\n";
        let bytes = npy(dict, &[1; 343]);
        let e = parse(&bytes, Path::new("bad.npy")).unwrap_err().to_string();
        assert!(e.contains("each side must be 1..=30000"), "{e}");
    }
}
