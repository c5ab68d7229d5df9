//! The scene's `[base]`: a rough surface below the bed, so that a coating
//! can be packed onto a substrate. Its height per column comes from a grey
//! PNG or a CSV height map, or from the top surface of an earlier run; the
//! voxels below it are fixed.
//!
//! Paths are relative to the scene file's folder. `voxpack run` stores the
//! heights it read as `base.csv` in the run folder and points the folder's
//! scene copy at it (with its CRC-32), so a run folder needs nothing outside
//! itself to resume or verify.

use crate::error::{Error, Result};
use crate::fsio::checksum::crc32;
use crate::grid::Dims;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The name of the stored heights in a run folder.
pub use crate::run::layout::BASE_FILE;

/// `[base]`: where the surface comes from and how its values become
/// heights: `height = round(value · scale + offset)` voxels, at least 0.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaseSpec {
    /// A height map: `.png` (grey, 8 or 16 bits; first row y = 0) or `.csv`
    /// (one row per y, y = 0 first, nx values each, as `heightmap.csv`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height_map: Option<String>,
    /// The folder of an earlier run: its top surface (per column the
    /// highest solid voxel + 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from_run: Option<String>,
    /// Voxels per grey level (PNG) or per unit (CSV); 1 for `from_run`.
    #[serde(default = "one")]
    pub scale: f64,
    /// Voxels added to every height (may be negative).
    #[serde(default)]
    pub offset: f64,
    /// Stretch a map of another size to nx × ny (nearest column); off: a
    /// map of another size is an error.
    #[serde(default)]
    pub resample: bool,
    /// Where a stored map came from (written by `voxpack run`; not read).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
    /// CRC-32 the map file must have (written by `voxpack run`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub crc32: Option<u32>,
}

/// Where a base surface is read from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum BaseSource {
    /// A height map file (PNG or CSV).
    Map(PathBuf),
    /// The folder of an earlier run.
    Run(PathBuf),
}

fn one() -> f64 {
    1.0
}

/// A map as read: `width × height` values, row by row.
#[derive(Debug, Clone, PartialEq)]
pub struct RawMap {
    pub width: usize,
    pub height: usize,
    pub values: Vec<f64>,
}

impl BaseSpec {
    /// Checks the keys and says where the surface comes from, paths
    /// relative to `dir`.
    pub fn source(&self, dir: &Path) -> Result<BaseSource> {
        if !(self.scale.is_finite() && self.scale > 0.0) {
            return Err(Error::value(
                "base.scale",
                format!("{}; a finite number of voxels per unit > 0", self.scale),
            ));
        }
        if !self.offset.is_finite() {
            return Err(Error::value(
                "base.offset",
                format!("{}; a finite number of voxels", self.offset),
            ));
        }
        match (&self.height_map, &self.from_run) {
            (Some(file), None) => {
                let path = dir.join(file);
                let kind = extension(&path);
                if kind != "png" && kind != "csv" {
                    return Err(Error::value(
                        "base.height_map",
                        format!(
                            "`{file}`: unknown kind `.{kind}`; a .png (grey levels) or a .csv (one row per y)"
                        ),
                    ));
                }
                Ok(BaseSource::Map(path))
            }
            (None, Some(run)) => {
                if self.scale != 1.0 {
                    return Err(Error::value(
                        "base.scale",
                        format!(
                            "{}; from_run gives heights in voxels, so scale does not apply",
                            self.scale
                        ),
                    ));
                }
                Ok(BaseSource::Run(dir.join(run)))
            }
            (Some(_), Some(_)) => Err(Error::value(
                "base.from_run",
                "given together with base.height_map; give one of them",
            )),
            (None, None) => Err(Error::value(
                "base.height_map",
                "missing; give height_map = \"FILE.png\" or \"FILE.csv\", or from_run = \"RUN_FOLDER\"",
            )),
        }
    }

    /// Reads the height map file `path` (a PNG or a CSV), checked against
    /// the CRC-32 the spec names, if any.
    pub fn read_map(&self, path: &Path) -> Result<RawMap> {
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        if let Some(want) = self.crc32
            && crc32(&bytes) != want
        {
            return Err(Error::corrupt(
                path,
                format!(
                    "CRC-32 {}, but the scene says {want}: the base map was changed since the run stored it; put it back",
                    crc32(&bytes)
                ),
            ));
        }
        if extension(path) == "png" {
            read_png(path, &bytes)
        } else {
            read_csv(path, &bytes)
        }
    }

    /// The heights of the box `d`'s columns (at `nx·y + x`) from the map
    /// `raw` read from `path`: `round(value · scale + offset)`, at least 0.
    pub fn heights(&self, raw: &RawMap, path: &Path, d: &Dims) -> Result<Vec<u32>> {
        let (nx, ny) = (d.nx as usize, d.ny as usize);
        if (raw.width, raw.height) != (nx, ny) && !self.resample {
            return Err(Error::corrupt(
                path,
                format!(
                    "a map of {} x {} columns, but the box has {nx} x {ny}; give a map of that size or set \
                     base.resample = true",
                    raw.width, raw.height
                ),
            ));
        }
        // Resampled, a small map may stand for a box of any size.
        let mut heights = super::column_heights("base", nx as u64 * ny as u64)?;
        for y in 0..ny {
            let j = y * raw.height / ny;
            for x in 0..nx {
                let v = raw.values[j * raw.width + x * raw.width / nx];
                let h = (v * self.scale + self.offset).round().max(0.0);
                heights.push(h.min(u32::MAX as f64) as u32);
            }
        }
        Ok(heights)
    }

    /// The spec a run folder's scene copy holds for `heights` read by this
    /// one, and the text of its [`BASE_FILE`]: the heights in voxels, one
    /// row per y.
    pub fn stored(&self, heights: &[u32], nx: u32) -> (BaseSpec, String) {
        let mut text = String::with_capacity(heights.len() * 4);
        for row in heights.chunks(nx.max(1) as usize) {
            let line: Vec<String> = row.iter().map(u32::to_string).collect();
            text.push_str(&line.join(","));
            text.push('\n');
        }
        let source = self.source.clone().unwrap_or_else(|| self.describe());
        let spec = BaseSpec {
            height_map: Some(BASE_FILE.into()),
            from_run: None,
            scale: 1.0,
            offset: 0.0,
            resample: false,
            source: Some(source),
            crc32: Some(crc32(text.as_bytes())),
        };
        (spec, text)
    }

    /// Where the surface comes from, in words.
    pub fn describe(&self) -> String {
        let shift = |s: String| {
            if self.offset != 0.0 {
                format!("{s}, offset {} voxels", self.offset)
            } else {
                s
            }
        };
        match (&self.height_map, &self.from_run) {
            (_, Some(run)) => shift(format!("the top surface of the run {run}")),
            (Some(map), None) => shift(format!(
                "the height map {map} at {} voxels per unit{}",
                self.scale,
                if self.resample { ", resampled" } else { "" }
            )),
            (None, None) => "no surface".into(),
        }
    }
}

/// The lowercase extension of `path`.
fn extension(path: &Path) -> String {
    path.extension()
        .map(|e| e.to_string_lossy().to_lowercase())
        .unwrap_or_default()
}

/// A grey PNG's levels (8 or 16 bits; lower depths are expanded).
fn read_png(path: &Path, bytes: &[u8]) -> Result<RawMap> {
    let bad = |why: String| Error::corrupt(path, why);
    let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    decoder.set_transformations(png::Transformations::EXPAND);
    let mut reader = decoder
        .read_info()
        .map_err(|e| bad(format!("not a readable PNG: {e}")))?;
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| bad("the image is too large".into()))?;
    let mut buf = vec![0; size];
    let info = reader
        .next_frame(&mut buf)
        .map_err(|e| bad(format!("not a readable PNG: {e}")))?;
    let channels = match info.color_type {
        png::ColorType::Grayscale => 1,
        png::ColorType::GrayscaleAlpha => 2,
        other => {
            return Err(bad(format!(
                "a {other:?} image; a height map must be grey levels (8 or 16 bits)"
            )));
        }
    };
    let wide = info.bit_depth == png::BitDepth::Sixteen;
    let (width, height) = (info.width as usize, info.height as usize);
    let step = channels * if wide { 2 } else { 1 };
    let mut values = Vec::with_capacity(width * height);
    for row in buf[..info.buffer_size()].chunks(info.line_size) {
        for px in row.chunks(step).take(width) {
            let v = if wide {
                u16::from_be_bytes([px[0], px[1]]) as f64
            } else {
                px[0] as f64
            };
            values.push(v);
        }
    }
    Ok(RawMap {
        width,
        height,
        values,
    })
}

/// A CSV of numbers: one row per y, the same count in every row.
fn read_csv(path: &Path, bytes: &[u8]) -> Result<RawMap> {
    let bad = |why: String| Error::corrupt(path, why);
    let text = std::str::from_utf8(bytes).map_err(|_| bad("not UTF-8 text".into()))?;
    let mut values = Vec::new();
    let (mut width, mut height) = (0, 0);
    for (i, line) in text.lines().enumerate() {
        // A comment line: the units line of a run's heightmap.csv.
        if line.trim().is_empty() || line.starts_with('#') {
            continue;
        }
        let mut n = 0;
        for (j, cell) in line.split(',').enumerate() {
            let cell = cell.trim();
            let v: f64 = cell.parse().map_err(|_| {
                bad(format!(
                    "line {}, value {}: `{cell}` is not a number",
                    i + 1,
                    j + 1
                ))
            })?;
            if !(v.is_finite() && v >= 0.0) {
                return Err(bad(format!(
                    "line {}, value {}: {v}; heights must be finite and >= 0",
                    i + 1,
                    j + 1
                )));
            }
            values.push(v);
            n += 1;
        }
        if height == 0 {
            width = n;
        } else if n != width {
            return Err(bad(format!(
                "line {} has {n} values, but the first row has {width}; every row (one per y) needs the same count",
                i + 1
            )));
        }
        height += 1;
    }
    if height == 0 {
        return Err(bad("holds no values".into()));
    }
    Ok(RawMap {
        width,
        height,
        values,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    fn boxed(nx: u32, ny: u32) -> Dims {
        Dims::new(nx, ny, 40, true, true)
    }

    /// The heights a height-map spec gives the box `b`.
    fn read(spec: &BaseSpec, dir: &Path, b: &Dims) -> Result<Vec<u32>> {
        let BaseSource::Map(path) = spec.source(dir)? else {
            panic!("a map spec")
        };
        spec.heights(&spec.read_map(&path)?, &path, b)
    }

    fn spec(file: &str) -> BaseSpec {
        toml::from_str(&format!("height_map = \"{file}\"\nscale = 2\noffset = 1")).unwrap()
    }

    #[test]
    fn csv_values_become_heights_and_are_stored_again() {
        let dir = tempfile::tempdir().unwrap();
        // The units line of a heightmap.csv is a comment.
        let map = "# 1 voxel = 2.5 um; lengths in this table are in voxels\n0,1,2\n3, 4 ,5.2\n";
        std::fs::write(dir.path().join("m.csv"), map).unwrap();
        let s = spec("m.csv");
        let heights = read(&s, dir.path(), &boxed(3, 2)).unwrap();
        assert_eq!(heights, &[1, 3, 5, 7, 9, 11]);
        let (stored, text) = s.stored(&heights, 3);
        assert_eq!(text, "1,3,5\n7,9,11\n");
        std::fs::write(dir.path().join(BASE_FILE), &text).unwrap();
        let again = stored.clone();
        assert_eq!(read(&again, dir.path(), &boxed(3, 2)).unwrap(), heights);
        assert!(stored.source.unwrap().contains("m.csv"));
        // The stored map is sealed by its checksum.
        std::fs::write(dir.path().join(BASE_FILE), "1,3,5\n7,9,12\n").unwrap();
        let e = read(&again, dir.path(), &boxed(3, 2)).unwrap_err();
        assert!(e.to_string().contains("base.csv: CRC-32"), "{e}");
    }

    #[test]
    fn png_grey_levels_and_resampling() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.png");
        let mut enc = png::Encoder::new(std::fs::File::create(&path).unwrap(), 2, 2);
        enc.set_color(png::ColorType::Grayscale);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header().unwrap();
        w.write_image_data(&[0, 10, 20, 30]).unwrap();
        w.finish().unwrap();
        let mut s = spec("m.png");
        let e = read(&s, dir.path(), &boxed(4, 4)).unwrap_err().to_string();
        assert!(
            e.contains("m.png") && e.contains("2 x 2") && e.contains("4 x 4"),
            "{e}"
        );
        s.resample = true;
        let h = read(&s, dir.path(), &boxed(4, 4)).unwrap();
        assert_eq!(&h[..4], &[1, 1, 21, 21]);
        assert_eq!(&h[12..], &[41, 41, 61, 61]);
    }

    #[test]
    fn a_resampled_map_for_a_huge_box_is_refused_before_it_is_stretched() {
        // Fuzz finding (suite::fuzz::at_length, seed 2, mutants 18665 and
        // 19169, in tests/fuzz/regressions/): a 4 x 3 map resampled to
        // 2^30 x 32 columns allocated 137 GB before any check, and aborted.
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("m.csv"), "0,1,2,3\n1,2,3,2\n2,3,2,1\n").unwrap();
        let mut s = spec("m.csv");
        s.resample = true;
        let b = Dims::new(1 << 30, 1 << 12, 40, true, true);
        let e = read(&s, dir.path(), &b).unwrap_err();
        assert!(
            matches!(e, Error::SceneValue { ref key, .. } if key == "base"),
            "{e}"
        );
        assert!(e.to_string().contains("column heights"), "{e}");
    }

    #[test]
    fn bad_maps_name_the_file_and_the_value() {
        let dir = tempfile::tempdir().unwrap();
        let err = |text: &str| {
            std::fs::write(dir.path().join("m.csv"), text).unwrap();
            read(&spec("m.csv"), dir.path(), &boxed(2, 2))
                .unwrap_err()
                .to_string()
        };
        assert!(err("1,2\n3,x\n").contains("line 2, value 2: `x` is not a number"));
        assert!(err("1,2\n3,-1\n").contains("-1; heights must be finite and >= 0"));
        assert!(err("1,2\n3\n").contains("line 2 has 1 values"));
        assert!(err("").contains("holds no values"));
        let e = read(&spec("none.csv"), dir.path(), &boxed(2, 2))
            .unwrap_err()
            .to_string();
        assert!(e.contains("none.csv"), "{e}");
        let e = read(&spec("m.tif"), dir.path(), &boxed(2, 2))
            .unwrap_err()
            .to_string();
        assert!(e.contains("base.height_map") && e.contains(".tif"), "{e}");
    }
}
