//! The scene file: what to pack and how. Parsed from TOML with serde
//! (unknown keys are rejected), then validated into limits the engine relies
//! on. Every key, its unit and its default is listed in the README's scene
//! reference.

use crate::error::{Error, Result};
use crate::orient::{Initial, Lattice, RotationRule};
use crate::shape::ShapeSpec;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The largest extent of one particle along any axis, in voxels. Sprite
/// offsets are stored as `i16`.
pub const MAX_PARTICLE_EXTENT: u32 = 30_000;

/// The largest box side, in voxels.
pub const MAX_BOX_SIDE: u32 = 1 << 30;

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
    #[serde(default)]
    pub checkpoint: CheckpointSpec,
    /// Periods of shaking; omitted: none.
    #[serde(default)]
    pub vibration: Option<Vibration>,
    /// A cylindrical container (fixed voxels outside it); omitted: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub container: Option<crate::fixed::ContainerSpec>,
    /// A base surface (fixed voxels below it); omitted: the flat floor.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base: Option<crate::fixed::BaseSpec>,
    /// A mixture of species by fractions of a total; omitted: each
    /// species gives its `count`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mixture: Option<crate::sizes::Mixture>,
    /// Skipping particles that nothing near has moved for a while; omitted:
    /// every particle tries a move every step.
    #[serde(default)]
    pub sleeping: Option<Sleeping>,
    /// The species as the scene file gives them.
    #[serde(rename = "species")]
    pub requested: Vec<Species>,
    /// The species the engine packs: the scene's species expanded into
    /// size classes by [`Scene::validate`] (one class per species without
    /// a size distribution); [`Species::class`] says which each comes from.
    #[serde(skip)]
    pub species: Vec<Species>,
    /// Warnings found by [`Scene::validate`] (e.g. a shape file in pieces).
    #[serde(skip)]
    pub warnings: Vec<String>,
}

/// Sleeping: a particle whose surroundings (the cells of a coarse grid that
/// its reach overlaps) saw no accepted move, its own included, for `after`
/// steps is skipped until a move touches one of those cells again.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sleeping {
    /// Quiet steps after which a particle sleeps.
    #[serde(default = "default_sleep_after")]
    pub after: u64,
    /// Side of a cell of the change-stamp grid, in voxels.
    #[serde(default = "default_sleep_cell")]
    pub cell: u32,
}

fn default_sleep_after() -> u64 {
    100
}
fn default_sleep_cell() -> u32 {
    16
}

/// Periods of shaking, as in DigiPac: from step `start`, every `every`
/// steps the box shakes for `duration` steps, with its own rebound
/// probability and upward kicks.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vibration {
    /// Steps between the starts of two shaking periods.
    pub every: u64,
    /// Steps a shaking period lasts (at most `every`).
    pub duration: u64,
    /// First step of the first period.
    #[serde(default)]
    pub start: u64,
    /// Rebound probability while shaking (default: the scene's `rebound`).
    #[serde(default)]
    pub rebound: Option<f64>,
    /// Probability that a particle's trial move is an upward kick (z part
    /// +1, whatever the rebound rule) while shaking.
    #[serde(default)]
    pub kick: f64,
}

impl Vibration {
    /// Whether the box shakes at `step`.
    pub fn shaking(&self, step: u64) -> bool {
        step >= self.start && (step - self.start) % self.every < self.duration
    }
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

/// When a run writes a checkpoint into its folder (besides at the start,
/// on Ctrl-C and at the end). `voxpack run` and `voxpack resume` flags
/// override both. Checkpoints never change the result.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CheckpointSpec {
    /// Steps between checkpoints; 0 = not by step count.
    pub every_steps: u64,
    /// Seconds of wall-clock time between checkpoints; 0 = not by time.
    pub every_seconds: f64,
}

impl Default for CheckpointSpec {
    fn default() -> Self {
        CheckpointSpec {
            every_steps: 0,
            every_seconds: 300.0,
        }
    }
}

impl CheckpointSpec {
    /// Checks the values (every step count is valid); `seconds_key` names
    /// the interval in the error: the scene key, or the flag that set it.
    pub fn validate(&self, seconds_key: &str) -> Result<()> {
        if !(self.every_seconds.is_finite() && self.every_seconds >= 0.0) {
            return Err(Error::value(
                seconds_key,
                format!(
                    "{}; a finite number of seconds >= 0 (0 = not by time)",
                    self.every_seconds
                ),
            ));
        }
        Ok(())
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
    /// One of [`crate::shape::keys::SHAPES`].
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
    pub parts: Option<Vec<crate::shape::keys::PartKeys>>,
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
    /// Set on the engine's species (size classes) by validation.
    #[serde(skip)]
    pub class: Option<crate::sizes::classes::Class>,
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

impl Scene {
    /// Reads and validates a scene file.
    pub fn load(path: &Path) -> Result<Scene> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let dir = path.parent().unwrap_or(Path::new(""));
        let scene = Scene::parse_in(&text, dir).map_err(|e| match e {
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
        Scene::parse_in(text, Path::new(""))
    }

    /// Parses and validates scene text whose file paths (a base map, an
    /// earlier run) are relative to the folder `dir`.
    pub fn parse_in(text: &str, dir: &Path) -> Result<Scene> {
        let mut scene: Scene = toml::from_str(text).map_err(|e| Error::SceneSyntax {
            path: "<scene>".into(),
            message: e.to_string(),
        })?;
        if let Some(base) = &mut scene.base {
            base.resolve(dir, &scene.box_)?;
        }
        // Shape files become absolute, so the scene copy in a run folder
        // names the same files.
        for s in &mut scene.requested {
            if let Some(f) = &s.file {
                s.file = Some(crate::shape::keys::resolve(f, dir));
            }
        }
        scene.validate()?;
        Ok(scene)
    }

    /// Checks every value against its limit, and draws the species' sizes
    /// from the seed into the size classes the engine packs
    /// ([`Scene::species`]).
    pub fn validate(&mut self) -> Result<()> {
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
            // Anchors are stored as i32 and may lie a particle's size outside.
            if n > MAX_BOX_SIDE {
                return Err(Error::value(
                    key,
                    format!("{n} voxels; at most {MAX_BOX_SIDE}"),
                ));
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
        self.checkpoint.validate("checkpoint.every_seconds")?;
        if let Some(v) = &self.vibration {
            if v.every == 0 {
                return Err(Error::value("vibration.every", "0; at least 1"));
            }
            if v.duration == 0 || v.duration > v.every {
                return Err(Error::value(
                    "vibration.duration",
                    format!(
                        "{}; between 1 and vibration.every ({})",
                        v.duration, v.every
                    ),
                ));
            }
            if let Some(r) = v.rebound
                && !(0.0..=1.0).contains(&r)
            {
                return Err(Error::value(
                    "vibration.rebound",
                    format!("{r} is outside 0..=1 (a probability)"),
                ));
            }
            if !(0.0..=1.0).contains(&v.kick) {
                return Err(Error::value(
                    "vibration.kick",
                    format!("{} is outside 0..=1 (a probability)", v.kick),
                ));
            }
        }
        if let Some(s) = &self.sleeping {
            if s.after == 0 || s.after > u32::MAX as u64 / 2 {
                return Err(Error::value(
                    "sleeping.after",
                    format!("{}; between 1 and {}", s.after, u32::MAX / 2),
                ));
            }
            if !(4..=1024).contains(&s.cell) {
                return Err(Error::value(
                    "sleeping.cell",
                    format!("{}; between 4 and 1024 voxels", s.cell),
                ));
            }
        }
        if self.requested.is_empty() {
            return Err(Error::value("species", "no species; at least one"));
        }
        self.species = crate::sizes::classes::expand(self)?;
        self.warnings = crate::shape::keys::check_pieces(self)?;
        if self.total_particles() == 0 {
            return Err(Error::value(
                "species.count",
                "all counts are 0; at least one particle",
            ));
        }
        for i in 0..self.species.len() {
            self.rotation_rule(i)?;
            let map = self.shape_spec(i)?.voxelise();
            let key = |k: &str| format!("species[{}].{k}", self.owner(i));
            if map.count() == 0 {
                return Err(Error::value(
                    key("shape"),
                    "the shape holds no voxel centre; make it larger",
                ));
            }
            // A turning particle may reach as far as its bounding sphere.
            let ext = match self.rotation_rule(i)? {
                None => map.extent(),
                Some(_) => {
                    let d = self
                        .shape_spec(i)?
                        .extent()
                        .iter()
                        .map(|e| e * e)
                        .sum::<f64>()
                        .sqrt();
                    [d.ceil() as u32 + 1; 3]
                }
            };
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
        // The container and the base: inside the box, room for every species.
        crate::fixed::Fixed::of_scene(self)?;
        Ok(())
    }

    /// The scene species that engine species (size class) `i` comes from.
    pub fn owner(&self, i: usize) -> usize {
        self.species[i].class.as_ref().map_or(i, |c| c.owner)
    }

    /// The shape of engine species (size class) `i`, checked for the keys
    /// it needs (see [`crate::shape::keys`]).
    pub fn shape_spec(&self, i: usize) -> Result<ShapeSpec> {
        match &self.species[i].class {
            Some(c) => Ok(c.shape.clone()),
            None => Ok(crate::sizes::classes::base(&self.species[i], i)?.0),
        }
    }

    /// The rotation rule of species `i`, checked; `None` when it does not
    /// turn: no rotation block, a sphere (which a rotation maps onto itself
    /// at voxel level), or limits that allow no change.
    pub fn rotation_rule(&self, i: usize) -> Result<Option<RotationRule>> {
        let Some(spec) = &self.species[i].rotation else {
            return Ok(None);
        };
        let owner = self.owner(i);
        let key = |k: &str| format!("species[{owner}].rotation.{k}");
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
        if change % spec.step != 0 || change > 180 {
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
        // Angles about which the shape is symmetric at voxel level change
        // nothing: the body turns about its own z first (Rz), so an
        // axisymmetric body along z ignores c.
        let shape = self.shape_spec(i)?;
        let thinnest = shape.extent().into_iter().fold(f64::INFINITY, f64::min);
        if thinnest < 2.0 {
            return Err(Error::value(
                format!("species[{owner}].rotation"),
                format!(
                    "the shape is {thinnest} voxel(s) thin; digitised at turned orientations a shape under 2 voxels thick \
                     breaks apart, vanishes or doubles its volume, so it cannot turn: make its thinnest extent at least 2 \
                     voxels or remove the rotation block"
                ),
            ));
        }
        let active = match shape {
            ShapeSpec::Sphere { .. } => return Ok(None),
            ShapeSpec::Cylinder { .. } => [true, true, false],
            ShapeSpec::Ellipsoid { size } if size[0] == size[1] => [true, true, false],
            ShapeSpec::Superellipsoid { size, exponents }
                if size[0] == size[1] && exponents[1] == 1.0 =>
            {
                [true, true, false]
            }
            _ => [true; 3],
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

    /// The display name of engine species (size class) `i`: its scene
    /// species' name, with the class size when that has a distribution.
    pub fn species_name(&self, i: usize) -> String {
        let owner = self.owner(i);
        let name = self.species[i]
            .name
            .clone()
            .unwrap_or_else(|| format!("{}{}", self.species[i].shape, owner));
        match self.species[i].class.as_ref().and_then(|c| c.size) {
            Some(d) => format!("{name} d={d:.2}"),
            None => name,
        }
    }

    /// Particles of all species together.
    pub fn total_particles(&self) -> u64 {
        self.species.iter().map(|s| s.count as u64).sum()
    }
}
