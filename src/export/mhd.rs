//! The MetaImage header (`.mhd`) of a raw volume: read by ParaView, ITK,
//! 3D Slicer and Fiji/ImageJ. `ObjectType` comes first (readers look for
//! it to recognise the format) and `ElementDataFile`, naming the raw file
//! relative to the header, last, as MetaImage requires. MetaImage has no
//! field for a unit: `ElementSpacing` is the voxel size and a comment line
//! names its unit.

use super::Volume;

/// The `.mhd` text for the raw file `data_file` holding `v`.
pub fn header(v: &Volume, data_file: &str) -> String {
    let [nx, ny, nz] = v.size;
    let [ox, oy, oz] = v.origin_centre();
    let s = v.spacing();
    let mut out = String::from("ObjectType = Image\nNDims = 3\n");
    for line in v.comment_lines() {
        out.push_str(&format!("Comment = {line}\n"));
    }
    out.push_str(&format!(
        "BinaryData = True\nBinaryDataByteOrderMSB = False\n\
         CompressedData = False\nTransformMatrix = 1 0 0 0 1 0 0 0 1\nOffset = {ox} {oy} {oz}\n\
         CenterOfRotation = 0 0 0\nElementSpacing = {s} {s} {s}\nDimSize = {nx} {ny} {nz}\n\
         ElementType = {}\nElementDataFile = {data_file}\n",
        v.element.met_type()
    ));
    out
}
