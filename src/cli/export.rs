//! `voxpack export DIR`: writes the box of a run folder, or a region of
//! it, as raw + `.nhdr` + `.mhd`, `.npy`, `.vti` or legacy `.vtk`, as
//! occupancy, pore space, particle labels or species, streamed slab by
//! slab within a memory budget.

use super::common::one_line;
use clap::ValueEnum;
use std::path::PathBuf;
use voxpack::export::particles::ParticleFormat;
use voxpack::export::{self, Data, Format, Request};
use voxpack::human::human_bytes;
use voxpack::run::RunFolder;
use voxpack::stats::{Packing, Region, RegionSpec};

/// A file format.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FormatArg {
    /// STEM.raw with the headers STEM.nhdr (NRRD) and STEM.mhd (MetaImage).
    Raw,
    /// STEM.npy (NumPy), shape (nz, ny, nx): a[z, y, x].
    Npy,
    /// STEM.npy, the same bytes in Fortran order, shape (nx, ny, nz): a[x, y, z].
    NpyXyz,
    /// STEM.vti, VTK XML ImageData (ParaView, PyVista), one cell per voxel.
    Vti,
    /// STEM.vtk, legacy VTK structured points (at most 2^26 voxels).
    Vtk,
    /// STEM.tif, a multi-page TIFF (one page per z layer) with ImageJ's spacing and unit (Fiji).
    Tiff,
    /// STEM.xyz (default STEM: DIR/particles): the particles as extended XYZ (OVITO, ASE).
    Xyz,
    /// STEM.lammpstrj (default STEM: DIR/particles): the particles as a LAMMPS dump.
    Lammps,
}

/// What each voxel holds.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum DataArg {
    /// u8: 1 solid, 0 void.
    Occupancy,
    /// bool (u8 0/1): 1 void (pore space), 0 solid; PoreSpy's convention.
    Pores,
    /// u32: particle id + 1 (the id of particles.csv), 0 void.
    Labels,
    /// u8: species index + 1 (scene order), 0 void.
    Species,
}

#[derive(clap::Args)]
pub struct ExportArgs {
    /// The run folder (the --out of `voxpack run`), finished or stopped at
    /// a checkpoint.
    pub dir: PathBuf,
    /// Formats, comma-separated.
    #[arg(long, value_enum, value_delimiter = ',', default_value = "raw")]
    pub format: Vec<FormatArg>,
    /// What each voxel holds.
    #[arg(long, value_enum, default_value_t = DataArg::Occupancy)]
    pub data: DataArg,
    /// Export only this block, half-open, in voxels; an axis or a bound
    /// left out spans the box (e.g. `:,:,0:100`). Default: the whole box.
    #[arg(long, value_name = "X0:X1,Y0:Y1,Z0:Z1")]
    pub region: Option<String>,
    /// Path of the files without extension (STEM.raw, STEM.npy, …).
    /// Default: DIR/DATA (e.g. DIR/occupancy), with the region appended
    /// when one is given.
    #[arg(long, short, value_name = "STEM")]
    pub out: Option<PathBuf>,
    /// Most memory the export allocates, in MiB: the slab of values, the
    /// write buffers and, for labels and species, an index of 8 bytes per
    /// particle. At least one layer of the region must fit.
    #[arg(long, value_name = "MIB", default_value_t = 256)]
    pub memory_mib: u64,
    /// Replace files that exist already (otherwise they are refused and
    /// nothing is written).
    #[arg(long)]
    pub overwrite: bool,
}

pub fn export(args: ExportArgs) -> anyhow::Result<()> {
    export_folder(args).map_err(one_line)
}

fn export_folder(args: ExportArgs) -> anyhow::Result<()> {
    let dir = &args.dir;
    RunFolder::expect_folder(dir)?;
    let spec = match &args.region {
        Some(text) => Some(RegionSpec::parse("--region", text)?),
        None => None,
    };
    let folder = RunFolder::open(dir)?;
    let resumed = folder.load()?;
    for note in &resumed.notes {
        eprintln!("note: {note}");
    }
    let engine = resumed.engine;
    let packing = Packing::of_engine(&engine);
    let d = packing.dims();
    let whole = Region::whole(d);
    let region = match &spec {
        Some(s) => s.resolve("--region", d, whole)?,
        None => whole,
    };
    let data = match args.data {
        DataArg::Occupancy => Data::Occupancy,
        DataArg::Pores => Data::Pores,
        DataArg::Labels => Data::Labels,
        DataArg::Species => Data::Species,
    };
    let stem = args.out.clone().unwrap_or_else(|| {
        let name = if region == whole {
            data.name().to_string()
        } else {
            format!(
                "{}_x{}-{}_y{}-{}_z{}-{}",
                data.name(),
                region.x[0],
                region.x[1],
                region.y[0],
                region.y[1],
                region.z[0],
                region.z[1]
            )
        };
        dir.join(name)
    });
    let (mut formats, mut particle_formats) = (Vec::new(), Vec::new());
    for f in &args.format {
        match f {
            FormatArg::Raw => formats.push(Format::Raw),
            FormatArg::Npy => formats.push(Format::Npy),
            FormatArg::NpyXyz => formats.push(Format::NpyXyz),
            FormatArg::Vti => formats.push(Format::Vti),
            FormatArg::Vtk => formats.push(Format::Vtk),
            FormatArg::Tiff => formats.push(Format::Tiff),
            FormatArg::Xyz => particle_formats.push(ParticleFormat::Xyz),
            FormatArg::Lammps => particle_formats.push(ParticleFormat::Lammps),
        }
    }
    let req = Request {
        stem,
        formats,
        data,
        region,
        memory_bytes: args.memory_mib.saturating_mul(1 << 20),
        overwrite: args.overwrite,
        source: format!(
            "from {} at step {}, region x {}:{}, y {}:{}, z {}:{} of a box of {} x {} x {}",
            dir.display(),
            engine.step(),
            region.x[0],
            region.x[1],
            region.y[0],
            region.y[1],
            region.z[0],
            region.z[1],
            d.nx,
            d.ny,
            d.nz
        ),
    };
    // The volume's request is checked (formats, region, files already
    // there, budget) before the particle files are written, so that a bad
    // request writes nothing at all.
    if !req.formats.is_empty() {
        export::plan(&packing, &req)?;
    }
    let particles_stem = args.out.clone().unwrap_or_else(|| dir.join("particles"));
    if !particle_formats.is_empty() {
        let start = std::time::Instant::now();
        let files =
            export::particles::write(&engine, &particles_stem, &particle_formats, args.overwrite)?;
        let u = engine.setup().units();
        say!(
            "exported {} particle(s) of {} (lengths in {}) in {:.2} s:",
            engine.particles().len(),
            dir.display(),
            if u.is_voxels() {
                "voxels".to_string()
            } else {
                format!("{}, {}", u.unit, u.describe())
            },
            start.elapsed().as_secs_f64()
        );
        for f in &files {
            say!("  {}", f.display());
        }
        if req.formats.is_empty() {
            return Ok(());
        }
    }
    let start = std::time::Instant::now();
    let report = export::export(&packing, &req)?;
    let [sx, sy, sz] = region.size();
    say!(
        "exported {} of {} (x {}:{}, y {}:{}, z {}:{}: {sx} x {sy} x {sz} = {} voxels, {} nonzero) as {}, {} per file, \
         in {} slab(s) of {} layer(s), at most {} of the {} MiB budget, in {:.2} s:",
        data.name(),
        dir.display(),
        region.x[0],
        region.x[1],
        region.y[0],
        region.y[1],
        region.z[0],
        region.z[1],
        report.voxels,
        report.nonzero,
        data.element().nrrd_type(),
        human_bytes(report.data_bytes),
        report.slabs,
        report.slab_layers,
        human_bytes(report.planned_bytes),
        args.memory_mib,
        start.elapsed().as_secs_f64()
    );
    for f in &report.files {
        say!("  {}", f.display());
    }
    Ok(())
}
