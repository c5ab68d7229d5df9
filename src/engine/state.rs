//! An engine's state between steps, apart from the box and the particle
//! table: what a checkpoint must keep so that a resumed run continues
//! exactly as the uninterrupted one would.

use super::saved::EngineState;
use super::{Engine, MoveCounts, StopReason, Timing};
use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::particle::Particle;
use crate::run::layout::{STATE_FILE, TABLE_FILE};
use crate::scene::Setup;

impl Engine {
    /// The state to save with the box and the particle table.
    pub fn state(&self) -> EngineState {
        EngineState {
            step: self.step,
            trials: self.moves.trials,
            accepted: self.moves.accepted,
            serial: self.moves.serial,
            slept: self.moves.slept,
            failed_events: self.failed_events,
            last_sample: self.last_sample,
            stop: self.stop.map(|s| s.kind().to_string()),
        }
    }

    /// A run continued from a saved state. `grid` must already hold exactly
    /// the fixed voxels and the `particles` (the caller checks it, or
    /// re-draws it); the particle
    /// table is checked against the scene here: a table or state that does
    /// not fit is an [`Error::Corrupt`] naming the run folder's file
    /// ([`TABLE_FILE`], [`STATE_FILE`]) relative to the folder.
    pub fn resume(
        setup: Setup,
        grid: Grid,
        mut particles: Vec<Particle>,
        state: EngineState,
    ) -> Result<Engine> {
        let mut engine = Engine::assemble(setup, grid)?;
        let dims = engine.grid.dims();
        let limits = [
            (dims.nx, dims.periodic_x),
            (dims.ny, dims.periodic_y),
            (dims.nz, false),
        ];
        particles.sort_unstable_by_key(|p| p.id);
        for (i, p) in particles.iter().enumerate() {
            let bad = |what: String| {
                Error::corrupt(
                    TABLE_FILE,
                    format!("does not fit the scene: particle {}: {what}", p.id),
                )
            };
            if p.id as usize != i {
                return Err(bad(format!(
                    "ids must run 0..{} without gaps",
                    particles.len()
                )));
            }
            if engine.schedule.get(i) != Some(&p.species) {
                return Err(bad(format!(
                    "species {} is not the scene's species for this id",
                    p.species
                )));
            }
            if let Some(rule) = engine.catalog.rule(p.species) {
                if !rule.lattice.contains(p.orient) || rule.mask_inactive(p.orient) != p.orient {
                    return Err(bad(format!(
                        "orientation {} is not on the species' lattice",
                        p.orient
                    )));
                }
            } else if p.orient != 0 {
                return Err(bad(format!(
                    "orientation {} for a species that does not turn",
                    p.orient
                )));
            }
            let segs = &engine.catalog.get(p.species, p.orient).full;
            for (a, &(n, periodic)) in limits.iter().enumerate() {
                let v = p.pos[a] as i64;
                let ok = if periodic {
                    v >= 0 && v < n as i64
                } else {
                    v + segs.lo[a] >= 0 && v + segs.hi[a] <= n as i64
                };
                if !ok {
                    return Err(bad(format!("position {:?} lies outside the box", p.pos)));
                }
            }
        }
        let stop = match state.stop.as_deref() {
            None => None,
            Some("settled") => Some(StopReason::Settled),
            Some("max_steps") => Some(StopReason::MaxSteps),
            Some("box_full") => Some(StopReason::BoxFull {
                placed: particles.len() as u64,
                total: engine.schedule.len() as u64,
            }),
            Some(other) => {
                return Err(Error::corrupt(
                    STATE_FILE,
                    format!("`state.stop`: unknown stop reason `{other}`"),
                ));
            }
        };
        engine.particles = particles;
        engine.step = state.step;
        engine.moves = MoveCounts {
            trials: state.trials,
            accepted: state.accepted,
            serial: state.serial,
            slept: state.slept,
        };
        engine.failed_events = state.failed_events;
        engine.last_sample = state.last_sample;
        engine.stop = stop;
        engine.timing = Timing::default();
        Ok(engine)
    }

    /// Lets a stopped (or running) run go on to `max_steps` steps in all;
    /// with `ignore_settled` the settled rule no longer ends it, so it runs
    /// all of them.
    pub fn extend_to(&mut self, max_steps: u64, ignore_settled: bool) {
        self.max_steps = max_steps;
        self.ignore_settled = ignore_settled;
        if matches!(self.stop, Some(StopReason::MaxSteps | StopReason::Settled)) {
            self.stop = None;
        }
        if self.step >= max_steps {
            self.stop = Some(StopReason::MaxSteps);
        }
    }
}
