//! The physical size of a voxel: the scene's `[box] voxel_size` and `unit`
//! (default 1 `voxel`), checked once into a [`Units`] that the exports'
//! headers, `summary.json`, the CSV tables and the pictures' axes read.
//! Lengths inside voxpack (the scene's keys, the engine, the statistics)
//! stay in voxels; only what is written for other tools is scaled.

use crate::error::{Error, Result};
use crate::limits::{MAX_UNIT_CHARS, MAX_VOXEL_SIZE, MIN_VOXEL_SIZE};
use serde::Serialize;

/// The unit of a scene without `[box] unit`.
pub const DEFAULT_UNIT: &str = "voxel";

/// The edge length of a voxel in a named unit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Units {
    /// Edge length of a voxel, in `unit`.
    pub voxel_size: f64,
    /// The unit of lengths, e.g. `um`, `mm`; `voxel` when none is given.
    pub unit: String,
}

impl Default for Units {
    fn default() -> Units {
        Units {
            voxel_size: 1.0,
            unit: DEFAULT_UNIT.into(),
        }
    }
}

impl Units {
    /// The units of the scene keys `[box] voxel_size` and `unit` (each
    /// optional), or an error naming the key, its value and the limit.
    pub fn new(voxel_size: Option<f64>, unit: Option<&str>) -> Result<Units> {
        let size = voxel_size.unwrap_or(1.0);
        if !(size.is_finite() && (MIN_VOXEL_SIZE..=MAX_VOXEL_SIZE).contains(&size)) {
            return Err(Error::value(
                "box.voxel_size",
                format!(
                    "{size}; a finite length > 0, from {MIN_VOXEL_SIZE:e} to {MAX_VOXEL_SIZE:e}"
                ),
            ));
        }
        let unit = unit.unwrap_or(DEFAULT_UNIT);
        let allowed = |c: char| c.is_ascii_alphanumeric() || matches!(c, '_' | '.' | '-');
        if unit.is_empty() || unit.chars().count() > MAX_UNIT_CHARS || !unit.chars().all(allowed) {
            let shown: String = unit.chars().take(40).collect();
            return Err(Error::value(
                "box.unit",
                format!(
                    "`{}`; 1 to {MAX_UNIT_CHARS} ASCII letters, digits, `_`, `.` or `-` (e.g. \"um\", \"mm\")",
                    shown.escape_debug()
                ),
            ));
        }
        Ok(Units {
            voxel_size: size,
            unit: unit.into(),
        })
    }

    /// Whether these are the default units (1 voxel).
    pub fn is_voxels(&self) -> bool {
        *self == Units::default()
    }

    /// `voxels` voxels in the unit.
    pub fn length(&self, voxels: f64) -> f64 {
        voxels * self.voxel_size
    }

    /// The size of a voxel in words: `1 voxel = 2.5 um`.
    pub fn describe(&self) -> String {
        format!("1 voxel = {} {}", self.voxel_size, self.unit)
    }

    /// An axis label with its unit, e.g. `z (um)`; in voxels without units.
    pub fn axis_label(&self, axis: &str) -> String {
        if self.is_voxels() {
            format!("{axis} (voxels)")
        } else {
            format!("{axis} ({})", self.unit)
        }
    }

    /// The line that starts every CSV table of a run with units given
    /// (none without): what a voxel is, and that the table's lengths stay
    /// in voxels. Readers skip it as a comment (`comment="#"`).
    pub fn csv_line(&self) -> Option<String> {
        (!self.is_voxels()).then(|| {
            format!(
                "# {}; lengths in this table are in voxels (voxpack [box] voxel_size, unit)\n",
                self.describe()
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_one_voxel_and_bad_values_name_their_key() {
        let u = Units::new(None, None).unwrap();
        assert!(u.is_voxels());
        assert_eq!(u.csv_line(), None);
        assert_eq!(u.axis_label("z"), "z (voxels)");
        let u = Units::new(Some(2.5), Some("um")).unwrap();
        assert_eq!(u.length(4.0), 10.0);
        assert_eq!(u.describe(), "1 voxel = 2.5 um");
        assert_eq!(u.axis_label("x"), "x (um)");
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY, 1e-40, 1e31] {
            let e = Units::new(Some(bad), None).unwrap_err().to_string();
            assert!(e.contains("box.voxel_size"), "{e}");
        }
        for bad in ["", "u m", "\"um\"", "µm", "abcdefghijklmnopq", "a\nb"] {
            let e = Units::new(None, Some(bad)).unwrap_err().to_string();
            assert!(e.contains("box.unit") && !e.contains('\n'), "{e}");
        }
    }
}
