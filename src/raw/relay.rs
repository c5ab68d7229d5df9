//! A [`Relay`] hands one borrowed closure from the thread that calls
//! [`Relay::run`] to threads waiting in [`Relay::serve`], and returns only
//! when none of them can reach it any more.
//!
//! It lets threads that live for a whole run work on data borrowed for one
//! step (the slabs of the box and of the particle table), without being
//! started, or woken, for each step: scoped threads and thread pools need
//! a fresh task per call, and a sleeping thread took 20–75 µs to wake on
//! the 2-core machine of `runs/scaling`, a few per cent of a step.
//!
//! The closure's lifetime is erased while it sits in the slot, which is
//! the `unsafe` part: it is sound because `run` does not return (nor
//! unwind) before it has emptied the slot and seen every server that took
//! the closure from it leave it.

use std::any::Any;
use std::panic::{AssertUnwindSafe, catch_unwind, resume_unwind};
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

/// Work for every thread of a round: called with the thread's index.
type Work<'w> = &'w (dyn Fn(usize) + Sync);

/// One closure at a time for a fixed set of serving threads.
pub struct Relay {
    /// The round's work while a `run` is in progress, with its number.
    slot: Mutex<Option<(u64, Work<'static>)>>,
    /// The last round published: servers poll it without the lock.
    round: AtomicU64,
    /// Servers that took this round's work and have not left it.
    active: AtomicUsize,
    /// Servers that finished this round's work.
    finished: AtomicUsize,
    /// The first panic of a server in this round, passed on by `run`.
    panic: Mutex<Option<Box<dyn Any + Send>>>,
}

impl Default for Relay {
    fn default() -> Self {
        Relay {
            slot: Mutex::new(None),
            round: AtomicU64::new(0),
            active: AtomicUsize::new(0),
            finished: AtomicUsize::new(0),
            panic: Mutex::new(None),
        }
    }
}

/// Empties the slot and waits for the servers inside the work to leave it,
/// when `run` returns or unwinds.
struct Withdraw<'r>(&'r Relay);

impl Drop for Withdraw<'_> {
    fn drop(&mut self) {
        *self.0.slot.lock().unwrap_or_else(|e| e.into_inner()) = None;
        wait_until(|| self.0.active.load(Ordering::Acquire) == 0);
    }
}

impl Relay {
    /// Runs `work(0)` on this thread while the servers run `work(i)` with
    /// their own indices, and returns once `servers` of them have finished
    /// it. `wake` is called once the work is published (to unpark servers
    /// that sleep). A panic in any of them is passed on here.
    pub fn run(&self, servers: usize, work: &(dyn Fn(usize) + Sync), wake: impl FnOnce()) {
        // SAFETY: the erased reference leaves this call only through the
        // slot. `Withdraw`, dropped before this call returns or unwinds,
        // empties the slot and waits until `active` is 0. A server takes
        // the reference and counts itself in `active` under the slot's
        // lock, and leaves `active` only after its last use of it, so once
        // the slot is empty and `active` is 0 no thread holds it.
        let erased: Work<'static> = unsafe { std::mem::transmute::<Work<'_>, Work<'static>>(work) };
        let round = self.round.load(Ordering::Relaxed) + 1;
        self.finished.store(0, Ordering::Relaxed);
        *self.slot.lock().unwrap_or_else(|e| e.into_inner()) = Some((round, erased));
        self.round.store(round, Ordering::Release);
        let withdraw = Withdraw(self);
        wake();
        work(0);
        wait_until(|| self.finished.load(Ordering::Acquire) >= servers);
        drop(withdraw);
        let panic = self.panic.lock().unwrap_or_else(|e| e.into_inner()).take();
        if let Some(p) = panic {
            resume_unwind(p);
        }
    }

    /// Whether a round newer than `seen` has been published (cheap: for
    /// polling).
    pub fn pending(&self, seen: u64) -> bool {
        self.round.load(Ordering::Acquire) != seen
    }

    /// Runs the published work with `index` if its round is newer than
    /// `*seen` (and notes its round there); returns whether it did.
    pub fn serve(&self, index: usize, seen: &mut u64) -> bool {
        if !self.pending(*seen) {
            return false;
        }
        let work = {
            let slot = self.slot.lock().unwrap_or_else(|e| e.into_inner());
            match *slot {
                Some((round, work)) if round != *seen => {
                    *seen = round;
                    self.active.fetch_add(1, Ordering::AcqRel);
                    work
                }
                _ => return false,
            }
        };
        if let Err(p) = catch_unwind(AssertUnwindSafe(|| work(index))) {
            self.panic
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .get_or_insert(p);
        }
        self.finished.fetch_add(1, Ordering::AcqRel);
        // The last touch: after it this thread holds nothing of the work.
        self.active.fetch_sub(1, Ordering::AcqRel);
        true
    }
}

/// Spins until `done()`, yielding the core after the first few thousand
/// polls (waits here last a fraction of a job).
fn wait_until(done: impl Fn() -> bool) {
    let mut polls = 0u32;
    while !done() {
        if polls < 4096 {
            polls += 1;
            std::hint::spin_loop();
        } else {
            std::thread::yield_now();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicBool;

    /// `threads` servers polling `relay` until `stop`.
    fn serving<'s>(
        scope: &'s std::thread::Scope<'s, '_>,
        relay: &'s Relay,
        stop: &'s AtomicBool,
        threads: usize,
    ) {
        for i in 1..=threads {
            scope.spawn(move || {
                let mut seen = 0;
                while !stop.load(Ordering::Acquire) {
                    if !relay.serve(i, &mut seen) {
                        std::thread::yield_now();
                    }
                }
            });
        }
    }

    #[test]
    fn every_index_runs_once_per_round_on_borrowed_data() {
        let relay = Relay::default();
        let stop = AtomicBool::new(false);
        std::thread::scope(|scope| {
            serving(scope, &relay, &stop, 3);
            for round in 0..200u64 {
                // Fresh data each round, borrowed only for it.
                let hits: Vec<AtomicU64> = (0..4).map(|_| AtomicU64::new(0)).collect();
                relay.run(
                    3,
                    &|i| {
                        hits[i].fetch_add(round + 1, Ordering::Relaxed);
                    },
                    || {},
                );
                let got: Vec<u64> = hits.iter().map(|h| h.load(Ordering::Relaxed)).collect();
                assert_eq!(got, vec![round + 1; 4]);
            }
            stop.store(true, Ordering::Release);
        });
    }

    #[test]
    fn a_server_panic_reaches_the_caller_after_the_round() {
        let relay = Relay::default();
        let stop = AtomicBool::new(false);
        std::thread::scope(|scope| {
            serving(scope, &relay, &stop, 2);
            let done = AtomicUsize::new(0);
            let caught = catch_unwind(AssertUnwindSafe(|| {
                relay.run(
                    2,
                    &|i| {
                        if i == 2 {
                            panic!("server two fails");
                        }
                        done.fetch_add(1, Ordering::Relaxed);
                    },
                    || {},
                );
            }));
            let message = caught.expect_err("the panic is passed on");
            assert_eq!(message.downcast_ref::<&str>(), Some(&"server two fails"));
            assert_eq!(done.load(Ordering::Relaxed), 2);
            // The relay still works afterwards.
            let n = AtomicUsize::new(0);
            relay.run(
                2,
                &|_| {
                    n.fetch_add(1, Ordering::Relaxed);
                },
                || {},
            );
            assert_eq!(n.load(Ordering::Relaxed), 3);
            stop.store(true, Ordering::Release);
        });
    }
}
