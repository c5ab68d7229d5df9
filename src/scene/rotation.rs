//! A species' rotation block, checked, as the [`RotationRule`] its particles
//! turn by: the lattice, the angles the shape's symmetry leaves active, the
//! limits in lattice steps and the initial orientation.

use super::species::{InitialSpec, RotationSpec};
use crate::error::{Error, Result};
use crate::orient::{Initial, Lattice, RotationRule};
use crate::shape::ShapeSpec;

/// The rule of scene species `species` (with the rotation block `spec`) for
/// one of its shapes; `None` when it does not turn: a shape that every
/// rotation maps onto itself at voxel level, or limits that allow no
/// change.
pub fn rule(
    spec: &RotationSpec,
    species: usize,
    shape: &ShapeSpec,
) -> Result<Option<RotationRule>> {
    let key = |k: &str| format!("species[{species}].rotation.{k}");
    let lattice = Lattice::new(spec.step).ok_or_else(|| {
        Error::value(
            key("step"),
            format!(
                "{} degrees; it must divide 360 (e.g. 1, 2, 5, 10, 15)",
                spec.step
            ),
        )
    })?;
    for (a, &dev) in spec.max_deviation.iter().enumerate() {
        if dev > 180 {
            return Err(Error::value(
                key("max_deviation"),
                format!("{dev} degrees for angle {a}; at most 180 (free)"),
            ));
        }
    }
    let change = spec.max_change.unwrap_or(spec.step);
    if !change.is_multiple_of(spec.step) || change > 180 {
        return Err(Error::value(
            key("max_change"),
            format!(
                "{change} degrees; a multiple of step ({}) up to 180",
                spec.step
            ),
        ));
    }
    let initial = match &spec.initial {
        InitialSpec::Named(name) if name == "random" => Initial::Random,
        InitialSpec::Named(other) => {
            return Err(Error::value(
                key("initial"),
                format!("`{other}`; \"random\" or angles [a, b, c] in degrees"),
            ));
        }
        InitialSpec::Angles(angles) => {
            if let Some(a) = angles.iter().find(|&&a| a % spec.step != 0 || a >= 360) {
                return Err(Error::value(
                    key("initial"),
                    format!(
                        "angle {a}; angles must be multiples of step ({}) below 360",
                        spec.step
                    ),
                ));
            }
            Initial::Fixed(lattice.index(angles.map(|a| a / spec.step)))
        }
    };
    let thinnest = shape.extent().into_iter().fold(f64::INFINITY, f64::min);
    if thinnest < 2.0 {
        return Err(Error::value(
            format!("species[{species}].rotation"),
            format!(
                "the shape is {thinnest} voxel(s) thin; digitised at turned orientations a shape under 2 voxels thick \
                 breaks apart, vanishes or doubles its volume, so it cannot turn: make its thinnest extent at least 2 \
                 voxels or remove the rotation block"
            ),
        ));
    }
    let Some(active) = shape.active_angles() else {
        return Ok(None);
    };
    let rule = RotationRule {
        lattice,
        active,
        max_deviation: spec.max_deviation.map(|d| d / spec.step),
        max_change: [change / spec.step; 3],
        initial,
    };
    let turned_at_entry = match initial {
        Initial::Random => true,
        Initial::Fixed(i) => rule.mask_inactive(i) != 0,
    };
    Ok((rule.rotates() || turned_at_entry).then_some(rule))
}

#[cfg(test)]
mod tests {
    use crate::{Error, Setup};

    #[test]
    fn a_step_of_zero_is_refused_not_divided_by() {
        let text = "[box]\nnx = 40\nny = 40\nnz = 40\n[[species]]\nshape = \"cuboid\"\n\
                    size = [8, 4, 4]\ncount = 10\n[species.rotation]\nstep = 0\n";
        let e = Setup::parse(text).unwrap_err();
        assert!(
            matches!(e, Error::SceneValue { ref key, .. } if key == "species[0].rotation.step"),
            "{e}"
        );
    }
}
