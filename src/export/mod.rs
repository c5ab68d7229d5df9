//! Exports of a packed box, or of a region of it, in the formats users'
//! tools read (docs/stats-and-export.md):
//!
//! | format | files | read by |
//! |---|---|---|
//! | `raw` | `STEM.raw` + `STEM.nhdr` ([`nrrd`]) + `STEM.mhd` ([`mhd`]) | ParaView, 3D Slicer, Fiji/ImageJ, ITK |
//! | `npy` | `STEM.npy` ([`npy`]) | NumPy, so PoreSpy, OpenPNM, scikit-image |
//! | `vtk` | `STEM.vtk` ([`vtk`], legacy structured points, at most [`vtk::MAX_VOXELS`]) | ParaView, VisIt |
//!
//! The values ([`Data`]) are occupancy (`u8`: 1 solid, 0 void), particle
//! labels (`u32`: the particle's id plus 1, 0 void) or species (`u8`: the
//! species index plus 1, 0 void). Every file holds the region with x fastest, then y, then z
//! (the box's own order), little-endian except legacy VTK (big-endian by
//! its definition). Sample (i, j, k) is voxel (x0 + i, y0 + j, z0 + k) of
//! the box; the headers put it at its centre, (x0 + i + ½, …), the frame
//! of the centroids in `particles.csv`, with a spacing of 1 voxel.
//!
//! The region is streamed slab by slab: a slab of whole layers of the
//! region is filled ([`source`]) and written to every file before the
//! next; the slab is as thick as the memory budget allows. Everything the
//! export allocates — the slab, the write buffers, the z index of the
//! particles for labels, small text — stays within the budget, whatever
//! the box's size. Files are written as `NAME.tmp` and renamed into place
//! only when all are complete; an existing file is never replaced unless
//! asked.

pub mod mhd;
pub mod npy;
pub mod nrrd;
pub mod source;
pub mod vtk;

use crate::error::{Error, Result, Setting};
use crate::fsio::atomic::{self, AtomicFile, Synced};
use crate::stats::labels::ZIndex;
use crate::stats::{Packing, Region};
use source::Value;
use std::path::{Path, PathBuf};

/// What each voxel of the export holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Data {
    /// `u8`: 1 solid, 0 void.
    Occupancy,
    /// `u32`: the id of the particle owning the voxel + 1, 0 void.
    Labels,
    /// `u8`: the species index (scene order) of the owner + 1, 0 void.
    Species,
}

impl Data {
    /// The name in file names and headers.
    pub fn name(self) -> &'static str {
        match self {
            Data::Occupancy => "occupancy",
            Data::Labels => "labels",
            Data::Species => "species",
        }
    }

    /// The element type.
    pub fn element(self) -> Element {
        match self {
            Data::Occupancy | Data::Species => Element::U8,
            Data::Labels => Element::U32,
        }
    }

    fn meaning(self) -> &'static str {
        match self {
            Data::Occupancy => "1 = solid, 0 = void",
            Data::Labels => "particle id + 1 (as in particles.csv), 0 = void",
            Data::Species => "species index + 1 (scene order), 0 = void",
        }
    }
}

/// The element type of an export.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Element {
    U8,
    U32,
}

impl Element {
    pub fn bytes(self) -> u64 {
        match self {
            Element::U8 => 1,
            Element::U32 => 4,
        }
    }
    pub fn nrrd_type(self) -> &'static str {
        match self {
            Element::U8 => "uint8",
            Element::U32 => "uint32",
        }
    }
    pub fn met_type(self) -> &'static str {
        match self {
            Element::U8 => "MET_UCHAR",
            Element::U32 => "MET_UINT",
        }
    }
    pub fn npy_descr(self) -> &'static str {
        match self {
            Element::U8 => "|u1",
            Element::U32 => "<u4",
        }
    }
    pub fn vtk_type(self) -> &'static str {
        match self {
            Element::U8 => "unsigned_char",
            Element::U32 => "unsigned_int",
        }
    }
}

/// A file format of an export.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Format {
    /// `STEM.raw` with the headers `STEM.nhdr` (NRRD) and `STEM.mhd`
    /// (MetaImage).
    Raw,
    /// `STEM.npy`.
    Npy,
    /// `STEM.vtk`, legacy VTK structured points.
    Vtk,
}

/// What the headers say about the exported volume.
#[derive(Debug, Clone, PartialEq)]
pub struct Volume {
    pub data: Data,
    pub element: Element,
    /// Samples along x, y, z.
    pub size: [u32; 3],
    /// The box voxel of sample (0, 0, 0).
    pub origin: [u32; 3],
    /// Where it came from, for comment lines.
    pub source: String,
}

impl Volume {
    pub fn new(data: Data, size: [u32; 3], origin: [u32; 3], source: String) -> Volume {
        Volume {
            data,
            element: data.element(),
            size,
            origin,
            source,
        }
    }

    /// Samples in the volume.
    pub fn voxels(&self) -> u64 {
        self.size.iter().map(|&n| n as u64).product()
    }

    /// The position of sample (0, 0, 0): the centre of its voxel.
    pub fn origin_centre(&self) -> [f64; 3] {
        self.origin.map(|o| o as f64 + 0.5)
    }

    /// Comment lines for the headers, without line breaks.
    pub fn comment_lines(&self) -> Vec<String> {
        let clean = |s: &str| {
            s.chars()
                .map(|c| if c.is_control() { ' ' } else { c })
                .collect::<String>()
        };
        let mut lines = vec![format!(
            "voxpack {}: {}; x fastest, then y, then z",
            self.data.name(),
            self.data.meaning()
        )];
        if !self.source.is_empty() {
            lines.push(clean(&self.source));
        }
        lines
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
const SWAP_VALUES: usize = 16 << 10;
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
fn with_ext(stem: &Path, ext: &str) -> PathBuf {
    let mut s = stem.as_os_str().to_owned();
    s.push(".");
    s.push(ext);
    PathBuf::from(s)
}

/// `stem` without an extension of ours (`vol.npy` → `vol`).
pub fn clean_stem(stem: &Path) -> PathBuf {
    match stem.extension().and_then(|e| e.to_str()) {
        Some("raw" | "nhdr" | "mhd" | "npy" | "vtk") => stem.with_extension(""),
        _ => stem.to_path_buf(),
    }
}

/// The files `req` writes: `(path, format)` with `None` for a header.
fn targets(req: &Request) -> Vec<(PathBuf, Option<Format>)> {
    let stem = clean_stem(&req.stem);
    let mut formats = req.formats.clone();
    formats.sort();
    formats.dedup();
    let mut out = Vec::new();
    for f in &formats {
        match f {
            Format::Raw => out.push((with_ext(&stem, "raw"), Some(Format::Raw))),
            Format::Npy => out.push((with_ext(&stem, "npy"), Some(Format::Npy))),
            Format::Vtk => out.push((with_ext(&stem, "vtk"), Some(Format::Vtk))),
        }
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
            "none given; give raw, npy or vtk",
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
    let index = if req.data == Data::Occupancy {
        0
    } else {
        ZIndex::bytes_for(packing.particles.len())
    };
    let swap = if req.formats.contains(&Format::Vtk) {
        (SWAP_VALUES as u64) * bpv
    } else {
        0
    };
    let fixed = data_files * WRITE_BUFFER as u64 + swap + index + SMALL_ALLOCATIONS;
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

/// A file being written beside its place, renamed there when all are done.
struct Open {
    format: Format,
    out: AtomicFile,
}

/// Writes the export `req` of `packing` (see the module documentation).
pub fn export(packing: &Packing, req: &Request) -> Result<Report> {
    let plan = plan(packing, req)?;
    match req.data.element() {
        Element::U8 => write_all::<u8>(packing, req, &plan),
        Element::U32 => write_all::<u32>(packing, req, &plan),
    }
}

fn write_all<T: Value>(packing: &Packing, req: &Request, plan: &Plan) -> Result<Report> {
    let r = req.region;
    let volume = Volume::new(
        req.data,
        r.size(),
        [r.x[0], r.y[0], r.z[0]],
        req.source.clone(),
    );
    let targets = targets(req);
    // On an error, the files not yet renamed into place are dropped and
    // remove their temporary files, leaving what was there before.
    let mut open: Vec<Open> = Vec::new();
    for (path, format) in &targets {
        let Some(format) = format else { continue };
        let mut out = AtomicFile::create(path, WRITE_BUFFER)?;
        let head: Vec<u8> = match format {
            Format::Raw => Vec::new(),
            Format::Npy => npy::header(&volume),
            Format::Vtk => vtk::header(&volume).into_bytes(),
        };
        out.write_all(&head)?;
        open.push(Open {
            format: *format,
            out,
        });
    }
    let index = (req.data != Data::Occupancy).then(|| ZIndex::new(packing));
    let layer = r.size()[0] as usize * r.size()[1] as usize;
    let mut slab: Vec<T> = vec![T::default(); plan.slab_layers as usize * layer];
    let mut swap: Vec<T> = if open.iter().any(|o| o.format == Format::Vtk) {
        vec![T::default(); SWAP_VALUES]
    } else {
        Vec::new()
    };
    let mut slabs = 0u32;
    let mut nonzero = 0u64;
    let zero = T::default();
    for z0 in (r.z[0]..r.z[1]).step_by(plan.slab_layers as usize) {
        let z1 = (z0 + plan.slab_layers).min(r.z[1]);
        let block = Region {
            x: r.x,
            y: r.y,
            z: [z0, z1],
        };
        let cells = block.voxels() as usize;
        source::fill(packing, index.as_ref(), req.data, &block, &mut slab);
        let values = &slab[..cells];
        nonzero += values
            .iter()
            .filter(|v| bytemuck::bytes_of(*v) != bytemuck::bytes_of(&zero))
            .count() as u64;
        for o in &mut open {
            match o.format {
                Format::Raw | Format::Npy => o.out.write_all(bytemuck::cast_slice(values))?,
                Format::Vtk => {
                    for chunk in values.chunks(SWAP_VALUES) {
                        let part = &mut swap[..chunk.len()];
                        for (s, v) in part.iter_mut().zip(chunk) {
                            *s = v.to_be();
                        }
                        o.out.write_all(bytemuck::cast_slice(part))?;
                    }
                }
            }
        }
        slabs += 1;
    }
    drop(slab);
    drop(swap);
    drop(index);
    let mut files = Vec::new();
    for Open { format, mut out } in open.drain(..) {
        if format == Format::Vtk {
            out.write_all(b"\n")?;
        }
        files.push(out.finish()?);
    }
    // The headers of the raw file name it by its file name, relative to
    // themselves.
    for (path, format) in &targets {
        if format.is_some() {
            continue;
        }
        let raw = with_ext(&clean_stem(&req.stem), "raw");
        let raw_name = raw
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let text = if path.extension().is_some_and(|e| e == "nhdr") {
            nrrd::header(&volume, &raw_name)
        } else {
            mhd::header(&volume, &raw_name)
        };
        files.push(Synced::write(path, text.as_bytes())?);
    }
    let mut renamed = Vec::with_capacity(files.len());
    for f in files {
        renamed.push(f.rename()?);
    }
    if let Some(dir) = renamed
        .first()
        .and_then(|p| p.parent())
        .filter(|p| !p.as_os_str().is_empty())
    {
        atomic::sync_dir(dir)?;
    }
    Ok(Report {
        files: renamed,
        region: r,
        voxels: r.voxels(),
        data_bytes: r.voxels() * req.data.element().bytes(),
        slab_layers: plan.slab_layers,
        slabs,
        planned_bytes: plan.total(),
        nonzero,
    })
}
