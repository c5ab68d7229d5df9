//! Writing an export: every data file opened beside its place, its header
//! written, then the region slab by slab into each (byte-swapped for
//! legacy VTK; page by page into a TIFF stack), its trailer, the raw
//! file's headers, and all renamed into place together once complete.

use super::source::{self, Value};
use super::{
    Element, Format, Plan, Report, Request, SWAP_VALUES, Volume, WRITE_BUFFER, clean_stem, mhd,
    npy, nrrd, plan, targets, tif, vti, vtk, with_ext,
};
use crate::error::Result;
use crate::fsio::atomic::{self, AtomicFile, Synced};
use crate::stats::labels::ZIndex;
use crate::stats::{Packing, Region};

/// A file being written beside its place, renamed there when all are done.
struct Open {
    format: Format,
    out: AtomicFile,
}

/// The bytes before the values of a data file of `format`.
fn head(format: Format, v: &Volume) -> Vec<u8> {
    match format {
        Format::Raw => Vec::new(),
        Format::Npy => npy::header(v, npy::Order::ZyxC),
        Format::NpyXyz => npy::header(v, npy::Order::XyzFortran),
        Format::Vti => vti::head(v),
        Format::Vtk => vtk::header(v).into_bytes(),
        // Written by its encoder, page by page.
        Format::Tiff => Vec::new(),
    }
}

/// The bytes after the values.
fn tail(format: Format) -> &'static [u8] {
    match format {
        Format::Vti => vti::TAIL.as_bytes(),
        Format::Vtk => b"\n",
        Format::Raw | Format::Npy | Format::NpyXyz | Format::Tiff => b"",
    }
}

/// Writes the export `req` of `packing` (see the module documentation).
pub fn export(packing: &Packing, req: &Request) -> Result<Report> {
    let plan = plan(packing, req)?;
    match req.data.element() {
        Element::U8 | Element::Bool => write_all::<u8>(packing, req, &plan),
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
        packing.units(),
    );
    let targets = targets(req);
    // On an error, the files not yet renamed into place are dropped and
    // remove their temporary files, leaving what was there before.
    let mut open: Vec<Open> = Vec::new();
    // The TIFF stack goes through its encoder, which seeks.
    let mut tiff_file: Option<AtomicFile> = None;
    for (path, format) in &targets {
        let Some(format) = format else { continue };
        if *format == Format::Tiff {
            tiff_file = Some(AtomicFile::create(path, WRITE_BUFFER)?);
            continue;
        }
        let mut out = AtomicFile::create(path, WRITE_BUFFER)?;
        out.write_all(&head(*format, &volume))?;
        open.push(Open {
            format: *format,
            out,
        });
    }
    let mut stack = match tiff_file.as_mut() {
        Some(f) => {
            let path = f.path().to_path_buf();
            Some(tif::Stack::new(f.writer(), &path, &volume)?)
        }
        None => None,
    };
    let index = req.data.from_table().then(|| ZIndex::new(packing));
    // The layers no particle or fixed voxel reaches are written as void
    // without reading them (one byte a layer).
    let solid = packing.solid_layers();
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
        source::fill_skipping(packing, index.as_ref(), req.data, &block, &mut slab, &solid);
        let values = &slab[..cells];
        nonzero += values
            .iter()
            .filter(|v| bytemuck::bytes_of(*v) != bytemuck::bytes_of(&zero))
            .count() as u64;
        for o in &mut open {
            if o.format == Format::Vtk {
                for chunk in values.chunks(SWAP_VALUES) {
                    let part = &mut swap[..chunk.len()];
                    for (s, v) in part.iter_mut().zip(chunk) {
                        *s = v.to_be();
                    }
                    o.out.write_all(bytemuck::cast_slice(part))?;
                }
            } else {
                o.out.write_all(bytemuck::cast_slice(values))?;
            }
        }
        if let Some(stack) = stack.as_mut() {
            stack.layers(values)?;
        }
        slabs += 1;
    }
    drop(stack);
    drop(slab);
    drop(swap);
    drop(index);
    let mut files = Vec::new();
    for Open { format, mut out } in open.drain(..) {
        out.write_all(tail(format))?;
        files.push(out.finish()?);
    }
    if let Some(f) = tiff_file {
        files.push(f.finish()?);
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
