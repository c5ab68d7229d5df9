//! The sort into sweep order on every thread of the team: the same stable
//! counting sort as [`super`] — by id, then by (layer, band) — with
//! each pass split between the threads.
//!
//! The table of a step is written by the slab jobs of every thread, so a
//! sort on one thread first pulls most of it from the other cores' caches,
//! while those threads wait: at two threads it was the largest part of a
//! step's serial time. Here each of T threads handles a 1/T share of each
//! pass, in four rounds:
//! 1. its share of the table is scattered to the particles' ids;
//! 2. it counts the (layer, band) buckets of its share of the ids;
//! 3. (one thread: each bucket's start for each share, shares in id order,
//!    so that a bucket keeps id order as in the serial sort) it places its
//!    share of the ids at those starts;
//! 4. it copies its share of the placed table back.
//!
//! In 150 steps of the settled 10^6 bed of `runs/large/million` at two
//! threads the sort took 2.80 s against 5.28 s on one thread (a temporary
//! probe, one run each), of about 36 s. On the 20,000 particles of
//! `runs/scaling/scene.toml` it gains little (0.207 s against 0.229 s over
//! 2,000 steps): there the rounds' hand-overs and the buckets weigh as
//! much as the particles.
//!
//! Threads write to slots no other thread writes in the same round; the
//! slots are atomic words (plain loads and stores on the machines we
//! build for), so this needs no `unsafe`. The result is the one order the
//! key defines, on any number of threads.

use super::buckets::Buckets;
use crate::engine::team::Team;
use crate::particle::Particle;
use std::ops::Range;
use std::sync::Mutex;
use std::sync::atomic::{AtomicI32, AtomicU64, Ordering::Relaxed};

/// Fewest particles worth sorting in parallel: below, the rounds' hand-overs
/// cost more than they share.
pub const PARALLEL_FROM: usize = 8192;

/// A particle as three words; its sweep key is that of the unpacked
/// particle ([`Particle::sweep_key`], the one definition).
type Packed = [AtomicU64; 3];

fn pack(p: &Particle, to: &Packed) {
    let w = [
        p.id as u64 | (p.species as u64) << 32,
        p.orient as u64 | (p.pos[0] as u32 as u64) << 32,
        p.pos[1] as u32 as u64 | (p.pos[2] as u32 as u64) << 32,
    ];
    for (slot, w) in to.iter().zip(w) {
        slot.store(w, Relaxed);
    }
}

fn unpack(from: &Packed) -> Particle {
    let [a, b, c] = [0, 1, 2].map(|k| from[k].load(Relaxed));
    Particle {
        id: a as u32,
        species: (a >> 32) as u16,
        orient: b as u32,
        pos: [(b >> 32) as i32, c as u32 as i32, (c >> 32) as i32],
    }
}

/// Buffers kept between steps.
#[derive(Default)]
pub struct ParallelSorter {
    by_id: Vec<Packed>,
    placed: Vec<Packed>,
    /// Per share: its count in each bucket, then where its next one goes.
    counts: Vec<Mutex<Vec<u32>>>,
}

impl std::fmt::Debug for ParallelSorter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "ParallelSorter({} slots)", self.by_id.len())
    }
}

impl ParallelSorter {
    /// Sorts `particles` (ids exactly 0..len) by sweep key on `team`,
    /// unless the buckets outnumber the particles by far; returns whether
    /// it did.
    pub fn sort(&mut self, team: &Team, particles: &mut [Particle]) -> bool {
        let n = particles.len();
        let t = team.threads();
        let share = |i: usize| -> Range<usize> { i * n / t..(i + 1) * n / t };
        for v in [&mut self.by_id, &mut self.placed] {
            v.truncate(n);
            v.resize_with(n, Default::default);
        }
        self.counts.resize_with(t, Default::default);
        let (by_id, placed, counts) = (&self.by_id[..], &self.placed[..], &self.counts[..]);
        // Round 1: to the ids, and the ranges of layers and bands.
        let lo_hi = || (AtomicI32::new(i32::MAX), AtomicI32::new(i32::MIN));
        let (z_range, b_range) = (lo_hi(), lo_hi());
        {
            let table = &*particles;
            team.run(&|i| {
                let (mut z, mut b) = ((i32::MAX, i32::MIN), (i32::MAX, i32::MIN));
                for p in &table[share(i)] {
                    pack(p, &by_id[p.id as usize]);
                    let (pz, pb, _) = p.sweep_key();
                    z = (z.0.min(pz), z.1.max(pz));
                    b = (b.0.min(pb), b.1.max(pb));
                }
                for (range, (lo, hi)) in [(&z_range, z), (&b_range, b)] {
                    range.0.fetch_min(lo, Relaxed);
                    range.1.fetch_max(hi, Relaxed);
                }
            });
        }
        let [z_lo, z_hi, b_lo, b_hi] =
            [z_range.0, z_range.1, b_range.0, b_range.1].map(AtomicI32::into_inner);
        let Some(layout) = Buckets::worth_counting((z_lo, z_hi), (b_lo, b_hi), n) else {
            return false;
        };
        let buckets = layout.count;
        let bucket = |p: &Packed| {
            let (z, b, _) = unpack(p).sweep_key();
            layout.of(z, b)
        };
        // Round 2: each share's count per bucket.
        team.run(&|i| {
            let mut c = counts[i].lock().expect("no share panicked");
            c.clear();
            c.resize(buckets, 0);
            for p in &by_id[share(i)] {
                c[bucket(p)] += 1;
            }
        });
        // Each share's start in each bucket: the buckets in order, and
        // within a bucket the shares in id order.
        let mut rows: Vec<_> = counts
            .iter()
            .map(|m| m.lock().expect("no share panicked"))
            .collect();
        let mut next = 0u32;
        for k in 0..buckets {
            for row in rows.iter_mut() {
                let c = row[k];
                row[k] = next;
                next += c;
            }
        }
        drop(rows);
        // Round 3: each share placed at its starts, in id order.
        team.run(&|i| {
            let mut starts = counts[i].lock().expect("no share panicked");
            for p in &by_id[share(i)] {
                let slot = &mut starts[bucket(p)];
                let w: [u64; 3] = [0, 1, 2].map(|k| p[k].load(Relaxed));
                for (to, w) in placed[*slot as usize].iter().zip(w) {
                    to.store(w, Relaxed);
                }
                *slot += 1;
            }
        });
        // Round 4: back into the table, each share its own part.
        let mut parts: Vec<Mutex<&mut [Particle]>> = Vec::with_capacity(t);
        let mut rest = &mut particles[..];
        for i in 0..t {
            let (part, tail) = std::mem::take(&mut rest).split_at_mut(share(i).len());
            rest = tail;
            parts.push(Mutex::new(part));
        }
        team.run(&|i| {
            let mut part = parts[i].lock().expect("no share panicked");
            let from = &placed[share(i)];
            for (p, w) in part.iter_mut().zip(from) {
                *p = unpack(w);
            }
        });
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::sort::buckets::tests::scattered;

    #[test]
    fn packing_keeps_every_field() {
        let p = Particle {
            id: 4_000_000_000,
            species: 65_000,
            orient: 3_000_000_000,
            pos: [-5, i32::MAX, i32::MIN],
        };
        let slot = Packed::default();
        pack(&p, &slot);
        assert_eq!(unpack(&slot), p);
    }

    #[test]
    fn the_parallel_sort_gives_the_key_order_on_any_team() {
        for threads in [1, 2, 3, 4] {
            let team = Team::new(threads).unwrap();
            let mut sorter = ParallelSorter::default();
            for (n, spread) in [(2, 10), (9000, 40), (20_011, 300), (500, 1_000_000)] {
                let mut expected = scattered(n, spread);
                expected.sort_unstable_by(Particle::sweep_order);
                let mut got = scattered(n, spread);
                if sorter.sort(&team, &mut got) {
                    assert_eq!(got, expected, "{threads} threads, n = {n}");
                } else {
                    // Refused only for layers far outnumbering particles,
                    // and then untouched.
                    assert_eq!((n, got), (500, scattered(n, spread)));
                }
            }
        }
    }
}
