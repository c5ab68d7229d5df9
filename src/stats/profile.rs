//! The solid-fraction profile along z: the fraction of each layer, over all
//! its voxels or over those that are not fixed (container, base), the
//! layers counted on every core.

use super::count::count_layers;
use crate::fixed::Fixed;
use crate::grid::Grid;
use rayon::prelude::*;

/// Solid fraction of each z layer, bottom first.
pub fn profile(grid: &Grid) -> Vec<f64> {
    profile_over(grid, &vec![true; grid.dims().nz as usize])
}

/// [`profile`] of a box that holds solid voxels only in the layers where
/// `layers` is true: the others are 0 without reading them.
fn profile_over(grid: &Grid, layers: &[bool]) -> Vec<f64> {
    let d = grid.dims();
    let per_layer = d.nx as f64 * d.ny as f64;
    (0..d.nz)
        .into_par_iter()
        .map(|z| {
            if layers[z as usize] {
                count_layers(grid, z, z + 1) as f64 / per_layer
            } else {
                0.0
            }
        })
        .collect()
}

/// Particle voxels over free voxels of each z layer, bottom first: the
/// [`profile`] with the fixed voxels (if any) left out; a layer with no
/// free voxel has 0. The box holds solid voxels only in the layers where
/// `layers` is true ([`super::Packing::solid_layers`]): the others are 0
/// without reading them.
pub fn profile_free(grid: &Grid, fixed: Option<&Fixed>, layers: &[bool]) -> Vec<f64> {
    let Some(f) = fixed else {
        return profile_over(grid, layers);
    };
    let d = grid.dims();
    let per_layer = d.nx as u64 * d.ny as u64;
    f.layers()
        .par_iter()
        .enumerate()
        .map(|(z, &fl)| {
            let z = z as u32;
            let free = per_layer - fl;
            if free == 0 || !layers[z as usize] {
                0.0
            } else {
                (count_layers(grid, z, z + 1) - fl) as f64 / free as f64
            }
        })
        .collect()
}
