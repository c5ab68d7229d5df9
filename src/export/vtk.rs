//! Legacy VTK (`.vtk`, version 3.0) structured points: one file that
//! ParaView and VisIt open directly. Binary legacy VTK is big-endian, so
//! multi-byte values are byte-swapped on the way out. ParaView reads such
//! a file whole into memory, so it is written only for boxes up to
//! [`MAX_VOXELS`] voxels; larger ones go to `.vti`, raw + `.nhdr`/`.mhd`
//! or `.npy`. The voxels are its points, spaced by the voxel size.

use super::Volume;

/// The most voxels a `.vtk` export holds: 2^26 = 67,108,864 (e.g.
/// 512 × 512 × 256), 64 MiB as u8 and 256 MiB as u32 labels.
pub const MAX_VOXELS: u64 = 1 << 26;

/// The header, up to and including the line before the data.
pub fn header(v: &Volume) -> String {
    let [nx, ny, nz] = v.size;
    let [ox, oy, oz] = v.origin_centre();
    let s = v.spacing();
    // The title line is at most 256 characters and a single line.
    // (Cut at a character, not a byte: a path may hold any.)
    let title: String = v.comment_lines().join("; ").chars().take(250).collect();
    format!(
        "# vtk DataFile Version 3.0\n{title}\nBINARY\nDATASET STRUCTURED_POINTS\nDIMENSIONS {nx} {ny} {nz}\n\
         ORIGIN {ox} {oy} {oz}\nSPACING {s} {s} {s}\nPOINT_DATA {}\nSCALARS {} {} 1\nLOOKUP_TABLE default\n",
        v.voxels(),
        v.data.name(),
        v.element.vtk_type()
    )
}
