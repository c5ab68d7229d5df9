//! Particle size distributions and mixtures of species.
//!
//! A size is the equivalent-volume sphere diameter `d_v` in voxels: the
//! diameter of a sphere, and for any other shape the diameter of the sphere
//! of its nominal volume, so one distribution means the same for every
//! shape (a shape keeps its proportions and is scaled to each `d_v`).
//!
//! A species draws one size per particle from its distribution with the
//! scene's seed; each drawn size is rounded to a size class on a geometric
//! grid (ratio `1 + resolution`), and every class becomes a species of
//! fixed shape for the engine (see [`crate::scene::classes`]). The rounding changes a
//! diameter by at most `resolution / 2` (a volume by about three times that).

use crate::error::{Error, Result};
use crate::rng::unit_f64;
use serde::{Deserialize, Serialize};

/// A species' `sizes` block as written in the scene.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SizeSpec {
    /// A log-normal distribution: median and geometric standard deviation.
    #[serde(default)]
    pub lognormal: Option<LogNormalSpec>,
    /// A table of `[size, fraction]` rows.
    #[serde(default)]
    pub table: Option<Vec<[f64; 2]>>,
    /// Whether fractions (table) or the median (log-normal) are by number
    /// or by volume.
    #[serde(default)]
    pub by: Weight,
    /// Smallest and largest size drawn (log-normal); default: the median
    /// divided and multiplied by gsd³ (99.7 % of the untruncated draws).
    #[serde(default)]
    pub min: Option<f64>,
    #[serde(default)]
    pub max: Option<f64>,
    /// Relative width of the size classes drawn sizes are rounded to.
    #[serde(default = "default_resolution")]
    pub resolution: f64,
}

fn default_resolution() -> f64 {
    0.01
}

/// Median (in voxels) and geometric standard deviation (> 1).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LogNormalSpec {
    pub median: f64,
    pub gsd: f64,
}

/// What fractions count: particles, or their volume.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Weight {
    #[default]
    Number,
    Volume,
}

impl Weight {
    pub fn name(self) -> &'static str {
        match self {
            Weight::Number => "number",
            Weight::Volume => "volume",
        }
    }
}

/// The scene's `[mixture]` block: species given by fractions of a total.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mixture {
    /// Particles of all species together.
    pub particles: u32,
    /// Whether each species' `fraction` is of the number or the volume.
    #[serde(default)]
    pub by: Weight,
}

/// A checked distribution of sizes, by number.
#[derive(Debug, Clone, PartialEq)]
pub enum Distribution {
    /// Sizes with their number fractions (summing to 1).
    Table {
        sizes: Vec<f64>,
        fractions: Vec<f64>,
    },
    /// ln d normal with mean `ln median` and deviation `sigma`, truncated
    /// to `lo..=hi`.
    LogNormal {
        median: f64,
        sigma: f64,
        lo: f64,
        hi: f64,
    },
}

/// A checked `sizes` block.
#[derive(Debug, Clone, PartialEq)]
pub struct Sizes {
    pub distribution: Distribution,
    /// The weight the scene gave, for reports.
    pub by: Weight,
    pub resolution: f64,
}

impl SizeSpec {
    /// Checks the block; `key` names it in errors (`species[1].sizes`).
    pub fn check(&self, key: &str) -> Result<Sizes> {
        let k = |n: &str| format!("{key}.{n}");
        if !(self.resolution > 0.0 && self.resolution <= 0.5) {
            return Err(Error::value(
                k("resolution"),
                format!("{}; a relative class width in (0, 0.5]", self.resolution),
            ));
        }
        let distribution = match (&self.lognormal, &self.table) {
            (Some(_), Some(_)) | (None, None) => {
                return Err(Error::value(
                    key,
                    "give exactly one of `lognormal` and `table`",
                ));
            }
            (Some(l), None) => {
                if !(l.median.is_finite() && l.median > 0.0) {
                    return Err(Error::value(
                        k("lognormal.median"),
                        format!("{}; a size in voxels > 0", l.median),
                    ));
                }
                if !(l.gsd.is_finite() && l.gsd > 1.0 && l.gsd <= 10.0) {
                    return Err(Error::value(
                        k("lognormal.gsd"),
                        format!("{}; a geometric standard deviation in (1, 10]", l.gsd),
                    ));
                }
                let sigma = l.gsd.ln();
                // Hatch-Choate: the volume median is exp(3σ²) times the
                // number median.
                let median = match self.by {
                    Weight::Number => l.median,
                    Weight::Volume => l.median * (-3.0 * sigma * sigma).exp(),
                };
                let lo = self.min.unwrap_or(l.median / l.gsd.powi(3));
                let hi = self.max.unwrap_or(l.median * l.gsd.powi(3));
                if !(lo.is_finite() && lo > 0.0 && hi.is_finite() && lo < hi) {
                    return Err(Error::value(
                        k("min"),
                        format!("min {lo}, max {hi}; sizes with 0 < min < max"),
                    ));
                }
                let d = Distribution::LogNormal {
                    median,
                    sigma,
                    lo,
                    hi,
                };
                if d.number_cdf(hi) - d.number_cdf(lo.min(hi)) <= 0.0 || d.mass(lo, hi) < 1e-9 {
                    return Err(Error::value(
                        k("min"),
                        format!("min {lo}, max {hi} leave almost nothing of the distribution"),
                    ));
                }
                d
            }
            (None, Some(rows)) => {
                if rows.is_empty() {
                    return Err(Error::value(
                        k("table"),
                        "no rows; at least one [size, fraction]",
                    ));
                }
                let mut sorted = rows.clone();
                sorted.sort_by(|a, b| a[0].total_cmp(&b[0]));
                for (i, r) in sorted.iter().enumerate() {
                    if !(r[0].is_finite() && r[0] > 0.0 && r[1].is_finite() && r[1] >= 0.0) {
                        return Err(Error::value(
                            k("table"),
                            format!("row [{}, {}]: a size > 0 and a fraction >= 0", r[0], r[1]),
                        ));
                    }
                    if i > 0 && sorted[i - 1][0] == r[0] {
                        return Err(Error::value(k("table"), format!("size {} twice", r[0])));
                    }
                }
                let weights: Vec<f64> = sorted
                    .iter()
                    .map(|r| match self.by {
                        Weight::Number => r[1],
                        Weight::Volume => r[1] / r[0].powi(3),
                    })
                    .collect();
                let total: f64 = weights.iter().sum();
                if total.is_nan() || total <= 0.0 {
                    return Err(Error::value(k("table"), "all fractions are 0"));
                }
                let given: f64 = sorted.iter().map(|r| r[1]).sum();
                if (given - 1.0).abs() > 1e-3 {
                    return Err(Error::value(
                        k("table"),
                        format!("fractions sum to {given}; they must sum to 1"),
                    ));
                }
                Distribution::Table {
                    sizes: sorted.iter().map(|r| r[0]).collect(),
                    fractions: weights.iter().map(|w| w / total).collect(),
                }
            }
        };
        Ok(Sizes {
            distribution,
            by: self.by,
            resolution: self.resolution,
        })
    }
}

impl Distribution {
    /// The untruncated normal CDF of ln d (log-normal only).
    fn mass(&self, a: f64, b: f64) -> f64 {
        match *self {
            Distribution::LogNormal { median, sigma, .. } => {
                normal_cdf((b / median).ln() / sigma) - normal_cdf((a / median).ln() / sigma)
            }
            Distribution::Table { .. } => 1.0,
        }
    }

    /// Fraction by number of sizes <= d.
    pub fn number_cdf(&self, d: f64) -> f64 {
        match self {
            Distribution::Table { sizes, fractions } => sizes
                .iter()
                .zip(fractions)
                .filter(|(s, _)| **s <= d)
                .map(|(_, f)| f)
                .sum(),
            &Distribution::LogNormal { lo, hi, .. } => {
                let d = d.clamp(lo, hi);
                self.mass(lo, d) / self.mass(lo, hi)
            }
        }
    }

    /// Fraction by volume (∝ d³) of sizes <= d.
    pub fn volume_cdf(&self, d: f64) -> f64 {
        match self {
            Distribution::Table { sizes, fractions } => {
                let all: f64 = sizes
                    .iter()
                    .zip(fractions)
                    .map(|(s, f)| f * s.powi(3))
                    .sum();
                let below: f64 = sizes
                    .iter()
                    .zip(fractions)
                    .filter(|(s, _)| **s <= d)
                    .map(|(s, f)| f * s.powi(3))
                    .sum();
                below / all
            }
            &Distribution::LogNormal {
                median,
                sigma,
                lo,
                hi,
            } => {
                // Weighting a log-normal by d³ shifts ln d by 3σ².
                let v = Distribution::LogNormal {
                    median: median * (3.0 * sigma * sigma).exp(),
                    sigma,
                    lo,
                    hi,
                };
                v.number_cdf(d)
            }
        }
    }

    /// The CDF weighted as `by`.
    pub fn cdf(&self, d: f64, by: Weight) -> f64 {
        match by {
            Weight::Number => self.number_cdf(d),
            Weight::Volume => self.volume_cdf(d),
        }
    }

    /// The mean of d³ by number.
    pub fn mean_cube(&self) -> f64 {
        match self {
            Distribution::Table { sizes, fractions } => sizes
                .iter()
                .zip(fractions)
                .map(|(s, f)| f * s.powi(3))
                .sum(),
            &Distribution::LogNormal {
                median,
                sigma,
                lo,
                hi,
            } => {
                let (a, b) = ((lo / median).ln() / sigma, (hi / median).ln() / sigma);
                let z = normal_cdf(b) - normal_cdf(a);
                median.powi(3)
                    * (4.5 * sigma * sigma).exp()
                    * (normal_cdf(b - 3.0 * sigma) - normal_cdf(a - 3.0 * sigma))
                    / z
            }
        }
    }

    /// The smallest and largest size the distribution can give.
    pub fn range(&self) -> (f64, f64) {
        match self {
            Distribution::Table { sizes, .. } => (sizes[0], *sizes.last().unwrap_or(&sizes[0])),
            &Distribution::LogNormal { lo, hi, .. } => (lo, hi),
        }
    }

    /// `n` sizes: a table's counts split by largest remainder (so each
    /// size gets its share to within one particle), a log-normal's drawn
    /// by inverting its truncated CDF at uniform numbers of `rng`.
    pub fn draw(&self, n: u32, rng: &mut impl rand_xoshiro::rand_core::Rng) -> Vec<f64> {
        match self {
            Distribution::Table { sizes, fractions } => {
                let counts = largest_remainder(fractions, n);
                sizes
                    .iter()
                    .zip(counts)
                    .flat_map(|(&s, c)| std::iter::repeat_n(s, c as usize))
                    .collect()
            }
            &Distribution::LogNormal {
                median,
                sigma,
                lo,
                hi,
            } => {
                let (a, b) = (
                    normal_cdf((lo / median).ln() / sigma),
                    normal_cdf((hi / median).ln() / sigma),
                );
                (0..n)
                    .map(|_| {
                        let u = a + (b - a) * unit_f64(rng);
                        let u = u.clamp(1e-300, 1.0 - 1e-16);
                        (median * (sigma * normal_quantile(u)).exp()).clamp(lo, hi)
                    })
                    .collect()
            }
        }
    }
}

/// `n` split in proportion to `weights` (summing to 1), rounding so the
/// parts add up to `n`: the largest remainders get the spare units.
pub fn largest_remainder(weights: &[f64], n: u32) -> Vec<u32> {
    let total: f64 = weights.iter().sum();
    let exact: Vec<f64> = weights.iter().map(|w| w / total * n as f64).collect();
    let mut counts: Vec<u32> = exact.iter().map(|e| e.floor() as u32).collect();
    let mut left = n.saturating_sub(counts.iter().sum());
    let mut order: Vec<usize> = (0..weights.len()).collect();
    order.sort_by(|&i, &j| {
        (exact[j] - exact[j].floor())
            .total_cmp(&(exact[i] - exact[i].floor()))
            .then(i.cmp(&j))
    });
    for i in order {
        if left == 0 {
            break;
        }
        counts[i] += 1;
        left -= 1;
    }
    counts
}

/// The standard normal CDF Φ(x), from the complementary error function.
pub fn normal_cdf(x: f64) -> f64 {
    0.5 * erfc(-x / std::f64::consts::SQRT_2)
}

/// erfc by the Chebyshev fit of Numerical Recipes (Press et al. 1992,
/// §6.2), fractional error below 1.2e-7 everywhere.
fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let r = t * poly.exp();
    if x >= 0.0 { r } else { 2.0 - r }
}

/// The standard normal quantile Φ⁻¹(p), 0 < p < 1, by Acklam's rational
/// approximation (relative error below 1.2e-9).
pub fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < 0.02425 {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - 0.02425 {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_functions_invert_each_other() {
        for p in [1e-6, 0.01, 0.2, 0.5, 0.77, 0.999] {
            assert!((normal_cdf(normal_quantile(p)) - p).abs() < 1e-6 * p.max(1e-1));
        }
        assert!((normal_cdf(1.0) - 0.841_344_746).abs() < 1e-7);
    }

    #[test]
    fn largest_remainder_adds_up() {
        assert_eq!(largest_remainder(&[0.5, 0.3, 0.2], 7), vec![4, 2, 1]);
        assert_eq!(
            largest_remainder(&[1.0 / 3.0; 3], 10).iter().sum::<u32>(),
            10
        );
    }

    #[test]
    fn volume_table_becomes_number_fractions() {
        let spec = SizeSpec {
            lognormal: None,
            table: Some(vec![[1.0, 0.5], [2.0, 0.5]]),
            by: Weight::Volume,
            min: None,
            max: None,
            resolution: 0.01,
        };
        let s = spec.check("sizes").unwrap();
        let Distribution::Table { fractions, .. } = &s.distribution else {
            panic!()
        };
        // Equal volumes: 8 times as many of size 1 as of size 2.
        assert!((fractions[0] - 8.0 / 9.0).abs() < 1e-12);
        assert!((s.distribution.volume_cdf(1.0) - 0.5).abs() < 1e-12);
    }
}
