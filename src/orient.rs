//! Orientations on an integer lattice, and the rotation moves between them.
//!
//! An orientation is three angles `(a, b, c)`, each a whole number of
//! lattice steps of `step` degrees, packed into one `u32` index, 9 bits an
//! angle (`a << 18 | b << 9 | c`), so that unpacking needs no division. Its
//! rotation is `R = Rx(a)·Ry(b)·Rz(c)` (the body is turned about its own z
//! first), computed in `f64` from the integers every time it is needed, never
//! by composing earlier rotations, so no error accumulates over a run.
//! Multiples of 90° use exact sines and cosines, so a quarter turn maps a
//! voxel map exactly onto its transposition.

use crate::rng::{below, unit_f64};
use rand_xoshiro::rand_core::Rng;

/// A 3×3 rotation matrix, rows first.
pub type Matrix = [[f64; 3]; 3];

/// The rotation that leaves a body as it is.
pub const IDENTITY: Matrix = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// The orientation lattice of a species: `n = 360 / step` values per angle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Lattice {
    pub step_deg: u32,
    pub n: u32,
}

impl Lattice {
    /// The lattice of `step_deg` degrees, which must divide 360.
    pub fn new(step_deg: u32) -> Option<Lattice> {
        // `then`, not `then_some`: the lattice (and its division by the
        // step) is made only for a step that divides 360.
        (step_deg > 0 && 360 % step_deg == 0).then(|| Lattice {
            step_deg,
            n: 360 / step_deg,
        })
    }

    /// The index of the angles `(a, b, c)` in lattice steps, each `< n`.
    #[inline]
    pub fn index(&self, steps: [u32; 3]) -> u32 {
        steps[0] << 18 | steps[1] << 9 | steps[2]
    }

    /// The angles of `index` in lattice steps.
    #[inline]
    pub fn steps(&self, index: u32) -> [u32; 3] {
        [index >> 18, index >> 9 & 511, index & 511]
    }

    /// Whether `index` names an orientation of this lattice.
    pub fn contains(&self, index: u32) -> bool {
        index < 1 << 27 && self.steps(index).iter().all(|&s| s < self.n)
    }

    /// Every orientation of the lattice.
    pub fn all(&self) -> impl Iterator<Item = u32> + '_ {
        let n = self.n;
        (0..n * n * n).map(move |i| self.index([i / (n * n), i / n % n, i % n]))
    }

    /// The angles of `index` in whole degrees.
    pub fn degrees(&self, index: u32) -> [u32; 3] {
        self.steps(index).map(|s| s * self.step_deg)
    }

    /// The rotation of `index`, from its integers.
    pub fn matrix(&self, index: u32) -> Matrix {
        let [a, b, c] = self.degrees(index);
        let (sa, ca) = sin_cos_deg(a);
        let (sb, cb) = sin_cos_deg(b);
        let (sc, cc) = sin_cos_deg(c);
        [
            [cb * cc, -cb * sc, sb],
            [ca * sc + sa * sb * cc, ca * cc - sa * sb * sc, -sa * cb],
            [sa * sc - ca * sb * cc, sa * cc + ca * sb * sc, ca * cb],
        ]
    }

    /// The index nearest to the rotation `r`.
    pub fn nearest(&self, r: &Matrix) -> u32 {
        let [a, b, c] = euler_xyz(r);
        let to_steps = |rad: f64| {
            let s = (rad.to_degrees() / self.step_deg as f64).round() as i64;
            s.rem_euclid(self.n as i64) as u32
        };
        self.index([to_steps(a), to_steps(b), to_steps(c)])
    }

    /// Signed difference `to - from` per angle, in steps, in `-n/2..n/2`.
    pub fn difference(&self, from: u32, to: u32) -> [i64; 3] {
        let (f, t) = (self.steps(from), self.steps(to));
        let n = self.n as i64;
        std::array::from_fn(|i| {
            // Both in 0..n, so one correction brings it into -n/2..n/2.
            let v = t[i] as i64 - f[i] as i64;
            if v >= n - n / 2 {
                v - n
            } else if v < -(n / 2) {
                v + n
            } else {
                v
            }
        })
    }
}

/// Sine and cosine of a whole number of degrees, exact at multiples of 90°.
pub fn sin_cos_deg(deg: u32) -> (f64, f64) {
    match deg % 360 {
        0 => (0.0, 1.0),
        90 => (1.0, 0.0),
        180 => (0.0, -1.0),
        270 => (-1.0, 0.0),
        d => (d as f64).to_radians().sin_cos(),
    }
}

/// Angles `(a, b, c)` in radians with `r = Rx(a)·Ry(b)·Rz(c)`.
pub fn euler_xyz(r: &Matrix) -> [f64; 3] {
    let sb = r[0][2].clamp(-1.0, 1.0);
    let b = sb.asin();
    if sb.abs() < 1.0 - 1e-12 {
        [(-r[1][2]).atan2(r[2][2]), b, (-r[0][1]).atan2(r[0][0])]
    } else {
        // Gimbal lock: only a ± c is defined; put it all in a.
        [r[2][1].atan2(r[1][1]), b, 0.0]
    }
}

/// The unit quaternion `(w, x, y, z)` of a rotation matrix.
pub fn quaternion(r: &Matrix) -> [f64; 4] {
    let t = r[0][0] + r[1][1] + r[2][2];
    let q = if t > 0.0 {
        let s = (t + 1.0).sqrt() * 2.0;
        [
            0.25 * s,
            (r[2][1] - r[1][2]) / s,
            (r[0][2] - r[2][0]) / s,
            (r[1][0] - r[0][1]) / s,
        ]
    } else if r[0][0] > r[1][1] && r[0][0] > r[2][2] {
        let s = (1.0 + r[0][0] - r[1][1] - r[2][2]).sqrt() * 2.0;
        [
            (r[2][1] - r[1][2]) / s,
            0.25 * s,
            (r[0][1] + r[1][0]) / s,
            (r[0][2] + r[2][0]) / s,
        ]
    } else if r[1][1] > r[2][2] {
        let s = (1.0 + r[1][1] - r[0][0] - r[2][2]).sqrt() * 2.0;
        [
            (r[0][2] - r[2][0]) / s,
            (r[0][1] + r[1][0]) / s,
            0.25 * s,
            (r[1][2] + r[2][1]) / s,
        ]
    } else {
        let s = (1.0 + r[2][2] - r[0][0] - r[1][1]).sqrt() * 2.0;
        [
            (r[1][0] - r[0][1]) / s,
            (r[0][2] + r[2][0]) / s,
            (r[1][2] + r[2][1]) / s,
            0.25 * s,
        ]
    };
    // One sign convention: w >= 0.
    if q[0] < 0.0 { q.map(|v| -v) } else { q }
}

/// A rotation drawn uniformly over all orientations (Shoemake's method).
pub fn uniform_rotation(rng: &mut impl Rng) -> Matrix {
    let (u1, u2, u3) = (unit_f64(rng), unit_f64(rng), unit_f64(rng));
    let tau = std::f64::consts::TAU;
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    let [w, x, y, z] = [
        a * (tau * u2).sin(),
        a * (tau * u2).cos(),
        b * (tau * u3).sin(),
        b * (tau * u3).cos(),
    ];
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - z * w),
            2.0 * (x * z + y * w),
        ],
        [
            2.0 * (x * y + z * w),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - x * w),
        ],
        [
            2.0 * (x * z - y * w),
            2.0 * (y * z + x * w),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ]
}

/// How a species rotates: its lattice, which angles move, the limits
/// measured from each particle's initial orientation, and the largest change
/// per step, all in lattice steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RotationRule {
    pub lattice: Lattice,
    /// Angles that change anything: an angle about which the shape is
    /// symmetric at voxel level stays 0.
    pub active: [bool; 3],
    /// Largest |deviation| from the initial orientation per angle; `n / 2`
    /// or more means free.
    pub max_deviation: [u32; 3],
    /// Largest change per step per angle.
    pub max_change: [u32; 3],
    pub initial: Initial,
}

/// A particle's orientation when it enters.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Initial {
    /// The same lattice index for every particle.
    Fixed(u32),
    /// Drawn uniformly over all orientations, then rounded to the lattice.
    Random,
}

impl RotationRule {
    /// Whether some active angle has a finite limit, so that a trial needs
    /// the particle's initial orientation.
    pub fn is_limited(&self) -> bool {
        (0..3).any(|i| self.active[i] && self.max_deviation[i] < self.lattice.n / 2)
    }

    /// Whether any angle can change at all.
    pub fn rotates(&self) -> bool {
        (0..3).any(|i| self.active[i] && self.max_change[i] > 0 && self.max_deviation[i] > 0)
    }

    /// How many orientations of the lattice the particles of this species
    /// can take: an inactive angle stays 0; an active one takes every value
    /// when the entry orientation is random or the angle is free, else the
    /// values within its limit around the fixed entry.
    pub fn reachable_orientations(&self) -> u64 {
        let n = self.lattice.n as u64;
        (0..3)
            .map(|i| {
                let moves = self.max_change[i] > 0 && self.max_deviation[i] > 0;
                match (self.active[i], self.initial) {
                    (false, _) => 1,
                    (true, Initial::Random) => n,
                    (true, Initial::Fixed(_)) if !moves => 1,
                    (true, Initial::Fixed(_)) => n.min(2 * self.max_deviation[i] as u64 + 1),
                }
            })
            .product()
    }

    /// The entry orientation of a particle, from its own random stream.
    pub fn initial_orientation(&self, rng: &mut impl Rng) -> u32 {
        let index = match self.initial {
            Initial::Fixed(i) => i,
            Initial::Random => self.lattice.nearest(&uniform_rotation(rng)),
        };
        self.mask_inactive(index)
    }

    /// `index` with its inactive angles set to 0.
    pub fn mask_inactive(&self, index: u32) -> u32 {
        let s = self.lattice.steps(index);
        self.lattice.index(std::array::from_fn(
            |i| if self.active[i] { s[i] } else { 0 },
        ))
    }

    /// A trial orientation from `current`: each active angle changes by a
    /// whole number of steps drawn uniformly from the changes that keep it
    /// within the limits around `initial`. `None` when nothing changed.
    pub fn draw(&self, current: u32, initial: u32, rng: &mut impl Rng) -> Option<u32> {
        let lat = self.lattice;
        let dev = lat.difference(initial, current);
        let mut steps = lat.steps(current);
        let mut changed = false;
        let half = lat.n as i64 / 2;
        for i in 0..3 {
            if !self.active[i] || self.max_change[i] == 0 {
                continue;
            }
            let m = self.max_change[i] as i64;
            let (lo, hi) = if self.max_deviation[i] as i64 >= half {
                (-m, m)
            } else {
                let lim = self.max_deviation[i] as i64;
                ((-m).max(-lim - dev[i]), m.min(lim - dev[i]))
            };
            let c = lo + below(rng, (hi - lo + 1) as u64) as i64;
            if c != 0 {
                changed = true;
                // |c| <= 180° so one correction wraps it into 0..n.
                let n = lat.n as i64;
                let v = steps[i] as i64 + c;
                steps[i] = if v < 0 {
                    v + n
                } else if v >= n {
                    v - n
                } else {
                    v
                } as u32;
            }
        }
        changed.then(|| lat.index(steps))
    }

    /// Whether `current` lies within the limits around `initial`.
    pub fn within_limits(&self, current: u32, initial: u32) -> bool {
        let dev = self.lattice.difference(initial, current);
        let half = self.lattice.n as i64 / 2;
        (0..3).all(|i| {
            self.max_deviation[i] as i64 >= half || dev[i].abs() <= self.max_deviation[i] as i64
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::stream;

    #[test]
    fn reachable_orientations_count_only_angles_that_can_move() {
        let lattice = Lattice::new(5).unwrap();
        let n = lattice.n as u64;
        let rule = |active, max_deviation, max_change, initial| RotationRule {
            lattice,
            active,
            max_deviation,
            max_change,
            initial,
        };
        let free = [n as u32; 3];
        // Axisymmetric about z, random entry: c stays 0.
        let axis = rule([true, true, false], free, [1; 3], Initial::Random);
        assert_eq!(axis.reachable_orientations(), n * n);
        assert_eq!(
            rule([true; 3], free, [1; 3], Initial::Random).reachable_orientations(),
            n.pow(3)
        );
        // A fixed entry, 2 steps either way about a and b, c free.
        let limited = rule([true; 3], [2, 2, n as u32], [1; 3], Initial::Fixed(0));
        assert_eq!(limited.reachable_orientations(), 5 * 5 * n);
        // A fixed entry that never turns.
        let still = rule([true; 3], free, [0; 3], Initial::Fixed(0));
        assert_eq!(still.reachable_orientations(), 1);
    }

    fn mul(a: &Matrix, b: &Matrix) -> Matrix {
        std::array::from_fn(|i| std::array::from_fn(|j| (0..3).map(|k| a[i][k] * b[k][j]).sum()))
    }

    #[test]
    fn matrices_are_rotations_and_euler_angles_round_trip() {
        let lat = Lattice::new(15).unwrap();
        for index in lat.all().step_by(37) {
            let r = lat.matrix(index);
            let rt: Matrix = std::array::from_fn(|i| std::array::from_fn(|j| r[j][i]));
            let id = mul(&r, &rt);
            for (i, row) in id.iter().enumerate() {
                for (j, v) in row.iter().enumerate() {
                    assert!((v - if i == j { 1.0 } else { 0.0 }).abs() < 1e-12);
                }
            }
            // The nearest index to an index's own matrix gives the same
            // rotation (the index may differ at gimbal lock).
            let back = lat.matrix(lat.nearest(&r));
            for i in 0..3 {
                for j in 0..3 {
                    assert!((back[i][j] - r[i][j]).abs() < 1e-9, "index {index}");
                }
            }
        }
        assert!(Lattice::new(7).is_none());
        assert_eq!(lat.matrix(lat.index([6, 0, 0]))[1][2], -1.0);
    }

    #[test]
    fn quaternions_are_unit_and_match_the_matrix() {
        let lat = Lattice::new(10).unwrap();
        for index in lat.all().step_by(101) {
            let r = lat.matrix(index);
            let [w, x, y, z] = quaternion(&r);
            assert!(((w * w + x * x + y * y + z * z) - 1.0).abs() < 1e-12);
            assert!((r[0][0] - (1.0 - 2.0 * (y * y + z * z))).abs() < 1e-9);
            assert!((r[1][0] - 2.0 * (x * y + z * w)).abs() < 1e-9);
        }
    }

    #[test]
    fn draws_stay_within_limits_forever() {
        let rule = RotationRule {
            lattice: Lattice::new(5).unwrap(),
            active: [true, true, false],
            max_deviation: [3, 6, 0],
            max_change: [2, 1, 4],
            initial: Initial::Fixed(0),
        };
        let initial = rule.lattice.index([70, 3, 0]);
        let mut current = initial;
        let mut rng = stream(1, 2, 3);
        let mut seen = std::collections::HashSet::new();
        for _ in 0..100_000 {
            if let Some(next) = rule.draw(current, initial, &mut rng) {
                current = next;
            }
            assert!(rule.within_limits(current, initial));
            assert_eq!(rule.lattice.steps(current)[2], 0);
            seen.insert(current);
        }
        // Every orientation within the limits is reached: 7 × 13.
        assert_eq!(seen.len(), 7 * 13);
    }

    #[test]
    fn random_initial_orientations_cover_the_sphere_evenly() {
        // The body z axis after a uniform rotation is uniform on the sphere:
        // its z component is uniform in -1..1.
        let mut rng = stream(4, 5, 6);
        let mut bins = [0u32; 4];
        for _ in 0..40_000 {
            let r = uniform_rotation(&mut rng);
            let z = r[2][2];
            bins[(((z + 1.0) / 2.0 * 4.0) as usize).min(3)] += 1;
        }
        for b in bins {
            assert!((b as f64 - 10_000.0).abs() < 400.0, "{bins:?}");
        }
    }
}
