//! VTK XML ImageData (`.vti`), the format ParaView opens for images and
//! PoreSpy's `to_vtk` writes: one cell per voxel (cell data, so a
//! threshold keeps whole voxels), the origin at the low corner of the
//! region's first voxel and the voxel size as spacing, in the scene's
//! unit. The values follow the XML header as appended raw binary: `_`, the
//! byte count as a `UInt64` (header_type, so a volume past 4 GiB is
//! described), then the values as they are streamed, x fastest,
//! little-endian. Nothing about the values is known before they are
//! written but their count, so the file is written in one pass.

use super::Volume;

/// What follows the values.
pub const TAIL: &str = "\n  </AppendedData>\n</VTKFile>\n";

/// `text` fit for an XML comment (no `--`, no line breaks).
fn comment(text: &str) -> String {
    let mut out: String = text
        .chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect();
    while out.contains("--") {
        out = out.replace("--", "- -");
    }
    out
}

/// Everything before the values: the XML header, `_` and the byte count.
pub fn head(v: &Volume) -> Vec<u8> {
    let [nx, ny, nz] = v.size;
    let [ox, oy, oz] = v.origin_corner();
    let s = v.spacing();
    let name = v.data.name();
    let mut text = String::from("<?xml version=\"1.0\"?>\n");
    for line in v.comment_lines() {
        text.push_str(&format!("<!-- {} -->\n", comment(&line)));
    }
    text.push_str(&format!(
        "<VTKFile type=\"ImageData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n\
         \x20 <ImageData WholeExtent=\"0 {nx} 0 {ny} 0 {nz}\" Origin=\"{ox} {oy} {oz}\" Spacing=\"{s} {s} {s}\" \
         Direction=\"1 0 0 0 1 0 0 0 1\">\n\
         \x20   <Piece Extent=\"0 {nx} 0 {ny} 0 {nz}\">\n\
         \x20     <CellData Scalars=\"{name}\">\n\
         \x20       <DataArray type=\"{}\" Name=\"{name}\" NumberOfComponents=\"1\" format=\"appended\" offset=\"0\"/>\n\
         \x20     </CellData>\n\
         \x20   </Piece>\n\
         \x20 </ImageData>\n\
         \x20 <AppendedData encoding=\"raw\">\n   _",
        v.element.vtk_xml_type()
    ));
    let mut out = text.into_bytes();
    let bytes = v.voxels() * v.element.bytes();
    out.extend_from_slice(&bytes.to_le_bytes());
    out
}

#[cfg(test)]
mod tests {
    use super::super::{Data, Volume};
    use super::*;
    use crate::units::Units;

    #[test]
    fn the_header_holds_extent_spacing_and_a_64_bit_count() {
        let units = Units::new(Some(2.5), Some("um")).unwrap();
        let v = Volume::new(
            Data::Labels,
            [3, 4, 5],
            [2, 0, 1],
            "from a -- b".into(),
            units,
        );
        let h = head(&v);
        let text = std::str::from_utf8(&h[..h.len() - 8]).unwrap();
        assert!(text.contains("WholeExtent=\"0 3 0 4 0 5\""), "{text}");
        assert!(text.contains("Origin=\"5 0 2.5\" Spacing=\"2.5 2.5 2.5\""));
        assert!(text.contains("type=\"UInt32\" Name=\"labels\""));
        assert!(text.contains("from a - - b") && !text.contains("a -- b"));
        assert!(text.ends_with("_"));
        let count = u64::from_le_bytes(h[h.len() - 8..].try_into().unwrap());
        assert_eq!(count, 3 * 4 * 5 * 4);
        // Past 4 GiB the count still fits its header.
        let v = Volume::new(
            Data::Labels,
            [65536, 65536, 3],
            [0; 3],
            String::new(),
            Units::default(),
        );
        let h = head(&v);
        let count = u64::from_le_bytes(h[h.len() - 8..].try_into().unwrap());
        assert_eq!(count, 65536 * 65536 * 3 * 4);
    }
}
