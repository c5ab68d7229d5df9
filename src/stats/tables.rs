//! The measures as CSV tables, for spreadsheets and `numpy.loadtxt`:
//!
//! | file | rows | columns |
//! |---|---|---|
//! | `particle_stats.csv` | one per particle, by id | `id,species,coordination,touches_floor,touches_wall,settled,in_bulk` (0/1 flags) |
//! | `coordination.csv` | one per coordination number k = 0..max | `coordination`, one count column per species, `total`, `bulk` (particles whose centroid lies in the bulk region) |
//! | `profile_species.csv` | one per layer z | `z`, one column per species: its solid voxels over the voxels of the layer |
//! | `heightmap.csv` | one per y (y = 0 first), no header | nx heights in voxels (x = 0 first) |

use super::Measures;
use super::packing::Packing;
use std::io::{self, Write};

/// Writes `particle_stats.csv`.
pub fn write_particle_stats(w: &mut impl Write, packing: &Packing, m: &Measures) -> io::Result<()> {
    let mut out = csv::Writer::from_writer(w);
    out.write_record([
        "id",
        "species",
        "coordination",
        "touches_floor",
        "touches_wall",
        "settled",
        "in_bulk",
    ])?;
    let mut order: Vec<usize> = (0..packing.particles.len()).collect();
    order.sort_unstable_by_key(|&i| packing.particles[i].id);
    let flag = |b: bool| if b { "1" } else { "0" };
    for i in order {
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
}

/// Per species and in the bulk region, particles per coordination number.
pub fn coordination_counts(packing: &Packing, m: &Measures) -> (Vec<Vec<u64>>, Vec<u64>) {
    let k = m.contacts.max as usize + 1;
    let mut species = vec![vec![0u64; k]; packing.species];
    let mut bulk = vec![0u64; k];
    for (i, p) in packing.particles.iter().enumerate() {
        let c = m.contacts.coordination[i] as usize;
        species[p.species as usize][c] += 1;
        if m.in_bulk[i] {
            bulk[c] += 1;
        }
    }
    (species, bulk)
}

/// Writes `coordination.csv`; `names` are the species' names.
pub fn write_coordination(
    w: &mut impl Write,
    packing: &Packing,
    m: &Measures,
    names: &[String],
) -> io::Result<()> {
    let mut out = csv::Writer::from_writer(w);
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
    let mut out = csv::Writer::from_writer(w);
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
    let mut line = String::new();
    for row in heights.chunks(nx.max(1) as usize) {
        line.clear();
        for (i, h) in row.iter().enumerate() {
            if i > 0 {
                line.push(',');
            }
            line.push_str(&h.to_string());
        }
        line.push('\n');
        w.write_all(line.as_bytes())?;
    }
    Ok(())
}
