//! The achieved size distributions and mixture against the requested ones:
//! per size class the requested fraction, the drawn particles and those in
//! the box, by number and by volume (nominal volumes, ∝ d³), with the
//! largest gap between requested and achieved cumulative fractions
//! (a Kolmogorov-Smirnov distance on the classes).

use crate::scene::Setup;
use crate::scene::classes::class_edges;
use crate::sizes::{Distribution, Weight};

/// One size class of a species.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SizeRow {
    /// Equivalent-sphere diameter of the class, voxels.
    pub size: f64,
    pub class_lo: f64,
    pub class_hi: f64,
    pub requested_number_fraction: f64,
    pub requested_volume_fraction: f64,
    pub drawn: u64,
    pub in_box: u64,
    /// Voxels of one particle of the class (reference orientation).
    pub voxels: u64,
}

/// The size distribution of one scene species.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SpeciesSizes {
    pub species: usize,
    pub name: String,
    /// The weight the scene gave the distribution in.
    pub by: Weight,
    pub rows: Vec<SizeRow>,
    /// Largest gap between the requested and the drawn cumulative number
    /// fractions at the class edges.
    pub ks_drawn: f64,
    /// The same for the particles in the box (`null` when none entered).
    pub ks_in_box: Option<f64>,
}

/// One species of a mixture.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MixtureRow {
    pub species: usize,
    pub name: String,
    pub by: Weight,
    pub requested_fraction: f64,
    pub drawn: u64,
    pub drawn_number_fraction: f64,
    pub drawn_volume_fraction: f64,
    pub in_box: u64,
    pub in_box_number_fraction: f64,
    pub in_box_volume_fraction: f64,
}

/// The size reports of `setup`'s species with a distribution, given the
/// particles of each class in the box and the voxels of one of each class.
pub fn sizes(setup: &Setup, in_box: &[u64], voxels: &[u64]) -> Vec<SpeciesSizes> {
    let mut out = Vec::new();
    for (j, s) in setup.scene().species.iter().enumerate() {
        let Some(Ok(sizes)) = s.sizes.as_ref().map(|z| z.check("sizes")) else {
            continue;
        };
        let d = &sizes.distribution;
        let mut rows = Vec::new();
        for (i, c) in setup.classes().iter().enumerate() {
            if c.owner != j {
                continue;
            }
            let size = c.size.unwrap_or(f64::NAN);
            let (lo, hi) = class_edges(&sizes, size);
            let (rn, rv) = match d {
                Distribution::Table {
                    sizes: t,
                    fractions,
                } => {
                    let k = t.iter().position(|&x| x == size);
                    let n = k.map_or(0.0, |k| fractions[k]);
                    (n, d.volume_cdf(size) - d.volume_cdf(size * (1.0 - 1e-12)))
                }
                Distribution::LogNormal { .. } => (
                    d.number_cdf(hi) - d.number_cdf(lo),
                    d.volume_cdf(hi) - d.volume_cdf(lo),
                ),
            };
            rows.push(SizeRow {
                size,
                class_lo: lo,
                class_hi: hi,
                requested_number_fraction: rn,
                requested_volume_fraction: rv,
                drawn: c.count as u64,
                in_box: in_box.get(i).copied().unwrap_or(0),
                voxels: voxels.get(i).copied().unwrap_or(0),
            });
        }
        let ks = |count: &dyn Fn(&SizeRow) -> u64| -> Option<f64> {
            let total: u64 = rows.iter().map(count).sum();
            if total == 0 {
                return None;
            }
            let mut seen = 0u64;
            let mut worst = 0.0f64;
            for r in &rows {
                seen += count(r);
                let want = d.number_cdf(r.class_hi);
                worst = worst.max((seen as f64 / total as f64 - want).abs());
            }
            Some(worst)
        };
        let ks_drawn = ks(&|r| r.drawn).unwrap_or(0.0);
        let ks_in_box = ks(&|r| r.in_box);
        out.push(SpeciesSizes {
            species: j,
            name: setup.species_name(j),
            by: sizes.by,
            rows,
            ks_drawn,
            ks_in_box,
        });
    }
    out
}

/// The mixture report of `setup`, if its scene has a `[mixture]`.
pub fn mixture(setup: &Setup, in_box: &[u64]) -> Option<Vec<MixtureRow>> {
    let scene = setup.scene();
    let mix = scene.mixture.as_ref()?;
    let n = scene.species.len();
    let (mut drawn, mut boxed) = (vec![0u64; n], vec![0u64; n]);
    let (mut drawn_v, mut boxed_v) = (vec![0.0f64; n], vec![0.0f64; n]);
    for (i, c) in setup.classes().iter().enumerate() {
        let j = c.owner;
        let v = c.shape.nominal_volume();
        let b = in_box.get(i).copied().unwrap_or(0);
        drawn[j] += c.count as u64;
        boxed[j] += b;
        drawn_v[j] += c.count as f64 * v;
        boxed_v[j] += b as f64 * v;
    }
    let share = |x: f64, all: f64| if all > 0.0 { x / all } else { 0.0 };
    let (dn, bn): (u64, u64) = (drawn.iter().sum(), boxed.iter().sum());
    let (dv, bv): (f64, f64) = (drawn_v.iter().sum(), boxed_v.iter().sum());
    Some(
        (0..n)
            .map(|j| MixtureRow {
                species: j,
                name: setup.species_name(j),
                by: mix.by,
                requested_fraction: scene.species[j].fraction.unwrap_or(0.0),
                drawn: drawn[j],
                drawn_number_fraction: share(drawn[j] as f64, dn as f64),
                drawn_volume_fraction: share(drawn_v[j], dv),
                in_box: boxed[j],
                in_box_number_fraction: share(boxed[j] as f64, bn as f64),
                in_box_volume_fraction: share(boxed_v[j], bv),
            })
            .collect(),
    )
}
