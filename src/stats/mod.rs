//! Measurements of a packed box (docs/stats-and-export.md), each in its own file:
//!
//! | file | measures |
//! |---|---|
//! | [`bed`] | packing fraction and porosity of the box, the bed below the mean surface and the bulk region |
//! | [`bulk`] | the bulk region: its margin rule, bounds given per axis, and the scene's margin |
//! | [`profile`] | the solid fraction per layer along z |
//! | [`species`] | the voxels of each species: in the box, in the bulk region and per layer |
//! | [`surface`] | the height map of the top surface and its roughness Sq, about the mean and about a fitted plane |
//! | [`contacts`] | coordination numbers: particles whose voxels share a face |
//! | [`settling`] | particles settled (no free downward move) or still moving |
//! | [`orientation`] | the angle of each particle's shape axis to z: mean, order parameter, histogram |
//! | [`labels`] | label views: the owner of each voxel of a slab, re-drawn from the table |
//! | [`packing`] | what the measures read: the box, the particle table and the sprites |
//! | [`region`] | box-aligned regions and their `X0:X1,Y0:Y1,Z0:Z1` form |
//! | [`free`] | the free volume beside fixed voxels (container, base) and what touches them |
//! | [`report`] | the short report on the terminal |
//!
//! [`measure`] runs them all; `voxpack run` (through
//! [`crate::output::write_results`]) and `voxpack stats` both call it.
//! Fractions count voxels, not nominal particle volumes. Memory: the box
//! itself, a height map (4 bytes per column), a few bytes per particle, and
//! label blocks (slabs of layers, or bands of rows of a layer when two
//! layers do not fit) within [`Options::memory_bytes`]; never a whole-box
//! label array.

pub mod bed;
pub mod bulk;
pub mod contacts;
mod count;
pub mod free;
pub mod labels;
pub mod orientation;
pub mod owners;
pub mod packing;
pub mod profile;
pub mod region;
pub mod report;
pub mod settling;
pub mod shells;
pub mod sizes;
pub mod species;
pub mod surface;
pub mod touching;

pub use bed::{BedStats, bed_stats};
pub use bulk::{Bulk, BulkChoice, bulk_margin};
pub use contacts::Contacts;
pub use labels::ZIndex;
pub use packing::{Packing, Sprites};
pub use region::{Region, RegionSpec};
pub use settling::Settling;
pub use shells::Shells;
pub use species::SpeciesFraction;
pub use surface::{Surface, height_map};

use crate::engine::Engine;
use crate::error::Result;
use rayon::prelude::*;
use serde::Serialize;

/// Default memory budget of the label slabs, in MiB.
pub const DEFAULT_MEMORY_MIB: u64 = 64;

/// How to measure.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Options {
    /// The bulk region.
    pub bulk: BulkChoice,
    /// Most bytes for the label slabs of the contact count.
    pub memory_bytes: u64,
}

impl Options {
    /// The options a run's results use: the scene's bulk margin (or twice
    /// the largest reference extent) and the default memory budget, raised
    /// to the three rows of two layers of labels the contact count needs at
    /// least, so that the results of a run never fail for the budget.
    pub fn for_engine(engine: &Engine) -> Options {
        let d = engine.grid().dims();
        let least = 2 * 3 * 4 * d.nx as u64;
        Options {
            bulk: BulkChoice::margin(bulk_margin(engine.scene(), engine.setup().largest_extent())),
            memory_bytes: (DEFAULT_MEMORY_MIB << 20).max(least),
        }
    }
}

/// Mean coordination inside the bulk region.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BulkCoordination {
    /// Particles whose centroid lies inside the bulk region.
    pub particles: u64,
    /// Their mean coordination number; `null` when there are none.
    pub mean: Option<f64>,
}

/// Everything [`measure`] finds.
#[derive(Debug, Clone)]
pub struct Measures {
    pub bed: BedStats,
    pub surface: Surface,
    /// The height map, at index `nx·y + x`.
    pub heights: Vec<u32>,
    /// Solid fraction per layer, bottom first.
    pub profile: Vec<f64>,
    /// Per species, in scene order.
    pub species: Vec<SpeciesFraction>,
    pub contacts: Contacts,
    pub bulk_coordination: BulkCoordination,
    pub settling: Settling,
    /// Whether each particle's centroid lies in the bulk region, by index
    /// in the table.
    pub in_bulk: Vec<bool>,
    /// Voxels of each layer that are not fixed (container, base), bottom
    /// first; `None` without fixed voxels (every layer has nx·ny).
    pub free_layers: Option<Vec<u64>>,
}

impl Measures {
    /// Voxels of layer `z` of the box `d` that fractions count: those not
    /// fixed.
    pub fn layer_voxels(&self, z: usize, d: crate::grid::Dims) -> u64 {
        self.free_layers
            .as_ref()
            .map_or(d.nx as u64 * d.ny as u64, |f| f[z])
    }

    /// `voxels` of layer `z` over the voxels it counts (0 when none).
    pub fn layer_fraction(&self, voxels: u64, z: usize, d: crate::grid::Dims) -> f64 {
        match self.layer_voxels(z, d) {
            0 => 0.0,
            n => voxels as f64 / n as f64,
        }
    }
}

/// The centroid of particle `p` of `packing`, wrapped into the box on
/// periodic axes.
pub fn centroid(packing: &Packing, p: &crate::particle::Particle) -> [f64; 3] {
    let d = packing.dims();
    let c = packing.sprite(p).centroid;
    let wrap = |v: f64, n: u32, periodic: bool| if periodic { v.rem_euclid(n as f64) } else { v };
    [
        wrap(p.pos[0] as f64 + c[0], d.nx, d.periodic_x),
        wrap(p.pos[1] as f64 + c[1], d.ny, d.periodic_y),
        p.pos[2] as f64 + c[2],
    ]
}

/// Half the largest horizontal extent of a particle of `packing`: the ring
/// along a container's wall that its surface leaves out.
pub fn surface_ring(packing: &Packing) -> f64 {
    let widest = packing
        .particles
        .iter()
        .map(|p| {
            let e = packing.sprite(p).extent;
            e[0].max(e[1])
        })
        .max()
        .unwrap_or(0);
    widest as f64 / 2.0
}

/// Measures `packing`. Errors only on options that do not fit the box (a
/// bulk region outside it, a memory budget below three rows of two layers
/// of labels), as
/// [`crate::Error::Setting`]s.
pub fn measure(packing: &Packing, opts: &Options) -> Result<Measures> {
    let grid = packing.grid;
    // Layers that no particle covers, above the fixed voxels, are empty:
    // the height map, the counts and the profile do not read them.
    let layers = packing.solid_layers();
    let heights = surface::height_map_over(grid, &layers);
    let d = grid.dims();
    // Columns outside a container are no part of the bed's surface, nor
    // are those within half a particle of its wall, which particles reach
    // only in part (a voxel wall is not round).
    let surface = match packing.fixed.and_then(|f| f.cylinder()) {
        Some(c) => {
            let inner = crate::fixed::Cylinder {
                centre: c.centre,
                radius: c.radius - surface_ring(packing),
            };
            surface::surface_over(&heights, d.nx, |i| {
                inner.holds(i as u32 % d.nx, i as u32 / d.nx)
            })
        }
        None => surface::surface(&heights, d.nx),
    };
    let mut bed = bed::bed_stats_over(grid, packing.fixed, &surface, &opts.bulk, &layers)?;
    if let Some(f) = packing.fixed {
        bed.fixed = Some(free::fixed_stats(packing, f, &heights));
    }
    let shells = Shells::new(packing);
    let contacts = contacts::count(packing, &shells, opts.memory_bytes)?;
    let species = species::species_fractions_with(packing, &shells, bed.bulk.as_ref());
    let in_bulk: Vec<bool> = packing
        .particles
        .par_iter()
        .map(|p| {
            let c = centroid(packing, p);
            bed.bulk.as_ref().is_some_and(|b| b.holds(c, packing.fixed))
        })
        .collect();
    let (n, mean) = contacts::mean_of(&contacts, |i| in_bulk[i]);
    Ok(Measures {
        profile: profile::profile_free(grid, packing.fixed, &layers),
        settling: settling::settling_with(packing, &shells),
        bed,
        surface,
        heights,
        species,
        contacts,
        bulk_coordination: BulkCoordination { particles: n, mean },
        in_bulk,
        free_layers: packing.fixed.map(|f| {
            let per_layer = d.nx as u64 * d.ny as u64;
            f.layers().iter().map(|&fl| per_layer - fl).collect()
        }),
    })
}
