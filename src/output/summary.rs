//! The JSON summary of a run: the scene's key facts, what the run did and
//! the bed's measures.

use super::RunInfo;
use super::orientation::{self, Orientation};
use crate::engine::Engine;
use crate::scene::Boundary;
use crate::stats::BedStats;
use serde::Serialize;

/// Everything `summary.json` holds.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    pub seed: u64,
    #[serde(rename = "box")]
    pub box_: BoxSummary,
    /// Time steps done.
    pub steps: u64,
    pub particles: ParticleCounts,
    pub species: Vec<SpeciesSummary>,
    pub moves: MoveSummary,
    pub wall_seconds: f64,
    /// Trial moves per wall-clock second; `null` when no time was measured.
    pub trial_moves_per_second: Option<f64>,
    pub stop: StopSummary,
    pub backing: String,
    pub threads: usize,
    /// The rotated-sprite cache (all zero when no species turns).
    pub sprite_cache: crate::catalog::CacheStats,
    pub bed: BedStats,
    /// The angle of each particle's shape axis to z: per species and over
    /// all particles (see [`super::orientation`]).
    pub orientation: Orientation,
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
}

#[derive(Debug, Clone, Serialize)]
pub struct ParticleCounts {
    /// Particles in the box.
    pub inserted: u64,
    /// Particles the scene asks for.
    pub total: u64,
}

#[derive(Debug, Clone, Serialize)]
pub struct SpeciesSummary {
    pub name: String,
    pub shape: String,
    /// Particles of this species the scene asks for.
    pub count: u32,
    /// Particles of this species in the box.
    pub inserted: u64,
    pub voxels_per_particle: u64,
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
}

#[derive(Debug, Clone, Serialize)]
pub struct StopSummary {
    /// The reason in words.
    pub reason: String,
    /// `settled`, `max_steps` or `box_full`.
    pub kind: &'static str,
}

impl Summary {
    /// The summary of `engine`'s run, with its bed measures `bed`.
    pub fn new(engine: &Engine, info: &RunInfo, bed: BedStats) -> Summary {
        let scene = engine.scene();
        let dims = engine.grid().dims();
        let mut inserted = vec![0u64; scene.species.len()];
        for p in engine.particles() {
            inserted[p.species as usize] += 1;
        }
        let species = scene
            .species
            .iter()
            .enumerate()
            .map(|(i, s)| SpeciesSummary {
                name: scene.species_name(i),
                shape: s.shape.clone(),
                count: s.count,
                inserted: inserted[i],
                voxels_per_particle: engine.catalog().get(i as u16, 0).voxels,
            })
            .collect();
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
            },
            steps: engine.step(),
            particles: ParticleCounts {
                inserted: engine.particles().len() as u64,
                total: scene.total_particles(),
            },
            species,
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
            },
            wall_seconds: info.wall_seconds,
            trial_moves_per_second: (info.wall_seconds > 0.0)
                .then(|| moves.trials as f64 / info.wall_seconds),
            stop: StopSummary {
                reason: info.stop.to_string(),
                kind: info.stop.kind(),
            },
            backing: info.backing.clone(),
            threads: info.threads,
            sprite_cache: engine.catalog().stats(),
            bed,
            orientation: orientation::of_engine(engine),
        }
    }
}
