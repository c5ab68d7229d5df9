//! The parallelism a run's decompositions offered (`engine/cells.rs`): jobs
//! per phase, how even their times were, and the speedup they allow on more
//! threads, from each phase's measured job times scheduled onto `T`
//! threads (longest first, each to the least loaded thread). A measure
//! only: never part of a result, not saved.

use super::cells::Decomposition;

/// The thread counts the projection is made for.
pub const PROJECTED_THREADS: [usize; 3] = [2, 16, 64];

/// Sums over the steps of a run.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Available {
    /// Steps, and those cut into strips as well as slabs.
    pub steps: u64,
    pub strip_steps: u64,
    /// Phases that had particles, and their jobs.
    pub phases: u64,
    pub jobs: u64,
    /// Particles that moved in a phase of two or more jobs, in one of a
    /// single job, and in the serial remainder.
    pub parallel_trials: u64,
    pub single_trials: u64,
    pub remainder_trials: u64,
    /// Seconds of all jobs.
    pub work: f64,
    /// Per phase, the longest job's seconds times the phase's jobs: `work`
    /// over it is how even the jobs were (1 = all alike).
    pub even: f64,
    /// Per phase, the seconds [`PROJECTED_THREADS`] threads would need for
    /// its jobs.
    pub makespan: [f64; 3],
}

impl Available {
    /// Adds one step's decomposition `d` and its jobs' seconds, phase by
    /// phase.
    pub fn record(&mut self, d: &Decomposition, seconds: &[Vec<f64>]) {
        self.steps += 1;
        self.strip_steps += d.has_strips() as u64;
        for (phase, s) in d.phases.iter().zip(seconds) {
            self.phases += 1;
            self.jobs += phase.jobs.len() as u64;
            let trials: usize = phase.jobs.iter().map(|j| j.particles.len()).sum();
            if phase.jobs.len() > 1 {
                self.parallel_trials += trials as u64;
            } else {
                self.single_trials += trials as u64;
            }
            let longest = s.iter().copied().fold(0.0, f64::max);
            self.work += s.iter().sum::<f64>();
            self.even += longest * s.len() as f64;
            for (m, &t) in self.makespan.iter_mut().zip(&PROJECTED_THREADS) {
                *m += makespan(s, t);
            }
        }
        self.remainder_trials += d.remainder.len() as u64;
    }

    /// Mean jobs per phase.
    pub fn jobs_per_phase(&self) -> f64 {
        self.jobs as f64 / self.phases.max(1) as f64
    }

    /// How even the jobs of a phase were: their mean time over the longest
    /// (1 = all alike), weighted by time.
    pub fn evenness(&self) -> f64 {
        if self.even > 0.0 {
            self.work / self.even
        } else {
            1.0
        }
    }

    /// The speedup at each of [`PROJECTED_THREADS`] of a run that took
    /// `total` seconds on one thread, `work` of them in jobs: the rest
    /// (sort, insertion, decomposition, the serial remainder) stays serial,
    /// each phase takes its jobs' schedule (phases one after the other).
    pub fn projected(&self, total: f64) -> [f64; 3] {
        let rest = (total - self.work).max(0.0);
        self.makespan.map(|m| total / (rest + m).max(1e-12))
    }
}

/// The time `threads` threads need for jobs of `seconds`, each taken,
/// longest first, by the least loaded thread.
pub fn makespan(seconds: &[f64], threads: usize) -> f64 {
    if seconds.len() <= threads {
        return seconds.iter().copied().fold(0.0, f64::max);
    }
    let mut sorted = seconds.to_vec();
    sorted.sort_by(|a, b| b.total_cmp(a));
    // A min-heap of thread loads, as ordered bits of non-negative floats.
    let mut loads: std::collections::BinaryHeap<std::cmp::Reverse<u64>> =
        (0..threads).map(|_| std::cmp::Reverse(0)).collect();
    for t in sorted {
        let std::cmp::Reverse(least) = loads.pop().expect("threads >= 1");
        loads.push(std::cmp::Reverse((f64::from_bits(least) + t).to_bits()));
    }
    loads
        .into_iter()
        .map(|std::cmp::Reverse(b)| f64::from_bits(b))
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_schedule_is_bounded_by_the_longest_job_and_the_mean_load() {
        assert_eq!(makespan(&[], 4), 0.0);
        assert_eq!(makespan(&[3.0, 1.0], 4), 3.0);
        // Longest first: 5 | 4 | 3+2 -> 5 on three threads.
        assert_eq!(makespan(&[2.0, 5.0, 3.0, 4.0], 3), 5.0);
        assert_eq!(makespan(&[1.0; 10], 2), 5.0);
        assert_eq!(makespan(&[1.0; 10], 1), 10.0);
    }
}
