//! The detached NRRD header (`.nhdr`, NRRD0004) of a raw volume: read by
//! 3D Slicer, Fiji/ImageJ (with the NRRD plugin), ParaView and ITK. The
//! data file is named relative to the header, so the pair can be moved
//! together.

use super::Volume;

/// The `.nhdr` text for the raw file `data_file` holding `v`.
pub fn header(v: &Volume, data_file: &str) -> String {
    let [nx, ny, nz] = v.size;
    let [ox, oy, oz] = v.origin_centre();
    let mut out = String::from("NRRD0004\n");
    for line in v.comment_lines() {
        out.push_str(&format!("# {line}\n"));
    }
    out.push_str(&format!(
        "type: {}\ndimension: 3\nsizes: {nx} {ny} {nz}\nspace dimension: 3\n\
         space directions: (1,0,0) (0,1,0) (0,0,1)\nspace origin: ({ox},{oy},{oz})\n\
         kinds: domain domain domain\nendian: little\nencoding: raw\ndata file: {data_file}\n",
        v.element.nrrd_type()
    ));
    out
}
