//! Voxel maps as NRRD: a detached header (`.nhdr`) naming a raw data file
//! beside it, or an attached `.nrrd` with the data after the header's blank
//! line. 8-bit types only (`uchar`, `uint8`, `signed char`, `int8`), raw
//! encoding, 3 dimensions with `sizes: nx ny nz` (x fastest); any nonzero
//! voxel is solid. These are the files `voxpack export --format nrrd`
//! writes.

use super::VoxelMap;
use super::mesh::bad_mesh as bad_file;
use crate::error::{Error, Result};
use std::path::Path;

/// Reads the voxel map of the NRRD header `path` (and its data file).
pub fn read(path: &Path) -> Result<VoxelMap> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let bad = |m: String| bad_file(path, m);
    if !bytes.starts_with(b"NRRD000") {
        return Err(bad(
            "not a NRRD header (it does not start with NRRD000…)".into()
        ));
    }
    // The header ends at the first empty line or at the end of the file.
    let (head, attached) = match bytes.windows(2).position(|w| w == b"\n\n") {
        Some(at) => (&bytes[..at], Some(&bytes[at + 2..])),
        None => (&bytes[..], None),
    };
    let head = std::str::from_utf8(head).map_err(|_| bad("the NRRD header is not text".into()))?;
    let mut fields = std::collections::HashMap::new();
    for line in head.lines().skip(1) {
        if line.starts_with('#') || line.trim().is_empty() {
            continue;
        }
        if let Some((k, v)) = line.split_once(':') {
            fields.insert(
                k.trim().to_ascii_lowercase(),
                v.trim_start_matches('=').trim().to_string(),
            );
        }
    }
    let field = |k: &str| {
        fields
            .get(k)
            .map(String::as_str)
            .ok_or_else(|| bad(format!("the NRRD header has no `{k}:` field")))
    };
    let ty = field("type")?;
    if !matches!(
        ty,
        "uchar" | "unsigned char" | "uint8" | "uint8_t" | "signed char" | "int8" | "int8_t"
    ) {
        return Err(bad(format!(
            "type `{ty}`; a voxel map must be 8-bit (uchar)"
        )));
    }
    let dim = field("dimension")?;
    if dim != "3" {
        return Err(bad(format!("dimension {dim}; a voxel map has 3")));
    }
    let sizes: Vec<u64> = field("sizes")?
        .split_whitespace()
        .map(|s| {
            s.parse()
                .map_err(|_| bad(format!("`sizes:` holds `{s}`, not a count")))
        })
        .collect::<Result<_>>()?;
    let [nx, ny, nz] = match sizes[..] {
        [a, b, c] => [a, b, c],
        _ => {
            return Err(bad(format!(
                "`sizes:` gives {} numbers; 3 needed",
                sizes.len()
            )));
        }
    };
    let limit = crate::limits::MAX_PARTICLE_EXTENT as u64;
    if [nx, ny, nz].iter().any(|&n| n == 0 || n > limit) {
        return Err(bad(format!(
            "sizes {nx} {ny} {nz}; each must be 1..={limit}"
        )));
    }
    let encoding = field("encoding")?;
    if encoding != "raw" {
        return Err(bad(format!(
            "encoding `{encoding}`; only raw is read (save it uncompressed)"
        )));
    }
    let skip: usize = match fields.get("byte skip") {
        None => 0,
        Some(s) => s
            .parse()
            .map_err(|_| bad(format!("`byte skip: {s}`; a count >= 0")))?,
    };
    // Sizes within the extent limit keep `need` in range; a skip may be
    // any count, so the sum is taken in u128.
    let need = (nx * ny * nz) as usize;
    let end = skip as u128 + need as u128;
    let data_file;
    let data: Vec<u8> = match fields.get("data file").or(fields.get("datafile")) {
        Some(name) => {
            data_file = path.parent().unwrap_or(Path::new("")).join(name);
            read_start(&data_file, end)?
        }
        None => {
            data_file = path.to_path_buf();
            attached
                .ok_or_else(|| bad("no `data file:` and no data after the header".into()))?
                .to_vec()
        }
    };
    if (data.len() as u128) < end {
        return Err(bad_file(
            &data_file,
            format!(
                "holds {} bytes; the header's `byte skip: {skip}` and sizes {nx} {ny} {nz} need {end}",
                data.len(),
            ),
        ));
    }
    let voxels = data[skip..skip + need].iter().map(|&v| v != 0).collect();
    Ok(VoxelMap::from_voxels([nx as u32, ny as u32, nz as u32], voxels).expect("sized above"))
}

/// The first `end` bytes of the data file `path` (all of it if shorter),
/// which must be a regular file: a header may name any path, and reading
/// all of `/dev/zero` would never end.
fn read_start(path: &Path, end: u128) -> Result<Vec<u8>> {
    use std::io::Read;
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let meta = file.metadata().map_err(|e| Error::io(path, e))?;
    if !meta.is_file() {
        return Err(bad_file(
            path,
            "the NRRD header's data file is not a regular file",
        ));
    }
    let mut data = Vec::new();
    file.take(end.min(meta.len() as u128) as u64)
        .read_to_end(&mut data)
        .map_err(|e| Error::io(path, e))?;
    Ok(data)
}

/// Writes `map` as the detached header `path` and, beside it, the raw data
/// file named like it with the extension `raw`.
pub fn write(map: &VoxelMap, path: &Path) -> Result<()> {
    let raw = path.with_extension("raw");
    let name = raw
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let [nx, ny, nz] = map.extent();
    let header = format!(
        "NRRD0004\ntype: uchar\ndimension: 3\nsizes: {nx} {ny} {nz}\nkinds: domain domain domain\n\
         encoding: raw\ndata file: {name}\n"
    );
    let data: Vec<u8> = map.voxels().iter().map(|&v| v as u8).collect();
    use std::io::Write as _;
    crate::fsio::atomic::write_atomic(&raw, |w| w.write_all(&data))?;
    crate::fsio::atomic::write_atomic(path, |w| w.write_all(header.as_bytes()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_byte_skip_past_any_file_is_refused_not_overflowed() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("skip.nrrd");
        let mut bytes = b"NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n\
                          byte skip: 18446744073709551615\n\n"
            .to_vec();
        bytes.extend_from_slice(&[1; 8]);
        std::fs::write(&path, bytes).unwrap();
        let e = read(&path).unwrap_err();
        assert!(
            matches!(e, Error::Io { ref cause, .. } if cause.kind() == std::io::ErrorKind::InvalidData),
            "{e}"
        );
        assert!(e.to_string().contains("byte skip"), "{e}");
    }

    #[test]
    fn a_data_file_that_is_not_a_regular_file_is_refused_not_read() {
        // Found beside the fuzzer: `data file: /dev/zero` read on until
        // memory ran out.
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("zero.nhdr");
        let head = "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n";
        std::fs::write(&path, format!("{head}data file: /dev/zero\n")).unwrap();
        let e = read(&path).unwrap_err().to_string();
        assert!(e.contains("not a regular file"), "{e}");
        // A data file longer than the map is read only as far as needed.
        std::fs::write(dir.path().join("long.raw"), vec![1u8; 1000]).unwrap();
        std::fs::write(&path, format!("{head}data file: long.raw\n")).unwrap();
        assert_eq!(read(&path).unwrap().count(), 8);
    }
}
