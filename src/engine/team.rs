//! The threads a sweep runs on: the caller and `threads − 1` helpers that
//! live as long as the engine and, between the parallel parts of the steps,
//! wait by spinning rather than sleeping.
//!
//! Each step has a serial part of a few per cent (insertion, the sort, the
//! slab plan, the particles that fit no slab), a hundred microseconds or so
//! between two parallel parts. A thread of a pool falls asleep during it
//! and takes 20–75 µs to wake at the next parallel part, and the thread
//! waiting for the last job of a part sleeps and wakes as well: measured on
//! `runs/scaling/scene.toml` at two threads, the threads began their first
//! job of a step 20–75 µs after its parallel part did, and a waiting
//! thread saw the end of the last job up to 115 µs late (steps of 2.5 ms). A helper here spins for
//! [`SPIN`], then yields its core to anyone else who wants it, and only
//! after [`PARK_AFTER`] without work (a checkpoint being written, the end
//! of a run) goes to sleep until the next work arrives.

use crate::raw::Relay;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long an idle helper spins before it starts yielding its core.
pub const SPIN: Duration = Duration::from_micros(100);

/// How long an idle helper waits before it sleeps until woken.
pub const PARK_AFTER: Duration = Duration::from_millis(5);

/// What the caller and the helpers share.
#[derive(Default)]
struct Shared {
    relay: Relay,
    stop: AtomicBool,
}

/// The caller and its helper threads.
pub struct Team {
    shared: Arc<Shared>,
    helpers: Vec<JoinHandle<()>>,
}

impl Team {
    /// A team of `threads` threads (the caller among them); an error if a
    /// helper thread cannot be started.
    pub fn new(threads: usize) -> std::io::Result<Team> {
        let mut team = Team {
            shared: Arc::default(),
            helpers: Vec::new(),
        };
        for index in 1..threads.max(1) {
            let shared = Arc::clone(&team.shared);
            let handle = std::thread::Builder::new()
                .name(format!("voxpack-sweep-{index}"))
                .spawn(move || help(&shared, index))?;
            // On an error the helpers started so far are stopped by drop.
            team.helpers.push(handle);
        }
        Ok(team)
    }

    /// Threads of the team, the caller included.
    pub fn threads(&self) -> usize {
        self.helpers.len() + 1
    }

    /// Runs `work(i)` for every index `i` of the team at once, `0` on the
    /// calling thread, and returns when all have returned (a panic in any
    /// is passed on).
    pub fn run(&self, work: &(dyn Fn(usize) + Sync)) {
        self.shared.relay.run(self.helpers.len(), work, || {
            // Only a helper that went to sleep needs this; for the others
            // it is an atomic swap.
            for h in &self.helpers {
                h.thread().unpark();
            }
        });
    }

    /// Runs `work` on every item, each taken, first to last, by whichever
    /// thread of the team is free.
    pub fn each<T: Send>(&self, items: Vec<T>, work: impl Fn(T) + Sync) {
        let queue = Mutex::new(items.into_iter());
        self.run(&|_| {
            // The lock is let go before the item's work.
            let next = || queue.lock().expect("no item panicked").next();
            while let Some(item) = next() {
                work(item);
            }
        });
    }
}

/// Fewest items a pass over the table is worth splitting between the
/// threads: below, the hand-over costs more than it shares.
pub const SPLIT_FROM: usize = 8192;

/// Fills `out[i]` with `fill(i)` for every `i`, on the threads of `team`
/// in contiguous shares when given and `out` is long enough, else on this
/// thread. The same values either way.
pub fn fill_split<T: Send>(team: Option<&Team>, out: &mut [T], fill: impl Fn(usize) -> T + Sync) {
    let n = out.len();
    let Some(team) = team.filter(|_| n >= SPLIT_FROM) else {
        for (i, v) in out.iter_mut().enumerate() {
            *v = fill(i);
        }
        return;
    };
    let share = n.div_ceil(team.threads());
    let parts: Vec<Mutex<&mut [T]>> = out.chunks_mut(share).map(Mutex::new).collect();
    team.run(&|t| {
        if let Some(part) = parts.get(t) {
            let mut part = part.lock().expect("no share panicked");
            for (k, v) in part.iter_mut().enumerate() {
                *v = fill(t * share + k);
            }
        }
    });
}

impl Drop for Team {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::Release);
        for h in std::mem::take(&mut self.helpers) {
            h.thread().unpark();
            // A helper only panics if its work did, which `run` passed on.
            let _ = h.join();
        }
    }
}

/// A helper's life: serve each round of work as soon as it is published.
fn help(shared: &Shared, index: usize) {
    let mut seen = 0;
    let mut idle_since = Instant::now();
    let mut polls = 0u32;
    while !shared.stop.load(Ordering::Acquire) {
        if shared.relay.serve(index, &mut seen) {
            (idle_since, polls) = (Instant::now(), 0);
            continue;
        }
        polls = polls.wrapping_add(1);
        // Reading the clock costs more than a poll: every 64th.
        if !polls.is_multiple_of(64) {
            std::hint::spin_loop();
            continue;
        }
        let idle = idle_since.elapsed();
        if idle < SPIN {
            std::hint::spin_loop();
        } else if idle < PARK_AFTER {
            std::thread::yield_now();
        } else if !shared.relay.pending(seen) {
            // Woken by `Team::run` (or by drop); a stale wake-up token
            // only costs one more round of this loop.
            std::thread::park();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicUsize;

    #[test]
    fn a_split_fill_equals_the_serial_one() {
        for threads in [1, 2, 3] {
            let team = Team::new(threads).unwrap();
            for n in [0, 5, SPLIT_FROM, SPLIT_FROM * 3 + 7] {
                let mut got = vec![0u64; n];
                fill_split(Some(&team), &mut got, |i| {
                    (i as u64).wrapping_mul(0x9e37_79b9)
                });
                let want: Vec<u64> = (0..n as u64).map(|i| i.wrapping_mul(0x9e37_79b9)).collect();
                assert_eq!(got, want, "{threads} threads, n = {n}");
            }
        }
    }

    #[test]
    fn each_item_is_worked_once() {
        let team = Team::new(3).unwrap();
        let seen: Vec<AtomicUsize> = (0..100).map(|_| AtomicUsize::new(0)).collect();
        team.each((0..100).collect(), |i: usize| {
            seen[i].fetch_add(1, Ordering::Relaxed);
        });
        assert!(seen.iter().all(|s| s.load(Ordering::Relaxed) == 1));
    }

    #[test]
    fn each_thread_works_once_per_run_also_after_the_helpers_slept() {
        for threads in 1..=4 {
            let team = Team::new(threads).unwrap();
            assert_eq!(team.threads(), threads);
            for round in 0..3 {
                let seen: Vec<AtomicUsize> = (0..threads).map(|_| AtomicUsize::new(0)).collect();
                team.run(&|i| {
                    seen[i].fetch_add(1, Ordering::Relaxed);
                });
                assert!(seen.iter().all(|s| s.load(Ordering::Relaxed) == 1));
                if round == 1 {
                    // Long enough for every helper to go to sleep.
                    std::thread::sleep(PARK_AFTER * 3);
                }
            }
        }
    }
}
