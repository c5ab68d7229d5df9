//! The CSV tables: one row per particle, one row per z layer.

use super::orientation::rotation;
use crate::engine::Engine;
use crate::orient::quaternion;
use serde::Serialize;
use std::io::{self, Write};

/// A row of `particles.csv`.
#[derive(Serialize)]
struct ParticleRow<'a> {
    id: u32,
    species: u16,
    name: &'a str,
    /// Origin: the low corner of the particle's bounding box.
    x: i32,
    y: i32,
    z: i32,
    /// Centroid of the particle's voxels, wrapped into the box on periodic
    /// axes.
    cx: f64,
    cy: f64,
    cz: f64,
    /// Unit quaternion (w ≥ 0) of the particle's rotation, body to box;
    /// the identity for a species that does not turn.
    qw: f64,
    qx: f64,
    qy: f64,
    qz: f64,
    voxels: u64,
}

/// Writes the particle table, sorted by id.
pub fn write_particles(w: &mut impl Write, engine: &Engine) -> io::Result<()> {
    let dims = engine.grid().dims();
    let names: Vec<String> = engine
        .setup()
        .classes()
        .iter()
        .map(|c| c.name.clone())
        .collect();
    let mut particles = engine.particles().to_vec();
    particles.sort_unstable_by_key(|p| p.id);
    let wrap = |v: f64, n: u32, periodic: bool| if periodic { v.rem_euclid(n as f64) } else { v };
    let mut out = ::csv::Writer::from_writer(w);
    for p in &particles {
        let sprite = engine.sprite(p);
        let c = sprite.centroid;
        // `+ 0.0` turns a negative zero into a plain one.
        let [qw, qx, qy, qz] =
            quaternion(&rotation(engine.catalog().rule(p.species), p.orient)).map(|v| v + 0.0);
        out.serialize(ParticleRow {
            id: p.id,
            species: p.species,
            name: &names[p.species as usize],
            x: p.pos[0],
            y: p.pos[1],
            z: p.pos[2],
            cx: wrap(p.pos[0] as f64 + c[0], dims.nx, dims.periodic_x),
            cy: wrap(p.pos[1] as f64 + c[1], dims.ny, dims.periodic_y),
            cz: p.pos[2] as f64 + c[2],
            qw,
            qx,
            qy,
            qz,
            voxels: sprite.voxels,
        })?;
    }
    // An empty table still gets its header.
    if particles.is_empty() {
        out.write_record([
            "id", "species", "name", "x", "y", "z", "cx", "cy", "cz", "qw", "qx", "qy", "qz",
            "voxels",
        ])?;
    }
    out.flush()
}

/// Writes the solid fraction of each z layer.
pub fn write_profile(w: &mut impl Write, profile: &[f64]) -> io::Result<()> {
    let mut out = ::csv::Writer::from_writer(w);
    out.write_record(["z", "solid_fraction"])?;
    for (z, f) in profile.iter().enumerate() {
        out.write_record([z.to_string(), f.to_string()])?;
    }
    out.flush()
}
