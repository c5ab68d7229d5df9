//! Orientation statistics: the angle θ between each particle's shape axis
//! and the box z axis, per species and over all particles, with its mean,
//! the order parameter S = ⟨P2(cos θ)⟩ = ⟨(3 cos²θ − 1) / 2⟩ and a
//! histogram in bins centred on the orientation lattice ([`Bins`]).
//! `crate::output` writes them to `summary.json`,
//! `orientation.csv` and `orientation.png`.
//!
//! The shape axis is the body axis (x, y, z of the reference shape) whose
//! extent differs from the two others when two are equal — the long axis of
//! a needle or a cylinder, the normal of a platelet — and else the longest
//! (see [`shape_axis`]). A shape with three equal extents (sphere, cube) has
//! none and is left out. The axis's direction in the box is that column of
//! the particle's rotation (body to box); a species without a rotation rule
//! keeps the identity. The axis is a line, not an arrow, so θ = acos |cos θ|
//! lies in 0..=90°. A platelet lying flat has its normal along z: θ = 0.
//!
//! For reference: long axes uniform over all directions give S = 0 and a
//! mean θ of 1 rad = 57.30°; all along z give S = 1, θ = 0; all lying flat
//! (perpendicular to z) give S = −0.5, θ = 90°.

use crate::engine::Engine;
use crate::orient::{IDENTITY, Matrix, RotationRule};
use crate::particle::Particle;
use serde::Serialize;

/// Width of the histogram's bins, in degrees, when no species turns (or
/// the finest lattice is finer than this).
pub const BIN_DEG: f64 = 5.0;

/// Angles within this many degrees below a bin edge count in the bin above
/// it, so that an angle `acos` returns a hair short lands in the bin that
/// holds it.
const EDGE_SLACK_DEG: f64 = 1e-9;

/// The histogram's bins over 0..=90°: `width` degrees wide and centred on
/// the multiples of `width`, the first `[0, width/2)` and the last closed
/// at 90°. With `width` an odd multiple of the orientation lattice's step,
/// no tilt a lattice rotation about one axis gives (a multiple of the
/// step) falls on an edge, so such tilts never leave alternate bins empty.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bins {
    pub width: f64,
}

impl Bins {
    /// The bins for lattice steps `steps` (in degrees) of the turning
    /// species: the finest step's smallest odd multiple of at least
    /// [`BIN_DEG`], at most 90°; [`BIN_DEG`] when none turns.
    pub fn for_steps(steps: impl IntoIterator<Item = u32>) -> Bins {
        let width = match steps.into_iter().min() {
            None => BIN_DEG,
            Some(step) => {
                let step = step.max(1) as f64;
                let mut m = 1.0;
                while step * m < BIN_DEG {
                    m += 2.0;
                }
                (step * m).min(90.0)
            }
        };
        Bins { width }
    }

    /// The edges, from 0 to 90.
    pub fn edges(&self) -> Vec<f64> {
        let mut e = vec![0.0];
        let mut k = 1.0;
        while (k - 0.5) * self.width < 90.0 {
            e.push((k - 0.5) * self.width);
            k += 1.0;
        }
        e.push(90.0);
        e
    }

    /// The number of bins.
    pub fn len(&self) -> usize {
        self.edges().len() - 1
    }

    /// Always false: there is at least one bin.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The bin of an angle in degrees (clamped to 0..=90).
    pub fn index(&self, theta_deg: f64) -> usize {
        let k = ((theta_deg.max(0.0) + EDGE_SLACK_DEG) / self.width + 0.5).floor();
        (k as usize).min(self.len() - 1)
    }
}

/// Names of the body axes.
const AXES: [&str; 3] = ["x", "y", "z"];

/// The rotation (body to box) of a particle at orientation `orient` of a
/// species with rotation rule `rule`; the identity for a species without
/// one.
pub fn rotation(rule: Option<&RotationRule>, orient: u32) -> Matrix {
    rule.map_or(IDENTITY, |r| r.lattice.matrix(orient))
}

/// Which body axis describes a shape's orientation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum AxisKind {
    /// The longest axis (a needle, a rod, a prolate or general shape).
    Long,
    /// The one short axis of a shape with two equal longest extents (a
    /// platelet, a disc, an oblate shape): its normal.
    Normal,
}

/// The body axis whose angle to z describes a shape of full extents
/// `extent`, and what it is: the extent that differs from the other two
/// equal ones (the long axis of a needle, the normal of a platelet), else
/// the longest; `None` when all three are equal (a sphere, a cube), whose
/// axes are all alike.
pub fn shape_axis(extent: [f64; 3]) -> Option<(usize, AxisKind)> {
    let longest = (0..3).fold(0, |best, i| if extent[i] > extent[best] { i } else { best });
    let ties = (0..3).filter(|&i| extent[i] == extent[longest]).count();
    match ties {
        3 => None,
        2 => {
            let short = (0..3)
                .find(|&i| extent[i] != extent[longest])
                .expect("one differs");
            Some((short, AxisKind::Normal))
        }
        _ => Some((longest, AxisKind::Long)),
    }
}

/// |cos θ| between body axis `axis` turned by `r` and the box z axis.
pub fn abs_cos_to_z(r: &Matrix, axis: usize) -> f64 {
    r[2][axis].abs().min(1.0)
}

/// Statistics of a set of axis angles.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AngleStats {
    pub particles: u64,
    /// Mean θ in degrees; `null` without particles.
    pub mean_angle_deg: Option<f64>,
    /// Mean of P2(cos θ); `null` without particles.
    pub order_parameter_p2: Option<f64>,
    /// Particles per bin (see [`Bins`] and `bin_edges`).
    pub histogram: Vec<u64>,
}

/// Sums towards an [`AngleStats`].
#[derive(Debug, Clone)]
pub struct Accumulator {
    n: u64,
    sum_theta_deg: f64,
    sum_p2: f64,
    bins: Bins,
    histogram: Vec<u64>,
}

impl Accumulator {
    /// Nothing added yet, histogram in `bins`.
    pub fn new(bins: Bins) -> Accumulator {
        Accumulator {
            n: 0,
            sum_theta_deg: 0.0,
            sum_p2: 0.0,
            bins,
            histogram: vec![0; bins.len()],
        }
    }

    /// Adds one axis of |cos θ| = `abs_cos` to z.
    pub fn add(&mut self, abs_cos: f64) {
        let c = abs_cos.abs().min(1.0);
        let theta = c.acos().to_degrees();
        self.n += 1;
        self.sum_theta_deg += theta;
        self.sum_p2 += 1.5 * c * c - 0.5;
        self.histogram[self.bins.index(theta)] += 1;
    }

    /// Adds the shape axis `axis` of a body turned by `r`.
    pub fn add_rotation(&mut self, r: &Matrix, axis: usize) {
        self.add(abs_cos_to_z(r, axis));
    }

    /// Adds everything `other` holds.
    pub fn merge(&mut self, other: &Accumulator) {
        self.n += other.n;
        self.sum_theta_deg += other.sum_theta_deg;
        self.sum_p2 += other.sum_p2;
        for (a, b) in self.histogram.iter_mut().zip(&other.histogram) {
            *a += b;
        }
    }

    /// The statistics of what was added.
    pub fn stats(&self) -> AngleStats {
        let mean = |s: f64| (self.n > 0).then(|| s / self.n as f64);
        AngleStats {
            particles: self.n,
            mean_angle_deg: mean(self.sum_theta_deg),
            order_parameter_p2: mean(self.sum_p2),
            histogram: self.histogram.clone(),
        }
    }
}

/// What the statistics need to know of a species.
#[derive(Debug, Clone)]
pub struct Body {
    pub name: String,
    pub rule: Option<RotationRule>,
    /// Full extents of the reference shape along body x, y, z.
    pub extent: [f64; 3],
}

/// The orientation statistics of one species.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpeciesOrientation {
    pub name: String,
    /// Whether the species has a rotation rule (its particles are turned at
    /// entry, during the run, or both); `false`: every particle keeps the
    /// reference orientation.
    pub turns: bool,
    /// The body axis measured: `x`, `y` or `z`; `null` for a shape whose
    /// three extents are equal (its particles are left out of `all`).
    pub axis: Option<&'static str>,
    /// `long` or `normal` (see [`shape_axis`]); `null` with `axis`.
    pub axis_kind: Option<AxisKind>,
    #[serde(flatten)]
    pub stats: AngleStats,
}

/// The orientation block of `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Orientation {
    /// What the angle is measured between.
    pub angle: &'static str,
    /// Width of the histogram bins, in degrees (see [`Bins`]).
    pub bin_deg: f64,
    /// Their edges, from 0 to 90 degrees.
    pub bin_edges: Vec<f64>,
    /// Per species, in scene order.
    pub species: Vec<SpeciesOrientation>,
    /// Over all particles together.
    pub all: AngleStats,
}

/// The orientation statistics of `particles` of the species `bodies`
/// (indexed by `Particle::species`).
pub fn measure(bodies: &[Body], particles: &[Particle]) -> Orientation {
    let axes: Vec<Option<(usize, AxisKind)>> =
        bodies.iter().map(|b| shape_axis(b.extent)).collect();
    // Bins aligned to the finest lattice of a species with an axis.
    let bins = Bins::for_steps(
        bodies
            .iter()
            .zip(&axes)
            .filter(|(_, a)| a.is_some())
            .filter_map(|(b, _)| b.rule.map(|r| r.lattice.step_deg)),
    );
    let mut acc = vec![Accumulator::new(bins); bodies.len()];
    for p in particles {
        let s = p.species as usize;
        if let Some((axis, _)) = axes[s] {
            acc[s].add_rotation(&rotation(bodies[s].rule.as_ref(), p.orient), axis);
        }
    }
    let mut all = Accumulator::new(bins);
    acc.iter().for_each(|a| all.merge(a));
    Orientation {
        angle: "between each particle's shape axis (the long axis of a needle or rod, the normal of a platelet; spheres and cubes have none) and the box z axis, 0..90 degrees",
        bin_deg: bins.width,
        bin_edges: bins.edges(),
        species: bodies
            .iter()
            .zip(&acc)
            .zip(&axes)
            .map(|((b, a), axis)| SpeciesOrientation {
                name: b.name.clone(),
                turns: b.rule.is_some(),
                axis: axis.map(|(a, _)| AXES[a]),
                axis_kind: axis.map(|(_, k)| k),
                stats: a.stats(),
            })
            .collect(),
        all: all.stats(),
    }
}

/// The species of `engine`'s scene as [`Body`]s.
pub fn bodies(engine: &Engine) -> Vec<Body> {
    engine
        .setup()
        .classes()
        .iter()
        .map(|c| Body {
            name: c.name.clone(),
            rule: c.rule,
            extent: c.shape.extent(),
        })
        .collect()
}

/// The orientation statistics of `engine`'s particles.
pub fn of_engine(engine: &Engine) -> Orientation {
    measure(&bodies(engine), engine.particles())
}

/// Particles, rules and bodies for the tests of the statistic and of its
/// writers (`output::orientation`).
#[cfg(test)]
pub(crate) mod fixtures {
    use super::Body;
    use crate::orient::{Initial, Lattice, RotationRule};
    use crate::particle::Particle;

    pub(crate) fn particle(id: u32, species: u16, orient: u32) -> Particle {
        Particle {
            id,
            species,
            orient,
            pos: [0; 3],
        }
    }

    pub(crate) fn free_rule(step: u32, initial: Initial) -> RotationRule {
        RotationRule {
            lattice: Lattice::new(step).unwrap(),
            active: [true; 3],
            max_deviation: [180 / step; 3],
            max_change: [1; 3],
            initial,
        }
    }

    pub(crate) fn body(name: &str, extent: [f64; 3], rule: Option<RotationRule>) -> Body {
        Body {
            name: name.into(),
            rule,
            extent,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::fixtures::{body, free_rule, particle};
    use super::*;
    use crate::orient::{Initial, uniform_rotation};
    use crate::rng::stream;

    fn close(a: Option<f64>, b: f64, tol: f64) -> bool {
        a.is_some_and(|a| (a - b).abs() <= tol)
    }

    #[test]
    fn the_shape_axis_is_the_odd_extent_else_the_longest() {
        assert_eq!(shape_axis([2.0, 2.0, 60.0]), Some((2, AxisKind::Long)));
        assert_eq!(shape_axis([20.0, 1.0, 1.0]), Some((0, AxisKind::Long)));
        assert_eq!(shape_axis([3.0, 7.0, 5.0]), Some((1, AxisKind::Long)));
        assert_eq!(shape_axis([10.0, 10.0, 2.0]), Some((2, AxisKind::Normal)));
        assert_eq!(shape_axis([10.0, 2.0, 10.0]), Some((1, AxisKind::Normal)));
        assert_eq!(shape_axis([6.0, 6.0, 6.0]), None);
    }

    #[test]
    fn bins_are_centred_on_the_lattice_and_edges_go_up() {
        let five = Bins::for_steps([]);
        assert_eq!(five.width, 5.0);
        let e = five.edges();
        assert_eq!(
            (e[0], e[1], e[2], *e.last().unwrap()),
            (0.0, 2.5, 7.5, 90.0)
        );
        assert_eq!(five.len(), 19);
        assert_eq!(five.index(0.0), 0);
        assert_eq!(five.index(2.49), 0);
        assert_eq!(five.index(2.5), 1);
        assert_eq!(five.index(90.0), 18);
        // A 10 degree lattice: bins centred on 0, 10, ..., 90.
        let ten = Bins::for_steps([15, 10]);
        assert_eq!((ten.width, ten.len()), (10.0, 10));
        for k in 0..=9 {
            assert_eq!(ten.index(10.0 * k as f64 - 1e-12), k);
            assert_eq!(ten.index(10.0 * k as f64 + 4.9), k);
        }
        // Finer steps: an odd multiple of at least 5 degrees, whose edges
        // are never multiples of the step.
        for step in [1u32, 2, 3, 4, 6, 8, 9, 12, 45, 120] {
            let b = Bins::for_steps([step]);
            assert!(b.width >= 5.0 && b.width <= 90.0, "{step}: {b:?}");
            let e = b.edges();
            assert!(e.windows(2).all(|w| w[0] < w[1]), "{step}: {e:?}");
            for edge in &e[1..e.len() - 1] {
                assert!(edge % step as f64 != 0.0, "{step}: edge {edge}");
            }
        }
    }

    #[test]
    fn all_along_z_give_s_one() {
        // Needles along z that never turn, and turned ones whose long axis
        // a lattice rotation brings back onto z (Rx(180)).
        let rule = free_rule(15, Initial::Fixed(0));
        let upside_down = rule.lattice.index([12, 0, 0]);
        let bodies = [
            body("needle", [2.0, 2.0, 60.0], None),
            body("turned", [2.0, 2.0, 9.0], Some(rule)),
        ];
        let ps: Vec<Particle> = (0..10)
            .map(|i| particle(i, (i % 2) as u16, if i % 2 == 1 { upside_down } else { 0 }))
            .collect();
        let o = measure(&bodies, &ps);
        for s in o.species.iter().map(|s| &s.stats).chain([&o.all]) {
            assert!(close(s.order_parameter_p2, 1.0, 1e-12), "{s:?}");
            assert!(close(s.mean_angle_deg, 0.0, 1e-6), "{s:?}");
            assert_eq!(s.histogram[0], s.particles);
        }
        assert_eq!(o.all.particles, 10);
        assert_eq!((o.species[0].turns, o.species[1].turns), (false, true));
        assert_eq!(o.species[0].axis, Some("z"));
    }

    #[test]
    fn all_lying_flat_give_s_minus_a_half() {
        // A rod along x that never turns, a needle along z turned a quarter
        // turn about x (its axis along y) and about y (along x).
        let rule = free_rule(10, Initial::Fixed(0));
        let lat = rule.lattice;
        let bodies = [
            body("rod", [20.0, 1.0, 1.0], None),
            body("needle", [2.0, 2.0, 60.0], Some(rule)),
        ];
        let ps = vec![
            particle(0, 0, 0),
            particle(1, 1, lat.index([9, 0, 0])),
            particle(2, 1, lat.index([0, 9, 0])),
            particle(3, 1, lat.index([27, 0, 5])),
        ];
        let o = measure(&bodies, &ps);
        for s in o.species.iter().map(|s| &s.stats).chain([&o.all]) {
            assert!(close(s.order_parameter_p2, -0.5, 1e-12), "{s:?}");
            assert!(close(s.mean_angle_deg, 90.0, 1e-9), "{s:?}");
            assert_eq!(*s.histogram.last().unwrap(), s.particles);
        }
        assert_eq!(o.species[0].axis, Some("x"));
        assert_eq!(o.species[0].axis_kind, Some(AxisKind::Long));
    }

    #[test]
    fn known_tilts_land_in_their_bins() {
        // Needles along z tilted about x by 0°, 30°, 45° and 60°: θ is the
        // tilt, and P2 follows it.
        let rule = free_rule(15, Initial::Fixed(0));
        let lat = rule.lattice;
        let bodies = [body("needle", [2.0, 2.0, 60.0], Some(rule))];
        let ps: Vec<Particle> = [0u32, 2, 3, 4]
            .iter()
            .enumerate()
            .map(|(i, &a)| particle(i as u32, 0, lat.index([a, 0, 0])))
            .collect();
        let o = measure(&bodies, &ps);
        // 15 degree bins centred on 0, 15, 30, ...
        assert_eq!(o.bin_deg, 15.0);
        let h = &o.all.histogram;
        assert_eq!((h[0], h[2], h[3], h[4]), (1, 1, 1, 1), "{h:?}");
        let p2 = |deg: f64| 1.5 * deg.to_radians().cos().powi(2) - 0.5;
        let want = (p2(0.0) + p2(30.0) + p2(45.0) + p2(60.0)) / 4.0;
        assert!(close(o.all.order_parameter_p2, want, 1e-12));
        assert!(close(o.all.mean_angle_deg, 135.0 / 4.0, 1e-9));
    }

    #[test]
    fn isotropic_axes_give_s_zero_and_mean_one_radian() {
        // Exact uniform rotations: |cos θ| is uniform on 0..1, so
        // S = 0 (standard deviation of P2 is 1/√5, so the standard error
        // over 100 000 is 0.0014), mean θ = 1 rad, and bin k holds the
        // fraction cos(lo) − cos(hi) of its edges.
        let n = 100_000;
        let mut rng = stream(11, 12, 13);
        let bins = Bins::for_steps([]);
        let edges = bins.edges();
        let mut acc = Accumulator::new(bins);
        for _ in 0..n {
            acc.add_rotation(&uniform_rotation(&mut rng), 0);
        }
        let s = acc.stats();
        assert!(close(s.order_parameter_p2, 0.0, 0.01), "{s:?}");
        assert!(close(s.mean_angle_deg, 1f64.to_degrees(), 0.3), "{s:?}");
        for (k, &c) in s.histogram.iter().enumerate() {
            let (lo, hi) = (edges[k].to_radians(), edges[k + 1].to_radians());
            let expect = n as f64 * (lo.cos() - hi.cos());
            let sigma = expect.sqrt();
            assert!(
                (c as f64 - expect).abs() < 5.0 * sigma,
                "bin {k}: {c} vs {expect:.0}"
            );
        }

        // The same through particles, with random initial orientations
        // rounded to a 5° lattice as the engine draws them: the rounding
        // leaves S within 0.02 of 0.
        let rule = free_rule(5, Initial::Random);
        let bodies = [
            body("rod", [2.0, 2.0, 12.0], Some(rule)),
            body("plate", [12.0, 12.0, 2.0], Some(rule)),
        ];
        let ps: Vec<Particle> = (0..40_000u32)
            .map(|i| {
                particle(
                    i,
                    (i % 2) as u16,
                    rule.initial_orientation(&mut stream(21, i as u64, 0)),
                )
            })
            .collect();
        let o = measure(&bodies, &ps);
        for s in o.species.iter().map(|s| &s.stats).chain([&o.all]) {
            assert!(close(s.order_parameter_p2, 0.0, 0.02), "{s:?}");
            assert!(close(s.mean_angle_deg, 1f64.to_degrees(), 1.0), "{s:?}");
        }
        assert_eq!(o.species[1].axis, Some("z"));
        assert_eq!(o.species[1].axis_kind, Some(AxisKind::Normal));
    }

    #[test]
    fn species_without_particles_have_no_mean() {
        let o = measure(&[body("none", [3.0, 3.0, 3.0], None)], &[]);
        assert_eq!(o.all.particles, 0);
        assert_eq!(o.all.mean_angle_deg, None);
        assert_eq!(o.species[0].stats.order_parameter_p2, None);
        let json = serde_json::to_value(&o).unwrap();
        assert!(json["all"]["mean_angle_deg"].is_null());
        assert_eq!(json["species"][0]["particles"], 0);
        assert_eq!(
            json["species"][0]["histogram"].as_array().unwrap().len(),
            Bins::for_steps([]).len()
        );
        assert_eq!(json["bin_edges"].as_array().unwrap().len(), 20);
    }
}
