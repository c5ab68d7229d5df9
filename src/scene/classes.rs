//! Size classes: every species of the scene becomes one or more classes of
//! fixed shape and size for the engine. A species without a `sizes` block
//! is one class; one with a distribution is one class per size class its
//! drawn particles fall in. The engine, the sprites and the particle table
//! see classes; reports group them back by the scene's species through
//! [`super::Class::owner`].

use super::keys::shape_of;
use super::{Scene, Species};
use crate::error::{Error, Result};
use crate::limits::{MAX_CLASSES, MAX_PARTICLE_EXTENT, MAX_PARTICLES};
use crate::rng::{SIZE_STREAM, stream};
use crate::shape::ShapeSpec;
use crate::sizes::{Distribution, Sizes, Weight, largest_remainder};
use std::collections::BTreeMap;

/// One size class as drawn: which scene species, at which size, how many.
#[derive(Debug, Clone)]
pub struct Drawn {
    /// Index of the scene species it comes from.
    pub owner: usize,
    /// Its size (equivalent-sphere diameter, voxels) when the owner has a
    /// size distribution.
    pub size: Option<f64>,
    /// Its particles.
    pub count: u32,
    /// Its shape at that size.
    pub shape: ShapeSpec,
}

/// The particle count of every scene species: its `count`, or its share of
/// the `[mixture]`'s particles.
pub fn counts(scene: &Scene, bases: &[(ShapeSpec, Option<Sizes>)]) -> Result<Vec<u32>> {
    let Some(mix) = &scene.mixture else {
        for (i, s) in scene.species.iter().enumerate() {
            if s.fraction.is_some() {
                return Err(Error::value(
                    format!("species[{i}].fraction"),
                    "a fraction needs a [mixture] block naming the total number of particles",
                ));
            }
        }
        return Ok(scene.species.iter().map(|s| s.count).collect());
    };
    let mut weights = Vec::new();
    for (i, s) in scene.species.iter().enumerate() {
        let key = format!("species[{i}].fraction");
        if s.count != 0 {
            return Err(Error::value(
                format!("species[{i}].count"),
                "with a [mixture] block a species gives its `fraction`, not a count",
            ));
        }
        let f = s.fraction.ok_or_else(|| {
            Error::value(
                &key,
                "missing; with a [mixture] block every species gives its fraction",
            )
        })?;
        if !(f.is_finite() && (0.0..=1.0).contains(&f)) {
            return Err(Error::value(&key, format!("{f}; a fraction in 0..=1")));
        }
        let (shape, sizes) = &bases[i];
        // The mean nominal volume of one particle of the species.
        let mean_volume = match sizes {
            None => shape.nominal_volume(),
            Some(z) => std::f64::consts::PI / 6.0 * z.distribution.mean_cube(),
        };
        weights.push(match mix.by {
            Weight::Number => f,
            Weight::Volume => f / mean_volume,
        });
    }
    let given: f64 = scene.species.iter().filter_map(|s| s.fraction).sum();
    if (given - 1.0).abs() > 1e-3 {
        return Err(Error::value(
            "species.fraction",
            format!("the species' fractions sum to {given}; they must sum to 1"),
        ));
    }
    Ok(largest_remainder(&weights, mix.particles))
}

/// The shape and checked size distribution of scene species `i`.
pub fn base(s: &Species, i: usize) -> Result<(ShapeSpec, Option<Sizes>)> {
    let prefix = format!("species[{i}]");
    // With a distribution the sizes come from it: a sphere needs no
    // diameter, a mesh no scale (the shape is only scaled to each size).
    let mut keys = s.keys();
    if s.sizes.is_some() {
        for (name, given, shape) in [
            ("diameter", keys.diameter.is_some(), "sphere"),
            ("scale", keys.scale.is_some(), "stl"),
        ] {
            if s.shape == shape && given {
                return Err(Error::value(
                    format!("{prefix}.{name}"),
                    format!(
                        "does not apply to a {shape} with `sizes`: the distribution gives its size"
                    ),
                ));
            }
        }
        if s.shape == "sphere" {
            keys.diameter = Some(1.0);
        }
        if s.shape == "stl" {
            keys.scale = Some(1.0);
        }
    }
    let shape = shape_of(&keys, &prefix)?;
    let sizes = match &s.sizes {
        None => None,
        Some(spec) => Some(spec.check(&format!("{prefix}.sizes"))?),
    };
    Ok((shape, sizes))
}

/// The classes of `scene`: its species expanded by their drawn sizes.
pub fn expand(scene: &Scene) -> Result<Vec<Drawn>> {
    let bases: Vec<_> = scene
        .species
        .iter()
        .enumerate()
        .map(|(i, s)| base(s, i))
        .collect::<Result<_>>()?;
    let counts = counts(scene, &bases)?;
    check_total(scene, &bases, &counts)?;
    let mut out = Vec::new();
    for (i, ((shape, sizes), &n)) in bases.into_iter().zip(&counts).enumerate() {
        let class = |shape: ShapeSpec, size: Option<f64>, count: u32| Drawn {
            owner: i,
            size,
            count,
            shape,
        };
        let Some(sizes) = sizes else {
            fits(scene, i, &shape, None)?;
            out.push(class(shape, None, n));
            continue;
        };
        let d0 = shape.equivalent_diameter();
        for (size, count) in drawn_classes(&sizes, n, scene.seed, i) {
            let shape = shape.scaled(size / d0);
            fits(scene, i, &shape, Some(size))?;
            out.push(class(shape, Some(size), count));
        }
        if out.len() > MAX_CLASSES {
            return Err(Error::value(
                format!("species[{i}].sizes.resolution"),
                format!(
                    "the sizes fall in more than {MAX_CLASSES} size classes; make the resolution coarser"
                ),
            ));
        }
    }
    Ok(out)
}

/// An error unless the particles of all species together (`counts`) are
/// within [`MAX_PARTICLES`], no more than the box has voxels (each takes
/// one at least), and their table, with the sizes drawn for them, fits the
/// memory available: checked before anything per particle is allocated.
fn check_total(scene: &Scene, bases: &[(ShapeSpec, Option<Sizes>)], counts: &[u32]) -> Result<()> {
    let total: u64 = counts.iter().map(|&n| n as u64).sum();
    let key = match (&scene.mixture, counts.len()) {
        (Some(_), _) => "mixture.particles".to_string(),
        (None, 1) => "species[0].count".to_string(),
        (None, _) => "species.count".to_string(),
    };
    let what = if counts.len() > 1 && scene.mixture.is_none() {
        format!("{total} particles in all species together")
    } else {
        format!("{total} particles")
    };
    if total > MAX_PARTICLES {
        return Err(Error::value(
            key,
            format!("{what}; at most {MAX_PARTICLES}"),
        ));
    }
    let b = &scene.box_;
    let voxels = b.nx as u64 * b.ny as u64 * b.nz as u64;
    if total > voxels {
        return Err(Error::value(
            key,
            format!(
                "{what}, but the box has {voxels} voxels and each particle takes one at least; at most {voxels}"
            ),
        ));
    }
    // Drawn sizes take one f64 per particle while the classes are made.
    let drawn: u64 = bases
        .iter()
        .zip(counts)
        .filter(|((_, sizes), _)| sizes.is_some())
        .map(|(_, &n)| n as u64 * 8)
        .sum();
    crate::memory::check(
        format!("the particle table of {what}"),
        crate::memory::particle_bytes(total).saturating_add(drawn),
    )
    .map_err(|e| Error::value(key, e.to_string()))
}

/// An error unless `shape` (of scene species `i`, at `size`) fits the box
/// with a voxel to move and its map the hard limits, checked before
/// anything is voxelised, so a mistyped scale cannot ask for a map larger
/// than memory.
fn fits(scene: &Scene, i: usize, shape: &ShapeSpec, size: Option<f64>) -> Result<()> {
    let s = &scene.species[i];
    let key = match (size, s.shape.as_str()) {
        (Some(_), _) => "sizes",
        (None, "stl" | "voxels") => "scale",
        // The key the checks after voxelising name too.
        _ => "size",
    };
    let b = &scene.box_;
    for (axis, e) in shape.extent().into_iter().enumerate() {
        let (n, name) = [(b.nx, "nx"), (b.ny, "ny"), (b.nz, "nz")][axis];
        let e = e.ceil();
        if !(e + 1.0 <= n as f64 && e <= MAX_PARTICLE_EXTENT as f64) {
            let at = size.map_or(String::new(), |d| format!(" at size {d:.2}"));
            return Err(Error::value(
                format!("species[{i}].{key}"),
                format!(
                    "the particle{at} is {e} voxels along {}, so box.{name} must be at least {} (it is {n})",
                    ["x", "y", "z"][axis],
                    e + 1.0
                ),
            ));
        }
    }
    shape.check_map_size().map_err(|m| {
        let at = size.map_or(String::new(), |d| format!("at size {d:.2}, "));
        Error::value(format!("species[{i}].{key}"), format!("{at}{m}"))
    })
}

/// The size classes (size, particles) of `n` particles of scene species
/// `index` drawn with `seed`, smallest first; one empty class at the
/// median when `n` is 0.
pub fn drawn_classes(sizes: &Sizes, n: u32, seed: u64, index: usize) -> Vec<(f64, u32)> {
    let mut rng = stream(seed, SIZE_STREAM, index as u64);
    let drawn = sizes.distribution.draw(n, &mut rng);
    if drawn.is_empty() {
        let (lo, hi) = sizes.distribution.range();
        return vec![((lo * hi).sqrt(), 0)];
    }
    match &sizes.distribution {
        // A table's sizes are the classes themselves.
        Distribution::Table { .. } => {
            let mut out: Vec<(f64, u32)> = Vec::new();
            for d in drawn {
                match out.last_mut() {
                    Some((s, c)) if *s == d => *c += 1,
                    _ => out.push((d, 1)),
                }
            }
            out
        }
        Distribution::LogNormal { .. } => {
            let ratio = (1.0 + sizes.resolution).ln();
            let mut classes: BTreeMap<i64, u32> = BTreeMap::new();
            for d in drawn {
                *classes.entry((d.ln() / ratio).round() as i64).or_insert(0) += 1;
            }
            classes
                .into_iter()
                .map(|(k, c)| ((k as f64 * ratio).exp(), c))
                .collect()
        }
    }
}

/// The edges `[lo, hi)` of the size class around `size`: half a class
/// either side on the geometric grid (a table's sizes: the size itself).
pub fn class_edges(sizes: &Sizes, size: f64) -> (f64, f64) {
    match sizes.distribution {
        Distribution::Table { .. } => (size, size),
        Distribution::LogNormal { .. } => {
            let half = (1.0 + sizes.resolution).sqrt();
            (size / half, size * half)
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::{Error, Setup};

    fn refused_key(text: &str) -> String {
        match Setup::parse(text) {
            Err(Error::SceneValue { key, .. }) => key,
            Err(e) => panic!("not a scene value error: {e}"),
            Ok(_) => panic!("accepted:\n{text}"),
        }
    }

    #[test]
    fn a_mixture_of_more_particles_than_the_box_has_voxels_is_refused_before_drawing() {
        let text = "[box]\nnx = 40\nny = 40\nnz = 40\n[mixture]\nparticles = 2147483647\nby = \"number\"\n\
                    [[species]]\nshape = \"sphere\"\nfraction = 1.0\n\
                    [species.sizes]\nlognormal = { median = 8.0, gsd = 1.2 }\n";
        assert_eq!(refused_key(text), "mixture.particles");
    }

    #[test]
    fn a_map_past_the_voxel_limit_is_refused_before_it_is_voxelised() {
        // A sphere of d = 1100 fits its box, but its map would hold 1.33e9
        // bytes (1e9 at most); found by hand beside the fuzzer: d = 29999
        // in a box of 30002 made `check` run for minutes toward 27 TB.
        let text = "[box]\nnx = 1102\nny = 1102\nnz = 1102\n\
                    [[species]]\nshape = \"sphere\"\ndiameter = 1100\ncount = 1\n";
        match Setup::parse(text) {
            Err(Error::SceneValue { key, message }) => {
                assert_eq!(key, "species[0].size");
                assert!(message.contains("1e9 in its bounding box"), "{message}");
            }
            other => panic!("not refused: {:?}", other.map(|_| ())),
        }
    }

    #[test]
    fn counts_past_the_box_or_the_limit_are_refused() {
        let one = |count: &str| {
            format!(
                "[box]\nnx = 40\nny = 40\nnz = 40\n[[species]]\nshape = \"sphere\"\ndiameter = 6\ncount = {count}\n"
            )
        };
        assert_eq!(refused_key(&one("1073741825")), "species[0].count");
        let two = String::from(
            "[box]\nnx = 1048576\nny = 1048576\nnz = 40\n[[species]]\nshape = \"sphere\"\ndiameter = 6\n\
             count = 4294967295\n[[species]]\nshape = \"sphere\"\ndiameter = 4\ncount = 4294967295\n",
        );
        assert_eq!(refused_key(&two), "species.count");
    }
}
