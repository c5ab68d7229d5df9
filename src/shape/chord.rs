//! Chords of the convex analytic shapes: the interval of a line that lies
//! inside, computed in closed form. It only brackets the exact answer; the
//! voxel-centre test decides each voxel, so rounding here never changes a
//! map.

use super::{ShapeSpec, analytic};

/// The parameters `t` for which `start + t·dir` (body coordinates) lies
/// inside `shape`, as an interval, or `None` when the line misses it by
/// more than rounding. `shape` must be convex and analytic.
pub(super) fn chord(shape: &ShapeSpec, start: [f64; 3], dir: [f64; 3]) -> Option<(f64, f64)> {
    match *shape {
        ShapeSpec::Sphere { diameter } => {
            let size = [diameter; 3];
            chord(&ShapeSpec::Ellipsoid { size }, start, dir)
        }
        ShapeSpec::Ellipsoid { size } => {
            let h = size.map(|s| s / 2.0);
            let a: f64 = (0..3).map(|i| (dir[i] / h[i]).powi(2)).sum();
            let b: f64 = (0..3)
                .map(|i| 2.0 * start[i] * dir[i] / (h[i] * h[i]))
                .sum();
            let c: f64 = (0..3).map(|i| (start[i] / h[i]).powi(2)).sum::<f64>() - 1.0;
            quadratic(a, b, c)
        }
        ShapeSpec::Cuboid { size } => boxed(start, dir, size.map(|s| s / 2.0)),
        ShapeSpec::Rhombohedron { edge, angle } => {
            // In edge coordinates the rhombohedron is the cube |u| <= ½.
            let m = analytic::rhombohedron_inverse(edge, angle);
            let apply = |v: [f64; 3]| -> [f64; 3] {
                std::array::from_fn(|i| m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2])
            };
            boxed(apply(start), apply(dir), [0.5; 3])
        }
        ShapeSpec::Cylinder { diameter, length } => {
            let r = diameter / 2.0;
            let a = dir[0] * dir[0] + dir[1] * dir[1];
            let radial = if a < 1e-12 {
                let inside = start[0] * start[0] + start[1] * start[1] <= r * r + 1e-9;
                inside.then_some((f64::NEG_INFINITY, f64::INFINITY))?
            } else {
                let b = 2.0 * (start[0] * dir[0] + start[1] * dir[1]);
                let c = start[0] * start[0] + start[1] * start[1] - r * r;
                quadratic(a, b, c)?
            };
            meet(radial, slab(start, dir, 2, length / 2.0)?)
        }
        // Not convex or not analytic: the caller scans the whole row.
        _ => Some((f64::NEG_INFINITY, f64::INFINITY)),
    }
}

/// t with a·t² + b·t + c <= 0, a > 0; a near-tangent line counts.
fn quadratic(a: f64, b: f64, c: f64) -> Option<(f64, f64)> {
    let disc = b * b - 4.0 * a * c;
    if disc < -1e-9 * (b * b + (4.0 * a * c).abs()).max(1e-300) {
        return None;
    }
    let root = disc.max(0.0).sqrt();
    Some(((-b - root) / (2.0 * a), (-b + root) / (2.0 * a)))
}

/// t with |start[axis] + t·dir[axis]| <= half.
fn slab(start: [f64; 3], dir: [f64; 3], axis: usize, half: f64) -> Option<(f64, f64)> {
    if dir[axis].abs() < 1e-12 {
        return (start[axis].abs() <= half + 1e-9).then_some((f64::NEG_INFINITY, f64::INFINITY));
    }
    let (u, v) = (
        (-half - start[axis]) / dir[axis],
        (half - start[axis]) / dir[axis],
    );
    Some((u.min(v), u.max(v)))
}

/// The common part of two intervals.
fn meet(a: (f64, f64), b: (f64, f64)) -> Option<(f64, f64)> {
    let (lo, hi) = (a.0.max(b.0), a.1.min(b.1));
    (lo <= hi + 1e-9).then_some((lo, hi.max(lo)))
}

/// t inside the axis-aligned box of half sides `half`.
fn boxed(start: [f64; 3], dir: [f64; 3], half: [f64; 3]) -> Option<(f64, f64)> {
    let x = slab(start, dir, 0, half[0])?;
    let y = meet(x, slab(start, dir, 1, half[1])?)?;
    meet(y, slab(start, dir, 2, half[2])?)
}
