//! Writing the orientation statistics ([`crate::stats::orientation`]):
//! `orientation.csv`, a row per bin (centred on the orientation lattice),
//! and the histogram chart of `orientation.png`.

use super::chart::{Chart, PALETTE};
use crate::stats::orientation::{Orientation, SpeciesOrientation};
use std::io::{self, Write};

/// Writes `orientation.csv`: `angle_lo_deg,angle_hi_deg`, one count column
/// per species (named by the species) and `total`, one row per bin.
pub fn write_csv(w: &mut impl Write, o: &Orientation) -> io::Result<()> {
    let mut out = ::csv::Writer::from_writer(w);
    let mut header = vec!["angle_lo_deg".to_string(), "angle_hi_deg".to_string()];
    header.extend(o.species.iter().map(|s| s.name.clone()));
    header.push("total".into());
    out.write_record(&header)?;
    let edges = &o.bin_edges;
    for k in 0..edges.len() - 1 {
        let mut row = vec![edges[k].to_string(), edges[k + 1].to_string()];
        row.extend(o.species.iter().map(|s| s.stats.histogram[k].to_string()));
        row.push(o.all.histogram[k].to_string());
        out.write_record(&row)?;
    }
    out.flush()
}

/// The histogram chart of `orientation.png`: all particles as bars and,
/// when several species have particles, each one's histogram as a step
/// outline; `None` when no particle has a shape axis (spheres and cubes
/// have none): no chart without data, `orientation.csv` and the summary
/// say so.
pub fn chart(o: &Orientation) -> Option<Chart> {
    let edges = &o.bin_edges;
    let counts = |h: &[u64]| h.iter().map(|&c| c as f64).collect::<Vec<f64>>();
    let (Some(s), Some(m)) = (o.all.order_parameter_p2, o.all.mean_angle_deg) else {
        return None;
    };
    if o.all.particles == 0 {
        return None;
    }
    let title = format!(
        "Shape axis to z: {} particles, S = {s:.3}, mean {m:.1}°",
        o.all.particles
    );
    let present: Vec<&SpeciesOrientation> =
        o.species.iter().filter(|s| s.stats.particles > 0).collect();
    let mut chart = Chart::new(
        title,
        "angle between shape axis and z (°)",
        format!(
            "particles per {}° bin, centred on the lattice (count)",
            o.bin_deg
        ),
    )
    .x_range(0.0, 90.0)
    .x_tick_step(if o.bin_deg == 15.0 || o.bin_deg == 45.0 {
        15.0
    } else {
        10.0
    })
    .bars(edges, &counts(&o.all.histogram))
    .colour([160, 174, 192]);
    if present.len() > 1 {
        chart = chart.name("all");
        for (k, s) in present.iter().enumerate() {
            let label = format!(
                "{} (S = {:.2})",
                s.name,
                s.stats.order_parameter_p2.unwrap_or(0.0)
            );
            chart = chart
                .steps(edges, &counts(&s.stats.histogram))
                .name(label)
                .colour(PALETTE[k % PALETTE.len()]);
        }
    } else if let Some(s) = present.first() {
        chart = chart.name(s.name.clone());
    }
    Some(chart)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::orient::Initial;
    use crate::particle::Particle;
    use crate::stats::orientation::fixtures::{body, free_rule, particle};
    use crate::stats::orientation::measure;

    #[test]
    fn csv_has_a_row_per_bin_and_totals() {
        let rule = free_rule(15, Initial::Fixed(0));
        let bodies = [
            body("a", [2.0, 2.0, 9.0], None),
            body("b", [9.0, 2.0, 2.0], Some(rule)),
        ];
        let ps: Vec<Particle> = (0..7).map(|i| particle(i, (i % 2) as u16, 0)).collect();
        let o = measure(&bodies, &ps);
        let mut buf = Vec::new();
        write_csv(&mut buf, &o).unwrap();
        let text = String::from_utf8(buf).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        // 15 degree bins centred on 0, 15, ..., 90.
        assert_eq!(lines.len(), 1 + 7);
        assert_eq!(lines[0], "angle_lo_deg,angle_hi_deg,a,b,total");
        assert_eq!(lines[1], "0,7.5,4,0,4");
        assert_eq!(lines[7], "82.5,90,0,3,3");
        // The chart renders.
        let c = chart(&o).unwrap().render();
        assert_eq!((c.width, c.height), (1280, 800));
        assert!(c.pixels.contains(&[160, 174, 192]));
    }

    #[test]
    fn without_an_axis_there_is_no_chart() {
        // Cubes have no shape axis.
        let o = measure(&[body("cube", [4.0, 4.0, 4.0], None)], &[particle(0, 0, 0)]);
        assert_eq!(o.all.particles, 0);
        assert!(chart(&o).is_none());
    }
}
