//! The validated setup of a run: what a [`Scene`] means, worked out once
//! with every value checked. Everything after the scene file (the plan, the
//! sprites, the engine, statistics, outputs, checkpoints) takes a
//! [`Setup`] and never re-derives a shape, a rotation rule or the fixed
//! voxels from the file's keys.
//!
//! Building one, in order: the scalar keys ([`super::checks`]); the size
//! classes with their drawn sizes and shapes, shape files read once
//! ([`super::classes`]); per class its rotation rule and its reference
//! voxel map (voxelised here, once, and shared with the sprites), its
//! connectedness and its reach against the box; then the container and
//! the base ([`Fixed`]) with room for every class. The size of a voxel
//! ([`Units`]) is checked with the scalar keys.

use super::Scene;
use super::checks::check_values;
use super::classes::expand;
use super::keys::{pieces_allowed, pieces_message};
use super::rotation;
use crate::error::{Error, Result};
use crate::fixed::{BaseSource, BaseSpec, Fixed};
use crate::grid::Dims;
use crate::limits::MAX_PARTICLE_EXTENT;
use crate::orient::RotationRule;
use crate::scene::Boundary;
use crate::shape::{ShapeSpec, VoxelMap};
use crate::units::Units;
use std::path::Path;
use std::sync::Arc;

/// One size class the engine packs: particles of one shape at one size.
#[derive(Debug, Clone)]
pub struct Class {
    /// Index of the scene species it comes from.
    pub owner: usize,
    /// Its display name: the species' name, with the class size when the
    /// species has a size distribution.
    pub name: String,
    /// Its size (equivalent-sphere diameter, voxels) when the species has a
    /// size distribution.
    pub size: Option<f64>,
    /// Its particles.
    pub count: u32,
    /// Its shape at that size.
    pub shape: ShapeSpec,
    /// How it turns; `None` when it keeps the reference orientation.
    pub rule: Option<RotationRule>,
    /// The shape voxelised at the reference orientation.
    pub reference: Arc<VoxelMap>,
}

impl Class {
    /// Its extent along x, y, z in voxels in any orientation it can take:
    /// the reference map's, or, when it turns, the voxels whose centres a
    /// sphere of the bounding diameter can hold (one more than the
    /// diameter rounded up).
    pub fn reach(&self) -> [u32; 3] {
        match self.rule {
            None => self.reference.extent(),
            Some(_) => [(2.0 * self.shape.bounding_radius()).ceil() as u32 + 1; 3],
        }
    }
}

/// A scene with everything it implies, checked.
#[derive(Debug, Clone)]
pub struct Setup {
    scene: Scene,
    dims: Dims,
    classes: Vec<Class>,
    /// The base surface's heights, one per column at `nx·y + x`.
    base: Option<Arc<Vec<u32>>>,
    fixed: Option<Fixed>,
    units: Units,
    warnings: Vec<String>,
}

impl Setup {
    /// Checks `scene` and works out what it means, or says which key is
    /// wrong. Files the scene names (shapes, a base map, an earlier run
    /// folder) are read here, each once.
    pub fn new(scene: Scene) -> Result<Setup> {
        check_values(&scene)?;
        let b = &scene.box_;
        let units = Units::new(b.voxel_size, b.unit.as_deref())?;
        let dims = Dims::new(
            b.nx,
            b.ny,
            b.nz,
            b.x == Boundary::Periodic,
            b.y == Boundary::Periodic,
        );
        let base = match &scene.base {
            None => None,
            Some(spec) => Some(Arc::new(read_base(spec, &scene.dir, &dims)?)),
        };
        let drawn = expand(&scene)?;
        let mut classes = Vec::with_capacity(drawn.len());
        let mut warnings = Vec::new();
        let mut warned = Vec::new();
        for d in drawn {
            let s = &scene.species[d.owner];
            let from_file = matches!(d.shape, ShapeSpec::Mesh { .. } | ShapeSpec::Voxels { .. });
            let warn = pieces_allowed(s, d.owner, from_file)?;
            let reference = Arc::new(d.shape.voxelise());
            // A warning once per species is enough.
            if from_file && !warned.contains(&d.owner) && !reference.is_connected(false) {
                warnings.push(pieces_message(s, d.owner, d.size, warn)?);
                warned.push(d.owner);
            }
            let base_name = s
                .name
                .clone()
                .unwrap_or_else(|| format!("{}{}", s.shape, d.owner));
            classes.push(Class {
                owner: d.owner,
                name: match d.size {
                    Some(size) => format!("{base_name} d={size:.2}"),
                    None => base_name,
                },
                size: d.size,
                count: d.count,
                rule: None,
                reference,
                shape: d.shape,
            });
        }
        if classes.iter().all(|c| c.count == 0) {
            return Err(Error::value(
                "species.count",
                "all counts are 0; at least one particle",
            ));
        }
        for c in &mut classes {
            if let Some(spec) = &scene.species[c.owner].rotation {
                c.rule = rotation::rule(spec, c.owner, &c.shape)?;
            }
            check_reach(c, &dims)?;
        }
        let fixed = Fixed::new(
            &dims,
            scene.container.as_ref(),
            base.as_deref().map(Vec::as_slice),
        )?;
        if let Some(f) = &fixed {
            f.check_room(classes.iter().map(|c| (c.owner, c.reach())))?;
        }
        if let Some(w) = overfilled(&classes, &dims, fixed.as_ref()) {
            warnings.push(w);
        }
        Ok(Setup {
            scene,
            dims,
            classes,
            base,
            fixed,
            units,
            warnings,
        })
    }

    /// The setup of scene text whose relative paths are relative to the
    /// current folder (see [`Scene::parse`]).
    pub fn parse(text: &str) -> Result<Setup> {
        Setup::new(Scene::parse(text)?)
    }

    /// The setup of the scene file `path` (see [`Scene::load`]).
    pub fn load(path: &Path) -> Result<Setup> {
        Setup::new(Scene::load(path)?)
    }

    /// The scene as given (with the overrides applied before [`Setup::new`]).
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The box.
    pub fn dims(&self) -> Dims {
        self.dims
    }

    /// The physical size of a voxel (`[box] voxel_size`, `unit`).
    pub fn units(&self) -> &Units {
        &self.units
    }

    /// The size classes, in the engine's species order.
    pub fn classes(&self) -> &[Class] {
        &self.classes
    }

    /// Size class `i`.
    pub fn class(&self, i: usize) -> &Class {
        &self.classes[i]
    }

    /// The container's and the base's voxels; `None` without either.
    pub fn fixed(&self) -> Option<&Fixed> {
        self.fixed.as_ref()
    }

    /// What the checks found worth saying without refusing the scene.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Particles of all classes together.
    pub fn total_particles(&self) -> u64 {
        self.classes.iter().map(|c| c.count as u64).sum()
    }

    /// The display name of scene species `j`.
    pub fn species_name(&self, j: usize) -> String {
        let s = &self.scene.species[j];
        s.name.clone().unwrap_or_else(|| format!("{}{j}", s.shape))
    }

    /// The largest extent of any class's reference shape, in voxels: the
    /// same whether or not it turns, so that runs with and without rotation
    /// measure the same bulk region.
    pub fn largest_extent(&self) -> u32 {
        self.classes
            .iter()
            .map(|c| match c.rule {
                None => c.reference.extent().into_iter().max().unwrap_or(0),
                Some(_) => c.shape.extent().into_iter().fold(0.0, f64::max).ceil() as u32,
            })
            .max()
            .unwrap_or(0)
    }

    /// Writes the base heights into the run folder `dir` and points the
    /// scene at that copy (with its CRC-32), so that the folder's scene copy
    /// reads the same surface wherever the folder goes.
    pub fn store_base(&mut self, dir: &Path) -> Result<()> {
        let (Some(spec), Some(heights)) = (&self.scene.base, &self.base) else {
            return Ok(());
        };
        self.scene.base = Some(crate::fixed::store_base(spec, heights, self.dims.nx, dir)?);
        Ok(())
    }
}

/// A warning when the particles of `classes` hold more voxels than the box
/// `dims` has free (not fixed): they cannot all fit, and the run will stop
/// with "box full".
fn overfilled(classes: &[Class], dims: &Dims, fixed: Option<&Fixed>) -> Option<String> {
    let solid: u128 = classes
        .iter()
        .map(|c| c.count as u128 * c.reference.count() as u128)
        .sum();
    let free = dims.voxels() - fixed.map_or(0, Fixed::voxels);
    (solid > free as u128).then(|| {
        format!(
            "the particles hold {solid} voxels, {:.1} times the {free} free voxels of the box: they cannot all fit, \
             and the run will stop with \"box full\" (exit code 3) before all are in",
            solid as f64 / free.max(1) as f64
        )
    })
}

/// The heights of the base `spec` over the box `dims`, its paths relative
/// to `dir`.
fn read_base(spec: &BaseSpec, dir: &Path, dims: &Dims) -> Result<Vec<u32>> {
    let (path, raw) = match spec.source(dir)? {
        BaseSource::Map(path) => {
            let raw = spec.read_map(&path)?;
            (path, raw)
        }
        BaseSource::Run(path) => {
            let raw = super::from_run::read_run_surface(&path)?;
            (path, raw)
        }
    };
    spec.heights(&raw, &path, dims)
}

/// An error unless class `c` fits the box in every orientation it can take,
/// with a voxel to move, and within [`MAX_PARTICLE_EXTENT`].
fn check_reach(c: &Class, dims: &Dims) -> Result<()> {
    let key = |k: &str| format!("species[{}].{k}", c.owner);
    if c.reference.count() == 0 {
        return Err(Error::value(
            key("shape"),
            "the shape holds no voxel centre; make it larger",
        ));
    }
    for (axis, e) in c.reach().into_iter().enumerate() {
        if e > MAX_PARTICLE_EXTENT {
            return Err(Error::value(
                key("size"),
                format!("extent {e} voxels; at most {MAX_PARTICLE_EXTENT}"),
            ));
        }
        let (n, name) = [(dims.nx, "nx"), (dims.ny, "ny"), (dims.nz, "nz")][axis];
        // One free voxel is needed for the ±1 moves of the rule.
        if e + 1 > n {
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
    Ok(())
}
