//! Sorting the particle table into sweep order each step, in linear time.
//!
//! The order is [`Particle::sweep_key`]: (z, y band, id). Ids run 0..n
//! without gaps, so placing each particle at its id sorts by id; a stable
//! counting sort by (z, band) then gives the whole key. Both passes are
//! O(n) plus the number of (z, band) buckets ([`buckets`]), where a
//! comparison sort costs O(n log n) every step (7 % of a one-thread run of
//! 20,000 particles, and more as n grows). When the buckets would outnumber the particles by far
//! (a few particles spread over a tall, wide box), a comparison sort by the
//! same key is cheaper and gives the same order. On two or more threads a
//! large table is sorted by all of them ([`parallel`]).
//!
//! The bands look redundant, since each slab visits its particles in its
//! own order by bricks and bands ([`super::visit`]), which keeps table
//! order among equals. Sorting by (z, id) alone gives the same results
//! and a third less time sorting, but the particles of one band of a layer
//! then lie scattered over the layer's range of the table instead of side
//! by side: 150 steps of the settled 10^6 bed of `runs/large/million` took
//! 83.2 s against 63.0 s at one thread, so the bands stay.

pub(super) mod buckets;
mod parallel;

use super::team::Team;
use crate::particle::Particle;
use buckets::{Buckets, counting_sort};
use parallel::{PARALLEL_FROM, ParallelSorter};

/// Reusable buffers of the sort, so that a step allocates nothing.
#[derive(Debug, Default)]
pub struct SweepSorter {
    by_id: Vec<Particle>,
    starts: Vec<u32>,
    parallel: ParallelSorter,
}

impl SweepSorter {
    /// Sorts `particles` (ids exactly 0..len in any order) by sweep key,
    /// on the threads of `team` when given and the table is large enough.
    pub fn sort(&mut self, particles: &mut [Particle], team: Option<&Team>) {
        let n = particles.len();
        if n < 2 {
            return;
        }
        if let Some(team) = team
            && n >= PARALLEL_FROM
            && self.parallel.sort(team, particles)
        {
            return;
        }
        let (mut z, mut b) = ((i32::MAX, i32::MIN), (i32::MAX, i32::MIN));
        for p in particles.iter() {
            let (pz, pb, _) = p.sweep_key();
            (z, b) = ((z.0.min(pz), z.1.max(pz)), (b.0.min(pb), b.1.max(pb)));
        }
        let Some(buckets) = Buckets::worth_counting(z, b, n) else {
            particles.sort_unstable_by_key(Particle::sweep_key);
            return;
        };
        // Pass 1: by id. Ids are exactly 0..n, so every slot is written:
        // the buffer is only sized (not a copy of the table each step).
        self.by_id.truncate(n);
        self.by_id.resize(n, particles[0]);
        for p in particles.iter() {
            self.by_id[p.id as usize] = *p;
        }
        // Pass 2: stable counting sort by (z, band).
        let bucket = |p: &Particle| {
            let (z, b, _) = p.sweep_key();
            buckets.of(z, b)
        };
        counting_sort(
            &self.by_id,
            buckets.count,
            bucket,
            &mut self.starts,
            particles,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::buckets::tests::scattered;
    use super::*;

    #[test]
    fn counting_sort_equals_the_comparison_sort() {
        for (n, spread) in [(0, 10), (1, 10), (2, 10), (5000, 40), (300, 100_000)] {
            let mut expected = scattered(n, spread);
            expected.sort_unstable_by(Particle::sweep_order);
            let mut got = scattered(n, spread);
            let mut sorter = SweepSorter::default();
            sorter.sort(&mut got, None);
            assert_eq!(got, expected, "n = {n}, spread = {spread}");
            // Sorting again (reused buffers, sorted input) changes nothing.
            sorter.sort(&mut got, None);
            assert_eq!(got, expected);
        }
    }
}
