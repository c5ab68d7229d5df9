//! The CSV tables of a run's results, for spreadsheets and
//! `numpy.loadtxt`:
//!
//! | file | rows | columns |
//! |---|---|---|
//! | `particles.csv` | one per particle, by id | `id,species,name,x,y,z,cx,cy,cz,qw,qx,qy,qz,voxels` |
//! | `profile.csv` | one per layer z | `z,solid_fraction` |
//! | `particle_stats.csv` | one per particle, by id | `id,species,coordination,touches_floor,touches_wall,settled,in_bulk` (0/1 flags) |
//! | `coordination.csv` | one per coordination number k = 0..max | `coordination`, one count column per species, `total`, `bulk` (particles whose centroid lies in the bulk region) |
//! | `profile_species.csv` | one per layer z | `z`, one column per species: its solid voxels over the voxels of the layer |
//! | `heightmap.csv` | one per y (y = 0 first), no header | nx heights in voxels (x = 0 first) |
//!
//! The long tables (a row per particle or per column) are formatted in
//! blocks of rows on every core and written in order.

use crate::engine::Engine;
use crate::orient::quaternion;
use crate::particle::Particle;
use crate::stats::contacts::coordination_counts;
use crate::stats::orientation::rotation;
use crate::stats::{Measures, Packing};
use rayon::prelude::*;
use serde::Serialize;
use std::io::{self, Write};

/// A row of `particles.csv`: a particle as the results describe it (also
/// what the Python package's `Packing.particles` holds).
#[derive(Debug, Clone, Serialize)]
pub struct ParticleRow<'a> {
    pub id: u32,
    pub species: u16,
    pub name: &'a str,
    /// Origin: the low corner of the particle's bounding box.
    pub x: i32,
    pub y: i32,
    pub z: i32,
    /// Centroid of the particle's voxels, wrapped into the box on periodic
    /// axes.
    pub cx: f64,
    pub cy: f64,
    pub cz: f64,
    /// Unit quaternion (w ≥ 0) of the particle's rotation, body to box;
    /// the identity for a species that does not turn.
    pub qw: f64,
    pub qx: f64,
    pub qy: f64,
    pub qz: f64,
    pub voxels: u64,
}

/// The rows of the particle table, sorted by id.
pub fn particle_rows(engine: &Engine) -> Vec<ParticleRow<'_>> {
    by_id(engine.particles())
        .iter()
        .map(|p| particle_row(engine, p))
        .collect()
}

/// `particles` sorted by id.
fn by_id(particles: &[Particle]) -> Vec<Particle> {
    let mut particles = particles.to_vec();
    particles.par_sort_unstable_by_key(|p| p.id);
    particles
}

/// The row of particle `p` of `engine`'s table.
fn particle_row<'a>(engine: &'a Engine, p: &Particle) -> ParticleRow<'a> {
    let dims = engine.grid().dims();
    let classes = engine.setup().classes();
    let wrap = |v: f64, n: u32, periodic: bool| if periodic { v.rem_euclid(n as f64) } else { v };
    let sprite = engine.sprite(p);
    let c = sprite.centroid;
    // `+ 0.0` turns a negative zero into a plain one.
    let [qw, qx, qy, qz] =
        quaternion(&rotation(engine.catalog().rule(p.species), p.orient)).map(|v| v + 0.0);
    ParticleRow {
        id: p.id,
        species: p.species,
        name: &classes[p.species as usize].name,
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
    }
}

/// Rows of a table formatted by one task (values of the height map), and
/// tasks at once.
const BLOCK_ROWS: usize = 4096;
const BLOCK_VALUES: usize = 1 << 16;
const BLOCKS_AT_ONCE: usize = 32;

/// Writes `items` to `w` in blocks of `block_rows` formatted on every core, each by
/// `block(k, items, bytes)` (`k` = 0 for the first block, which writes the
/// header), and written in their order: the bytes one writer would write,
/// in memory for a few blocks at a time.
fn in_blocks<T: Sync>(
    w: &mut impl Write,
    items: &[T],
    block_rows: usize,
    block: impl Fn(usize, &[T], &mut Vec<u8>) -> io::Result<()> + Sync,
) -> io::Result<()> {
    let block_rows = block_rows.max(1);
    for (g, group) in items.chunks(block_rows * BLOCKS_AT_ONCE).enumerate() {
        let parts: Vec<io::Result<Vec<u8>>> = group
            .par_chunks(block_rows)
            .enumerate()
            .map(|(k, rows)| {
                let mut bytes = Vec::new();
                block(g * BLOCKS_AT_ONCE + k, rows, &mut bytes).map(|_| bytes)
            })
            .collect();
        for part in parts {
            w.write_all(&part?)?;
        }
    }
    Ok(())
}

/// A CSV writer into `bytes` for block `k` of a table: only the first
/// writes the header.
fn block_writer(k: usize, bytes: &mut Vec<u8>) -> ::csv::Writer<&mut Vec<u8>> {
    ::csv::WriterBuilder::new()
        .has_headers(k == 0)
        .from_writer(bytes)
}

/// Writes the particle table, sorted by id.
pub fn write_particles(w: &mut impl Write, engine: &Engine) -> io::Result<()> {
    let particles = by_id(engine.particles());
    // An empty table still gets its header.
    if particles.is_empty() {
        let mut out = ::csv::Writer::from_writer(w);
        out.write_record([
            "id", "species", "name", "x", "y", "z", "cx", "cy", "cz", "qw", "qx", "qy", "qz",
            "voxels",
        ])?;
        return out.flush();
    }
    in_blocks(w, &particles, BLOCK_ROWS, |k, rows, bytes| {
        let mut out = block_writer(k, bytes);
        for p in rows {
            out.serialize(particle_row(engine, p))?;
        }
        out.flush()
    })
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

/// Writes `particle_stats.csv`.
pub fn write_particle_stats(w: &mut impl Write, packing: &Packing, m: &Measures) -> io::Result<()> {
    let mut out = ::csv::Writer::from_writer(&mut *w);
    out.write_record([
        "id",
        "species",
        "coordination",
        "touches_floor",
        "touches_wall",
        "settled",
        "in_bulk",
    ])?;
    out.flush()?;
    drop(out);
    let mut order: Vec<usize> = (0..packing.particles.len()).collect();
    order.par_sort_unstable_by_key(|&i| packing.particles[i].id);
    let flag = |b: bool| if b { "1" } else { "0" };
    in_blocks(w, &order, BLOCK_ROWS, |_, rows, bytes| {
        let mut out = block_writer(1, bytes);
        for &i in rows {
            let p = &packing.particles[i];
            out.write_record([
                p.id.to_string().as_str(),
                &p.species.to_string(),
                &m.contacts.coordination[i].to_string(),
                flag(m.contacts.floor[i]),
                flag(m.contacts.wall[i]),
                flag(!m.settling.can_sink[i]),
                flag(m.in_bulk[i]),
            ])?;
        }
        out.flush()
    })
}

/// Writes `coordination.csv`; `names` are the species' names.
pub fn write_coordination(
    w: &mut impl Write,
    packing: &Packing,
    m: &Measures,
    names: &[String],
) -> io::Result<()> {
    let mut out = ::csv::Writer::from_writer(w);
    let mut header = vec!["coordination".to_string()];
    header.extend(names.iter().cloned());
    header.push("total".into());
    header.push("bulk".into());
    out.write_record(&header)?;
    let (species, bulk) = coordination_counts(packing, m);
    for (k, total) in m.contacts.distribution.iter().enumerate() {
        let mut row = vec![k.to_string()];
        row.extend(species.iter().map(|s| s[k].to_string()));
        row.push(total.to_string());
        row.push(bulk[k].to_string());
        out.write_record(&row)?;
    }
    out.flush()
}

/// Writes `profile_species.csv`; `layer_voxels` is nx·ny (the voxels of a
/// layer that are not fixed, when the box has fixed voxels).
pub fn write_species_profile(
    w: &mut impl Write,
    m: &Measures,
    names: &[String],
    layer_voxels: u64,
) -> io::Result<()> {
    let mut out = ::csv::Writer::from_writer(w);
    let mut header = vec!["z".to_string()];
    header.extend(names.iter().cloned());
    out.write_record(&header)?;
    for z in 0..m.profile.len() {
        let mut row = vec![z.to_string()];
        row.extend(m.species.iter().map(|s| {
            let n = m.free_layers.as_ref().map_or(layer_voxels, |f| f[z]);
            let f = if n == 0 {
                0.0
            } else {
                s.layers[z] as f64 / n as f64
            };
            f.to_string()
        }));
        out.write_record(&row)?;
    }
    out.flush()
}

/// Writes `heightmap.csv`: row y holds the heights of x = 0..nx.
pub fn write_height_map(w: &mut impl Write, heights: &[u32], nx: u32) -> io::Result<()> {
    let rows: Vec<&[u32]> = heights.chunks(nx.max(1) as usize).collect();
    in_blocks(
        w,
        &rows,
        BLOCK_VALUES / nx.max(1) as usize,
        |_, rows, bytes| {
            let mut line = String::new();
            for row in rows {
                for (i, h) in row.iter().enumerate() {
                    if i > 0 {
                        line.push(',');
                    }
                    // Into the line itself: no string per value (a wide box
                    // has tens of millions of columns).
                    let _ = std::fmt::Write::write_fmt(&mut line, format_args!("{h}"));
                }
                line.push('\n');
            }
            bytes.extend_from_slice(line.as_bytes());
            Ok(())
        },
    )
}
