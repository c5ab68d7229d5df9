//! The scene's `[container]`: a vertical cylinder standing on the floor.
//! Every column whose centre lies outside its disc is fixed from the floor
//! to the top, so the packer sees it as a wall like any other voxel.

use crate::error::{Error, Result};
use crate::grid::Dims;
use serde::{Deserialize, Serialize};

/// `[container]`: a vertical cylinder inside the box.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContainerSpec {
    /// `"cylinder"`, the one shape so far.
    pub shape: String,
    /// Inner diameter in voxels (or give `radius`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diameter: Option<f64>,
    /// Inner radius in voxels (or give `diameter`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// Axis position `[x, y]` in voxels; default the box centre.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub centre: Option<[f64; 2]>,
}

/// A checked cylinder: the disc every free column lies in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cylinder {
    pub centre: [f64; 2],
    pub radius: f64,
}

impl Cylinder {
    /// Whether column (x, y), centred at (x + ½, y + ½), lies in the disc.
    pub fn holds(&self, x: u32, y: u32) -> bool {
        let dx = x as f64 + 0.5 - self.centre[0];
        let dy = y as f64 + 0.5 - self.centre[1];
        dx * dx + dy * dy <= self.radius * self.radius
    }

    /// The columns `[lo, hi)` along axis `a` (0 = x, 1 = y) that the disc
    /// can reach: its bounding square.
    pub fn span(&self, a: usize) -> [u32; 2] {
        let c = self.centre[a];
        let lo = (c - self.radius - 0.5).ceil().max(0.0) as u32;
        let hi = (c + self.radius - 0.5).floor().max(-1.0) as i64 + 1;
        [lo, hi.max(lo as i64) as u32]
    }
}

impl ContainerSpec {
    /// The cylinder in the box `d`, checked: a positive size, given once,
    /// and a disc inside the box; on a periodic axis it must stay a voxel
    /// off both faces, so nothing can wrap around it.
    pub fn cylinder(&self, d: &Dims) -> Result<Cylinder> {
        if self.shape != "cylinder" {
            return Err(Error::value(
                "container.shape",
                format!("unknown container `{}`; \"cylinder\"", self.shape),
            ));
        }
        let radius = match (self.diameter, self.radius) {
            (Some(d), None) => positive("container.diameter", d)? / 2.0,
            (None, Some(r)) => positive("container.radius", r)?,
            (Some(_), Some(_)) => {
                return Err(Error::value(
                    "container.radius",
                    "given together with container.diameter; give one of them",
                ));
            }
            (None, None) => {
                return Err(Error::value(
                    "container.diameter",
                    "missing; a cylinder needs diameter (or radius) in voxels",
                ));
            }
        };
        let centre = self
            .centre
            .unwrap_or([d.nx as f64 / 2.0, d.ny as f64 / 2.0]);
        let axes = [("x", d.nx, d.periodic_x), ("y", d.ny, d.periodic_y)];
        for (a, (name, n, periodic)) in axes.into_iter().enumerate() {
            let c = centre[a];
            if !c.is_finite() {
                return Err(Error::value(
                    "container.centre",
                    format!("{c} along {name}; a finite number of voxels"),
                ));
            }
            let margin = if periodic { 1.0 } else { 0.0 };
            let (lo, hi) = (c - radius, c + radius);
            if lo < margin || hi > n as f64 - margin {
                let room = if periodic {
                    format!(
                        "box.{name} is periodic, so the disc must stay inside {margin}..{} (a voxel off each face)",
                        n as f64 - margin
                    )
                } else {
                    format!("the box spans 0..{n} along {name} (walls)")
                };
                return Err(Error::value(
                    "container.diameter",
                    format!(
                        "a cylinder of diameter {} about {name} = {c} spans {lo}..{hi}, outside the box: {room}; \
                         at most {} here",
                        2.0 * radius,
                        2.0 * (c - margin).min(n as f64 - margin - c).max(0.0)
                    ),
                ));
            }
        }
        Ok(Cylinder { centre, radius })
    }
}

/// `v` if it is a finite size above 0.
fn positive(key: &str, v: f64) -> Result<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(Error::value(
            key,
            format!("{v}; a finite number of voxels > 0"),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn boxed(nx: u32, ny: u32, periodic_x: bool) -> Dims {
        Dims::new(nx, ny, 10, periodic_x, false)
    }

    fn spec(diameter: f64) -> ContainerSpec {
        ContainerSpec {
            shape: "cylinder".into(),
            diameter: Some(diameter),
            radius: None,
            centre: None,
        }
    }

    #[test]
    fn the_disc_holds_the_columns_within_its_radius() {
        let c = spec(10.0).cylinder(&boxed(20, 20, false)).unwrap();
        assert!(c.holds(10, 10) && c.holds(5, 10) && c.holds(14, 9));
        assert!(!c.holds(4, 10) && !c.holds(0, 0) && !c.holds(15, 15));
        assert_eq!(c.span(0), [5, 15]);
        let inside = (0..20)
            .flat_map(|y| (0..20).map(move |x| (x, y)))
            .filter(|&(x, y)| c.holds(x, y))
            .count();
        // About pi r^2 = 78.5.
        assert!((70..=90).contains(&inside), "{inside}");
    }

    #[test]
    fn a_disc_that_leaves_the_box_is_refused() {
        let e = spec(21.0)
            .cylinder(&boxed(20, 30, false))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("container.diameter") && e.contains("at most 20"),
            "{e}"
        );
        // On a periodic axis it must stay a voxel off both faces.
        let e = spec(20.0)
            .cylinder(&boxed(20, 30, true))
            .unwrap_err()
            .to_string();
        assert!(e.contains("periodic") && e.contains("at most 18"), "{e}");
        spec(18.0).cylinder(&boxed(20, 30, true)).unwrap();
        let mut both = spec(8.0);
        both.radius = Some(4.0);
        assert!(
            both.cylinder(&boxed(20, 20, false))
                .unwrap_err()
                .to_string()
                .contains("give one of them")
        );
        let mut cube = spec(8.0);
        cube.shape = "cube".into();
        assert!(
            cube.cylinder(&boxed(20, 20, false))
                .unwrap_err()
                .to_string()
                .contains("container.shape")
        );
    }
}
