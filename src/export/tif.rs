//! Multi-page TIFF (`STEM.tif`), the stack Fiji/ImageJ opens: one page per
//! z layer of the region, x along the rows, written with the `tiff` crate,
//! uncompressed. The voxel size is where Fiji looks for it: the first
//! page's ImageJ description (`images`, `slices`, `unit`, `spacing` for z)
//! and every page's resolution tags (pixels per unit for x and y, with
//! ResolutionUnit none, as ImageJ writes them). Classic TIFF holds 32-bit
//! offsets, so a stack of more than about 4 GiB is written as BigTIFF
//! (tifffile and Fiji's Bio-Formats read it; ImageJ's own opener does not).

use super::Volume;
use super::source::Value;
use crate::error::{Error, Result};
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};
use tiff::encoder::colortype::{ColorType, Gray8, Gray32};
use tiff::encoder::{Rational, TiffEncoder, TiffKind, TiffKindBig, TiffKindStandard};
use tiff::tags::Tag;

/// Bytes a classic TIFF may hold, less room for the pages' directories.
const CLASSIC_LIMIT: u64 = u32::MAX as u64 - (64 << 20);

/// The two kinds of TIFF file.
enum Encoder<W: Write + Seek> {
    Classic(TiffEncoder<W, TiffKindStandard>),
    Big(TiffEncoder<W, TiffKindBig>),
}

/// A TIFF stack being written page by page.
pub struct Stack<W: Write + Seek> {
    encoder: Encoder<W>,
    path: PathBuf,
    width: u32,
    height: u32,
    /// Pages written so far.
    pages: u32,
    description: String,
    resolution: Rational,
}

/// Whether `v` needs BigTIFF.
pub fn is_big(v: &Volume) -> bool {
    v.voxels() * v.element.bytes() + v.size[2] as u64 * 512 > CLASSIC_LIMIT
}

/// The best fraction n/d of `x` with n and d in u32 (continued fractions),
/// clamped to what a TIFF rational holds.
pub fn rational(x: f64) -> Rational {
    let max = u32::MAX as f64;
    if x.is_nan() || x <= 1.0 / max {
        return Rational { n: 1, d: u32::MAX };
    }
    if x >= max {
        return Rational { n: u32::MAX, d: 1 };
    }
    let (mut h0, mut h1, mut k0, mut k1) = (0.0, 1.0, 1.0, 0.0);
    let mut r = x;
    for _ in 0..64 {
        let a = r.floor();
        let (h2, k2) = (a * h1 + h0, a * k1 + k0);
        if h2 > max || k2 > max {
            break;
        }
        (h0, h1, k0, k1) = (h1, h2, k1, k2);
        let frac = r - a;
        if frac < 1e-12 * r.max(1.0) {
            break;
        }
        r = 1.0 / frac;
    }
    Rational {
        n: h1 as u32,
        d: k1 as u32,
    }
}

/// ImageJ's description of the stack `v`.
pub fn description(v: &Volume) -> String {
    let nz = v.size[2];
    let mut text = format!("ImageJ=1.11a\nimages={nz}\nslices={nz}\n");
    if !v.units.is_voxels() {
        text.push_str(&format!("unit={}\n", v.units.unit));
    }
    text.push_str(&format!("spacing={}\nloop=false\n", v.spacing()));
    text
}

fn tiff_error(path: &Path, e: tiff::TiffError) -> Error {
    match e {
        tiff::TiffError::IoError(e) => Error::io(path, e),
        other => Error::io(path, std::io::Error::other(other.to_string())),
    }
}

impl<W: Write + Seek> Stack<W> {
    /// Starts the stack of `v` in `out` (the file `path`), as BigTIFF when
    /// it needs it ([`is_big`]).
    pub fn new(out: W, path: &Path, v: &Volume) -> Result<Stack<W>> {
        Stack::of_kind(out, path, v, is_big(v))
    }

    /// Starts the stack of `v`, as BigTIFF when `big`.
    fn of_kind(out: W, path: &Path, v: &Volume, big: bool) -> Result<Stack<W>> {
        let e = |err| tiff_error(path, err);
        let encoder = if big {
            Encoder::Big(TiffEncoder::new_big(out).map_err(e)?)
        } else {
            Encoder::Classic(TiffEncoder::new(out).map_err(e)?)
        };
        Ok(Stack {
            encoder,
            path: path.to_path_buf(),
            width: v.size[0],
            height: v.size[1],
            pages: 0,
            description: description(v),
            resolution: rational(1.0 / v.spacing()),
        })
    }

    /// Writes whole layers (`width · height` values each), one page each.
    pub fn layers<T: Value>(&mut self, values: &[T]) -> Result<()> {
        let layer = self.width as usize * self.height as usize;
        for page in values.chunks_exact(layer) {
            let first = self.pages == 0;
            let (w, h, res) = (self.width, self.height, self.resolution.clone());
            let desc = first.then_some(self.description.as_str());
            let done = match (&mut self.encoder, size_of::<T>()) {
                (Encoder::Classic(enc), 1) => {
                    put::<_, _, Gray8>(enc, w, h, res, desc, bytemuck::cast_slice(page))
                }
                (Encoder::Classic(enc), _) => {
                    put::<_, _, Gray32>(enc, w, h, res, desc, bytemuck::cast_slice(page))
                }
                (Encoder::Big(enc), 1) => {
                    put::<_, _, Gray8>(enc, w, h, res, desc, bytemuck::cast_slice(page))
                }
                (Encoder::Big(enc), _) => {
                    put::<_, _, Gray32>(enc, w, h, res, desc, bytemuck::cast_slice(page))
                }
            };
            done.map_err(|e| tiff_error(&self.path, e))?;
            self.pages += 1;
        }
        Ok(())
    }
}

/// One page: its tags, then its values.
fn put<W: Write + Seek, K: TiffKind, C: ColorType>(
    enc: &mut TiffEncoder<W, K>,
    width: u32,
    height: u32,
    resolution: Rational,
    description: Option<&str>,
    values: &[C::Inner],
) -> tiff::TiffResult<()>
where
    [C::Inner]: tiff::encoder::TiffValue,
{
    let mut image = enc.new_image::<C>(width, height)?;
    let dir = image.encoder();
    if let Some(text) = description {
        dir.write_tag(Tag::ImageDescription, text)?;
        dir.write_tag(Tag::Software, "voxpack")?;
    }
    dir.write_tag(Tag::XResolution, resolution.clone())?;
    dir.write_tag(Tag::YResolution, resolution)?;
    image.write_data(values)
}

/// The stack written into an export's file.
pub type FileStack<'a> = Stack<&'a mut BufWriter<File>>;

#[cfg(test)]
mod tests {
    use super::super::Data;
    use super::*;
    use crate::units::Units;
    use std::io::Cursor;
    use tiff::decoder::{Decoder, DecodingResult};

    #[test]
    fn classic_and_big_stacks_read_back_with_their_metadata() {
        let units = Units::new(Some(0.5), Some("mm")).unwrap();
        let v = Volume::new(Data::Labels, [3, 2, 4], [0; 3], String::new(), units);
        let values: Vec<u32> = (0..24).map(|i| i * 1000).collect();
        for big in [false, true] {
            let mut bytes = Cursor::new(Vec::new());
            let mut stack = Stack::of_kind(&mut bytes, Path::new("t.tif"), &v, big).unwrap();
            // Two slabs of two layers.
            stack.layers(&values[..12]).unwrap();
            stack.layers(&values[12..]).unwrap();
            drop(stack);
            let bytes = bytes.into_inner();
            assert_eq!(&bytes[..4], if big { b"II+\0" } else { b"II*\0" });
            let mut d = Decoder::new(Cursor::new(bytes)).unwrap();
            let text = d.get_tag_ascii_string(Tag::ImageDescription).unwrap();
            assert_eq!(
                text,
                "ImageJ=1.11a\nimages=4\nslices=4\nunit=mm\nspacing=0.5\nloop=false\n"
            );
            let mut back = Vec::new();
            for page in 0..4 {
                assert_eq!(d.dimensions().unwrap(), (3, 2));
                let res = d.get_tag_u32_vec(Tag::XResolution).unwrap();
                assert_eq!(res, [2, 1], "page {page}: 2 pixels per mm");
                match d.read_image().unwrap() {
                    DecodingResult::U32(v) => back.extend(v),
                    _ => panic!("32-bit pages"),
                }
                if page < 3 {
                    d.next_image().unwrap();
                }
            }
            assert!(!d.more_images());
            assert_eq!(back, values);
        }
        let huge = Volume::new(
            Data::Occupancy,
            [65536, 65536, 2],
            [0; 3],
            String::new(),
            Units::default(),
        );
        assert!(is_big(&huge) && !is_big(&v));
    }

    #[test]
    fn resolutions_are_the_nearest_fractions() {
        let r = rational(1.0 / 2.5);
        assert_eq!((r.n, r.d), (2, 5));
        let r = rational(1.0);
        assert_eq!((r.n, r.d), (1, 1));
        let r = rational(1.0 / 0.3);
        assert_eq!((r.n, r.d), (10, 3));
        let r = rational(1e-30);
        assert_eq!((r.n, r.d), (1, u32::MAX));
        let r = rational(1e30);
        assert_eq!((r.n, r.d), (u32::MAX, 1));
        let x = std::f64::consts::PI;
        let r = rational(x);
        assert!((r.n as f64 / r.d as f64 - x).abs() < 1e-15);
    }
}
