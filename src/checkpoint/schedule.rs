//! When the next checkpoint is due: every K steps and/or every T seconds
//! of wall-clock time, counted from the last checkpoint written.

use std::time::{Duration, Instant};

/// The checkpoint intervals of a session and when the last one was written.
#[derive(Debug, Clone)]
pub struct Schedule {
    every_steps: u64,
    every: Option<Duration>,
    last_time: Instant,
}

impl Schedule {
    /// Checkpoints every `every_steps` steps (0: not by steps) and every
    /// `every_seconds` seconds (0: not by time), counted from now. The
    /// scene checks bound the interval ([`crate::limits::MAX_CHECKPOINT_SECONDS`]);
    /// one past what a [`Duration`] holds is never due.
    pub fn new(every_steps: u64, every_seconds: f64) -> Schedule {
        let every = (every_seconds > 0.0)
            .then(|| Duration::try_from_secs_f64(every_seconds).ok())
            .flatten();
        Schedule {
            every_steps,
            every,
            last_time: Instant::now(),
        }
    }

    /// Whether a checkpoint is due after `step` steps: `step` is a multiple
    /// of the step interval (so the checkpoints of a run fall on the same
    /// steps however often it is resumed), or the time interval has passed.
    pub fn due(&self, step: u64) -> bool {
        let by_steps = self.every_steps > 0 && step.is_multiple_of(self.every_steps);
        let by_time = self.every.is_some_and(|t| self.last_time.elapsed() >= t);
        by_steps || by_time
    }

    /// Notes that a checkpoint was just written.
    pub fn written(&mut self) {
        self.last_time = Instant::now();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_and_time() {
        let s = Schedule::new(5, 0.0);
        assert!(!s.due(4) && s.due(5) && s.due(10) && !s.due(11));
        let never = Schedule::new(0, 0.0);
        assert!(!(1..100).any(|k| never.due(k)));
        let mut t = Schedule::new(0, 0.01);
        assert!(!t.due(1));
        std::thread::sleep(Duration::from_millis(15));
        assert!(t.due(1));
        t.written();
        assert!(!t.due(2));
    }

    #[test]
    fn an_interval_past_what_a_duration_holds_does_not_panic() {
        let s = Schedule::new(0, 1e308);
        assert!(!s.due(1));
    }
}
