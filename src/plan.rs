//! What a scene will do before it runs: box size and memory, particle
//! shapes and counts, and where the box words will live. `voxpack check`
//! prints it; `voxpack run` checks it against the machine first.

use crate::error::{Error, Result};
use crate::grid::{Backing, Dims};
use crate::human::human_bytes;
use crate::particle::Particle;
use crate::run::layout::BOX_FILE;
use crate::scene::{Class, Setup};
use crate::sprite::Sprite;
use std::fmt::Write as _;
use std::path::Path;

/// One size class as it will be packed.
#[derive(Debug, Clone)]
pub struct SpeciesPlan {
    pub name: String,
    pub shape: String,
    pub count: u32,
    pub voxels: u64,
    pub extent: [u32; 3],
    /// For a turning class: the lattice step in degrees and the number of
    /// its orientations the particles can reach.
    pub turning: Option<(u32, u64)>,
}

/// The resources and contents of a scene.
#[derive(Debug, Clone)]
pub struct Plan {
    pub dims: Dims,
    pub species: Vec<SpeciesPlan>,
    pub particles: u64,
    pub particle_bytes: u64,
}

impl Plan {
    /// The plan of `setup`.
    pub fn new(setup: &Setup) -> Plan {
        let species = setup
            .classes()
            .iter()
            .map(|c| SpeciesPlan {
                name: c.name.clone(),
                shape: setup.scene().species[c.owner].shape.clone(),
                count: c.count,
                voxels: c.reference.count(),
                extent: c.reference.extent(),
                turning: c
                    .rule
                    .map(|r| (r.lattice.step_deg, r.reachable_orientations())),
            })
            .collect();
        let particles = setup.total_particles();
        Plan {
            dims: setup.dims(),
            species,
            particles,
            particle_bytes: particles * std::mem::size_of::<Particle>() as u64,
        }
    }

    /// Bytes of memory the particles take once all are in: their table and
    /// the insertion schedule (one species index each).
    pub fn table_bytes(&self) -> u64 {
        crate::memory::particle_bytes(self.particles)
    }

    /// Layers a bed of every particle would fill at a packing fraction of
    /// 0.60, over the container's columns only (above the base).
    pub fn bed_depth(&self, setup: &Setup) -> f64 {
        let d = &self.dims;
        let floor = match setup.fixed() {
            Some(f) => (0..d.ny)
                .flat_map(|y| (0..d.nx).map(move |x| (x, y)))
                .filter(|&(x, y)| f.open(x, y))
                .count() as f64,
            _ => d.nx as f64 * d.ny as f64,
        };
        self.solid_voxels() as f64 / 0.6 / floor.max(1.0)
    }

    /// Solid voxels once every particle is in.
    pub fn solid_voxels(&self) -> u64 {
        self.species.iter().map(|s| s.voxels * s.count as u64).sum()
    }

    /// The backing a run picks: `requested`, or under `auto` a memory map
    /// when the box exceeds `mmap_above` bytes.
    pub fn backing(&self, requested: BackingChoice, mmap_above: u64, out: &Path) -> Backing {
        let mapped = match requested {
            BackingChoice::Memory => false,
            BackingChoice::Mmap => true,
            BackingChoice::Auto => self.dims.bytes() > mmap_above,
        };
        if mapped {
            Backing::Mapped(out.join(BOX_FILE))
        } else {
            Backing::Memory
        }
    }

    /// Checks that the box fits where it will live: RAM for a memory box
    /// (at most 80 % of what is available now), the disk of `dir` for a
    /// mapped one.
    pub fn check_fits(&self, backing: &Backing, dir: &Path) -> Result<()> {
        // The particle table (and the insertion schedule) is in memory
        // whatever the backing of the box.
        crate::memory::check(
            format!("the particle table of {} particles", self.particles),
            self.table_bytes(),
        )?;
        let bytes = self.dims.bytes();
        match backing {
            Backing::Memory => {
                if let Some(avail) = crate::memory::available()
                    && bytes > crate::memory::limit(avail)
                {
                    return Err(Error::TooLarge {
                        bytes,
                        message: format!(
                            "only {} of memory available (the limit is 80 % of it); use --backing mmap",
                            human_bytes(avail)
                        ),
                    });
                }
            }
            Backing::Mapped(_) => {
                let free = fs4::available_space(dir).map_err(|e| Error::io(dir, e))?;
                if bytes > free {
                    return Err(Error::TooLarge {
                        bytes,
                        message: format!(
                            "only {} free on the disk of {}",
                            human_bytes(free),
                            dir.display()
                        ),
                    });
                }
            }
        }
        Ok(())
    }

    /// The cells of the sweep's decomposition (`engine/cells.rs`) a bed of
    /// every particle (at a packing fraction of 0.60) would allow: slabs,
    /// strips, jobs per phase, and the most threads equal jobs would keep
    /// busy, in one line.
    pub fn parallelism(&self, setup: &Setup) -> String {
        let d = &self.dims;
        // Each class's reach in z and y, as the catalog takes it, from
        // extents (no sprite is built for a report).
        let reach = |c: &Class, axis: usize| -> u32 {
            match c.rule {
                None => c.reference.extent()[axis] + 2,
                Some(_) => (2.0 * c.shape.bounding_radius()).ceil() as u32 + 5,
            }
        };
        let most = |axis| {
            setup
                .classes()
                .iter()
                .map(|c| reach(c, axis))
                .max()
                .unwrap_or(2)
        };
        let depth = self.bed_depth(setup).min(d.nz as f64);
        let room = crate::engine::cells::room_of(
            d.ny,
            (2 * most(2), 2 * most(1)),
            depth as u32,
            self.particles as usize,
            None,
        );
        let jobs = room.jobs();
        let busy: Vec<String> = crate::engine::available::PROJECTED_THREADS
            .iter()
            .map(|&t| format!("{:.1} at {t}", jobs as f64 / jobs.div_ceil(t) as f64))
            .collect();
        let strips = if room.strips > 1 {
            format!(" x {} strips of >= {} rows", room.strips, room.width)
        } else {
            String::new()
        };
        format!(
            "parallel   a settled bed about {depth:.1} layers deep: {} slab(s) of >= {} layers{strips} = {jobs} job(s) per phase; \
             equal jobs would keep busy at most {} threads",
            room.slabs,
            room.thickness,
            busy.join(", ")
        )
    }

    /// A human-readable report.
    pub fn report(&self, setup: &Setup) -> String {
        let scene = setup.scene();
        let d = &self.dims;
        let sprite_bytes: Vec<usize> = setup.classes().iter().map(|c| sprite_bytes(c, d)).collect();
        let b = |p: bool| if p { "periodic" } else { "wall" };
        let mut s = String::new();
        let _ = writeln!(
            s,
            "box        {} x {} x {} voxels = {} voxels; x {}, y {}, floor at z = 0",
            d.nx,
            d.ny,
            d.nz,
            d.voxels(),
            b(d.periodic_x),
            b(d.periodic_y)
        );
        // The container and the base (fixed voxels), when the scene has them.
        if let Some(fixed) = setup.fixed() {
            for line in fixed.describe(scene.base.as_ref()) {
                let _ = writeln!(s, "{line}");
            }
        }
        let _ = writeln!(
            s,
            "box memory {} (1 bit per voxel, rows padded to {} words of 64 bits)",
            human_bytes(d.bytes()),
            d.wpr
        );
        let _ = writeln!(
            s,
            "particles  {} in {} species{}; metadata {} bytes each, {} in all",
            self.particles,
            scene.species.len(),
            if self.species.len() > scene.species.len() {
                format!(" ({} size classes)", self.species.len())
            } else {
                String::new()
            },
            std::mem::size_of::<Particle>(),
            human_bytes(self.particle_bytes)
        );
        // The size classes of one scene species make one line.
        let mut shown = vec![false; scene.species.len()];
        let owner_of = |k: usize| setup.class(k).owner;
        for (i, sp) in self.species.iter().enumerate() {
            let owner = owner_of(i);
            let members: Vec<usize> = (0..self.species.len())
                .filter(|&k| owner_of(k) == owner)
                .collect();
            let classes: Vec<&SpeciesPlan> = members.iter().map(|&k| &self.species[k]).collect();
            if classes.len() > 1 {
                if !shown[owner] {
                    shown[owner] = true;
                    let count: u64 = classes.iter().map(|c| c.count as u64).sum();
                    let vmin = classes.iter().map(|c| c.voxels).min().unwrap_or(0);
                    let vmax = classes.iter().map(|c| c.voxels).max().unwrap_or(0);
                    let ext =
                        (0..3).map(|a| classes.iter().map(|c| c.extent[a]).max().unwrap_or(0));
                    let ext: Vec<String> = ext.map(|e| e.to_string()).collect();
                    let bytes: u64 = members.iter().map(|&k| sprite_bytes[k] as u64).sum();
                    let name = setup.species_name(owner);
                    let _ = writeln!(
                        s,
                        "  {:<12} {:<9} x{:<7} in {} size classes, {vmin}..{vmax} voxels each, extent up to {}, sprites {}{}",
                        name,
                        sp.shape,
                        count,
                        classes.len(),
                        ext.join(" x "),
                        human_bytes(bytes),
                        match sp.turning {
                            Some((step, _)) =>
                                format!("; each class turns on a {step} degree lattice"),
                            None => String::new(),
                        }
                    );
                }
                continue;
            }
            let c = setup.class(i);
            let estimated = if c.rule.is_none() && map_voxels(&c.reference) > EXACT_SPRITE_VOXELS {
                " (estimated)"
            } else {
                ""
            };
            let _ = write!(
                s,
                "  {:<12} {:<9} x{:<7} {} voxels each, extent {} x {} x {}, sprite {}{}",
                sp.name,
                sp.shape,
                sp.count,
                sp.voxels,
                sp.extent[0],
                sp.extent[1],
                sp.extent[2],
                human_bytes(sprite_bytes[i] as u64),
                estimated
            );
            match sp.turning {
                Some((step, n)) => {
                    let _ = writeln!(
                        s,
                        "; turns on a {step} degree lattice, {n} orientations within reach (all of them cached: about {})",
                        human_bytes(n * sprite_bytes[i] as u64)
                    );
                }
                None => s.push('\n'),
            }
        }
        for line in distributions(setup) {
            let _ = writeln!(s, "{line}");
        }
        for w in setup.warnings() {
            let _ = writeln!(s, "warning    {w}");
        }
        let solid = self.solid_voxels();
        let _ = writeln!(
            s,
            "solid      {} voxels = {:.3} of the box; a bed at 0.60 would be {:.0} layers deep",
            solid,
            solid as f64 / d.voxels() as f64,
            self.bed_depth(setup)
        );
        let _ = writeln!(s, "{}", self.parallelism(setup));
        let ins = &scene.insertion;
        // Any `every` up to u64::MAX is a valid scene, so the product may
        // pass what a step count holds (the last event is never reached).
        let all_in = match self
            .particles
            .div_ceil(ins.per_event as u64)
            .checked_mul(ins.every)
        {
            Some(steps) => format!("all in after about {steps} steps"),
            None => "the last one due after more steps than a run can take (2^64)".to_string(),
        };
        let _ = writeln!(
            s,
            "insertion  {} particle(s) every {} step(s) at the top; {all_in}",
            ins.per_event, ins.every,
        );
        let _ = writeln!(
            s,
            "rule       rebound {}; stop at {} steps or when settled (mean height falls < {} voxels in {} steps)",
            scene.rebound,
            scene.stop.max_steps,
            scene.stop.settle_tolerance,
            scene.stop.settle_window
        );
        s
    }
}

/// The backing asked for on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BackingChoice {
    Auto,
    Memory,
    Mmap,
}

/// The bytes of class `c`'s sprite in a box of `dims`; for a turning class,
/// which keeps no shells but one turned sprite per orientation it visits,
/// of one at an oblique orientation (45°, 35°, 20°), about the size of
/// each.
fn sprite_bytes(c: &Class, dims: &Dims) -> usize {
    match c.rule {
        // Building the 78 shell lists scans the map's bounding box 78 times
        // (53 s for a sphere of d = 600): a large one is estimated instead.
        None if map_voxels(&c.reference) > EXACT_SPRITE_VOXELS => {
            estimated_sprite_bytes(&c.reference)
        }
        None => Sprite::new(&c.reference, dims).bytes(),
        Some(_) => {
            let lattice = crate::orient::Lattice::new(5).expect("5 divides 360");
            let oblique = lattice.matrix(lattice.index([9, 7, 4]));
            Sprite::from_runs(&c.shape.runs_rotated(&oblique), dims).bytes()
        }
    }
}

/// The bounding box of a map, in voxels.
fn map_voxels(map: &crate::shape::VoxelMap) -> u64 {
    map.extent().iter().map(|&e| e as u64).product()
}

/// Above this many voxels in its bounding box a sprite's size is estimated
/// for the report rather than built (a sphere of d = 128 is 2.1 M).
const EXACT_SPRITE_VOXELS: u64 = 1 << 21;

/// The bytes of a translation-only sprite of `map`, estimated in one scan:
/// its full list holds a segment per 64 voxels of each row's span, and
/// each of the 78 shell lists (lead, trail, change for 26 directions)
/// and of the 26 step lists (the change lists with their leading voxels)
/// about one segment per row (the ends a move uncovers or covers; a
/// sphere of d = 300 before the step lists: 131.6 MiB built, about 132 MiB
/// estimated; d = 130: 10 % over).
fn estimated_sprite_bytes(map: &crate::shape::VoxelMap) -> usize {
    let [nx, ny, nz] = map.extent().map(|e| e as usize);
    let voxels = map.voxels();
    let (mut rows, mut full) = (0usize, 0usize);
    for row in voxels.chunks(nx.max(1)).take(ny * nz) {
        if let (Some(lo), Some(hi)) = (row.iter().position(|&v| v), row.iter().rposition(|&v| v)) {
            rows += 1;
            full += (hi - lo + 1).div_ceil(64);
        }
    }
    (full + 78 * rows) * std::mem::size_of::<crate::grid::Seg>()
        + 26 * rows * std::mem::size_of::<crate::sprite::StepSeg>()
}

/// One line per scene species with a size distribution or a mixture
/// share: what was asked and how many size classes the drawn sizes fill.
fn distributions(setup: &Setup) -> Vec<String> {
    use crate::sizes::Distribution;
    let scene = setup.scene();
    let mut out = Vec::new();
    if let Some(m) = &scene.mixture {
        out.push(format!(
            "mixture    {} particles, species fractions by {}",
            m.particles,
            m.by.name()
        ));
    }
    for (j, s) in scene.species.iter().enumerate() {
        let Some(Ok(z)) = s.sizes.as_ref().map(|z| z.check("sizes")) else {
            continue;
        };
        let classes: Vec<(f64, u32)> = setup
            .classes()
            .iter()
            .filter(|c| c.owner == j)
            .map(|c| (c.size.unwrap_or(0.0), c.count))
            .collect();
        let n: u32 = classes.iter().map(|c| c.1).sum();
        let what = match &z.distribution {
            Distribution::LogNormal {
                median,
                sigma,
                lo,
                hi,
            } => format!(
                "log-normal, number median {median:.3}, gsd {:.3}, cut to {lo:.2}..{hi:.2}",
                sigma.exp()
            ),
            Distribution::Table { sizes, .. } => format!("table of {} sizes", sizes.len()),
        };
        let name = setup.species_name(j);
        out.push(format!(
            "sizes      {name}: {what} (equivalent-sphere diameters); {n} particles in {} size classes of {:.1} % from {:.2} to {:.2} voxels",
            classes.len(),
            100.0 * z.resolution,
            classes.first().map_or(0.0, |c| c.0),
            classes.last().map_or(0.0, |c| c.0),
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sphere(d: u32) -> Setup {
        Setup::parse(&format!(
            "[box]\nnx = {n}\nny = {n}\nnz = {n}\n[[species]]\nshape = \"sphere\"\ndiameter = {d}\ncount = 1\n",
            n = d + 10
        ))
        .unwrap()
    }

    #[test]
    fn a_large_sprite_is_estimated_for_the_report_not_built() {
        // Just above the exact limit: the estimate is close to the sprite.
        let setup = sphere(130);
        let c = setup.class(0);
        assert!(map_voxels(&c.reference) > EXACT_SPRITE_VOXELS);
        let exact = Sprite::new(&c.reference, &setup.dims()).bytes() as f64;
        let estimate = sprite_bytes(c, &setup.dims()) as f64;
        assert!(
            (estimate / exact - 1.0).abs() < 0.25,
            "{estimate} vs {exact}"
        );
        let report = Plan::new(&setup).report(&setup);
        assert!(report.contains("(estimated)"), "{report}");
        // A small one is still exact.
        let small = sphere(16);
        assert!(!Plan::new(&small).report(&small).contains("(estimated)"));
    }

    #[test]
    fn insertion_events_past_any_step_count_are_reported_not_overflowed() {
        // Fuzz regression (tests/fuzz/regressions/cylinder-s1-m537.toml):
        // `every` near 2^63 overflowed the steps until all are in.
        for every in [1u64 << 62, u64::MAX] {
            let setup = Setup::parse(&format!(
                "[box]\nnx = 20\nny = 20\nnz = 20\n[insertion]\nevery = {every}\n\
                 [[species]]\nshape = \"sphere\"\ndiameter = 4\ncount = 5\n"
            ))
            .unwrap();
            let report = Plan::new(&setup).report(&setup);
            assert!(
                report.contains("more steps than a run can take"),
                "{report}"
            );
        }
    }

    #[test]
    fn the_particle_table_is_checked_against_memory_whatever_the_backing() {
        let setup = sphere(16);
        let mut plan = Plan::new(&setup);
        // 2^40 particles: 26 TiB of table, whatever holds the box.
        plan.particles = 1 << 40;
        let dir = tempfile::tempdir().unwrap();
        for backing in [
            Backing::Memory,
            Backing::Mapped(dir.path().join("box.bits")),
        ] {
            let e = plan.check_fits(&backing, dir.path()).unwrap_err();
            assert!(matches!(e, Error::Memory { .. }), "{e}");
            assert!(
                e.to_string()
                    .starts_with("the particle table of 1099511627776 particles needs"),
                "{e}"
            );
        }
    }
}
