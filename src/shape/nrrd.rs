//! Voxel maps as NRRD: a detached header (`.nhdr`) naming a raw data file
//! beside it, or an attached `.nrrd` with the data after the header's blank
//! line. 8-bit types only (`uchar`, `uint8`, `signed char`, `int8`), raw
//! or gzip encoding (`gzip`/`gz`, 3D Slicer's default when it saves a
//! segmentation), 3 dimensions with `sizes: nx ny nz` (x fastest); any
//! nonzero voxel is solid. Raw ones are the files `voxpack export` writes.
//!
//! The data (a detached file, streamed, or the bytes after the header) is
//! read, and a gzip stream inflated, only as far as the header's sizes need
//! after its `byte skip` (which counts inflated bytes, as in teem), into
//! memory checked against what is available before it is allocated, so a
//! large data file or a small stream that would inflate without end costs
//! no more than the sizes.

use super::VoxelMap;
use super::mesh::bad_mesh as bad_file;
use crate::error::{Error, Result};
use std::io::Read;
use std::path::{Path, PathBuf};

/// Reads the voxel map of the NRRD header `path` (and its data file).
pub fn read(path: &Path) -> Result<VoxelMap> {
    // An attached .nrrd is read whole: its data follows the header.
    let len = std::fs::metadata(path)
        .map_err(|e| Error::io(path, e))?
        .len();
    crate::memory::check(format!("the NRRD file {}", path.display()), len)?;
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
    let gzip = match encoding {
        "raw" => false,
        "gzip" | "gz" => true,
        _ => {
            return Err(bad(format!(
                "encoding `{encoding}`; raw or gzip is read (save it uncompressed or gzip-compressed)"
            )));
        }
    };
    let skip: usize = match fields.get("byte skip") {
        None => 0,
        Some(s) => s
            .parse()
            .map_err(|_| bad(format!("`byte skip: {s}`; a count >= 0")))?,
    };
    // Sizes within the extent limit keep `need` in range. The map holds a
    // bool per voxel besides the bytes read.
    let need = (nx * ny * nz) as usize;
    crate::memory::check(
        format!("the voxel map {}", path.display()),
        (need as u64).saturating_mul(2),
    )?;
    // The data: a file beside the header, streamed, or the bytes after
    // its blank line; only the bytes the sizes need are kept.
    let (data_file, stream): (PathBuf, Box<dyn Read + '_>) =
        match fields.get("data file").or(fields.get("datafile")) {
            Some(name) => {
                let file = path.parent().unwrap_or(Path::new("")).join(name);
                let f = std::fs::File::open(&file).map_err(|e| Error::io(&file, e))?;
                // A header may name any path: a device or a FIFO is refused.
                if !f.metadata().map_err(|e| Error::io(&file, e))?.is_file() {
                    return Err(bad_file(
                        &file,
                        "the NRRD header's data file is not a regular file",
                    ));
                }
                (file, Box::new(std::io::BufReader::new(f)))
            }
            None => {
                (
                    path.to_path_buf(),
                    Box::new(attached.ok_or_else(|| {
                        bad("no `data file:` and no data after the header".into())
                    })?),
                )
            }
        };
    let stream: Box<dyn Read> = if gzip {
        Box::new(flate2::read::MultiGzDecoder::new(stream))
    } else {
        stream
    };
    let (skipped, data) = take(&data_file, stream, skip, need, gzip)?;
    if data.len() < need {
        return Err(bad_file(
            &data_file,
            format!(
                "holds {} bytes{}; the header's `byte skip: {skip}` and sizes {nx} {ny} {nz} need {}",
                skipped + data.len() as u64,
                if gzip { " once inflated" } else { "" },
                skip as u128 + need as u128,
            ),
        ));
    }
    let voxels = data.iter().map(|&v| v != 0).collect();
    Ok(VoxelMap::from_voxels([nx as u32, ny as u32, nz as u32], voxels).expect("sized above"))
}

/// The bytes skipped (at most `skip`) and then the `need` bytes after
/// them of `stream` (the data of the file `path`, inflated when `gzip`):
/// fewer when the stream ends first, which the caller reports. The stream
/// is read no further than that.
fn take(
    path: &Path,
    mut stream: impl Read,
    skip: usize,
    need: usize,
    gzip: bool,
) -> Result<(u64, Vec<u8>)> {
    let failed = |e: std::io::Error| {
        if gzip {
            bad_file(path, format!("not a readable gzip stream: {e}"))
        } else {
            Error::io(path, e)
        }
    };
    let skipped = std::io::copy(&mut (&mut stream).take(skip as u64), &mut std::io::sink())
        .map_err(failed)?;
    let mut out = Vec::new();
    if skipped == skip as u64 {
        out.try_reserve_exact(need).map_err(|_| {
            bad_file(
                path,
                format!("{need} bytes for the voxels could not be allocated"),
            )
        })?;
        stream
            .take(need as u64)
            .read_to_end(&mut out)
            .map_err(failed)?;
    }
    Ok((skipped, out))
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
    use std::io::Write;

    /// `data` gzip-compressed.
    fn gz(data: &[u8]) -> Vec<u8> {
        let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
        e.write_all(data).unwrap();
        e.finish().unwrap()
    }

    #[test]
    fn gzip_maps_attached_or_detached_read_as_their_raw_twins() {
        let dir = tempfile::tempdir().unwrap();
        // A 3 x 2 x 2 map with a byte skip of 4 (inflated bytes).
        let voxels: Vec<u8> = vec![0, 1, 1, 0, 2, 0, 1, 1, 0, 0, 0, 255];
        let mut skipped = vec![9u8; 4];
        skipped.extend_from_slice(&voxels);
        let head = "NRRD0005\n# saved by a test\ntype: uint8\ndimension: 3\nsizes: 3 2 2\n\
                    space directions: (0.5,0,0) (0,0.5,0) (0,0,0.5)\nbyte skip: 4\n";
        let raw_path = dir.path().join("raw.nrrd");
        let mut raw = format!("{head}encoding: raw\n\n").into_bytes();
        raw.extend_from_slice(&skipped);
        std::fs::write(&raw_path, raw).unwrap();
        let attached = dir.path().join("gz.nrrd");
        let mut bytes = format!("{head}encoding: gzip\n\n").into_bytes();
        bytes.extend_from_slice(&gz(&skipped));
        std::fs::write(&attached, bytes).unwrap();
        std::fs::write(dir.path().join("d.raw.gz"), gz(&skipped)).unwrap();
        let detached = dir.path().join("d.nhdr");
        std::fs::write(
            &detached,
            format!("{head}encoding: gz\ndata file: d.raw.gz\n"),
        )
        .unwrap();
        let want = read(&raw_path).unwrap();
        assert_eq!(want.extent(), [3, 2, 2]);
        assert_eq!(want.voxels().iter().filter(|&&v| v).count(), 6);
        assert_eq!(read(&attached).unwrap().voxels(), want.voxels());
        assert_eq!(read(&detached).unwrap().voxels(), want.voxels());
    }

    #[test]
    fn a_short_or_broken_gzip_stream_is_refused_naming_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let head = "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 4 4\nencoding: gzip\n\n";
        for (name, body, says) in [
            ("short.nrrd", gz(&[1; 63]), "once inflated"),
            (
                "broken.nrrd",
                b"not gzip at all".to_vec(),
                "not a readable gzip stream",
            ),
        ] {
            let path = dir.path().join(name);
            let mut bytes = head.as_bytes().to_vec();
            bytes.extend_from_slice(&body);
            std::fs::write(&path, bytes).unwrap();
            let e = read(&path).unwrap_err().to_string();
            assert!(
                e.contains(name) && e.contains(says) && !e.contains('\n'),
                "{e}"
            );
        }
        // A stream that inflates far past the sizes is read only as far as
        // they need.
        let path = dir.path().join("long.nrrd");
        let mut bytes = head.as_bytes().to_vec();
        bytes.extend_from_slice(&gz(&vec![1; 10 << 20]));
        std::fs::write(&path, bytes).unwrap();
        assert_eq!(read(&path).unwrap().voxels().len(), 64);
    }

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
