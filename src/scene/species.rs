//! One species as the scene file gives it: its shape keys, size or size
//! distribution, count or mixture fraction, and rotation block; and the
//! shape keys of a species or of a union's part, borrowed as one [`Keys`]
//! for [`super::keys::shape_of`].

use serde::{Deserialize, Serialize};
use std::path::Path;

/// One kind of particle: a shape, its size and how many enter.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Species {
    #[serde(default)]
    pub name: Option<String>,
    /// One of [`super::keys::SHAPES`].
    pub shape: String,
    /// Diameter in voxels (sphere, cylinder).
    #[serde(default)]
    pub diameter: Option<f64>,
    /// Full extents along x, y, z in voxels (ellipsoid, cuboid).
    #[serde(default)]
    pub size: Option<[f64; 3]>,
    /// Length along z in voxels (cylinder).
    #[serde(default)]
    pub length: Option<f64>,
    /// Number of particles of this species (0 with a `[mixture]`).
    #[serde(default)]
    pub count: u32,
    /// Share of the `[mixture]`'s particles, by its weight.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fraction: Option<f64>,
    /// Shape file of an `stl` or `voxels` shape, relative to the scene file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<std::path::PathBuf>,
    /// Voxels per mesh unit (stl) or per file voxel (voxels; default 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale: Option<f64>,
    /// Superellipsoid exponents `[e1, e2]` (z, and the x-y plane).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub exponents: Option<[f64; 2]>,
    /// Rhombohedron edge length in voxels.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub edge: Option<f64>,
    /// Rhombohedron angle between edges in degrees (default 101.9, calcite).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub angle: Option<f64>,
    /// Parts of a union.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parts: Option<Vec<PartKeys>>,
    /// A shape file whose voxels are not one piece: `"error"` (default) or
    /// `"warn"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pieces: Option<String>,
    /// A size distribution (equivalent-sphere diameters); omitted: one size.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sizes: Option<crate::sizes::SizeSpec>,
    /// How the particles turn; omitted: they keep the reference orientation.
    #[serde(default)]
    pub rotation: Option<RotationSpec>,
}

/// A species' rotation block: angles in whole degrees, measured as the
/// angles `(a, b, c)` of `R = Rx(a)·Ry(b)·Rz(c)` (see the `orient` module).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotationSpec {
    /// Angular step of the orientation lattice; must divide 360.
    #[serde(default = "default_rotation_step")]
    pub step: u32,
    /// Largest deviation per angle from the particle's initial orientation,
    /// 0..=180 (180 = free).
    #[serde(default = "default_max_deviation")]
    pub max_deviation: [u32; 3],
    /// Largest change per angle in one time step, a multiple of `step`
    /// (default: one step).
    #[serde(default)]
    pub max_change: Option<u32>,
    /// `"random"` (uniform over all orientations, rounded to the lattice)
    /// or fixed angles `[a, b, c]`, multiples of `step`.
    #[serde(default = "default_initial")]
    pub initial: InitialSpec,
}

fn default_rotation_step() -> u32 {
    10
}
fn default_max_deviation() -> [u32; 3] {
    [180, 180, 180]
}
fn default_initial() -> InitialSpec {
    InitialSpec::Angles([0, 0, 0])
}

/// The initial orientation as written in the scene.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(untagged)]
pub enum InitialSpec {
    Named(String),
    Angles([u32; 3]),
}

/// One part of a `union`: an analytic shape and where its centre lies.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PartKeys {
    pub shape: String,
    #[serde(default)]
    pub diameter: Option<f64>,
    #[serde(default)]
    pub size: Option<[f64; 3]>,
    #[serde(default)]
    pub length: Option<f64>,
    #[serde(default)]
    pub exponents: Option<[f64; 2]>,
    #[serde(default)]
    pub edge: Option<f64>,
    #[serde(default)]
    pub angle: Option<f64>,
    /// Centre of the part, in voxels, in the union's own frame.
    #[serde(default)]
    pub at: [f64; 3],
}

/// The shape keys of a species or a part, borrowed.
pub struct Keys<'a> {
    pub shape: &'a str,
    pub diameter: Option<f64>,
    pub size: Option<[f64; 3]>,
    pub length: Option<f64>,
    pub exponents: Option<[f64; 2]>,
    pub edge: Option<f64>,
    pub angle: Option<f64>,
    pub file: Option<&'a Path>,
    pub scale: Option<f64>,
    pub parts: Option<&'a [PartKeys]>,
}

impl PartKeys {
    pub fn keys(&self) -> Keys<'_> {
        Keys {
            shape: &self.shape,
            diameter: self.diameter,
            size: self.size,
            length: self.length,
            exponents: self.exponents,
            edge: self.edge,
            angle: self.angle,
            file: None,
            scale: None,
            parts: None,
        }
    }
}

impl Species {
    /// The species' shape keys.
    pub fn keys(&self) -> Keys<'_> {
        Keys {
            shape: &self.shape,
            diameter: self.diameter,
            size: self.size,
            length: self.length,
            exponents: self.exponents,
            edge: self.edge,
            angle: self.angle,
            file: self.file.as_deref(),
            scale: self.scale,
            parts: self.parts.as_deref(),
        }
    }
}
