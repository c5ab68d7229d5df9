//! The size-distribution and mixture results of a run: `sizes.csv` and
//! one cumulative chart per species with a distribution
//! (`sizes_<species>.png`: requested, drawn and in the box), `mixture.csv`
//! for a scene with a `[mixture]`. Written by `run` and `stats`; nothing
//! for a scene without either.

use super::chart::{Chart, Formats};
use super::{Put, put_picture};
use crate::engine::Engine;
use crate::sizes::{Distribution, Weight};
use crate::stats::sizes::{self as report, MixtureRow, SpeciesSizes};
use std::io::Write;

pub use crate::run::layout::{MIXTURE_CSV, SIZES_CSV};

/// The name of the chart of scene species `j`.
pub fn chart_name(j: usize) -> String {
    format!("sizes_{j}.png")
}

/// Particles in the box and voxels of one particle, per engine species.
pub fn class_counts(engine: &Engine) -> (Vec<u64>, Vec<u64>) {
    let n = engine.setup().classes().len();
    let mut in_box = vec![0u64; n];
    for p in engine.particles() {
        in_box[p.species as usize] += 1;
    }
    let voxels = (0..n)
        .map(|i| engine.catalog().get(i as u16, 0).voxels)
        .collect();
    (in_box, voxels)
}

/// The reports of `engine`'s scene.
pub fn reports(engine: &Engine) -> (Vec<SpeciesSizes>, Option<Vec<MixtureRow>>) {
    let (in_box, voxels) = class_counts(engine);
    let setup = engine.setup();
    (
        report::sizes(setup, &in_box, &voxels),
        report::mixture(setup, &in_box),
    )
}

pub fn write_sizes_csv(w: &mut impl Write, sizes: &[SpeciesSizes]) -> std::io::Result<()> {
    writeln!(
        w,
        "species,name,size,class_lo,class_hi,requested_number_fraction,drawn,drawn_number_fraction,\
         in_box,in_box_number_fraction,requested_volume_fraction,drawn_volume_fraction,\
         in_box_volume_fraction,voxels_per_particle"
    )?;
    for s in sizes {
        let dn: u64 = s.rows.iter().map(|r| r.drawn).sum();
        let bn: u64 = s.rows.iter().map(|r| r.in_box).sum();
        let dv: f64 = s.rows.iter().map(|r| r.drawn as f64 * r.size.powi(3)).sum();
        let bv: f64 = s
            .rows
            .iter()
            .map(|r| r.in_box as f64 * r.size.powi(3))
            .sum();
        let share = |x: f64, all: f64| if all > 0.0 { x / all } else { 0.0 };
        for r in &s.rows {
            let v = r.size.powi(3);
            writeln!(
                w,
                "{},{},{:.4},{:.4},{:.4},{:.6},{},{:.6},{},{:.6},{:.6},{:.6},{:.6},{}",
                s.species,
                s.name,
                r.size,
                r.class_lo,
                r.class_hi,
                r.requested_number_fraction,
                r.drawn,
                share(r.drawn as f64, dn as f64),
                r.in_box,
                share(r.in_box as f64, bn as f64),
                r.requested_volume_fraction,
                share(r.drawn as f64 * v, dv),
                share(r.in_box as f64 * v, bv),
                r.voxels
            )?;
        }
    }
    Ok(())
}

pub fn write_mixture_csv(w: &mut impl Write, rows: &[MixtureRow]) -> std::io::Result<()> {
    writeln!(
        w,
        "species,name,by,requested_fraction,drawn,drawn_number_fraction,drawn_volume_fraction,\
         in_box,in_box_number_fraction,in_box_volume_fraction"
    )?;
    for r in rows {
        writeln!(
            w,
            "{},{},{},{:.6},{},{:.6},{:.6},{},{:.6},{:.6}",
            r.species,
            r.name,
            r.by.name(),
            r.requested_fraction,
            r.drawn,
            r.drawn_number_fraction,
            r.drawn_volume_fraction,
            r.in_box,
            r.in_box_number_fraction,
            r.in_box_volume_fraction
        )?;
    }
    Ok(())
}

/// The cumulative chart of one species: requested (line), drawn and in
/// the box (steps), weighted as the scene gave the distribution.
pub fn chart(s: &SpeciesSizes, distribution: &Distribution) -> Chart {
    let by = s.by;
    let weight = |r: &report::SizeRow, n: u64| match by {
        Weight::Number => n as f64,
        Weight::Volume => n as f64 * r.size.powi(3),
    };
    let (lo, hi) = distribution.range();
    let (lo, hi) = (
        lo.min(s.rows.first().map_or(lo, |r| r.class_lo)),
        hi.max(s.rows.last().map_or(hi, |r| r.class_hi)),
    );
    let requested: Vec<[f64; 2]> = match distribution {
        Distribution::Table { sizes, .. } => {
            let mut pts = vec![[lo, 0.0]];
            for &d in sizes {
                pts.push([d, distribution.cdf(d * (1.0 - 1e-12), by)]);
                pts.push([d, distribution.cdf(d, by)]);
            }
            pts.push([hi, 1.0]);
            pts
        }
        Distribution::LogNormal { .. } => (0..=200)
            .map(|k| {
                let d = lo + (hi - lo) * k as f64 / 200.0;
                [d, distribution.cdf(d, by)]
            })
            .collect(),
    };
    let cumulative = |count: &dyn Fn(&report::SizeRow) -> u64| -> Vec<[f64; 2]> {
        let total: f64 = s.rows.iter().map(|r| weight(r, count(r))).sum();
        let mut pts = vec![[lo, 0.0]];
        let mut acc = 0.0;
        for r in &s.rows {
            pts.push([r.size, if total > 0.0 { acc / total } else { 0.0 }]);
            acc += weight(r, count(r));
            pts.push([r.size, if total > 0.0 { acc / total } else { 0.0 }]);
        }
        pts.push([hi, if total > 0.0 { 1.0 } else { 0.0 }]);
        pts
    };
    let mut chart = Chart::new(
        format!("Sizes of {} (cumulative by {})", s.name, by.name()),
        "equivalent-sphere diameter (voxels)",
        format!("fraction by {}", by.name()),
    )
    .x_range(lo, hi)
    .y_range(0.0, 1.0)
    .line(&requested)
    .name("requested")
    .line(&cumulative(&|r| r.drawn))
    .name("drawn");
    if s.ks_in_box.is_some() {
        chart = chart.line(&cumulative(&|r| r.in_box)).name("in the box");
    }
    chart
}

/// Writes the size and mixture results of `engine`'s run through `put`,
/// the charts in `formats`.
pub(crate) fn write(
    engine: &Engine,
    put: &mut Put<'_>,
    formats: Formats,
) -> crate::error::Result<()> {
    let (sizes, mixture) = reports(engine);
    if !sizes.is_empty() {
        put(SIZES_CSV, &mut |w| write_sizes_csv(w, &sizes))?;
        for s in &sizes {
            let spec = engine.scene().species[s.species].sizes.as_ref();
            if let Some(Ok(z)) = spec.map(|z| z.check("sizes")) {
                let chart = chart(s, &z.distribution);
                put_picture(put, formats, &chart_name(s.species), &chart)?;
            }
        }
    }
    if let Some(rows) = mixture {
        put(MIXTURE_CSV, &mut |w| write_mixture_csv(w, &rows))?;
    }
    Ok(())
}

/// The measures with the size classes of each scene species added up,
/// the scene species' names and the class → scene species map; `None`
/// when every scene species is one class (nothing to group).
pub fn by_scene_species(
    engine: &Engine,
    m: &crate::stats::Measures,
) -> Option<(crate::stats::Measures, Vec<String>, Vec<u16>)> {
    let setup = engine.setup();
    if setup.classes().len() == setup.scene().species.len() {
        return None;
    }
    let groups: Vec<u16> = setup.classes().iter().map(|c| c.owner as u16).collect();
    let names = (0..setup.scene().species.len())
        .map(|j| setup.species_name(j))
        .collect();
    let mut grouped = m.clone();
    let mut species: Vec<crate::stats::SpeciesFraction> = Vec::new();
    for (i, f) in m.species.iter().enumerate() {
        let j = groups[i] as usize;
        if species.len() <= j {
            species.resize_with(j + 1, || crate::stats::SpeciesFraction {
                particles: 0,
                solid_voxels: 0,
                box_fraction: 0.0,
                bulk_solid_voxels: 0,
                bulk_fraction: None,
                layers: vec![0; f.layers.len()],
            });
        }
        let t = &mut species[j];
        t.particles += f.particles;
        t.solid_voxels += f.solid_voxels;
        t.box_fraction += f.box_fraction;
        t.bulk_solid_voxels += f.bulk_solid_voxels;
        if let Some(b) = f.bulk_fraction {
            t.bulk_fraction = Some(t.bulk_fraction.unwrap_or(0.0) + b);
        }
        for (a, b) in t.layers.iter_mut().zip(&f.layers) {
            *a += b;
        }
    }
    grouped.species = species;
    Some((grouped, names, groups))
}

/// Short lines on the size distributions and the mixture, for the
/// terminal report of `voxpack stats`.
pub fn report_lines(engine: &Engine) -> Vec<String> {
    let (sizes, mixture) = reports(engine);
    let mut out: Vec<String> = sizes
        .iter()
        .map(|s| {
            format!(
                "sizes of {}: {} size classes; largest gap to the requested cumulative fraction by number {:.4} drawn, {} in the box",
                s.name,
                s.rows.len(),
                s.ks_drawn,
                s.ks_in_box.map_or("-".into(), |d| format!("{d:.4}"))
            )
        })
        .collect();
    if let Some(rows) = mixture {
        let parts: Vec<String> = rows
            .iter()
            .map(|r| {
                let (got, boxed) = match r.by {
                    Weight::Number => (r.drawn_number_fraction, r.in_box_number_fraction),
                    Weight::Volume => (r.drawn_volume_fraction, r.in_box_volume_fraction),
                };
                format!(
                    "{} {:.3} asked, {got:.3} drawn, {boxed:.3} in the box",
                    r.name, r.requested_fraction
                )
            })
            .collect();
        let by = rows.first().map_or("number", |r| r.by.name());
        out.push(format!("mixture by {by}: {}", parts.join("; ")));
    }
    out
}
