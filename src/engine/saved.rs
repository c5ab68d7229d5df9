//! What a checkpoint keeps of an engine besides the box and the particle
//! table: its counters and stop-rule memory, as plain data (the checkpoint
//! format reads it without the engine).

use serde::{Deserialize, Serialize};

/// The counters and stop-rule memory of a run after `step` steps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EngineState {
    pub step: u64,
    pub trials: u64,
    pub accepted: u64,
    pub serial: u64,
    /// Particle-steps skipped asleep (absent before sleeping existed).
    #[serde(default)]
    pub slept: u64,
    /// Consecutive insertion events that placed nothing.
    pub failed_events: u64,
    /// Mean centroid height at the last settle sample.
    pub last_sample: Option<f64>,
    /// `settled`, `max_steps` or `box_full`, once the run has stopped.
    pub stop: Option<String>,
}
