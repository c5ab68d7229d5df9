//! What a run's progress shows, as values: a [`Status`] snapshot of a
//! session (the step against its limit, particles in, a packing fraction
//! estimate, the settled rule's state) and a [`Rate`] of steps over the
//! recent past with the time left to the step limit. The command line
//! draws them as a bar or as log lines; other callers may show them as
//! they like.

use super::session::Session;
use std::collections::VecDeque;
use std::time::{Duration, Instant};

/// The settled rule's state at a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Settle {
    /// The rule is off (an extension by `resume --steps/--until`).
    Off,
    /// Not every particle is in yet; the rule samples only after.
    Filling,
    /// Every particle is in, but two samples are not taken yet; the next
    /// is at step `next`.
    Sampling { next: u64 },
    /// The mean height fell by `creep` voxels over the last window; the
    /// run settles when a window's creep is below `tolerance`. The next
    /// sample is at step `next`.
    Creep {
        creep: f64,
        tolerance: f64,
        next: u64,
    },
}

/// A snapshot of a session for its progress.
#[derive(Debug, Clone, PartialEq)]
pub struct Status {
    pub step: u64,
    /// The step limit in force.
    pub max_steps: u64,
    /// Particles in the box, and in the scene.
    pub inserted: u64,
    pub total: u64,
    /// Solid voxels over the volume below twice the mean centroid height
    /// (a uniform bed of height H has its mean centroid at H / 2): an
    /// estimate of the bed's packing fraction that needs no box scan.
    pub phi_estimate: f64,
    pub settle: Settle,
    /// The step of the last checkpoint written or read.
    pub saved_step: Option<u64>,
    /// The run's wall-clock seconds so far, over all its sessions.
    pub wall: f64,
}

impl Status {
    /// The status of `s` now. It reads the whole particle table: call it
    /// when it is shown, not at every step of a large run.
    pub fn of(s: &Session) -> Status {
        let e = s.engine();
        let dims = e.grid().dims();
        let solid: u64 = e.particles().iter().map(|p| e.sprite(p).voxels).sum();
        let footprint = dims.nx as f64 * dims.ny as f64;
        let phi_estimate = solid as f64 / (footprint * 2.0 * e.mean_height()).max(1.0);
        let stop = &e.scene().stop;
        let next = (e.step() / stop.settle_window + 1) * stop.settle_window;
        let settle = if !s.settle_rule() {
            Settle::Off
        } else if e.waiting() > 0 {
            Settle::Filling
        } else {
            match e.last_creep() {
                Some(creep) => Settle::Creep {
                    creep,
                    tolerance: stop.settle_tolerance,
                    next,
                },
                None => Settle::Sampling { next },
            }
        };
        Status {
            step: e.step(),
            max_steps: e.max_steps(),
            inserted: e.particles().len() as u64,
            total: e.setup().total_particles(),
            phi_estimate,
            settle,
            saved_step: s.saved_step(),
            wall: s.wall(),
        }
    }
}

/// Steps per second over the last `span` of wall-clock time, from the
/// (time, step) pairs it is given: the rate of the run as it is now (a bed
/// steps slower as it fills), not its average since the start.
#[derive(Debug, Clone)]
pub struct Rate {
    span: Duration,
    seen: VecDeque<(Instant, u64)>,
}

impl Rate {
    /// A rate over the last `span`.
    pub fn new(span: Duration) -> Rate {
        Rate {
            span,
            seen: VecDeque::new(),
        }
    }

    /// Records that the run was at `step` at time `t` (times in order).
    pub fn add(&mut self, t: Instant, step: u64) {
        self.seen.push_back((t, step));
        // Keep one pair at least `span` old, so that the rate spans it.
        while self.seen.len() > 2 && t.duration_since(self.seen[1].0) >= self.span {
            self.seen.pop_front();
        }
    }

    /// Steps per second between the oldest and newest pairs kept; `None`
    /// before two pairs a moment apart.
    pub fn steps_per_second(&self) -> Option<f64> {
        let (&(t0, s0), &(t1, s1)) = (self.seen.front()?, self.seen.back()?);
        let dt = t1.duration_since(t0).as_secs_f64();
        (dt > 0.0 && s1 >= s0).then(|| (s1 - s0) as f64 / dt)
    }

    /// Seconds to `remaining` more steps at the current rate; `None` while
    /// the rate is not known or zero.
    pub fn seconds_for(&self, remaining: u64) -> Option<f64> {
        let r = self.steps_per_second()?;
        (r > 0.0).then(|| remaining as f64 / r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rate_spans_the_recent_past_only() {
        let t0 = Instant::now();
        let at = |s: u64| t0 + Duration::from_secs(s);
        let mut r = Rate::new(Duration::from_secs(10));
        assert_eq!(r.steps_per_second(), None);
        r.add(at(0), 0);
        assert_eq!(r.steps_per_second(), None);
        // 100 steps/s for 20 s, then 10 steps/s.
        for s in 1..=20 {
            r.add(at(s), 100 * s);
        }
        assert_eq!(r.steps_per_second(), Some(100.0));
        for s in 21..=40 {
            r.add(at(s), 2000 + 10 * (s - 20));
        }
        assert_eq!(r.steps_per_second(), Some(10.0));
        assert_eq!(r.seconds_for(500), Some(50.0));
    }

    #[test]
    fn status_follows_a_session_from_filling_to_the_settle_samples() {
        use crate::run::start::{self, Overrides, RunOptions};
        let dir = tempfile::tempdir().unwrap();
        let scene = crate::Scene::parse(
            "seed = 2\n[box]\nnx = 24\nny = 24\nnz = 40\n[stop]\nmax_steps = 400\n\
             settle_window = 20\nsettle_tolerance = 0.0\n\
             [[species]]\nshape = \"sphere\"\ndiameter = 5\ncount = 10\n",
        )
        .unwrap();
        let overrides = Overrides {
            seed: None,
            max_steps: None,
            checkpoint: scene.checkpoint.clone(),
        };
        let setup = start::configure(scene, &overrides).unwrap();
        let opts = RunOptions {
            out: dir.path().join("run"),
            backing: crate::plan::BackingChoice::Memory,
            mmap_above: u64::MAX,
            threads: 1,
            slab_limit: None,
            cache_bytes: 1 << 20,
        };
        let mut s = start::begin(setup, &opts, &mut |_| {}).unwrap();
        let mut seen = Vec::new();
        struct Watch<'a>(&'a mut Vec<Status>);
        impl super::super::Progress for Watch<'_> {
            fn stepped(&mut self, s: &Session) {
                self.0.push(Status::of(s));
            }
        }
        super::super::drive(&mut s, &Default::default(), &mut Watch(&mut seen)).unwrap();
        assert_eq!(seen[0].settle, Settle::Filling);
        assert!(seen.iter().all(|st| st.max_steps == 400 && st.total == 10));
        let full = seen.iter().position(|st| st.inserted == 10).unwrap();
        assert!(matches!(seen[full].settle, Settle::Sampling { next } if next % 20 == 0));
        let creep = seen
            .iter()
            .find_map(|st| match st.settle {
                Settle::Creep {
                    tolerance, next, ..
                } => Some((tolerance, next)),
                _ => None,
            })
            .expect("two samples taken");
        assert_eq!(creep.0, 0.0);
        assert!(
            seen.iter()
                .all(|st| st.phi_estimate > 0.0 && st.phi_estimate <= 1.0)
        );
    }
}
