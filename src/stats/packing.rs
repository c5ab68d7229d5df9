//! What the measures read: the box, the particle table and each particle's
//! sprite, bundled as a [`Packing`]; and the voxels of one placed particle
//! as rows of up to 64 voxels in box coordinates ([`for_each_row`]), which
//! per-species counts, label views and the settling test walk.

use crate::catalog::Catalog;
use crate::engine::Engine;
use crate::fixed::Fixed;
use crate::grid::{Dims, Grid, SegList};
use crate::particle::Particle;
use crate::scene::Setup;
use crate::sprite::Sprite;
use std::ops::ControlFlow;

/// The sprite of a particle (its species at its orientation); shared by
/// the threads of the measures.
pub trait Sprites: Sync {
    fn sprite(&self, p: &Particle) -> &Sprite;
}

impl Sprites for Catalog {
    fn sprite(&self, p: &Particle) -> &Sprite {
        self.get(p.species, p.orient)
    }
}

/// One sprite per species, for species that do not turn (hand-built
/// boxes in tests and tools).
impl Sprites for [Sprite] {
    fn sprite(&self, p: &Particle) -> &Sprite {
        &self[p.species as usize]
    }
}

impl Sprites for Vec<Sprite> {
    fn sprite(&self, p: &Particle) -> &Sprite {
        &self[p.species as usize]
    }
}

/// A packed box to measure: the bit box, the particles in it (each drawn
/// in it exactly once, as in a run) and their sprites.
#[derive(Clone, Copy)]
pub struct Packing<'a> {
    pub grid: &'a Grid,
    pub particles: &'a [Particle],
    pub sprites: &'a dyn Sprites,
    /// Number of species; every particle's species is below it.
    pub species: usize,
    /// The fixed voxels (container, base) in the box, if any.
    pub fixed: Option<&'a Fixed>,
    /// The run's setup, if known: it names the scene species each of the
    /// species above (the size classes of a size distribution) comes from.
    pub setup: Option<&'a Setup>,
    /// Whether the box holds the fixed voxels and the particles' sprites
    /// and nothing else, as a run's box does: then the measures skip the
    /// layers above them ([`Packing::solid_top`]).
    pub drawn: bool,
}

impl<'a> Packing<'a> {
    /// Per layer, whether it may hold a solid voxel: for a
    /// [`Packing::drawn`] box, the layers some particle's sprite covers and
    /// those below the highest fixed voxel (a run's box is the union of
    /// them, which `verify` checks), so the measures need not read the
    /// others (in a wide box, nearly all: the empty space above the bed,
    /// or below particles that are still falling); else every layer.
    pub fn solid_layers(&self) -> Vec<bool> {
        let nz = self.dims().nz as i64;
        if !self.drawn {
            return vec![true; nz as usize];
        }
        // +1 where a particle's layers begin, -1 past their end.
        let mut starts = vec![0i64; nz as usize + 1];
        for p in self.particles {
            let segs = &self.sprite(p).full;
            let lo = (p.pos[2] as i64 + segs.lo[2]).clamp(0, nz);
            let hi = (p.pos[2] as i64 + segs.hi[2]).clamp(0, nz);
            if lo < hi {
                starts[lo as usize] += 1;
                starts[hi as usize] -= 1;
            }
        }
        let fixed =
            self.fixed
                .map_or(0, |f| f.tops().iter().copied().max().unwrap_or(0)) as usize;
        let mut covering = 0;
        (0..nz as usize)
            .map(|z| {
                covering += starts[z];
                covering > 0 || z < fixed
            })
            .collect()
    }

    /// The packing of a run.
    pub fn of_engine(engine: &'a Engine) -> Packing<'a> {
        Packing {
            grid: engine.grid(),
            particles: engine.particles(),
            sprites: engine.catalog(),
            species: engine.setup().classes().len(),
            fixed: engine.fixed(),
            setup: Some(engine.setup()),
            drawn: true,
        }
    }

    /// The scene species (in scene order) that species `species` comes
    /// from: itself without a known scene.
    pub fn scene_species(&self, species: u16) -> usize {
        self.setup
            .map_or(species as usize, |s| s.class(species as usize).owner)
    }

    /// How many scene species there are.
    pub fn scene_species_count(&self) -> usize {
        (0..self.species)
            .map(|i| self.scene_species(i as u16) + 1)
            .max()
            .unwrap_or(0)
    }

    pub fn dims(&self) -> Dims {
        self.grid.dims()
    }

    /// The size of a voxel: the setup's, 1 voxel without one.
    pub fn units(&self) -> crate::units::Units {
        self.setup.map(|s| s.units().clone()).unwrap_or_default()
    }

    /// The sprite of `p`.
    pub fn sprite(&self, p: &Particle) -> &'a Sprite {
        self.sprites.sprite(p)
    }
}

/// Calls `f(y, z, x0, bits)` for each run of up to 64 voxels of `segs`
/// placed at `origin`, in box coordinates: bit `i` of `bits` is voxel
/// `x0 + i`, and a run never passes `nx`. Periodic axes are wrapped; voxels
/// outside the box on a wall axis, below the floor or above the top are
/// left out. Stops early when `f` breaks, and says so.
pub fn for_each_row(
    d: Dims,
    segs: &SegList,
    origin: [i64; 3],
    mut f: impl FnMut(u32, u32, u32, u64) -> ControlFlow<()>,
) -> ControlFlow<()> {
    let (nx, ny, nz) = (d.nx as i64, d.ny as i64, d.nz as i64);
    // Most lists lie whole in the box: nothing to wrap nor cut, each
    // segment one run.
    let size = [nx, ny, nz];
    if (0..3).all(|a| origin[a] + segs.lo[a] >= 0 && origin[a] + segs.hi[a] <= size[a]) {
        for s in &segs.segs {
            if s.bits != 0 {
                f(
                    (origin[1] + s.dy as i64) as u32,
                    (origin[2] + s.dz as i64) as u32,
                    (origin[0] + s.x as i64) as u32,
                    s.bits,
                )?;
            }
        }
        return ControlFlow::Continue(());
    }
    for s in &segs.segs {
        let z = origin[2] + s.dz as i64;
        if !(0..nz).contains(&z) {
            continue;
        }
        let mut y = origin[1] + s.dy as i64;
        if d.periodic_y {
            y = y.rem_euclid(ny);
        } else if !(0..ny).contains(&y) {
            continue;
        }
        let mut x = origin[0] + s.x as i64;
        let mut bits = s.bits;
        if d.periodic_x {
            x = x.rem_euclid(nx);
        } else if x < 0 {
            let cut = -x;
            if cut >= 64 {
                continue;
            }
            bits >>= cut;
            x = 0;
        }
        while bits != 0 {
            let room = nx - x;
            if room <= 0 {
                break;
            }
            if room >= 64 {
                f(y as u32, z as u32, x as u32, bits)?;
                break;
            }
            let low = bits & ((1u64 << room) - 1);
            if low != 0 {
                f(y as u32, z as u32, x as u32, low)?;
            }
            if !d.periodic_x {
                break;
            }
            bits >>= room;
            x = 0;
        }
    }
    ControlFlow::Continue(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shape::VoxelMap;

    /// The layers left out of `solid_layers` are empty, the others not
    /// (here), and the measures over them are those of the whole box, for
    /// turning platelets, still falling or settled, and for a container's
    /// fixed voxels.
    #[test]
    fn the_solid_layers_hold_the_box_and_change_no_measure() {
        use crate::stats::count::{count_layers, count_layers_over};
        use crate::stats::profile;
        use crate::stats::surface::{height_map, height_map_over};
        for extra in ["", "[container]\nshape = \"cylinder\"\ndiameter = 30\n"] {
            let text = format!(
                "seed = 3\n[box]\nnx = 36\nny = 34\nnz = 70\n{extra}[stop]\nmax_steps = 120\n\
                 [[species]]\nshape = \"cuboid\"\nsize = [9, 9, 2]\ncount = 30\n\
                 [species.rotation]\nstep = 15\ninitial = \"random\"\n"
            );
            let setup = crate::scene::Setup::parse(&text).unwrap();
            let mut engine = Engine::in_memory(setup).unwrap();
            // Early (particles high up, the layers below them empty) and
            // at the end.
            for steps in [15, 200] {
                engine.extend_to(steps, true);
                engine.run(|_| {});
                let packing = Packing::of_engine(&engine);
                let (grid, d) = (engine.grid(), engine.grid().dims());
                let layers = packing.solid_layers();
                let all = vec![true; d.nz as usize];
                for z in 0..d.nz {
                    let n = count_layers(grid, z, z + 1);
                    assert!(layers[z as usize] || n == 0, "{extra} step {steps} z {z}");
                }
                // A container's columns are fixed to the top: every layer.
                assert_eq!(layers.iter().all(|&l| l), !extra.is_empty(), "step {steps}");
                assert_eq!(
                    count_layers_over(grid, &layers, 0, d.nz),
                    count_layers(grid, 0, d.nz)
                );
                assert_eq!(height_map_over(grid, &layers), height_map(grid));
                assert_eq!(
                    profile::profile_free(grid, packing.fixed, &layers),
                    profile::profile_free(grid, packing.fixed, &all)
                );
            }
        }
    }

    /// Every voxel `for_each_row` gives, as (x, y, z).
    fn voxels(d: Dims, segs: &SegList, origin: [i64; 3]) -> Vec<[u32; 3]> {
        let mut out = Vec::new();
        let _ = for_each_row(d, segs, origin, |y, z, x0, mut bits| {
            assert!(x0 + (64 - bits.leading_zeros()) <= d.nx);
            while bits != 0 {
                out.push([x0 + bits.trailing_zeros(), y, z]);
                bits &= bits - 1;
            }
            ControlFlow::Continue(())
        });
        out.sort();
        out
    }

    #[test]
    fn rows_wrap_on_periodic_axes_and_are_cut_at_walls() {
        let mut map = VoxelMap::empty([5, 2, 1]);
        for i in 0..5 {
            for j in 0..2 {
                map.set(i, j, 0);
            }
        }
        // Periodic: a block at x = 8..13 in a box of nx = 10 wraps to 0..3.
        let d = Dims::new(10, 4, 3, true, true);
        let sprite = Sprite::new(&map, &d);
        let got = voxels(d, &sprite.full, [8, 3, 1]);
        let mut want = Vec::new();
        for x in [8, 9, 0, 1, 2] {
            for y in [3, 0] {
                want.push([x, y, 1]);
            }
        }
        want.sort();
        assert_eq!(got, want);
        // Walls: what lies outside is left out.
        let d = Dims::new(10, 4, 3, false, false);
        let got = voxels(d, &sprite.full, [-2, 3, 2]);
        assert_eq!(got, vec![[0, 3, 2], [1, 3, 2], [2, 3, 2]]);
        assert!(voxels(d, &sprite.full, [0, 0, 3]).is_empty());
    }

    #[test]
    fn long_rows_wrap_in_a_narrow_periodic_box() {
        // A row of 64 voxels in a periodic box of nx = 20 covers the row
        // (several times over; each voxel is listed once per cover).
        let mut map = VoxelMap::empty([64, 1, 1]);
        for i in 0..64 {
            map.set(i, 0, 0);
        }
        let d = Dims::new(20, 2, 2, true, true);
        let sprite = Sprite::new(&map, &d);
        let got = voxels(d, &sprite.full, [5, 0, 0]);
        assert_eq!(got.len(), 64);
        for x in 0..20 {
            let n = got.iter().filter(|v| v[0] == x).count();
            assert!(n == 3 || n == 4, "{x}: {n}");
        }
    }
}
