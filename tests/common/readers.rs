//! Independent readers of the exported volumes (NPY, NRRD, MetaImage and
//! legacy VTK): each parses its header by hand, checks what voxpack must
//! write, and returns the sizes and values, so that an export is compared
//! with the box without going through voxpack's own writers.

use std::collections::HashMap;
use std::path::Path;

/// The values of a file of `u8` or `u32` (`bytes` per value), little- or
/// big-endian.
fn values(data: &[u8], bytes: usize, big: bool) -> Vec<u32> {
    data.chunks_exact(bytes)
        .map(|c| match (bytes, big) {
            (1, _) => c[0] as u32,
            (4, false) => u32::from_le_bytes([c[0], c[1], c[2], c[3]]),
            (4, true) => u32::from_be_bytes([c[0], c[1], c[2], c[3]]),
            _ => panic!("{bytes}-byte values"),
        })
        .collect()
}

/// A volume read back: sizes (x, y, z) and values, x fastest.
#[derive(Debug, PartialEq)]
pub struct Read {
    pub size: [usize; 3],
    pub values: Vec<u32>,
}

/// The voxel size of NRRD space directions `(s,0,0) (0,s,0) (0,0,s)`.
fn spacing(directions: &str) -> String {
    directions
        .trim_start_matches('(')
        .split(',')
        .next()
        .unwrap()
        .to_string()
}

/// The header fields of a `.npy` file and the bytes of its data.
pub fn npy_parts(path: &Path) -> (HashMap<String, String>, Vec<u8>) {
    let b = std::fs::read(path).unwrap();
    assert_eq!(&b[..6], b"\x93NUMPY", "magic");
    let len = u16::from_le_bytes([b[8], b[9]]) as usize;
    let dict = std::str::from_utf8(&b[10..10 + len]).unwrap().trim_end();
    let mut f = HashMap::new();
    for key in ["descr", "fortran_order", "shape"] {
        let at = dict.find(&format!("'{key}':")).unwrap() + key.len() + 3;
        let rest = dict[at..].trim_start();
        let end = if rest.starts_with('(') {
            rest.find(')').unwrap() + 1
        } else {
            rest.find(',').unwrap()
        };
        f.insert(key.to_string(), rest[..end].trim_matches('\'').to_string());
    }
    (f, b[10 + len..].to_vec())
}

pub fn read_npy(path: &Path) -> Read {
    let b = std::fs::read(path).unwrap();
    assert_eq!(&b[..6], b"\x93NUMPY", "magic");
    assert_eq!((b[6], b[7]), (1, 0), "version 1.0");
    let len = u16::from_le_bytes([b[8], b[9]]) as usize;
    assert_eq!((10 + len) % 64, 0, "data aligned to 64 bytes");
    let header = std::str::from_utf8(&b[10..10 + len]).unwrap();
    assert!(header.ends_with('\n'));
    let dict = header.trim_end();
    assert!(dict.starts_with('{') && dict.ends_with('}'), "{dict}");
    let field = |key: &str| -> String {
        let at = dict
            .find(&format!("'{key}':"))
            .unwrap_or_else(|| panic!("{key} in {dict}"));
        let rest = dict[at + key.len() + 3..].trim_start();
        if let Some(r) = rest.strip_prefix('(') {
            r[..r.find(')').unwrap()].to_string()
        } else if let Some(r) = rest.strip_prefix('\'') {
            r[..r.find('\'').unwrap()].to_string()
        } else {
            rest[..rest.find(',').unwrap()].trim().to_string()
        }
    };
    assert_eq!(field("fortran_order"), "False");
    let shape: Vec<usize> = field("shape")
        .split(',')
        .filter(|s| !s.trim().is_empty())
        .map(|s| s.trim().parse().unwrap())
        .collect();
    assert_eq!(shape.len(), 3);
    let bytes = match field("descr").as_str() {
        "|u1" | "|b1" => 1,
        "<u4" => 4,
        other => panic!("descr {other}"),
    };
    let data = &b[10 + len..];
    assert_eq!(data.len(), shape.iter().product::<usize>() * bytes);
    // C order (nz, ny, nx): x fastest.
    Read {
        size: [shape[2], shape[1], shape[0]],
        values: values(data, bytes, false),
    }
}

pub fn read_nhdr(path: &Path) -> Read {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("NRRD0004"));
    let mut f = HashMap::new();
    for line in lines {
        if line.starts_with('#') || line.is_empty() {
            continue;
        }
        let (k, v) = line.split_once(": ").unwrap_or_else(|| panic!("{line}"));
        f.insert(k.to_string(), v.to_string());
    }
    assert_eq!(f["dimension"], "3");
    assert_eq!(f["encoding"], "raw");
    assert_eq!(f["endian"], "little");
    let sp = spacing(&f["space directions"]);
    assert_eq!(
        f["space directions"],
        format!("({sp},0,0) (0,{sp},0) (0,0,{sp})")
    );
    let size: Vec<usize> = f["sizes"].split(' ').map(|s| s.parse().unwrap()).collect();
    let bytes = match f["type"].as_str() {
        "uint8" => 1,
        "uint32" => 4,
        t => panic!("type {t}"),
    };
    let data = std::fs::read(path.parent().unwrap().join(&f["data file"])).unwrap();
    assert_eq!(data.len(), size.iter().product::<usize>() * bytes);
    Read {
        size: [size[0], size[1], size[2]],
        values: values(&data, bytes, false),
    }
}

pub fn read_mhd(path: &Path) -> Read {
    let text = std::fs::read_to_string(path).unwrap();
    let mut f = HashMap::new();
    let mut keys = Vec::new();
    for line in text.lines() {
        let (k, v) = line.split_once(" = ").unwrap_or_else(|| panic!("{line}"));
        keys.push(k.to_string());
        f.insert(k.to_string(), v.to_string());
    }
    assert_eq!(keys.first().map(String::as_str), Some("ObjectType"));
    assert_eq!(keys.last().map(String::as_str), Some("ElementDataFile"));
    assert_eq!(f["NDims"], "3");
    assert_eq!(f["BinaryDataByteOrderMSB"], "False");
    let sp = &f["ElementSpacing"];
    assert_eq!(sp.split(' ').count(), 3, "{sp}");
    let size: Vec<usize> = f["DimSize"]
        .split(' ')
        .map(|s| s.parse().unwrap())
        .collect();
    let bytes = match f["ElementType"].as_str() {
        "MET_UCHAR" => 1,
        "MET_UINT" => 4,
        t => panic!("type {t}"),
    };
    let data = std::fs::read(path.parent().unwrap().join(&f["ElementDataFile"])).unwrap();
    Read {
        size: [size[0], size[1], size[2]],
        values: values(&data, bytes, false),
    }
}

pub fn read_vtk(path: &Path) -> Read {
    let b = std::fs::read(path).unwrap();
    let mut at = 0;
    let mut line = || {
        let end = at + b[at..].iter().position(|&c| c == b'\n').unwrap();
        let l = String::from_utf8(b[at..end].to_vec()).unwrap();
        at = end + 1;
        l
    };
    assert_eq!(line(), "# vtk DataFile Version 3.0");
    let _title = line();
    assert_eq!(line(), "BINARY");
    assert_eq!(line(), "DATASET STRUCTURED_POINTS");
    let dims: Vec<usize> = line()
        .strip_prefix("DIMENSIONS ")
        .unwrap()
        .split(' ')
        .map(|s| s.parse().unwrap())
        .collect();
    assert!(line().starts_with("ORIGIN "));
    assert!(line().starts_with("SPACING "));
    let n: usize = line().strip_prefix("POINT_DATA ").unwrap().parse().unwrap();
    assert_eq!(n, dims.iter().product::<usize>());
    let scalars = line();
    let bytes = if scalars.ends_with(" unsigned_char 1") {
        1
    } else if scalars.ends_with(" unsigned_int 1") {
        4
    } else {
        panic!("{scalars}")
    };
    assert_eq!(line(), "LOOKUP_TABLE default");
    let data = &b[at..at + n * bytes];
    assert_eq!(&b[at + n * bytes..], b"\n");
    Read {
        size: [dims[0], dims[1], dims[2]],
        values: values(data, bytes, true),
    }
}

/// A `.vti` (VTK XML ImageData, cell data, appended raw, UInt64 header)
/// read back: the attributes checked, the values after `_` and the byte
/// count.
pub fn read_vti(path: &Path) -> Read {
    let b = std::fs::read(path).unwrap();
    let mark = b"<AppendedData encoding=\"raw\">";
    let open = b.windows(mark.len()).position(|w| w == mark).unwrap() + mark.len();
    let start = open + b[open..].iter().position(|&c| c == b'_').unwrap();
    assert!(b[open..start].iter().all(u8::is_ascii_whitespace));
    let head = std::str::from_utf8(&b[..start]).unwrap();
    let attr = |name: &str| -> String {
        let key = format!(" {name}=\"");
        let i = head
            .find(&key)
            .unwrap_or_else(|| panic!("{name} in {head}"))
            + key.len();
        head[i..i + head[i..].find('"').unwrap()].to_string()
    };
    assert_eq!(attr("type"), "ImageData");
    assert_eq!(attr("byte_order"), "LittleEndian");
    assert_eq!(attr("header_type"), "UInt64");
    assert_eq!(attr("format"), "appended");
    assert_eq!(attr("offset"), "0");
    assert!(head.contains("<CellData Scalars="), "{head}");
    let ext: Vec<usize> = attr("WholeExtent")
        .split(' ')
        .map(|s| s.parse().unwrap())
        .collect();
    assert_eq!(attr("Extent"), attr("WholeExtent"));
    let size = [ext[1] - ext[0], ext[3] - ext[2], ext[5] - ext[4]];
    let bytes = if head.contains("type=\"UInt8\"") {
        1
    } else if head.contains("type=\"UInt32\"") {
        4
    } else {
        panic!("type in {head}")
    };
    let count = u64::from_le_bytes(b[start + 1..start + 9].try_into().unwrap()) as usize;
    assert_eq!(count, size.iter().product::<usize>() * bytes);
    let data = &b[start + 9..start + 9 + count];
    let tail = std::str::from_utf8(&b[start + 9 + count..]).unwrap();
    assert_eq!(tail, "\n  </AppendedData>\n</VTKFile>\n");
    Read {
        size,
        values: values(data, bytes, false),
    }
}

/// A multi-page TIFF read back with the `tiff` crate's decoder: one page
/// per layer, all of one size, 8- or 32-bit grey.
pub fn read_tiff(path: &Path) -> Read {
    use tiff::decoder::{Decoder, DecodingResult};
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let mut d = Decoder::new(file).unwrap();
    let (w, h) = d.dimensions().unwrap();
    let mut values = Vec::new();
    let mut pages = 0;
    loop {
        assert_eq!(d.dimensions().unwrap(), (w, h), "page {pages}");
        match d.read_image().unwrap() {
            DecodingResult::U8(v) => values.extend(v.into_iter().map(u32::from)),
            DecodingResult::U32(v) => values.extend(v),
            _ => panic!("page {pages}: neither 8- nor 32-bit"),
        }
        pages += 1;
        if !d.more_images() {
            break;
        }
        d.next_image().unwrap();
    }
    Read {
        size: [w as usize, h as usize, pages],
        values,
    }
}
