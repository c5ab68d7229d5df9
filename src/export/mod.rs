//! Exports of a packed box, or of a region of it, in the formats users'
//! tools read (docs/stats-and-export.md):
//!
//! | format | files | read by |
//! |---|---|---|
//! | `raw` | `STEM.raw` + `STEM.nhdr` ([`nrrd`]) + `STEM.mhd` ([`mhd`]) | ParaView, 3D Slicer, Fiji/ImageJ, ITK |
//! | `npy` | `STEM.npy` ([`npy`], shape (nz, ny, nx)) | NumPy, so PoreSpy, OpenPNM, scikit-image |
//! | `npy-xyz` | `STEM.npy` (the same bytes, Fortran order, shape (nx, ny, nz)) | NumPy users who index `a[x, y, z]` |
//! | `vti` | `STEM.vti` ([`vti`], VTK XML ImageData, cell data, appended raw) | ParaView, VisIt, PyVista |
//! | `vtk` | `STEM.vtk` ([`vtk`], legacy structured points, at most [`vtk::MAX_VOXELS`]) | ParaView, VisIt |
//! | `tiff` | `STEM.tif` ([`tif`], one page per layer, ImageJ's spacing and unit) | Fiji/ImageJ, tifffile |
//! | `xyz`, `lammps` | `STEM.xyz`, `STEM.lammpstrj`: the particles, not the voxels ([`particles`]) | OVITO, ASE; LAMMPS |
//!
//! The values ([`Data`]) are occupancy (`u8`: 1 solid, 0 void), pore space
//! (boolean: 1 void, 0 solid), particle labels (`u32`: the particle's id
//! plus 1, 0 void) or species (`u8`: the species index plus 1, 0 void).
//! Every file holds the region with x fastest, then y, then z (the box's
//! own order), little-endian except legacy VTK (big-endian by its
//! definition). Sample (i, j, k) is voxel (x0 + i, y0 + j, z0 + k) of the
//! box; the headers put it at its centre, (x0 + i + ½, …) voxels, the frame
//! of the centroids in `particles.csv` (a cell-data `.vti` puts the cell's
//! corner at (x0 + i, …)), with every position and spacing multiplied by
//! the scene's voxel size ([`crate::units`]).
//!
//! The region is streamed slab by slab ([`stream`]): a slab of whole layers
//! of the region is filled ([`source`]) and written to every file before
//! the next; the slab is as thick as the memory budget allows. Everything
//! the export allocates — the slab, the write buffers, the z index of the
//! particles for labels, small text — stays within the budget, whatever
//! the box's size. Files are written as `NAME.tmp` and renamed into place
//! only when all are complete; an existing file is never replaced unless
//! asked.

pub mod mhd;
pub mod npy;
pub mod nrrd;
pub mod particles;
pub mod source;
mod stream;
pub mod tif;
pub mod volume;
pub mod vti;
pub mod vtk;

pub use stream::export;
pub use volume::{Data, Element, Volume};

use crate::error::{Error, Result, Setting};
use crate::stats::labels::ZIndex;
use crate::stats::{Packing, Region};
use std::path::{Path, PathBuf};

/// A file format of an export.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Format {
    /// `STEM.raw` with the headers `STEM.nhdr` (NRRD) and `STEM.mhd`
    /// (MetaImage).
    Raw,
    /// `STEM.npy`, shape (nz, ny, nx) in C order.
    Npy,
    /// `STEM.npy`, shape (nx, ny, nz) in Fortran order: the same bytes.
    NpyXyz,
    /// `STEM.vti`, VTK XML ImageData with cell data.
    Vti,
    /// `STEM.vtk`, legacy VTK structured points.
    Vtk,
    /// `STEM.tif`, a multi-page TIFF: one page per layer.
    Tiff,
}

impl Format {
    /// The extension of its data file.
    pub fn ext(self) -> &'static str {
        match self {
            Format::Raw => "raw",
            Format::Npy | Format::NpyXyz => "npy",
            Format::Vti => "vti",
            Format::Vtk => "vtk",
            Format::Tiff => "tif",
        }
    }

    /// Its name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Format::Raw => "raw",
            Format::Npy => "npy",
            Format::NpyXyz => "npy-xyz",
            Format::Vti => "vti",
            Format::Vtk => "vtk",
            Format::Tiff => "tiff",
        }
    }
}

/// What to export.
#[derive(Debug, Clone, PartialEq)]
pub struct Request {
    /// Path of the files without extension (`STEM.raw`, `STEM.npy`, …).
    pub stem: PathBuf,
    pub formats: Vec<Format>,
    pub data: Data,
    pub region: Region,
    /// Most bytes the export may allocate.
    pub memory_bytes: u64,
    /// Replace files that exist already.
    pub overwrite: bool,
    /// Where the box came from, for the headers' comments.
    pub source: String,
}

/// What an export wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// The files written, data files first.
    pub files: Vec<PathBuf>,
    pub region: Region,
    pub voxels: u64,
    /// Bytes of values per data file.
    pub data_bytes: u64,
    /// Layers per slab, and slabs written.
    pub slab_layers: u32,
    pub slabs: u32,
    /// The bytes the export planned to allocate at most, within the budget.
    pub planned_bytes: u64,
    /// Voxels with a value other than 0.
    pub nonzero: u64,
}

/// Bytes of each file's write buffer.
pub const WRITE_BUFFER: usize = 64 << 10;
/// Values byte-swapped at a time for legacy VTK.
pub(crate) const SWAP_VALUES: usize = 16 << 10;
/// The extensions an export writes, taken off a `--out` that ends in one.
const EXTENSIONS: [&str; 9] = [
    "tif",
    "raw",
    "nhdr",
    "mhd",
    "npy",
    "vtk",
    "vti",
    "xyz",
    "lammpstrj",
];
/// Allowance for small allocations: paths, header text, the report.
pub const SMALL_ALLOCATIONS: u64 = 64 << 10;

/// The plan of an export: how thick a slab is and what it all costs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Plan {
    pub slab_layers: u32,
    /// Bytes of the slab buffer.
    pub slab_bytes: u64,
    /// Bytes of everything else (buffers, index, small allocations).
    pub fixed_bytes: u64,
}

impl Plan {
    pub fn total(&self) -> u64 {
        self.slab_bytes + self.fixed_bytes
    }
}

/// The file names of `stem` for `ext`.
pub(crate) fn with_ext(stem: &Path, ext: &str) -> PathBuf {
    let mut s = stem.as_os_str().to_owned();
    s.push(".");
    s.push(ext);
    PathBuf::from(s)
}

/// `stem` without an extension of ours (`vol.npy` → `vol`).
pub fn clean_stem(stem: &Path) -> PathBuf {
    match stem.extension().and_then(|e| e.to_str()) {
        Some(e) if EXTENSIONS.contains(&e) => stem.with_extension(""),
        _ => stem.to_path_buf(),
    }
}

/// The files `req` writes: `(path, format)` with `None` for a header.
pub(crate) fn targets(req: &Request) -> Vec<(PathBuf, Option<Format>)> {
    let stem = clean_stem(&req.stem);
    let mut formats = req.formats.clone();
    formats.sort();
    formats.dedup();
    let mut out = Vec::new();
    for &f in &formats {
        out.push((with_ext(&stem, f.ext()), Some(f)));
    }
    if formats.contains(&Format::Raw) {
        out.push((with_ext(&stem, "nhdr"), None));
        out.push((with_ext(&stem, "mhd"), None));
    }
    out
}

/// Checks `req` against the box of `packing` and plans it: formats, the
/// VTK size limit, files already there, and the budget (which must hold
/// one layer of the region and the fixed costs). Nothing is written.
pub fn plan(packing: &Packing, req: &Request) -> Result<Plan> {
    if req.formats.is_empty() {
        return Err(Error::setting(
            Setting::ExportFormat,
            "none given; give raw, npy, npy-xyz, vti or vtk",
        ));
    }
    if req.formats.contains(&Format::Npy) && req.formats.contains(&Format::NpyXyz) {
        return Err(Error::setting(
            Setting::ExportFormat,
            "npy and npy-xyz both write STEM.npy; give one of them",
        ));
    }
    let r = &req.region;
    let d = packing.dims();
    if r.is_empty() || r.x[1] > d.nx || r.y[1] > d.ny || r.z[1] > d.nz {
        return Err(Error::setting(
            Setting::ExportRegion,
            format!(
                "{} does not lie inside the box ({} x {} x {}) or holds no voxel",
                r.text(),
                d.nx,
                d.ny,
                d.nz
            ),
        ));
    }
    let voxels = r.voxels();
    if req.formats.contains(&Format::Vtk) && voxels > vtk::MAX_VOXELS {
        return Err(Error::setting(
            Setting::ExportFormat,
            format!(
                "vtk: the region holds {voxels} voxels, more than the {} (2^26) a legacy VTK export allows \
                 (ParaView reads it whole into memory); export a smaller --region, or use raw (with .nhdr and .mhd) or npy",
                vtk::MAX_VOXELS
            ),
        ));
    }
    // 255 marks the fixed voxels.
    let species = packing.scene_species_count();
    if req.data == Data::Species && species > 254 {
        return Err(Error::setting(
            Setting::ExportData,
            format!(
                "species: {species} species do not fit the u8 values (at most 254; 255 marks fixed voxels); use labels",
            ),
        ));
    }
    if req.data == Data::Labels && packing.particles.len() >= u32::MAX as usize {
        return Err(Error::setting(
            Setting::ExportData,
            "labels: too many particles for u32 labels",
        ));
    }
    let stem = clean_stem(&req.stem);
    let name = stem.file_name().map(|n| n.to_string_lossy().into_owned());
    let refuse = |path: &Path, kind: std::io::ErrorKind, message: &str| {
        Err(Error::io(
            path,
            std::io::Error::new(kind, message.to_string()),
        ))
    };
    match &name {
        None => {
            return refuse(
                &req.stem,
                std::io::ErrorKind::InvalidInput,
                "names no file (give --out a path such as out/run1/occupancy)",
            );
        }
        Some(n) if req.formats.contains(&Format::Raw) && n.chars().any(char::is_whitespace) => {
            return refuse(
                &req.stem,
                std::io::ErrorKind::InvalidInput,
                "contains a space: the .nhdr and .mhd headers name the raw file on one line, which a space breaks; choose another --out",
            );
        }
        _ => {}
    }
    if let Some(parent) = stem.parent().filter(|p| !p.as_os_str().is_empty())
        && !parent.is_dir()
    {
        return refuse(
            parent,
            std::io::ErrorKind::NotFound,
            "no such folder (the folder of --out must exist)",
        );
    }
    if !req.overwrite {
        for (path, _) in targets(req) {
            if path.exists() {
                return refuse(
                    &path,
                    std::io::ErrorKind::AlreadyExists,
                    "exists already; nothing was written (give --overwrite to replace it, or another --out)",
                );
            }
        }
    }
    let bpv = req.data.element().bytes();
    let data_files = targets(req).iter().filter(|t| t.1.is_some()).count() as u64;
    let index = if req.data.from_table() {
        ZIndex::bytes_for(packing.particles.len())
    } else {
        0
    };
    let swap = if req.formats.contains(&Format::Vtk) {
        (SWAP_VALUES as u64) * bpv
    } else {
        0
    };
    // Which layers may hold a solid voxel, and its count while made.
    let layers = packing.dims().nz as u64 * 9;
    let fixed = data_files * WRITE_BUFFER as u64 + swap + index + layers + SMALL_ALLOCATIONS;
    let layer = r.size()[0] as u64 * r.size()[1] as u64 * bpv;
    let room = req.memory_bytes.saturating_sub(fixed) / layer;
    if room == 0 {
        let need = fixed + layer;
        return Err(Error::setting(
            Setting::MemoryBudget,
            format!(
                "{:.2} MiB is too small for this export: one layer of the region ({} x {} {} values) is {:.2} MiB, \
                 and the write buffers{} need {:.2} MiB more; give at least {} MiB",
                req.memory_bytes as f64 / (1 << 20) as f64,
                r.size()[0],
                r.size()[1],
                req.data.element().nrrd_type(),
                layer as f64 / (1 << 20) as f64,
                if index > 0 {
                    " and the particle index"
                } else {
                    ""
                },
                fixed as f64 / (1 << 20) as f64,
                need.div_ceil(1 << 20)
            ),
        ));
    }
    let k = room.min(r.size()[2] as u64) as u32;
    Ok(Plan {
        slab_layers: k,
        slab_bytes: k as u64 * layer,
        fixed_bytes: fixed,
    })
}
