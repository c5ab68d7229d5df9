//! The formulas of the superellipsoid and the rhombohedron: inside tests,
//! extents and volumes.

use std::f64::consts::PI;

/// Barr's superellipsoid inside test (Barr 1981, "Superquadrics and
/// angle-preserving transformations"), `size` full axis lengths,
/// `[e1, e2]` the exponents along z and in the x-y plane.
pub(super) fn superellipsoid_contains(size: [f64; 3], e: [f64; 2], p: [f64; 3]) -> bool {
    let [a, b, c] = size.map(|s| s / 2.0);
    let (x, y, z) = ((p[0] / a).abs(), (p[1] / b).abs(), (p[2] / c).abs());
    if x > 1.0 || y > 1.0 || z > 1.0 {
        return false;
    }
    let xy = (x.powf(2.0 / e[1]) + y.powf(2.0 / e[1])).powf(e[1] / e[0]);
    xy + z.powf(2.0 / e[0]) <= 1.0
}

/// Volume of the superellipsoid: `2abc·e1·e2·B(e1/2 + 1, e1)·B(e2/2, e2/2)`
/// with semi-axes a, b, c (Jaklič, Leonardis & Solina 2000, "Segmentation
/// and Recovery of Superquadrics", §2.5).
pub(super) fn superellipsoid_volume(size: [f64; 3], e: [f64; 2]) -> f64 {
    let [a, b, c] = size.map(|s| s / 2.0);
    2.0 * a * b * c * e[0] * e[1] * beta(e[0] / 2.0 + 1.0, e[0]) * beta(e[1] / 2.0, e[1] / 2.0)
}

fn beta(x: f64, y: f64) -> f64 {
    (ln_gamma(x) + ln_gamma(y) - ln_gamma(x + y)).exp()
}

/// ln Γ(x) for x > 0 by the Lanczos approximation (g = 7, nine terms;
/// relative error below 1e-13).
fn ln_gamma(x: f64) -> f64 {
    const G: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection: Γ(x)Γ(1 - x) = π / sin(πx).
        return (PI / (PI * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut sum = G[0];
    for (i, g) in G.iter().enumerate().skip(1) {
        sum += g / (x + i as f64);
    }
    let t = x + 7.5;
    0.5 * (2.0 * PI).ln() + (x + 0.5) * t.ln() - t + sum.ln()
}

/// The rhombohedron's edge vectors as columns: length `edge`, each pair at
/// `angle` degrees, spread evenly about z.
fn rhombohedron_edges(edge: f64, angle: f64) -> [[f64; 3]; 3] {
    // e_k = edge·(sinθ cos φk, sinθ sin φk, cosθ), φk = 120°·k; then
    // e_i·e_j = edge²·(cos²θ - sin²θ/2) = edge²·cos α.
    let cos_a = angle.to_radians().cos();
    let cos2 = ((2.0 * cos_a + 1.0) / 3.0).clamp(0.0, 1.0);
    let (ct, st) = (cos2.sqrt(), (1.0 - cos2).sqrt());
    let mut m = [[0.0; 3]; 3];
    for k in 0..3 {
        let phi = 2.0 * PI * k as f64 / 3.0;
        let column = [edge * st * phi.cos(), edge * st * phi.sin(), edge * ct];
        for (row, v) in m.iter_mut().zip(column) {
            row[k] = v;
        }
    }
    m
}

/// The inverse of the edge matrix: box point to edge coordinates, in which
/// the rhombohedron is `|u_i| <= ½`.
pub(super) fn rhombohedron_inverse(edge: f64, angle: f64) -> [[f64; 3]; 3] {
    let m = rhombohedron_edges(edge, angle);
    let det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    let mut inv = [[0.0; 3]; 3];
    for (i, row) in inv.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            // Cofactor of m[j][i] over the determinant.
            let (r0, r1) = ((j + 1) % 3, (j + 2) % 3);
            let (c0, c1) = ((i + 1) % 3, (i + 2) % 3);
            *v = (m[r0][c0] * m[r1][c1] - m[r0][c1] * m[r1][c0]) / det;
        }
    }
    inv
}

/// The full extent of the rhombohedron along x, y, z: the vertices are
/// `±½e1 ±½e2 ±½e3`.
pub(super) fn rhombohedron_extent(edge: f64, angle: f64) -> [f64; 3] {
    let m = rhombohedron_edges(edge, angle);
    std::array::from_fn(|a| m[a].iter().map(|v| v.abs()).sum())
}

/// `edge³·sqrt(1 - 3cos²α + 2cos³α)`, the volume of the parallelepiped.
pub(super) fn rhombohedron_volume(edge: f64, angle: f64) -> f64 {
    let c = angle.to_radians().cos();
    edge.powi(3) * (1.0 - 3.0 * c * c + 2.0 * c * c * c).max(0.0).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn superellipsoid_volume_meets_known_cases() {
        let ellipsoid = superellipsoid_volume([2.0, 4.0, 6.0], [1.0, 1.0]);
        assert!((ellipsoid - PI * 48.0 / 6.0).abs() < 1e-9);
        // Octahedron |x| + |y| + |z| <= 1: 4/3.
        let oct = superellipsoid_volume([2.0; 3], [2.0, 2.0]);
        assert!((oct - 4.0 / 3.0).abs() < 1e-9);
        // Towards a cube of side 2 as the exponents vanish.
        let cube = superellipsoid_volume([2.0; 3], [0.01, 0.01]);
        assert!((cube - 8.0).abs() < 0.1, "{cube}");
    }

    #[test]
    fn rhombohedron_edges_meet_at_the_angle() {
        let m = rhombohedron_edges(3.0, 101.9);
        let col = |k: usize| [m[0][k], m[1][k], m[2][k]];
        let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        assert!((dot(col(0), col(0)) - 9.0).abs() < 1e-9);
        let cos = dot(col(0), col(1)) / 9.0;
        assert!((cos - 101.9f64.to_radians().cos()).abs() < 1e-12);
        // 90 degrees is a cube of volume edge³.
        assert!((rhombohedron_volume(3.0, 90.0) - 27.0).abs() < 1e-9);
    }
}
