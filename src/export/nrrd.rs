//! The detached NRRD header (`.nhdr`, NRRD0004) of a raw volume: read by
//! 3D Slicer, Fiji/ImageJ (with the NRRD plugin), ParaView and ITK. The
//! data file is named relative to the header, so the pair can be moved
//! together. The space directions are the voxel size along each axis and,
//! with a unit given, `space units` names it.

use super::Volume;

/// The `.nhdr` text for the raw file `data_file` holding `v`.
pub fn header(v: &Volume, data_file: &str) -> String {
    let [nx, ny, nz] = v.size;
    let [ox, oy, oz] = v.origin_centre();
    let s = v.spacing();
    let mut out = String::from("NRRD0004\n");
    for line in v.comment_lines() {
        out.push_str(&format!("# {line}\n"));
    }
    out.push_str(&format!(
        "type: {}\ndimension: 3\nsizes: {nx} {ny} {nz}\nspace dimension: 3\n\
         space directions: ({s},0,0) (0,{s},0) (0,0,{s})\n",
        v.element.nrrd_type()
    ));
    // "voxel" is no unit a reader knows: without units the field is left out.
    if !v.units.is_voxels() {
        let u = &v.units.unit;
        out.push_str(&format!("space units: \"{u}\" \"{u}\" \"{u}\"\n"));
    }
    out.push_str(&format!(
        "space origin: ({ox},{oy},{oz})\nkinds: domain domain domain\nendian: little\n\
         encoding: raw\ndata file: {data_file}\n"
    ));
    out
}
