//! The short human-readable report of [`super::Measures`] that
//! `voxpack stats` prints: a few lines, each a measure with its region and
//! units.

use super::Measures;
use crate::grid::Dims;

/// The report, one line per entry; `names` are the species' names.
pub fn lines(m: &Measures, names: &[String], d: Dims) -> Vec<String> {
    let b = &m.bed;
    let basis = if b.fixed.is_some() {
        "particle voxels / voxels not fixed"
    } else {
        "solid voxels / voxels"
    };
    let mut out = vec![format!(
        "packing fraction ({basis}): box {:.4} (porosity {:.4}), bed below the mean surface {:.4}",
        b.box_fraction, b.box_porosity, b.bed_fraction
    )];
    if let Some(f) = &b.fixed {
        let mut what = Vec::new();
        if let Some(c) = &f.container {
            what.push(format!(
                "a {} of diameter {} ({} columns)",
                c.shape, c.diameter, c.columns
            ));
        }
        if let Some(base) = &f.base {
            what.push(format!(
                "a base at heights {}..{} (mean {:.2}, Sq {:.3}) under a coating {:.2} voxels thick on average \
                 ({} bare columns)",
                base.min, base.max, base.mean, base.sq, base.coating_mean_thickness, base.bare_columns
            ));
        }
        out.push(format!(
            "fixed voxels: {} ({}); {} particle(s) touch them (not counted as contacts)",
            f.voxels,
            what.join(", "),
            f.particles_touching
        ));
    }
    match &b.bulk {
        Some(r) => {
            let mut from: Vec<String> = ["x", "y", "z"]
                .iter()
                .zip(r.from)
                .map(|(a, f)| match f {
                    "margin" => format!("{a} margin {}", b.bulk_margin),
                    other => format!("{a} {other}"),
                })
                .collect();
            if let Some(radius) = r.radius {
                from.push(format!("within {radius} of the container's axis"));
            }
            if let Some(m) = r.above_base {
                from.push(format!("at least {m} above the base"));
            }
            out.push(format!(
                "bulk region x {}:{}, y {}:{}, z {}:{} ({}; {} voxels): packing fraction {:.4} (porosity {:.4})",
                r.x[0],
                r.x[1],
                r.y[0],
                r.y[1],
                r.z[0],
                r.z[1],
                from.join(", "),
                r.voxels,
                r.fraction,
                r.porosity
            ));
        }
        None => out.push(format!(
            "bulk region: none (a margin of {} voxels from the floor, the walls and the mean surface at {:.1} leaves no voxel; \
             give --bulk-margin or --bulk X0:X1,Y0:Y1,Z0:Z1)",
            b.bulk_margin, b.surface_mean
        )),
    }
    for (s, name) in m.species.iter().zip(names) {
        let bulk = s
            .bulk_fraction
            .map_or("-".to_string(), |f| format!("{f:.4}"));
        out.push(format!(
            "  species {name}: {} particles, packing fraction box {:.4}, bulk {bulk}",
            s.particles, s.box_fraction
        ));
    }
    let sf = &m.surface;
    out.push(format!(
        "top surface ({} x {} columns): mean height {:.2} voxels (min {}, max {}); roughness Sq {:.3} voxels about the mean, \
         {:.3} about the fitted plane (tilt {:.2}°)",
        d.nx, d.ny, sf.mean, sf.min, sf.max, sf.sq, sf.sq_plane, sf.plane.tilt_deg
    ));
    let c = &m.contacts;
    let f = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.2}"));
    out.push(format!(
        "contacts (shared voxel faces): {} touching pairs; coordination number mean {}, in the bulk {} ({} particles), max {}; \
         {} particle(s) touch none",
        c.pairs,
        f(c.mean),
        f(m.bulk_coordination.mean),
        m.bulk_coordination.particles,
        c.max,
        c.distribution.first().copied().unwrap_or(0)
    ));
    let s = &m.settling;
    out.push(format!(
        "particles: {} in the box, {} settled, {} still moving (with a free downward move)",
        s.inserted, s.settled, s.still_moving
    ));
    out
}
