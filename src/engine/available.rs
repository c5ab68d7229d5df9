//! The parallelism a run's decompositions offered (`engine/cells.rs`): jobs
//! per phase, how even they were, and the speedup they allow on more
//! threads, from each phase's jobs scheduled onto `T` threads (longest
//! first, each to the least loaded thread). A job's size is its trial
//! moves: measured job times would carry what the machine does besides (on
//! a shared machine, a job preempted for a time slice of milliseconds is 30
//! to 80 times its size), and the counts are the same on any machine and
//! thread count. A measure only: never part of a result, not saved.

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
    /// Trials in the phases of steps that had a phase of two or more jobs
    /// (the steps whose phases count as parallel time).
    pub work: f64,
    /// Per phase of those steps, the largest job's trials times the
    /// phase's jobs: `work` over it is how even the jobs were (1 = all
    /// alike).
    pub even: f64,
    /// Per phase of those steps, the trials of the busiest of
    /// [`PROJECTED_THREADS`] threads.
    pub makespan: [f64; 3],
}

impl Available {
    /// Adds one step's decomposition `d`; `parallel` when a phase had two
    /// or more jobs.
    pub fn record(&mut self, d: &Decomposition, parallel: bool) {
        self.steps += 1;
        self.strip_steps += d.has_strips() as u64;
        for phase in &d.phases {
            self.phases += 1;
            self.jobs += phase.jobs.len() as u64;
            let sizes: Vec<f64> = phase
                .jobs
                .iter()
                .map(|j| j.particles.len() as f64)
                .collect();
            let trials: f64 = sizes.iter().sum();
            if phase.jobs.len() > 1 {
                self.parallel_trials += trials as u64;
            } else {
                self.single_trials += trials as u64;
            }
            if parallel {
                let largest = sizes.iter().copied().fold(0.0, f64::max);
                self.work += trials;
                self.even += largest * sizes.len() as f64;
                for (m, &t) in self.makespan.iter_mut().zip(&PROJECTED_THREADS) {
                    *m += makespan(&sizes, t);
                }
            }
        }
        self.remainder_trials += d.remainder.len() as u64;
    }

    /// Mean jobs per phase.
    pub fn jobs_per_phase(&self) -> f64 {
        self.jobs as f64 / self.phases.max(1) as f64
    }

    /// How even the jobs of a phase were: their mean size over the largest
    /// (1 = all alike), weighted by size.
    pub fn evenness(&self) -> f64 {
        if self.even > 0.0 {
            self.work / self.even
        } else {
            1.0
        }
    }

    /// The speedup at each of [`PROJECTED_THREADS`] of a run whose serial
    /// time (outside phases of two or more jobs: sort, insertion,
    /// decomposition, the serial remainder) was the fraction `serial` of
    /// its time: that part stays serial, the parallel phases take their
    /// busiest thread's share of the trials (phases one after the other,
    /// each trial alike).
    pub fn projected(&self, serial: f64) -> [f64; 3] {
        let serial = serial.clamp(0.0, 1.0);
        self.makespan.map(|m| {
            let share = if self.work > 0.0 { m / self.work } else { 1.0 };
            1.0 / (serial + (1.0 - serial) * share).max(1e-12)
        })
    }
}

/// The load of the busiest of `threads` threads given jobs of sizes
/// `sizes`, each taken, largest first, by the least loaded thread.
pub fn makespan(sizes: &[f64], threads: usize) -> f64 {
    if sizes.len() <= threads {
        return sizes.iter().copied().fold(0.0, f64::max);
    }
    let mut sorted = sizes.to_vec();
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
