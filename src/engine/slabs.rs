//! Slab borders for the parallel sweep (docs/design.md, §4): the z cuts of
//! the step's decomposition (`engine/cells.rs`, which adds strips in y).
//!
//! Grid A cuts the box into horizontal slabs with borders balanced by
//! particle count; grid B uses borders half a slab away (the midpoints of
//! A's). A particle moves in the first phase whose cell holds its whole
//! reach for the step — its footprint and one voxel of translation on each
//! side in z — and in the serial phase only if none does. Slabs are at
//! least twice the largest reach thick, so a particle cut by an A border
//! sits inside a B slab. Borders depend on the particle positions only,
//! never on the thread count.

use crate::catalog::Catalog;
use crate::particle::Particle;

/// Most slabs in a phase: enough to balance 64 threads.
pub const MAX_SLABS: usize = 256;

/// Fewest particles per slab that makes a slab worth a task.
const MIN_PARTICLES_PER_SLAB: usize = 16;

/// The z layers of one step's two phases: `borders[k]..borders[k + 1]` is
/// slab k; the first border is 0 and the last nz. No particle of the step
/// reaches above layer `top`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SlabPlan {
    pub a: Vec<u32>,
    pub b: Vec<u32>,
    pub top: u32,
}

/// The z range a particle can touch this step, in any orientation its turn
/// may take: `[lo, hi)`, clipped to the box.
#[inline]
pub fn reach(p: &Particle, catalog: &Catalog, nz: u32) -> (u32, u32) {
    let (lo, hi) = catalog.reach(p.species);
    let z = p.pos[2] as i64;
    ((z + lo).max(0) as u32, (z + hi).min(nz as i64) as u32)
}

/// The slab of `borders` holding the reach `[lo, hi)`, if one does (the
/// sweep asks each particle instead; the tests check plans with it).
#[cfg(test)]
fn slab_holding(borders: &[u32], (lo, hi): (u32, u32)) -> Option<usize> {
    // The last border <= lo starts the candidate slab.
    let k = borders.partition_point(|&b| b <= lo) - 1;
    (hi <= borders[k + 1]).then_some(k)
}

/// The thinnest a slab may be: twice the largest reach in z of any
/// species, so that a particle cut by an A border sits inside a B slab.
pub fn min_thickness(catalog: &Catalog) -> u32 {
    let max_reach = (0..catalog.species() as u16)
        .map(|s| {
            let (lo, hi) = catalog.reach(s);
            (hi - lo) as u32
        })
        .max()
        .unwrap_or(2);
    2 * max_reach
}

/// The most A slabs of a step whose particles (`particles` of them) reach
/// up to layer `height`, under the cap `limit`: 1 means the whole step is
/// serial.
pub fn most_slabs(catalog: &Catalog, height: u32, particles: usize, limit: Option<usize>) -> usize {
    slabs_for(min_thickness(catalog), height, particles, limit)
}

/// [`most_slabs`] for slabs at least `thickness` layers thick.
pub fn slabs_for(thickness: u32, height: u32, particles: usize, limit: Option<usize>) -> usize {
    let by_height = (height / thickness.max(1)) as usize;
    let by_count = particles / MIN_PARTICLES_PER_SLAB;
    by_height
        .min(by_count)
        .min(limit.unwrap_or(MAX_SLABS))
        .clamp(1, MAX_SLABS)
}

/// Plans the slabs of a step for `particles` sorted by `Particle::sweep_order` (by z
/// first). `limit` caps the number of A slabs (1 = the serial reference).
pub fn plan(particles: &[Particle], catalog: &Catalog, nz: u32, limit: Option<usize>) -> SlabPlan {
    let min_thickness = min_thickness(catalog);
    // The highest reach: sorted by z, only the particles within the largest
    // upward reach of the top one can hold it, so the scan stops early.
    let max_hi = (0..catalog.species() as u16)
        .map(|s| catalog.reach(s).1)
        .max()
        .unwrap_or(0);
    let mut top = 0;
    for p in particles.iter().rev() {
        if (p.pos[2] as i64 + max_hi).min(nz as i64) <= top as i64 {
            break;
        }
        top = top.max(reach(p, catalog, nz).1);
    }
    let slabs = most_slabs(catalog, top, particles.len(), limit);
    let mut a = vec![0u32];
    for k in 1..slabs {
        let z = particles[k * particles.len() / slabs].pos[2].max(0) as u32;
        let last = *a.last().expect("a starts with 0");
        if z >= last + min_thickness && z + min_thickness <= top {
            a.push(z);
        }
    }
    a.push(nz);
    let mut b = vec![0u32];
    b.extend(a.windows(2).map(|w| (w[0] + w[1]) / 2).filter(|&z| z > 0));
    b.push(nz);
    b.dedup();
    SlabPlan { a, b, top }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Setup;

    /// A catalog of one sphere species of diameter 8.
    fn spheres() -> Catalog {
        let setup = Setup::parse(
            "[box]\nnx = 64\nny = 64\nnz = 400\n[[species]]\nshape = \"sphere\"\ndiameter = 8\ncount = 1\n",
        )
        .unwrap();
        Catalog::new(&setup, 1 << 20)
    }

    fn particles_at(zs: &[i32]) -> Vec<Particle> {
        zs.iter()
            .enumerate()
            .map(|(i, &z)| Particle {
                id: i as u32,
                species: 0,
                orient: 0,
                pos: [0, 0, z],
            })
            .collect()
    }

    #[test]
    fn borders_are_thick_enough_and_every_particle_fits_a_phase() {
        let catalog = spheres();
        let zs: Vec<i32> = (0..2000).map(|i| i * 7919 % 300).collect();
        let mut ps = particles_at(&zs);
        ps.sort_unstable_by(Particle::sweep_order);
        let plan = plan(&ps, &catalog, 400, None);
        assert!(plan.a.len() > 3, "{plan:?}");
        for w in plan.a.windows(2) {
            assert!(w[1] - w[0] >= 20, "{plan:?}");
        }
        assert_eq!((plan.a[0], *plan.a.last().unwrap()), (0, 400));
        assert_eq!((plan.b[0], *plan.b.last().unwrap()), (0, 400));
        for p in &ps {
            let r = reach(p, &catalog, 400);
            assert!(
                slab_holding(&plan.a, r).is_some() || slab_holding(&plan.b, r).is_some(),
                "{r:?}"
            );
        }
    }

    #[test]
    fn a_limit_of_one_gives_one_slab() {
        let catalog = spheres();
        let ps = particles_at(&(0..1000).map(|i| i % 300).collect::<Vec<_>>());
        let plan = plan(&ps, &catalog, 400, Some(1));
        assert_eq!(plan.a, vec![0, 400]);
        assert_eq!(slab_holding(&plan.a, (0, 400)), Some(0));
        assert_eq!(slab_holding(&[0, 10, 20], (9, 11)), None);
        assert_eq!(slab_holding(&[0, 10, 20], (10, 20)), Some(1));
    }
}
