//! The length unit of a picture's axes, as data: its name for the axis
//! titles and its length per voxel for the tick values. The default is the
//! voxel itself; a scene's physical unit (a voxel size in micrometres, say)
//! plugs in here without changing the charts.

/// The unit of lengths on a picture's axes.
#[derive(Debug, Clone, PartialEq)]
pub struct LengthUnit {
    /// As written in an axis title: "voxels", "µm".
    pub name: String,
    /// The length of one voxel in this unit (1 for voxels).
    pub per_voxel: f64,
}

impl Default for LengthUnit {
    fn default() -> LengthUnit {
        LengthUnit {
            name: "voxels".into(),
            per_voxel: 1.0,
        }
    }
}

impl LengthUnit {
    /// An axis title: `what` and the unit in parentheses, with `extra`
    /// words after the unit ("z (voxels, up)").
    pub fn axis(&self, what: &str, extra: &str) -> String {
        if extra.is_empty() {
            format!("{what} ({})", self.name)
        } else {
            format!("{what} ({}, {extra})", self.name)
        }
    }

    /// Where voxel layer `index` of `axis` lies: "y = 30" in voxels, else
    /// its centre in the unit with the layer ("y = 76.25 um (voxel 30)").
    pub fn at(&self, axis: &str, index: u32) -> String {
        if *self == LengthUnit::default() {
            format!("{axis} = {index}")
        } else {
            let centre = self.length(index as f64 + 0.5);
            format!("{axis} = {centre} {} (voxel {index})", self.name)
        }
    }

    /// `voxels` voxels in this unit.
    pub fn length(&self, voxels: f64) -> f64 {
        voxels * self.per_voxel
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_is_the_voxel_and_another_unit_scales() {
        let v = LengthUnit::default();
        assert_eq!(v.axis("x", ""), "x (voxels)");
        assert_eq!(v.axis("z", "up"), "z (voxels, up)");
        assert_eq!(v.length(12.0), 12.0);
        let um = LengthUnit {
            name: "µm".into(),
            per_voxel: 2.5,
        };
        assert_eq!(um.axis("x", ""), "x (µm)");
        assert_eq!(um.length(12.0), 30.0);
        assert_eq!(v.at("y", 30), "y = 30");
        assert_eq!(um.at("y", 30), "y = 76.25 µm (voxel 30)");
    }
}
