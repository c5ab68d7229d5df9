//! The scene file: what to pack and how, exactly as the TOML file says it
//! (unknown keys are rejected). This module is the schema only; what the
//! scene means (its size classes, shapes, rotation rules, fixed voxels) is
//! worked out once, with every value checked, into a [`Setup`]. Every key,
//! its unit and its default is listed in the README's scene reference.
//!
//! | file | holds |
//! |---|---|
//! | `mod.rs` | [`Scene`] and its sections; reading the file |
//! | [`species`] | a species' keys: shape, size, count, rotation |
//! | [`keys`] | a species' shape keys -> [`crate::shape::ShapeSpec`] |
//! | [`classes`] | species -> size classes (counts, drawn sizes) |
//! | [`rotation`] | a rotation block -> [`crate::orient::RotationRule`] |
//! | [`checks`] | the limits of the scalar keys |
//! | [`from_run`] | the top surface of an earlier run folder, for a base |
//! | [`setup`] | the validated [`Setup`] every consumer takes |

pub mod checks;
pub mod classes;
pub mod from_run;
pub mod keys;
pub mod rotation;
pub mod setup;
pub mod species;

pub use setup::{Class, Setup};
pub use species::{InitialSpec, RotationSpec, Species};

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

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
    /// The species as the scene file gives them (the engine packs their
    /// size classes, [`Setup::classes`]).
    pub species: Vec<Species>,
    /// The folder the file's relative paths (a base map, an earlier run)
    /// are read from: the scene file's own folder.
    #[serde(skip)]
    pub dir: PathBuf,
}

/// Sleeping: a particle whose surroundings (the cells of a coarse grid that
/// its reach overlaps) saw no accepted move, its own included, for `after`
/// steps is skipped until a move touches one of those cells again. With
/// `rattle = R > 0`, moves that stay within `R` voxels of a particle's home
/// (the place its last other move ended), not below it, turned or not,
/// touch nothing, and only a particle at home sleeps (see `engine/sleep.rs`).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sleeping {
    /// Quiet steps after which a particle sleeps.
    #[serde(default = "default_sleep_after")]
    pub after: u64,
    /// Side of a cell of the change-stamp grid, in voxels.
    #[serde(default = "default_sleep_cell")]
    pub cell: u32,
    /// Reach of a rattle in voxels; 0 (the default): no rattlers.
    #[serde(default)]
    pub rattle: u32,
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

/// The box: size in voxels, the boundary of each horizontal axis and the
/// physical size of a voxel. The floor (z = 0) is solid; the box ends at
/// z = nz.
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
    /// Edge length of a voxel in `unit`, for the headers and tables written
    /// for other tools (default 1); every length of the scene stays in
    /// voxels. Omitted from the folder's copy when not given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub voxel_size: Option<f64>,
    /// The unit of `voxel_size`, e.g. "um" (default "voxel").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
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
    pub fn check(&self, seconds_key: &str) -> Result<()> {
        let max = crate::limits::MAX_CHECKPOINT_SECONDS;
        if !(self.every_seconds.is_finite() && (0.0..=max).contains(&self.every_seconds)) {
            return Err(Error::value(
                seconds_key,
                format!(
                    "{}; a number of seconds from 0 (not by time) to {max:e}",
                    self.every_seconds
                ),
            ));
        }
        Ok(())
    }
}

/// A TOML error in `text` as one line: ``line L, column C (`the line`):
/// what``, the line shortened to 80 characters, instead of the excerpt
/// that the error's own display draws over several lines.
pub fn toml_error_line(text: &str, e: &toml::de::Error) -> String {
    let what = e
        .message()
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ");
    match e.span() {
        Some(span) => {
            let before = text.get(..span.start).unwrap_or(text);
            let line = before.matches('\n').count() + 1;
            let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
            let text_line = text.lines().nth(line - 1).unwrap_or("").trim();
            let mut shown: String = text_line.chars().take(80).collect();
            if shown.len() < text_line.len() {
                shown.push('…');
            }
            format!("line {line}, column {column} (`{shown}`): {what}")
        }
        None => what,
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

impl Scene {
    /// Reads a scene file: its TOML parsed, its shape files' paths made
    /// absolute (so a copy of the scene elsewhere names the same files).
    /// Nothing is checked beyond the file's syntax: [`Setup::new`] does.
    pub fn load(path: &Path) -> Result<Scene> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let dir = path.parent().unwrap_or(Path::new(""));
        Scene::parse_in(&text, dir).map_err(|e| match e {
            Error::SceneSyntax { message, .. } => Error::SceneSyntax {
                path: path.to_path_buf(),
                message,
            },
            other => other,
        })
    }

    /// Parses scene text whose relative paths are relative to the current
    /// folder.
    pub fn parse(text: &str) -> Result<Scene> {
        Scene::parse_in(text, Path::new(""))
    }

    /// Parses scene text whose file paths (shape files, a base map, an
    /// earlier run) are relative to the folder `dir`.
    pub fn parse_in(text: &str, dir: &Path) -> Result<Scene> {
        let mut scene: Scene = toml::from_str(text).map_err(|e| Error::SceneSyntax {
            path: "<scene>".into(),
            message: toml_error_line(text, &e),
        })?;
        scene.dir = dir.to_path_buf();
        for s in &mut scene.species {
            if let Some(f) = &s.file {
                s.file = Some(keys::resolve(f, dir));
            }
        }
        Ok(scene)
    }

    /// The scene as TOML, as a run folder keeps it.
    pub fn to_toml(&self) -> Result<String> {
        toml::to_string_pretty(self).map_err(|e| Error::value("scene", e.to_string()))
    }
}
