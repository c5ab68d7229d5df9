//! The decomposition of a step's sweep into jobs (docs/design.md, §4): which
//! particle moves in which phase and job, chosen from the particles alone.
//!
//! The box is cut in z into slabs (`engine/slabs.rs`) and, when the slabs
//! alone give few jobs and the box is wide enough, in y into strips: grid A
//! of each axis has borders balanced by particle count, at least twice the
//! largest reach of that axis apart; grid B's borders lie halfway between
//! A's. A phase pairs a grid of z with a grid of y (or whole rows), and its
//! jobs are the cells of that pair: no two jobs of a phase share a voxel. A
//! particle moves in the first phase one of whose cells holds its whole
//! reach (in any orientation, one voxel of translation), and only if none
//! does, in the serial remainder. Since every reach is at most half a cell,
//! a particle cut by an A border of an axis lies inside a B cell of it, so
//! the four phases (A, A), (A, B), (B, A), (B, B) hold every particle but
//! those that wrap around a periodic y, which the two phases of whole-row
//! slabs that follow take. With slabs only, the phases are today's two:
//! (A, whole rows) and (B, whole rows).
//!
//! Everything here depends on the particle positions and the scene, never on
//! the thread count, so the same particles move in the same jobs, in the
//! same order within a job, on any number of threads or ranks.

use super::slabs::{self, SlabPlan};
use super::team::{Team, fill_split};
use crate::catalog::Catalog;
use crate::grid::Dims;
use crate::particle::Particle;
use std::ops::Range;

/// Jobs per phase worth aiming for: two for each of 64 threads.
pub const TARGET_JOBS: usize = 128;

/// Slabs per phase from which strips are not needed.
pub const SLABS_ENOUGH: usize = TARGET_JOBS / 2;

/// Fewest particles per cell that make a cell worth a job of its own (a
/// job costs a few microseconds besides its particles' moves).
pub const MIN_PARTICLES_PER_CELL: usize = 32;

/// The cells of one axis a phase uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cut {
    /// Between grid A's borders.
    A,
    /// Between grid B's borders (A's midpoints).
    B,
    /// The whole axis as one cell (y only: slabs of whole rows).
    Whole,
}

/// One job: a cell of a phase and the particles that move in it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Job {
    /// Layers `z.start..z.end` of the box, clipped to the highest reach of
    /// the step: no particle of the step touches a layer above it.
    pub z: Range<u32>,
    /// Rows `y.start..y.end` (`0..ny` for whole rows).
    pub y: Range<u32>,
    /// Its particles: `order[particles]` are their positions in the
    /// sorted table, ascending, visited in the job's fixed order
    /// (`engine/visit.rs`).
    pub particles: Range<usize>,
    /// The half cells it covers: `z_halves[z.0]..` and `y_halves[y.0]..`
    /// of the [`Decomposition`]'s half borders (how the pipeline hands the
    /// box from job to job).
    pub halves: (Range<usize>, Range<usize>),
}

/// One phase: cells of one grid pair, none sharing a voxel with another.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Phase {
    /// The cells in z and in y.
    pub cuts: (Cut, Cut),
    /// Its jobs that have particles, by z cell, then y cell.
    pub jobs: Vec<Job>,
}

/// A step's decomposition: phases run one after the other (a job may start
/// as soon as the jobs of earlier phases that share its half cells are
/// done), then the remainder serially over the whole box.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Decomposition {
    /// Half borders in z: A's at the even indices, B's at the odd, from 0
    /// to the step's highest reach.
    pub z_halves: Vec<u32>,
    /// Half borders in y, from 0 to ny; `[0, ny]` without strips.
    pub y_halves: Vec<u32>,
    /// The phases that have particles, in order.
    pub phases: Vec<Phase>,
    /// Positions in the table of every particle that tries a move: job by
    /// job in phase order, then the remainder's; ascending within each.
    pub order: Vec<u32>,
    /// The remainder's part of `order`.
    pub remainder: Range<usize>,
    /// A slabs and y strips of grid A (1: no strips).
    pub slabs: usize,
    pub strips: usize,
}

impl Decomposition {
    /// Whether the box is cut in y as well.
    pub fn has_strips(&self) -> bool {
        self.strips > 1
    }
}

/// The cells a bed allows: slabs and strips per phase, and their least
/// thickness and width in voxels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Room {
    pub slabs: usize,
    pub strips: usize,
    pub thickness: u32,
    pub width: u32,
}

impl Room {
    /// Jobs a phase of grid A can have.
    pub fn jobs(&self) -> usize {
        self.slabs * self.strips
    }
}

/// The least width of a strip: twice the largest reach in y of any species.
pub fn min_width(catalog: &Catalog) -> u32 {
    let max_reach = (0..catalog.species() as u16)
        .map(|s| {
            let (lo, hi) = catalog.reach_y(s);
            (hi - lo) as u32
        })
        .max()
        .unwrap_or(2);
    2 * max_reach
}

/// The strips to use beside `slabs` slabs for `particles` particles in a
/// box of `ny` rows, strips at least `width` rows wide, under the slab cap
/// `limit` (a cap asks for slabs only): 1 when slabs are enough or the box
/// is too narrow for two.
pub fn strips_for(
    ny: u32,
    width: u32,
    slabs: usize,
    particles: usize,
    limit: Option<usize>,
) -> usize {
    if limit.is_some() || slabs >= SLABS_ENOUGH {
        return 1;
    }
    let by_width = (ny / width.max(1)) as usize;
    let by_count = particles / (MIN_PARTICLES_PER_CELL * slabs.max(1));
    let wanted = TARGET_JOBS.div_ceil(slabs.max(1));
    let strips = by_width.min(by_count).min(wanted);
    if strips < 2 { 1 } else { strips }
}

/// The cells of a bed whose particles (`particles` of them) reach up to
/// layer `height`, slabs at least `thickness` layers thick and strips
/// `width` rows wide, under the slab cap `limit`: the rule
/// [`decompose`] applies, for a report before a run.
pub fn room_of(
    ny: u32,
    (thickness, width): (u32, u32),
    height: u32,
    particles: usize,
    limit: Option<usize>,
) -> Room {
    let slabs = slabs::slabs_for(thickness, height, particles, limit);
    Room {
        slabs,
        strips: strips_for(ny, width, slabs, particles, limit),
        thickness,
        width,
    }
}

/// [`room_of`] for the species of `catalog`.
pub fn room(
    catalog: &Catalog,
    dims: Dims,
    height: u32,
    particles: usize,
    limit: Option<usize>,
) -> Room {
    let sizes = (slabs::min_thickness(catalog), min_width(catalog));
    room_of(dims.ny, sizes, height, particles, limit)
}

/// The y range `[lo, hi)` a particle can touch this step: clipped to the
/// box at walls; on a periodic y it may pass 0 or ny (then no strip holds
/// it).
#[inline]
fn reach_y(p: &Particle, catalog: &Catalog, dims: &Dims) -> (i64, i64) {
    let (lo, hi) = catalog.reach_y(p.species);
    let y = p.pos[1] as i64;
    if dims.periodic_y {
        (y + lo, y + hi)
    } else {
        ((y + lo).max(0), (y + hi).min(dims.ny as i64))
    }
}

/// Strip borders of grid A: `strips` strips balanced by the particles'
/// anchors, each at least `width` rows wide, from 0 to ny.
fn strip_borders(particles: &[Particle], ny: u32, strips: usize, width: u32) -> Vec<u32> {
    let mut count = vec![0u32; ny as usize];
    for p in particles {
        count[p.pos[1].clamp(0, ny as i32 - 1) as usize] += 1;
    }
    let n = particles.len();
    let mut borders = vec![0u32];
    let (mut seen, mut k) = (0usize, 1usize);
    for (y, &c) in count.iter().enumerate() {
        // The first row past the k-th quantile starts strip k.
        while k < strips && seen >= k * n / strips {
            let last = *borders.last().expect("starts with 0");
            let y = y as u32;
            if y >= last + width && y + width <= ny {
                borders.push(y);
            }
            k += 1;
        }
        seen += c as usize;
    }
    borders.push(ny);
    borders
}

/// Half borders from A's borders: `a0, mid0, a1, mid1, ..., an`.
fn halves_of(a: &[u32]) -> Vec<u32> {
    let mut cuts = Vec::with_capacity(2 * a.len());
    for w in a.windows(2) {
        cuts.extend([w[0], (w[0] + w[1]) / 2]);
    }
    cuts.push(*a.last().expect("at least two borders"));
    cuts
}

/// One axis's half cells: per coordinate the half it lies in, and the
/// grid cells over them.
struct Axis {
    cuts: Vec<u32>,
    /// `half[v]`: the half holding coordinate `v`, for `v` in `0..n`.
    half: Vec<u32>,
}

impl Axis {
    fn new(cuts: Vec<u32>) -> Axis {
        let n = *cuts.last().expect("at least one border") as usize;
        let mut half = vec![0u32; n];
        for (h, w) in cuts.windows(2).enumerate() {
            half[w[0] as usize..w[1] as usize].fill(h as u32);
        }
        Axis { cuts, half }
    }

    /// A cells: 2 halves each. B cells: the first and last 1 half, 2 else.
    fn cells(&self, cut: Cut) -> usize {
        let halves = self.cuts.len() - 1;
        match cut {
            Cut::A => halves / 2,
            Cut::B => halves / 2 + 1,
            Cut::Whole => 1,
        }
    }

    /// The halves holding the first and the last voxel of `[lo, hi)` (a
    /// non-empty range inside `0..n`).
    #[inline]
    fn ends(&self, lo: usize, hi: usize) -> (usize, usize) {
        (self.half[lo] as usize, self.half[hi - 1] as usize)
    }

    /// The cell of `cut` holding a range whose ends lie in halves `(a, b)`
    /// ([`Axis::ends`]), if one does.
    #[inline]
    fn cell(cut: Cut, (a, b): (usize, usize)) -> Option<usize> {
        let (ca, cb) = match cut {
            Cut::A => (a / 2, b / 2),
            Cut::B => (a.div_ceil(2), b.div_ceil(2)),
            Cut::Whole => (0, 0),
        };
        (ca == cb).then_some(ca)
    }

    /// The halves of cell `c` of `cut`.
    fn halves(&self, cut: Cut, c: usize) -> Range<usize> {
        let halves = self.cuts.len() - 1;
        match cut {
            Cut::A => 2 * c..2 * c + 2,
            Cut::B => (2 * c).saturating_sub(1)..(2 * c + 1).min(halves),
            Cut::Whole => 0..halves,
        }
    }

    /// The coordinates of a range of halves.
    fn span(&self, h: &Range<usize>) -> Range<u32> {
        self.cuts[h.start]..self.cuts[h.end]
    }
}

/// Reused between steps: fresh buffers would cost page faults.
#[derive(Debug, Default)]
pub struct Scratch {
    cell_of: Vec<u32>,
    starts: Vec<usize>,
}

/// The decomposition of a step for `particles` sorted by
/// [`Particle::sweep_order`]; `skip[i]` marks those that make no trial
/// (asleep). `limit` caps the slabs per phase (1: the serial reference).
/// The particles' cells are found on the threads of `team` when given
/// (the same decomposition on any).
pub fn decompose(
    particles: &[Particle],
    skip: &[bool],
    catalog: &Catalog,
    dims: Dims,
    limit: Option<usize>,
    scratch: &mut Scratch,
    team: Option<&Team>,
) -> Decomposition {
    let SlabPlan { a, top, .. } = slabs::plan(particles, catalog, dims.nz, limit);
    let slabs = a.len() - 1;
    let strips = strips_for(dims.ny, min_width(catalog), slabs, particles.len(), limit);
    let y_borders = if strips > 1 {
        strip_borders(particles, dims.ny, strips, min_width(catalog))
    } else {
        vec![0, dims.ny]
    };
    let strips = y_borders.len() - 1;
    // No particle reaches above `top`: the halves end there.
    let mut z_cuts = halves_of(&a);
    for c in &mut z_cuts {
        *c = (*c).min(top);
    }
    let z = Axis::new(z_cuts);
    let y = Axis::new(if strips > 1 {
        halves_of(&y_borders)
    } else {
        vec![0, dims.ny]
    });
    let mut kinds = Vec::new();
    if strips > 1 {
        kinds.extend([
            (Cut::A, Cut::A),
            (Cut::A, Cut::B),
            (Cut::B, Cut::A),
            (Cut::B, Cut::B),
        ]);
    }
    if strips == 1 || dims.periodic_y {
        kinds.extend([(Cut::A, Cut::Whole), (Cut::B, Cut::Whole)]);
    }
    if slabs == 1 {
        // One slab holds every reach: the B slabs would have no particle.
        kinds.retain(|k| k.0 == Cut::A);
    }
    // Cell ids: phase by phase, z cell then y cell; the remainder last.
    let mut first = Vec::with_capacity(kinds.len());
    let mut remainder_id = 0;
    for &(cz, cy) in &kinds {
        first.push(remainder_id);
        remainder_id += z.cells(cz) * y.cells(cy);
    }
    let Scratch { cell_of, starts } = scratch;
    let none = u32::MAX;
    // Per phase: its cuts, its first cell id and its cells along y.
    let kinds: Vec<(Cut, Cut, usize, usize)> = kinds
        .iter()
        .zip(&first)
        .map(|(&(cz, cy), &f)| (cz, cy, f, y.cells(cy)))
        .collect();
    // Each particle's cell: the first phase one of whose cells holds its
    // reach. Independent per particle, so split between the threads.
    let cell = |i: usize| -> u32 {
        if skip[i] {
            return none;
        }
        let p = &particles[i];
        let (zl, zh) = slabs::reach(p, catalog, dims.nz);
        let (yl, yh) = reach_y(p, catalog, &dims);
        let y_inside = yl >= 0 && yh <= dims.ny as i64;
        // The halves of the reach's ends, looked up once for all phases.
        let hz = z.ends(zl as usize, zh as usize);
        let hy = if y_inside {
            y.ends(yl as usize, yh as usize)
        } else {
            (0, 0)
        };
        for &(cz, cy, first, y_cells) in &kinds {
            if cy != Cut::Whole && !y_inside {
                continue;
            }
            let Some(iz) = Axis::cell(cz, hz) else {
                continue;
            };
            let Some(iy) = Axis::cell(cy, hy) else {
                continue;
            };
            return (first + iz * y_cells + iy) as u32;
        }
        remainder_id as u32
    };
    // Every slot is written: sized, not cleared.
    cell_of.resize(particles.len(), none);
    cell_of.truncate(particles.len());
    fill_split(team, cell_of, cell);
    // A stable counting sort of the positions by cell.
    starts.clear();
    starts.resize(remainder_id + 2, 0);
    for &c in cell_of.iter().filter(|&&c| c != none) {
        starts[c as usize + 1] += 1;
    }
    for i in 1..starts.len() {
        starts[i] += starts[i - 1];
    }
    let mut order = vec![0u32; starts[remainder_id + 1]];
    let mut next = starts.clone();
    for (i, &c) in cell_of.iter().enumerate() {
        if c != none {
            order[next[c as usize]] = i as u32;
            next[c as usize] += 1;
        }
    }
    let mut phases = Vec::new();
    for &(cz, cy, first, y_cells) in &kinds {
        let mut jobs = Vec::new();
        for iz in 0..z.cells(cz) {
            for iy in 0..y_cells {
                let id = first + iz * y_cells + iy;
                let range = starts[id]..starts[id + 1];
                if range.is_empty() {
                    continue;
                }
                let halves = (z.halves(cz, iz), y.halves(cy, iy));
                jobs.push(Job {
                    z: z.span(&halves.0),
                    y: y.span(&halves.1),
                    particles: range,
                    halves,
                });
            }
        }
        if !jobs.is_empty() {
            phases.push(Phase {
                cuts: (cz, cy),
                jobs,
            });
        }
    }
    Decomposition {
        z_halves: z.cuts,
        y_halves: y.cuts,
        phases,
        remainder: starts[remainder_id]..starts[remainder_id + 1],
        order,
        slabs,
        strips,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Setup;

    /// A catalog of spheres of diameter 8 in a box `nx x ny x nz`.
    fn spheres(nx: u32, ny: u32, nz: u32, periodic: bool) -> (Catalog, Dims) {
        let b = if periodic { "periodic" } else { "wall" };
        let setup = Setup::parse(&format!(
            "[box]\nnx = {nx}\nny = {ny}\nnz = {nz}\nx = \"{b}\"\ny = \"{b}\"\n\
             [[species]]\nshape = \"sphere\"\ndiameter = 8\ncount = 1\n"
        ))
        .unwrap();
        (Catalog::new(&setup, 1 << 20), setup.dims())
    }

    /// `n` particles scattered over `0..nx x 0..ny x 0..depth`, sorted.
    fn scattered(n: usize, nx: u32, ny: u32, depth: u32) -> Vec<Particle> {
        let mut ps: Vec<Particle> = (0..n)
            .map(|i| Particle {
                id: i as u32,
                species: 0,
                orient: 0,
                pos: [
                    (i * 7919 % nx as usize) as i32,
                    (i * 104_729 % (ny as usize - 8)) as i32,
                    (i * 15_485_863 % depth as usize) as i32,
                ],
            })
            .collect();
        ps.sort_unstable_by(Particle::sweep_order);
        ps
    }

    /// The decomposition of `ps` with no particle asleep.
    fn decompose_awake(
        ps: &[Particle],
        catalog: &Catalog,
        dims: Dims,
        slab_limit: Option<usize>,
    ) -> Decomposition {
        let skip = vec![false; ps.len()];
        decompose(
            ps,
            &skip,
            catalog,
            dims,
            slab_limit,
            &mut Scratch::default(),
            None,
        )
    }

    /// Every particle lies in exactly one job or the remainder, its reach
    /// inside its job's cell; no two jobs of a phase overlap.
    fn assert_valid(d: &Decomposition, ps: &[Particle], catalog: &Catalog, dims: Dims) {
        let mut seen = vec![0; ps.len()];
        for &i in &d.order {
            seen[i as usize] += 1;
        }
        assert!(seen.iter().all(|&s| s == 1), "each particle once");
        for phase in &d.phases {
            for (n, job) in phase.jobs.iter().enumerate() {
                let idx = &d.order[job.particles.clone()];
                assert!(idx.windows(2).all(|w| w[0] < w[1]), "table order");
                for &i in idx {
                    let p = &ps[i as usize];
                    let (zl, zh) = slabs::reach(p, catalog, dims.nz);
                    let (yl, yh) = reach_y(p, catalog, &dims);
                    assert!(job.z.start <= zl && zh <= job.z.end, "{job:?} {p:?}");
                    if phase.cuts.1 != Cut::Whole {
                        assert!(
                            job.y.start as i64 <= yl && yh <= job.y.end as i64,
                            "{job:?} {p:?}"
                        );
                    }
                }
                for other in &phase.jobs[n + 1..] {
                    let z = job.z.start.max(other.z.start) < job.z.end.min(other.z.end);
                    let y = job.y.start.max(other.y.start) < job.y.end.min(other.y.end);
                    assert!(!(z && y), "{job:?} and {other:?} overlap");
                }
            }
        }
    }

    #[test]
    fn a_tall_narrow_box_keeps_slabs_and_a_wide_shallow_one_gets_strips() {
        // A column 40 wide (two strips need 2 x 2 x 10 rows) and 1000 deep.
        let (catalog, dims) = spheres(40, 40, 1000, false);
        let ps = scattered(3000, 40, 40, 990);
        let d = decompose_awake(&ps, &catalog, dims, None);
        assert_valid(&d, &ps, &catalog, dims);
        assert!(!d.has_strips() && d.slabs > 10, "{} slabs", d.slabs);
        let cuts: Vec<_> = d.phases.iter().map(|p| p.cuts).collect();
        assert_eq!(cuts, [(Cut::A, Cut::Whole), (Cut::B, Cut::Whole)]);
        assert!(d.remainder.is_empty());
        // Deep enough for SLABS_ENOUGH slabs: slabs, however wide.
        let (catalog, dims) = spheres(400, 400, 1400, false);
        let ps = scattered(20_000, 400, 400, 1390);
        let d = decompose_awake(&ps, &catalog, dims, None);
        assert!(
            !d.has_strips() && d.slabs >= SLABS_ENOUGH,
            "{} slabs",
            d.slabs
        );
        // A wide shallow bed: one slab, many strips, four phases.
        let (catalog, dims) = spheres(1024, 1024, 60, false);
        let ps = scattered(4000, 1024, 1024, 12);
        let d = decompose_awake(&ps, &catalog, dims, None);
        assert_valid(&d, &ps, &catalog, dims);
        assert_eq!(d.slabs, 1);
        assert!(d.strips >= 40, "{} strips", d.strips);
        let cuts: Vec<_> = d.phases.iter().map(|p| p.cuts).collect();
        assert_eq!(cuts, [(Cut::A, Cut::A), (Cut::A, Cut::B)]);
        assert!(d.phases[0].jobs.len() >= 40);
        assert!(d.remainder.is_empty());
        // A cap on the slabs asks for the slabs alone.
        let d = decompose_awake(&ps, &catalog, dims, Some(1));
        assert!(!d.has_strips() && d.phases.len() == 1 && d.phases[0].jobs.len() == 1);
    }

    #[test]
    fn the_decomposition_is_the_same_on_any_team() {
        let (catalog, dims) = spheres(512, 512, 200, true);
        let ps = scattered(20_000, 512, 512, 150);
        let skip: Vec<bool> = (0..ps.len()).map(|i| i % 11 == 4).collect();
        let alone = decompose(
            &ps,
            &skip,
            &catalog,
            dims,
            None,
            &mut Scratch::default(),
            None,
        );
        for threads in [2, 3] {
            let team = Team::new(threads).unwrap();
            let mut scratch = Scratch::default();
            for _ in 0..2 {
                let d = decompose(&ps, &skip, &catalog, dims, None, &mut scratch, Some(&team));
                assert_eq!(d, alone, "{threads} threads");
            }
        }
    }

    #[test]
    fn slabs_and_strips_hold_every_particle_and_periodic_seams_go_to_whole_rows() {
        let (catalog, dims) = spheres(512, 512, 200, true);
        let ps = scattered(6000, 512, 512, 100);
        let mut skip = vec![false; ps.len()];
        skip[17] = true;
        let d = decompose(
            &ps,
            &skip,
            &catalog,
            dims,
            None,
            &mut Scratch::default(),
            None,
        );
        assert!(d.has_strips() && d.slabs > 1, "{} x {}", d.slabs, d.strips);
        assert_eq!(d.order.len(), ps.len() - 1, "the sleeper makes no trial");
        assert!(!d.order.contains(&17));
        // Validity with the sleeper put back as moved by nobody.
        let mut seen = vec![false; ps.len()];
        for &i in &d.order {
            seen[i as usize] = true;
        }
        assert!(seen.iter().enumerate().all(|(i, &s)| s == (i != 17)));
        let whole: usize = d
            .phases
            .iter()
            .filter(|p| p.cuts.1 == Cut::Whole)
            .flat_map(|p| &p.jobs)
            .map(|j| j.particles.len())
            .sum();
        // The seam at y = 0 cuts only the particles within a reach of it.
        assert!(whole > 0 && whole * 20 < ps.len(), "{whole}");
        assert!(d.remainder.is_empty());
        let d = decompose_awake(&ps, &catalog, dims, None);
        assert_valid(&d, &ps, &catalog, dims);
    }
}
