//! The charts of a packing's measures: the solid-fraction profile along z
//! and the coordination numbers.

use super::colours::species_colour;
use crate::grid::Dims;
use crate::output::chart::{Chart, INK, LengthUnit, PALETTE};
use crate::stats::Measures;

/// The chart of the solid fraction per layer along z: all particles, each
/// species when there are several, the bulk region's z bounds and the mean
/// surface height; heights in `unit`.
pub fn profile_chart(m: &Measures, names: &[String], d: Dims, unit: &LengthUnit) -> Chart {
    let nz = m.profile.len();
    let edges: Vec<f64> = (0..=nz).map(|z| unit.length(z as f64)).collect();
    let mut chart = Chart::new(
        format!(
            "Solid fraction along z: box {:.3}, bulk {}",
            m.bed.box_fraction,
            m.bed
                .bulk
                .as_ref()
                .map_or("-".to_string(), |b| format!("{:.3}", b.fraction))
        ),
        unit.axis("height z", "above the floor"),
        "solid fraction of the layer",
    )
    .x_range(0.0, unit.length(nz as f64))
    .y_range(0.0, 1.0)
    .y_tick_step(0.1)
    .steps(&edges, &m.profile)
    .name("all particles")
    .colour(INK);
    if m.species.len() > 1 {
        for (k, s) in m.species.iter().enumerate() {
            let values: Vec<f64> = s
                .layers
                .iter()
                .enumerate()
                .map(|(z, &v)| m.layer_fraction(v, z, d))
                .collect();
            chart = chart
                .steps(&edges, &values)
                .name(names.get(k).cloned().unwrap_or_default())
                .colour(species_colour(k as u16));
        }
    }
    if let Some(b) = &m.bed.bulk {
        for (k, z) in b.z.iter().enumerate() {
            let z = unit.length(*z as f64);
            chart = chart.line(&[[z, 0.0], [z, 1.0]]).colour([150, 150, 150]);
            if k == 0 {
                chart = chart.name(format!("bulk region z {}:{}", b.z[0], b.z[1]));
            }
        }
    }
    let s = unit.length(m.surface.mean);
    chart
        .line(&[[s, 0.0], [s, 1.0]])
        .colour([214, 39, 40])
        .name(format!("mean surface {s:.1}"))
}

/// The chart of the coordination numbers: all particles as bars, those in
/// the bulk region (`bulk[k]` with k contacts) as an outline.
pub fn coordination_chart(m: &Measures, bulk: &[u64]) -> Chart {
    let c = &m.contacts;
    let k = c.distribution.len().max(1);
    let edges: Vec<f64> = (0..=k).map(|i| i as f64 - 0.5).collect();
    let mut values: Vec<f64> = c.distribution.iter().map(|&v| v as f64).collect();
    values.resize(k, 0.0);
    let f = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.2}"));
    let mut chart = Chart::new(
        format!(
            "Coordination numbers: mean {} (bulk {}), {} particles",
            f(c.mean),
            f(m.bulk_coordination.mean),
            c.particles
        ),
        "contacts per particle (other particles sharing a voxel face)",
        "particles (count)",
    )
    .x_range(-0.5, k as f64 - 0.5)
    .bars(&edges, &values)
    .colour([160, 174, 192])
    .name("all particles");
    if k <= 25 {
        chart = chart.x_tick_step(1.0);
    }
    if m.bulk_coordination.particles > 0 {
        let mut b: Vec<f64> = bulk.iter().map(|&v| v as f64).collect();
        b.resize(k, 0.0);
        chart = chart
            .steps(&edges, &b)
            .name("centroid in the bulk region")
            .colour(PALETTE[0]);
    }
    chart
}
