//! The JSON summary of a run: the scene's key facts, what the run did and
//! the bed's measures (see [`crate::stats`]).

use super::RunFacts;
use crate::engine::Engine;
use crate::provenance::Build;
use crate::scene::Boundary;
use crate::stats::orientation::{self, Orientation};
use crate::stats::{BedStats, BulkCoordination, Contacts, Measures, Surface, contacts};
use crate::units::Units;
use serde::Serialize;

/// Everything `summary.json` holds.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    pub seed: u64,
    #[serde(rename = "box")]
    pub box_: BoxSummary,
    /// The size of a voxel (`[box] voxel_size`, `unit`); the lengths of
    /// this summary are in voxels (see `box.size`).
    pub units: Units,
    /// Time steps done.
    pub steps: u64,
    pub particles: ParticleCounts,
    /// Per species the engine packs: the scene's species, or their size
    /// classes when they have a size distribution.
    pub species: Vec<SpeciesSummary>,
    /// Per species of the scene file (its size classes together).
    pub scene_species: Vec<SceneSpeciesSummary>,
    /// Requested against drawn and packed sizes, per species with a size
    /// distribution (see `sizes.csv`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub size_distributions: Vec<crate::stats::sizes::SpeciesSizes>,
    /// Requested against achieved fractions of a `[mixture]`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mixture: Option<Vec<crate::stats::sizes::MixtureRow>>,
    pub moves: MoveSummary,
    pub wall_seconds: f64,
    /// Trial moves per wall-clock second; `null` when no time was measured.
    pub trial_moves_per_second: Option<f64>,
    pub stop: StopSummary,
    pub backing: String,
    /// Threads of the run; `null` when not known (`voxpack stats` of a run
    /// whose earlier summary is missing).
    pub threads: Option<usize>,
    /// The rotated-sprite cache (all zero when no species turns).
    pub sprite_cache: crate::catalog::CacheStats,
    pub bed: BedStats,
    /// The top surface: height map statistics and roughness.
    pub surface: Surface,
    /// Contacts and coordination numbers.
    pub contacts: ContactSummary,
    /// The angle of each particle's shape axis to z: per species and over
    /// all particles (see [`super::orientation`]).
    pub orientation: Orientation,
    /// Which voxpack measured the run and which stepped it.
    pub provenance: Provenance,
}

/// The builds of voxpack behind a summary (see [`crate::provenance`]).
#[derive(Debug, Clone, Serialize)]
pub struct Provenance {
    /// The build that wrote this summary.
    pub written_by: Build,
    /// The builds that wrote the run's checkpoints, oldest first; empty
    /// for a run folder of a build that did not record them.
    pub run_by: Vec<Build>,
}

#[derive(Debug, Clone, Serialize)]
pub struct BoxSummary {
    pub nx: u32,
    pub ny: u32,
    pub nz: u32,
    pub x: Boundary,
    pub y: Boundary,
    pub voxels: u64,
    /// Bytes of the bit box, row padding included.
    pub bytes: u64,
    /// The box's edge lengths along x, y, z in `units.unit`.
    pub size: [f64; 3],
}

#[derive(Debug, Clone, Serialize)]
pub struct ParticleCounts {
    /// Particles in the box.
    pub inserted: u64,
    /// Particles the scene asks for.
    pub total: u64,
    /// Particles not yet in the box.
    pub waiting: u64,
    /// Particles in the box that cannot sink (see `settled_definition`).
    pub settled: u64,
    /// Particles in the box with a free downward move.
    pub still_moving: u64,
    pub settled_definition: &'static str,
}

/// Contacts over all particles, and over those in the bulk region.
#[derive(Debug, Clone, Serialize)]
pub struct ContactSummary {
    #[serde(flatten)]
    pub all: Contacts,
    /// Particles whose centroid lies in the bulk region.
    pub bulk: BulkCoordination,
}

#[derive(Debug, Clone, Serialize)]
pub struct SpeciesSummary {
    pub name: String,
    pub shape: String,
    /// Particles of this species the scene asks for.
    pub count: u32,
    /// Particles of this species in the box.
    pub inserted: u64,
    /// Voxels of a particle in the reference orientation.
    pub voxels_per_particle: u64,
    /// Volume of the analytic shape, in cubic voxels.
    pub nominal_volume: f64,
    /// `voxels_per_particle / nominal_volume`: how much more (or less) the
    /// digitised shape holds than the ideal one.
    pub voxels_over_nominal: f64,
    /// Solid voxels of the species' particles in the box.
    pub solid_voxels: u64,
    /// Those over the voxels of the box.
    pub box_fraction: f64,
    /// The species' solid voxels in the bulk region over its voxels; `null`
    /// without a bulk region.
    pub bulk_fraction: Option<f64>,
    /// Mean coordination number of the species' particles; `null` without
    /// particles.
    pub mean_coordination: Option<f64>,
    /// Particles of the species that are settled and that can still sink.
    pub settled: u64,
    pub still_moving: u64,
}

/// One species of the scene file, its size classes added up.
#[derive(Debug, Clone, Serialize)]
pub struct SceneSpeciesSummary {
    pub name: String,
    pub shape: String,
    /// Size classes it was drawn into (1 without a distribution).
    pub size_classes: usize,
    /// Particles the scene asks for (its count, or its mixture share).
    pub count: u64,
    pub inserted: u64,
    pub solid_voxels: u64,
    pub box_fraction: f64,
    pub bulk_fraction: Option<f64>,
}

#[derive(Debug, Clone, Serialize)]
pub struct MoveSummary {
    pub trials: u64,
    pub accepted: u64,
    /// `accepted / trials`; 0 when there were no trials.
    pub accepted_fraction: f64,
    /// Trials made outside a parallel phase (one slab, or fitting no slab).
    pub serialised: u64,
    /// `serialised / trials`; 0 when there were no trials.
    pub serialised_fraction: f64,
    /// Particle-steps skipped asleep, with no trial (`[sleeping]`).
    pub slept: u64,
}

#[derive(Debug, Clone, Serialize)]
pub struct StopSummary {
    /// The reason in words.
    pub reason: String,
    /// `settled`, `max_steps` or `box_full`; `running` for a run measured at
    /// a checkpoint before it ended.
    pub kind: &'static str,
}

impl Summary {
    /// The summary of `engine`'s run, with its measures `m` (see
    /// [`crate::stats::measure`]).
    pub fn new(engine: &Engine, info: &RunFacts, m: &Measures) -> Summary {
        let setup = engine.setup();
        let scene = setup.scene();
        let dims = engine.grid().dims();
        let n = setup.classes().len();
        let (mut settled, mut moving) = (vec![0u64; n], vec![0u64; n]);
        for (i, p) in engine.particles().iter().enumerate() {
            let s = p.species as usize;
            if m.settling.can_sink[i] {
                moving[s] += 1;
            } else {
                settled[s] += 1;
            }
        }
        let species = setup
            .classes()
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let voxels = engine.catalog().get(i as u16, 0).voxels;
                let nominal = c.shape.nominal_volume();
                let f = &m.species[i];
                SpeciesSummary {
                    name: c.name.clone(),
                    shape: scene.species[c.owner].shape.clone(),
                    count: c.count,
                    inserted: f.particles,
                    voxels_per_particle: voxels,
                    nominal_volume: nominal,
                    voxels_over_nominal: voxels as f64 / nominal,
                    solid_voxels: f.solid_voxels,
                    box_fraction: f.box_fraction,
                    bulk_fraction: f.bulk_fraction,
                    mean_coordination: contacts::mean_of(&m.contacts, |k| {
                        engine.particles()[k].species as usize == i
                    })
                    .1,
                    settled: settled[i],
                    still_moving: moving[i],
                }
            })
            .collect();
        let mut scene_species: Vec<SceneSpeciesSummary> = scene
            .species
            .iter()
            .enumerate()
            .map(|(j, s)| SceneSpeciesSummary {
                name: setup.species_name(j),
                shape: s.shape.clone(),
                size_classes: 0,
                count: 0,
                inserted: 0,
                solid_voxels: 0,
                box_fraction: 0.0,
                bulk_fraction: None,
            })
            .collect();
        for (i, c) in setup.classes().iter().enumerate() {
            let (f, t) = (&m.species[i], &mut scene_species[c.owner]);
            t.size_classes += 1;
            t.count += c.count as u64;
            t.inserted += f.particles;
            t.solid_voxels += f.solid_voxels;
            t.box_fraction += f.box_fraction;
            if let Some(b) = f.bulk_fraction {
                t.bulk_fraction = Some(t.bulk_fraction.unwrap_or(0.0) + b);
            }
        }
        let (size_distributions, mixture) = super::sizes::reports(engine);
        let moves = engine.moves();
        Summary {
            seed: scene.seed,
            box_: BoxSummary {
                nx: dims.nx,
                ny: dims.ny,
                nz: dims.nz,
                x: scene.box_.x,
                y: scene.box_.y,
                voxels: dims.voxels(),
                bytes: dims.bytes(),
                size: [dims.nx, dims.ny, dims.nz].map(|n| setup.units().length(n as f64)),
            },
            units: setup.units().clone(),
            steps: engine.step(),
            particles: ParticleCounts {
                inserted: engine.particles().len() as u64,
                total: setup.total_particles(),
                waiting: engine.waiting(),
                settled: m.settling.settled,
                still_moving: m.settling.still_moving,
                settled_definition: m.settling.definition,
            },
            species,
            scene_species,
            size_distributions,
            mixture,
            moves: MoveSummary {
                trials: moves.trials,
                accepted: moves.accepted,
                accepted_fraction: if moves.trials == 0 {
                    0.0
                } else {
                    moves.accepted as f64 / moves.trials as f64
                },
                serialised: moves.serial,
                serialised_fraction: if moves.trials == 0 {
                    0.0
                } else {
                    moves.serial as f64 / moves.trials as f64
                },
                slept: moves.slept,
            },
            wall_seconds: info.wall_seconds,
            trial_moves_per_second: (info.wall_seconds > 0.0)
                .then(|| moves.trials as f64 / info.wall_seconds),
            stop: match info.stop {
                Some(stop) => StopSummary {
                    reason: stop.to_string(),
                    kind: stop.kind(),
                },
                None => StopSummary {
                    reason: format!(
                        "not finished: measured at the checkpoint of step {}",
                        engine.step()
                    ),
                    kind: "running",
                },
            },
            backing: info.backing.clone(),
            threads: info.threads,
            sprite_cache: engine.catalog().stats(),
            bed: m.bed.clone(),
            surface: m.surface.clone(),
            contacts: ContactSummary {
                all: m.contacts.clone(),
                bulk: m.bulk_coordination.clone(),
            },
            orientation: orientation::of_engine(engine),
            provenance: Provenance {
                written_by: Build::this(),
                run_by: info.builds.clone(),
            },
        }
    }
}
