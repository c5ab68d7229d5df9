//! The solid-fraction profile along z: the fraction of each layer, over all
//! its voxels or over those that are not fixed (container, base).

use super::count::count_layers;
use crate::fixed::Fixed;
use crate::grid::Grid;

/// Solid fraction of each z layer, bottom first.
pub fn profile(grid: &Grid) -> Vec<f64> {
    profile_below(grid, grid.dims().nz)
}

/// [`profile`] of a box known to be empty from layer `top` up: those
/// layers are 0 without reading them.
pub fn profile_below(grid: &Grid, top: u32) -> Vec<f64> {
    let d = grid.dims();
    let per_layer = d.nx as f64 * d.ny as f64;
    (0..d.nz)
        .map(|z| {
            if z >= top {
                0.0
            } else {
                count_layers(grid, z, z + 1) as f64 / per_layer
            }
        })
        .collect()
}

/// Particle voxels over free voxels of each z layer, bottom first: the
/// [`profile`] with the fixed voxels (if any) left out; a layer with no
/// free voxel has 0. The box is known to be empty from layer `top` up
/// ([`super::Packing::solid_top`]): those layers are 0 without reading.
pub fn profile_free(grid: &Grid, fixed: Option<&Fixed>, top: u32) -> Vec<f64> {
    let Some(f) = fixed else {
        return profile_below(grid, top);
    };
    let d = grid.dims();
    let per_layer = d.nx as u64 * d.ny as u64;
    f.layers()
        .iter()
        .enumerate()
        .map(|(z, &fl)| {
            let z = z as u32;
            let free = per_layer - fl;
            if free == 0 || z >= top {
                0.0
            } else {
                (count_layers(grid, z, z + 1) - fl) as f64 / free as f64
            }
        })
        .collect()
}
