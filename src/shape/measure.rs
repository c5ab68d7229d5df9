//! Measures of a voxelised shape, for `voxpack shape`: voxel count,
//! equivalent-sphere diameter, bounding box, principal lengths and aspect
//! ratios, surface area and sphericity.
//!
//! The surface area comes from the Cauchy-Crofton formula as used in
//! stereology (Ohser & Mücklich 2000, "Statistical Analysis of
//! Microstructures", ch. 4): a surface of area A is crossed on average
//! `A / 2` times per unit length of isotropic test lines (`S_V = 2 P_L`).
//! The lattice lines along the 13 directions of the 3x3x3 neighbourhood
//! stand in for all directions, each weighted by the share of the sphere of
//! directions nearest to it. Counting exposed voxel faces instead would
//! overestimate a sphere's area by half.

use super::VoxelMap;

/// What `voxpack shape` reports.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ShapeMeasures {
    pub voxels: u64,
    /// Diameter of the sphere of the same volume, `(6V/π)^(1/3)`.
    pub equivalent_diameter: f64,
    /// Bounding box in voxels, x, y, z.
    pub extent: [u32; 3],
    /// Full lengths along the principal axes, longest first: those of the
    /// solid ellipsoid with the same second moments (`2·sqrt(5λ)`).
    pub principal_lengths: [f64; 3],
    /// Intermediate over long principal length.
    pub elongation: f64,
    /// Short over intermediate principal length.
    pub flatness: f64,
    /// Estimated surface area in square voxels.
    pub surface_area: f64,
    /// Wadell's sphericity `π^(1/3)·(6V)^(2/3) / A`: 1 for a sphere.
    pub sphericity: f64,
}

/// The 13 lattice directions, one of each ± pair.
const DIRECTIONS: [[i64; 3]; 13] = [
    [1, 0, 0],
    [0, 1, 0],
    [0, 0, 1],
    [1, 1, 0],
    [1, -1, 0],
    [1, 0, 1],
    [1, 0, -1],
    [0, 1, 1],
    [0, 1, -1],
    [1, 1, 1],
    [1, 1, -1],
    [1, -1, 1],
    [-1, 1, 1],
];

/// The share of the sphere of directions nearest to each of ±`DIRECTIONS`,
/// measured on a Fibonacci lattice of points on the sphere.
fn direction_weights() -> [f64; 13] {
    let unit: Vec<[f64; 3]> = DIRECTIONS
        .iter()
        .map(|d| {
            let n = ((d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) as f64).sqrt();
            d.map(|v| v as f64 / n)
        })
        .collect();
    let points = 20_000;
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let mut counts = [0u32; 13];
    for i in 0..points {
        let z = 1.0 - 2.0 * (i as f64 + 0.5) / points as f64;
        let r = (1.0 - z * z).sqrt();
        let p = [
            r * (golden * i as f64).cos(),
            r * (golden * i as f64).sin(),
            z,
        ];
        let best = (0..13)
            .max_by(|&a, &b| {
                let da = (unit[a][0] * p[0] + unit[a][1] * p[1] + unit[a][2] * p[2]).abs();
                let db = (unit[b][0] * p[0] + unit[b][1] * p[1] + unit[b][2] * p[2]).abs();
                da.total_cmp(&db)
            })
            .unwrap_or(0);
        counts[best] += 1;
    }
    counts.map(|c| c as f64 / points as f64)
}

/// The measures of `map`.
pub fn measure(map: &VoxelMap) -> ShapeMeasures {
    let e = map.extent().map(|v| v as i64);
    let voxels = map.count();
    let v = voxels as f64;
    // Second moments about the centroid.
    let c = map.centroid();
    let mut m = [[0.0f64; 3]; 3];
    let mut crossings = [0u64; 13];
    for k in 0..e[2] {
        for j in 0..e[1] {
            for i in 0..e[0] {
                if !map.get(i, j, k) {
                    continue;
                }
                let p = [
                    i as f64 + 0.5 - c[0],
                    j as f64 + 0.5 - c[1],
                    k as f64 + 0.5 - c[2],
                ];
                for a in 0..3 {
                    for b in 0..3 {
                        m[a][b] += p[a] * p[b];
                    }
                }
                // Each solid voxel with an empty neighbour either way along
                // a direction adds a crossing.
                for (n, d) in DIRECTIONS.iter().enumerate() {
                    for s in [-1, 1] {
                        if !map.get(i + s * d[0], j + s * d[1], k + s * d[2]) {
                            crossings[n] += 1;
                        }
                    }
                }
            }
        }
    }
    // Each voxel's cube has a variance of 1/12 along every axis.
    let cov: [[f64; 3]; 3] = std::array::from_fn(|a| {
        std::array::from_fn(|b| {
            if v == 0.0 {
                0.0
            } else {
                m[a][b] / v + if a == b { 1.0 / 12.0 } else { 0.0 }
            }
        })
    });
    let mut lambda = eigenvalues(cov);
    lambda.sort_by(|a, b| b.total_cmp(a));
    let principal_lengths = lambda.map(|l| 2.0 * (5.0 * l.max(0.0)).sqrt());
    let w = direction_weights();
    let surface_area: f64 = 2.0
        * (0..13)
            .map(|n| {
                let d = DIRECTIONS[n];
                let len = ((d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) as f64).sqrt();
                w[n] * crossings[n] as f64 / len
            })
            .sum::<f64>();
    let ratio = |a: f64, b: f64| if b > 0.0 { a / b } else { 0.0 };
    ShapeMeasures {
        voxels,
        equivalent_diameter: (6.0 * v / std::f64::consts::PI).cbrt(),
        extent: map.extent(),
        principal_lengths,
        elongation: ratio(principal_lengths[1], principal_lengths[0]),
        flatness: ratio(principal_lengths[2], principal_lengths[1]),
        surface_area,
        sphericity: ratio(
            std::f64::consts::PI.cbrt() * (6.0 * v).powf(2.0 / 3.0),
            surface_area,
        ),
    }
}

/// Eigenvalues of a symmetric 3x3 matrix by cyclic Jacobi rotations.
fn eigenvalues(mut a: [[f64; 3]; 3]) -> [f64; 3] {
    for _ in 0..50 {
        let off = a[0][1].powi(2) + a[0][2].powi(2) + a[1][2].powi(2);
        if off < 1e-24 {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q].abs() < 1e-300 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let (c, s) = (1.0 / (t * t + 1.0).sqrt(), t / (t * t + 1.0).sqrt());
            // a <- Jᵀ a J with the rotation J in the (p, q) plane.
            let old = a;
            for k in 0..3 {
                a[k][p] = c * old[k][p] - s * old[k][q];
                a[k][q] = s * old[k][p] + c * old[k][q];
            }
            let mid = a;
            for k in 0..3 {
                a[p][k] = c * mid[p][k] - s * mid[q][k];
                a[q][k] = s * mid[p][k] + c * mid[q][k];
            }
        }
    }
    [a[0][0], a[1][1], a[2][2]]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shape::ShapeSpec;

    #[test]
    fn a_sphere_is_round_and_a_rod_is_long() {
        let m = measure(&ShapeSpec::Sphere { diameter: 30.0 }.voxelise());
        assert!((m.equivalent_diameter - 30.0).abs() < 0.3, "{m:?}");
        assert!((m.sphericity - 1.0).abs() < 0.05, "{m:?}");
        assert!((m.principal_lengths[0] - 30.0).abs() < 0.5, "{m:?}");
        assert!(m.elongation > 0.99 && m.flatness > 0.99);
        let rod = measure(
            &ShapeSpec::Ellipsoid {
                size: [40.0, 10.0, 10.0],
            }
            .voxelise(),
        );
        assert!((rod.principal_lengths[0] - 40.0).abs() < 1.0, "{rod:?}");
        assert!((rod.elongation - 0.25).abs() < 0.02, "{rod:?}");
        assert!(rod.sphericity < 0.85);
        // A cube's sphericity is (π/6)^(1/3) = 0.806; 13 directions see its
        // flat faces about 10 % small.
        let cube = measure(&ShapeSpec::Cuboid { size: [20.0; 3] }.voxelise());
        assert!((cube.sphericity - 0.806).abs() < 0.1, "{cube:?}");
    }

    #[test]
    fn jacobi_finds_eigenvalues() {
        let mut l = eigenvalues([[2.0, 1.0, 0.0], [1.0, 2.0, 0.0], [0.0, 0.0, 5.0]]);
        l.sort_by(f64::total_cmp);
        assert!(
            (l[0] - 1.0).abs() < 1e-9 && (l[1] - 3.0).abs() < 1e-9 && (l[2] - 5.0).abs() < 1e-9
        );
    }
}
