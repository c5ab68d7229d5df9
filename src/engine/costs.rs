//! Which slab jobs of a phase to start first: the ones expected to take
//! longest, so that a phase ends with short jobs on every thread.
//!
//! A slab's expected time comes from the last step's slabs of the same
//! phase, each one's seconds spread evenly over its layers and summed over
//! the layers the new slab spans. Borders move from step to step with the
//! particles, and their number changes often (the quantile borders too
//! close together are dropped), so matching slabs by index, as a first
//! version did, fell back to particle counts in many steps. Counts say
//! little: a slab where particles fall onto the bed costs up to seven
//! times as much per particle as one in the settled bed.
//!
//! A scheduling hint only: the order of the jobs never changes a result,
//! and it is not saved.

/// The last step's slab borders and job seconds of one phase.
#[derive(Debug, Default, Clone)]
pub struct JobCosts {
    borders: Vec<u32>,
    seconds: Vec<f64>,
}

impl JobCosts {
    /// Keeps the seconds each slab of `borders` took.
    pub fn record(&mut self, borders: &[u32], seconds: &[f64]) {
        debug_assert_eq!(borders.len(), seconds.len() + 1);
        self.borders.clear();
        self.borders.extend_from_slice(borders);
        self.seconds.clear();
        self.seconds.extend_from_slice(seconds);
    }

    /// Seconds the last step's slabs spent on the layers `lo..hi`.
    fn expected(&self, lo: u32, hi: u32) -> f64 {
        let mut sum = 0.0;
        for (w, &s) in self.borders.windows(2).zip(&self.seconds) {
            let overlap = hi.min(w[1]).saturating_sub(lo.max(w[0]));
            if overlap > 0 {
                sum += s * overlap as f64 / (w[1] - w[0]) as f64;
            }
        }
        sum
    }

    /// The indices of the slabs between `borders`, longest expected first;
    /// by particle count (`sizes`) before anything was recorded.
    pub fn longest_first(&self, borders: &[u32], sizes: &[usize]) -> Vec<usize> {
        let cost: Vec<f64> = if self.seconds.is_empty() {
            sizes.iter().map(|&n| n as f64).collect()
        } else {
            borders
                .windows(2)
                .map(|w| self.expected(w[0], w[1]))
                .collect()
        };
        let mut order: Vec<usize> = (0..cost.len()).collect();
        order.sort_by(|&a, &b| cost[b].total_cmp(&cost[a]));
        order
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_order_the_first_step_and_seconds_spread_over_layers_the_next() {
        let mut costs = JobCosts::default();
        assert_eq!(costs.longest_first(&[0, 10, 20, 30], &[5, 9, 1]), [1, 0, 2]);
        // Layers 0..10 took 1 s, 10..40 took 6 s (0.2 s per layer).
        costs.record(&[0, 10, 40], &[1.0, 6.0]);
        assert!((costs.expected(5, 15) - 1.5).abs() < 1e-12);
        assert!((costs.expected(0, 40) - 7.0).abs() < 1e-12);
        assert_eq!(costs.expected(40, 50), 0.0);
        // New borders 0..5 (0.5 s), 5..30 (0.5 + 4 s), 30..40 (2 s).
        assert_eq!(
            costs.longest_first(&[0, 5, 30, 40], &[100, 1, 1]),
            [1, 2, 0]
        );
    }
}
