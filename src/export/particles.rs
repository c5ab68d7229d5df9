//! The particle table for particle viewers and simulators, lengths in the
//! scene's unit ([`crate::units`]):
//!
//! | format | file | read by |
//! |---|---|---|
//! | `xyz` | `STEM.xyz`, extended XYZ | OVITO, ASE (`ase.io.read`) |
//! | `lammps` | `STEM.lammpstrj`, a LAMMPS dump (one snapshot) | LAMMPS (`read_dump`), OVITO |
//!
//! Each particle, by id, is its centroid (the mean of its voxel centres,
//! wrapped into the box on periodic axes, as `particles.csv`), its
//! orientation as the unit quaternion body → box, its scene species and
//! its voxel count. The box spans 0..n·voxel_size on each axis.

use super::{WRITE_BUFFER, clean_stem, with_ext};
use crate::engine::Engine;
use crate::error::{Error, Result};
use crate::fsio::atomic::{self, AtomicFile, Synced};
use crate::orient::quaternion;
use crate::particle::Particle;
use crate::stats::Packing;
use crate::stats::orientation::rotation;
use std::path::{Path, PathBuf};

/// A file format of the particles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum ParticleFormat {
    /// `STEM.xyz`, extended XYZ.
    Xyz,
    /// `STEM.lammpstrj`, a LAMMPS dump.
    Lammps,
}

impl ParticleFormat {
    /// The extension of its file.
    pub fn ext(self) -> &'static str {
        match self {
            ParticleFormat::Xyz => "xyz",
            ParticleFormat::Lammps => "lammpstrj",
        }
    }
}

/// One particle as the files write it.
struct Row {
    id: u32,
    /// Scene species index.
    species: usize,
    centroid: [f64; 3],
    /// `[w, x, y, z]`, w ≥ 0.
    q: [f64; 4],
    voxels: u64,
}

/// The particles of `engine` by id, in the unit.
fn rows(engine: &Engine) -> impl Iterator<Item = Row> + '_ {
    let packing = Packing::of_engine(engine);
    let units = engine.setup().units().clone();
    let mut order: Vec<&Particle> = engine.particles().iter().collect();
    order.sort_unstable_by_key(|p| p.id);
    order.into_iter().map(move |p| {
        let c = crate::stats::centroid(&packing, p);
        // `+ 0.0` turns a negative zero into a plain one.
        let q = quaternion(&rotation(engine.catalog().rule(p.species), p.orient)).map(|v| v + 0.0);
        Row {
            id: p.id,
            species: packing.scene_species(p.species),
            centroid: c.map(|v| units.length(v)),
            q,
            voxels: engine.sprite(p).voxels,
        }
    })
}

/// Writes `line(row)` for each particle, by id.
fn each_line(engine: &Engine, out: &mut AtomicFile, line: impl Fn(&Row) -> String) -> Result<()> {
    for r in rows(engine) {
        out.write_all(line(&r).as_bytes())?;
    }
    Ok(())
}

/// A species name as one token: blanks become `_`.
fn token(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_whitespace() || c == '"' {
                '_'
            } else {
                c
            }
        })
        .collect()
}

/// Writes the particle files `formats` of `engine` at `stem`, each beside its place
/// first, and renames them into place when all are written. A file that
/// exists is refused, before anything is written, unless `overwrite`.
/// Returns their paths.
pub fn write(
    engine: &Engine,
    stem: &Path,
    formats: &[ParticleFormat],
    overwrite: bool,
) -> Result<Vec<PathBuf>> {
    let stem = clean_stem(stem);
    let mut formats = formats.to_vec();
    formats.sort();
    formats.dedup();
    let paths: Vec<PathBuf> = formats.iter().map(|f| with_ext(&stem, f.ext())).collect();
    if !overwrite && let Some(p) = paths.iter().find(|p| p.exists()) {
        return Err(Error::io(
            p,
            std::io::Error::new(
                std::io::ErrorKind::AlreadyExists,
                "exists already; nothing was written (give --overwrite to replace it, or another --out)",
            ),
        ));
    }
    let mut done: Vec<Synced> = Vec::new();
    for (&f, path) in formats.iter().zip(&paths) {
        let mut out = AtomicFile::create(path, WRITE_BUFFER)?;
        if f == ParticleFormat::Xyz {
            xyz(engine, &mut out)?;
        } else {
            lammps(engine, &mut out)?;
        }
        done.push(out.finish()?);
    }
    let renamed: Vec<PathBuf> = done
        .into_iter()
        .map(Synced::rename)
        .collect::<Result<_>>()?;
    if let Some(dir) = stem.parent().filter(|p| !p.as_os_str().is_empty()) {
        atomic::sync_dir(dir)?;
    }
    Ok(renamed)
}

/// The extended XYZ file: the count, a comment line of `key=value` pairs
/// (the lattice, the columns, the periodic axes, the unit), one line per
/// particle. The quaternion is written in OVITO's order (x, y, z, w).
fn xyz(engine: &Engine, out: &mut AtomicFile) -> Result<()> {
    let d = engine.grid().dims();
    let u = engine.setup().units();
    let [lx, ly, lz] = [d.nx, d.ny, d.nz].map(|n| u.length(n as f64));
    let pbc = |p: bool| if p { "T" } else { "F" };
    let names: Vec<String> = (0..engine.setup().scene().species.len())
        .map(|j| token(&engine.setup().species_name(j)))
        .collect();
    out.write_all(
        format!(
            "{}\nLattice=\"{lx} 0 0 0 {ly} 0 0 0 {lz}\" Origin=\"0 0 0\" \
             Properties=type_name:S:1:pos:R:3:orientation:R:4:voxels:I:1:id:I:1:type:I:1 \
             pbc=\"{} {} F\" Time={} unit={} voxel_size={} orientation_order=xyzw\n",
            engine.particles().len(),
            pbc(d.periodic_x),
            pbc(d.periodic_y),
            engine.step(),
            u.unit,
            u.voxel_size
        )
        .as_bytes(),
    )?;
    each_line(engine, out, |r| {
        let [x, y, z] = r.centroid;
        let [qw, qx, qy, qz] = r.q;
        format!(
            "{} {x} {y} {z} {qx} {qy} {qz} {qw} {} {} {}\n",
            names[r.species],
            r.voxels,
            r.id,
            r.species + 1
        )
    })
}

/// The LAMMPS dump: one snapshot at the run's step, the box bounds (`pp`
/// on a periodic axis, `ff` on a wall and along z), then per particle its
/// id (+ 1: LAMMPS counts from 1), type (scene species + 1), centroid,
/// quaternion (`quatw quati quatj quatk`, as LAMMPS' ellipsoids) and
/// voxels.
fn lammps(engine: &Engine, out: &mut AtomicFile) -> Result<()> {
    let d = engine.grid().dims();
    let u = engine.setup().units();
    let [lx, ly, lz] = [d.nx, d.ny, d.nz].map(|n| u.length(n as f64));
    let bound = |p: bool| if p { "pp" } else { "ff" };
    out.write_all(
        format!(
            "ITEM: TIMESTEP\n{}\nITEM: NUMBER OF ATOMS\n{}\nITEM: BOX BOUNDS {} {} ff\n\
             0 {lx}\n0 {ly}\n0 {lz}\nITEM: ATOMS id type x y z quatw quati quatj quatk voxels\n",
            engine.step(),
            engine.particles().len(),
            bound(d.periodic_x),
            bound(d.periodic_y),
        )
        .as_bytes(),
    )?;
    each_line(engine, out, |r| {
        let [x, y, z] = r.centroid;
        let [qw, qx, qy, qz] = r.q;
        format!(
            "{} {} {x} {y} {z} {qw} {qx} {qy} {qz} {}\n",
            r.id as u64 + 1,
            r.species + 1,
            r.voxels
        )
    })
}
