//! The scene file: what to pack and how. Parsed from TOML with serde
//! (unknown keys are rejected), then validated into limits the engine relies
//! on. Every key, its unit and its default is listed in the README's scene
//! reference.

use crate::error::{Error, Result};
use crate::shape::ShapeSpec;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The largest extent of one particle along any axis, in voxels. Sprite
/// offsets are stored as `i16`.
pub const MAX_PARTICLE_EXTENT: u32 = 30_000;

/// A whole scene, as read from its TOML file.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Seed of every random stream of the run.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Probability (0..=1) that the upward part of a move is kept.
    #[serde(default = "default_rebound")]
    pub rebound: f64,
    #[serde(rename = "box")]
    pub box_: BoxSpec,
    #[serde(default)]
    pub insertion: Insertion,
    #[serde(default)]
    pub stop: StopRule,
    #[serde(default)]
    pub output: OutputSpec,
    pub species: Vec<Species>,
}

fn default_seed() -> u64 {
    1
}
fn default_rebound() -> f64 {
    0.1
}

/// The box: size in voxels and the boundary of each horizontal axis. The
/// floor (z = 0) is solid; the box ends at z = nz.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxSpec {
    pub nx: u32,
    pub ny: u32,
    pub nz: u32,
    #[serde(default)]
    pub x: Boundary,
    #[serde(default)]
    pub y: Boundary,
}

/// What happens at the two faces of a horizontal axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Boundary {
    /// A particle leaving one face enters at the other.
    #[default]
    Periodic,
    /// A solid wall: a move into it is rejected.
    Wall,
}

/// How particles enter the box.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Insertion {
    /// Particles that enter at each insertion event.
    pub per_event: u32,
    /// Steps between insertion events (1 = every step).
    pub every: u64,
    /// Random (x, y) positions tried per particle before it waits for the
    /// next event.
    pub attempts: u32,
    /// Consecutive insertion events with no particle placed after which the
    /// run stops as "box full".
    pub give_up_after: u64,
}

impl Default for Insertion {
    fn default() -> Self {
        Insertion {
            per_event: 1,
            every: 1,
            attempts: 20,
            give_up_after: 200,
        }
    }
}

/// When the run ends.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StopRule {
    /// Hard limit on time steps.
    pub max_steps: u64,
    /// Steps over which the bed's mean height is compared.
    pub settle_window: u64,
    /// The bed is settled when, after all particles entered, its mean
    /// particle height fell by less than this many voxels over one window.
    pub settle_tolerance: f64,
}

impl Default for StopRule {
    fn default() -> Self {
        StopRule {
            max_steps: 200_000,
            settle_window: 200,
            settle_tolerance: 0.05,
        }
    }
}

/// Options of the results written at the end.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputSpec {
    /// Margin in voxels between the bulk region and the floor, the walls and
    /// the bed surface. Default: twice the largest particle extent.
    pub bulk_margin: Option<u32>,
}

/// One kind of particle: a shape, its size and how many enter.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Species {
    #[serde(default)]
    pub name: Option<String>,
    /// `sphere`, `ellipsoid`, `cuboid` or `cylinder`.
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
    /// Number of particles of this species.
    pub count: u32,
}

impl Scene {
    /// Reads and validates a scene file.
    pub fn load(path: &Path) -> Result<Scene> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let scene = Scene::parse(&text).map_err(|e| match e {
            Error::SceneSyntax { message, .. } => Error::SceneSyntax {
                path: path.to_path_buf(),
                message,
            },
            other => other,
        })?;
        Ok(scene)
    }

    /// Parses and validates scene text.
    pub fn parse(text: &str) -> Result<Scene> {
        let scene: Scene = toml::from_str(text).map_err(|e| Error::SceneSyntax {
            path: "<scene>".into(),
            message: e.to_string(),
        })?;
        scene.validate()?;
        Ok(scene)
    }

    /// Checks every value against its limit.
    pub fn validate(&self) -> Result<()> {
        if !(0.0..=1.0).contains(&self.rebound) {
            return Err(Error::value(
                "rebound",
                format!("{} is outside 0..=1 (a probability)", self.rebound),
            ));
        }
        let b = &self.box_;
        for (key, n) in [("box.nx", b.nx), ("box.ny", b.ny), ("box.nz", b.nz)] {
            if n < 2 {
                return Err(Error::value(key, format!("{n} voxels; at least 2")));
            }
        }
        if self.insertion.per_event == 0 {
            return Err(Error::value("insertion.per_event", "0; at least 1"));
        }
        if self.insertion.every == 0 {
            return Err(Error::value("insertion.every", "0; at least 1"));
        }
        if self.insertion.attempts == 0 {
            return Err(Error::value("insertion.attempts", "0; at least 1"));
        }
        if self.insertion.give_up_after == 0 {
            return Err(Error::value("insertion.give_up_after", "0; at least 1"));
        }
        if self.stop.max_steps == 0 {
            return Err(Error::value("stop.max_steps", "0; at least 1"));
        }
        if self.stop.settle_window == 0 {
            return Err(Error::value("stop.settle_window", "0; at least 1"));
        }
        if !(self.stop.settle_tolerance.is_finite() && self.stop.settle_tolerance >= 0.0) {
            return Err(Error::value(
                "stop.settle_tolerance",
                format!("{}; a finite value >= 0", self.stop.settle_tolerance),
            ));
        }
        if self.species.is_empty() {
            return Err(Error::value("species", "no species; at least one"));
        }
        if self.total_particles() == 0 {
            return Err(Error::value("species.count", "all counts are 0; at least one particle"));
        }
        for i in 0..self.species.len() {
            let map = self.shape_spec(i)?.voxelise();
            let key = |k: &str| format!("species[{i}].{k}");
            if map.count() == 0 {
                return Err(Error::value(
                    key("shape"),
                    "the shape holds no voxel centre; make it larger",
                ));
            }
            let ext = map.extent();
            for (axis, e) in ext.iter().enumerate() {
                if *e > MAX_PARTICLE_EXTENT {
                    return Err(Error::value(
                        key("size"),
                        format!("extent {e} voxels; at most {MAX_PARTICLE_EXTENT}"),
                    ));
                }
                let (n, name) = [(b.nx, "nx"), (b.ny, "ny"), (b.nz, "nz")][axis];
                // One free voxel is needed for the ±1 moves of the rule.
                if *e + 1 > n {
                    return Err(Error::value(
                        key("size"),
                        format!(
                            "the particle is {e} voxels along {}, so box.{name} must be at least {} (it is {n})",
                            ["x", "y", "z"][axis],
                            e + 1
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The analytic shape of species `i`, checked for the keys it needs.
    pub fn shape_spec(&self, i: usize) -> Result<ShapeSpec> {
        let s = &self.species[i];
        let key = |k: &str| format!("species[{i}].{k}");
        let positive = |k: &str, v: Option<f64>| -> Result<f64> {
            match v {
                None => Err(Error::value(key(k), format!("missing; a {} needs it", s.shape))),
                Some(v) if !(v.is_finite() && v > 0.0) => Err(Error::value(
                    key(k),
                    format!("{v}; a size must be a finite number of voxels > 0"),
                )),
                Some(v) => Ok(v),
            }
        };
        let unused = |k: &str, present: bool| -> Result<()> {
            if present {
                Err(Error::value(key(k), format!("does not apply to a {}", s.shape)))
            } else {
                Ok(())
            }
        };
        let size3 = |k: &str| -> Result<[f64; 3]> {
            let v = s.size.ok_or_else(|| Error::value(key(k), format!("missing; a {} needs [x, y, z]", s.shape)))?;
            for c in v {
                positive(k, Some(c))?;
            }
            Ok(v)
        };
        match s.shape.as_str() {
            "sphere" => {
                unused("size", s.size.is_some())?;
                unused("length", s.length.is_some())?;
                Ok(ShapeSpec::Sphere {
                    diameter: positive("diameter", s.diameter)?,
                })
            }
            "ellipsoid" | "cuboid" => {
                unused("diameter", s.diameter.is_some())?;
                unused("length", s.length.is_some())?;
                let size = size3("size")?;
                Ok(if s.shape == "ellipsoid" {
                    ShapeSpec::Ellipsoid { size }
                } else {
                    ShapeSpec::Cuboid { size }
                })
            }
            "cylinder" => {
                unused("size", s.size.is_some())?;
                Ok(ShapeSpec::Cylinder {
                    diameter: positive("diameter", s.diameter)?,
                    length: positive("length", s.length)?,
                })
            }
            other => Err(Error::value(
                key("shape"),
                format!("unknown shape `{other}`; one of sphere, ellipsoid, cuboid, cylinder"),
            )),
        }
    }

    /// The display name of species `i`.
    pub fn species_name(&self, i: usize) -> String {
        self.species[i]
            .name
            .clone()
            .unwrap_or_else(|| format!("{}{}", self.species[i].shape, i))
    }

    /// Particles of all species together.
    pub fn total_particles(&self) -> u64 {
        self.species.iter().map(|s| s.count as u64).sum()
    }
}
