//! The two parallel phases of a step without a barrier between them.
//!
//! Phase A's slab k and phase B's slab j (which spans the upper half of A
//! slab j − 1 and the lower half of A slab j) touch only their own layers
//! and particles, so B slab j can start as soon as A slabs j − 1 and j are
//! done, while other A slabs still run: the threads that finish their A
//! slabs early take B slabs instead of waiting at the end of phase A. Every
//! slab sees exactly the box it would after a barrier, so the result is the
//! same as the two phases one after the other (and the same on any number
//! of threads).
//!
//! The box words, the particle table and the moved flags are split into
//! half slabs; an A job joins the two halves of its slab, and when it ends
//! hands each half on to the B job that needs it; the B job whose last half
//! arrives joins the queue of ready jobs.
//!
//! Each thread of the team ([`super::team`]) runs one loop that takes
//! ready jobs from the queue (A jobs longest expected first, then B jobs
//! as they become ready) and spins while none is ready, until all are
//! done. A first version spawned every job as a task of a thread pool:
//! each spawn could wake a sleeping thread, a thread that ran out of jobs
//! fell asleep, and the waits to wake them cost 20–75 µs at the start of
//! each step and up to 115 µs at its end, in steps of 2.5 ms
//! (`runs/scaling/scene.toml` on two threads).

use super::MoveCounts;
use super::kernel::{Effects, SweepContext, sweep_slab};
use super::team::Team;
use crate::grid::{Dims, GridView, join_adjacent};
use crate::particle::Particle;
use std::collections::VecDeque;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

/// One half slab: its first layer, words, particles and moved flags.
struct Half<'a> {
    z0: u32,
    words: &'a mut [u64],
    particles: &'a mut [Particle],
    moved: &'a mut [bool],
}

/// Joins two adjacent halves into one slab's view and table range.
fn join<'b>(
    dims: Dims,
    lo: &'b mut Half,
    hi: Option<&'b mut Half>,
) -> (GridView<'b>, &'b mut [Particle], &'b mut [bool]) {
    let z0 = lo.z0;
    match hi {
        None => (GridView::new(dims, z0, lo.words), lo.particles, lo.moved),
        Some(hi) => {
            let joined = "half slabs are split from one slice, in order";
            (
                GridView::new(
                    dims,
                    z0,
                    join_adjacent(&mut *lo.words, &mut *hi.words).expect(joined),
                ),
                join_adjacent(&mut *lo.particles, &mut *hi.particles).expect(joined),
                join_adjacent(&mut *lo.moved, &mut *hi.moved).expect(joined),
            )
        }
    }
}

/// Sets its flag if dropped while its thread unwinds from a panic.
struct PanicWatch<'f>(&'f AtomicBool);

impl Drop for PanicWatch<'_> {
    fn drop(&mut self) {
        if std::thread::panicking() {
            self.0.store(true, Ordering::Release);
        }
    }
}

/// A slab job: A slab k with its two halves, or B slab j.
enum Job<'a> {
    A(usize, Half<'a>, Half<'a>),
    B(usize),
}

/// The shared state of one step's pipelined phases.
struct Pipeline<'a> {
    dims: Dims,
    effects: Effects,
    cx: SweepContext<'a>,
    /// Jobs ready to run, in the order to take them.
    ready: Mutex<VecDeque<Job<'a>>>,
    /// Length of `ready`, read without the lock by threads looking for work.
    queued: AtomicUsize,
    /// Jobs not yet done.
    unfinished: AtomicUsize,
    /// Set when a job panicked: the other threads stop looking for work,
    /// and the scope passes the panic on.
    abandoned: AtomicBool,
    /// Halves handed on by finished A jobs, waiting for their B job.
    parked: Vec<Mutex<Option<Half<'a>>>>,
    /// Halves each B job still waits for.
    missing: Vec<AtomicUsize>,
    counts: Mutex<MoveCounts>,
    /// Seconds each A job and each B job took.
    seconds: [Mutex<Vec<f64>>; 2],
}

impl<'a> Pipeline<'a> {
    /// Takes ready jobs and runs them until every job is done; spins while
    /// none is ready (a wait is at most one job, a fraction of a step, far
    /// shorter than waking a sleeping thread).
    fn work(&self) {
        let _watch = PanicWatch(&self.abandoned);
        let mut idle_polls = 0u32;
        loop {
            if self.abandoned.load(Ordering::Acquire) {
                return;
            }
            if self.queued.load(Ordering::Acquire) > 0 {
                let job = self.ready.lock().expect("no job panicked").pop_front();
                if let Some(job) = job {
                    self.queued.fetch_sub(1, Ordering::AcqRel);
                    match job {
                        Job::A(k, lo, hi) => self.run_a(k, lo, hi),
                        Job::B(j) => self.run_b(j),
                    }
                    // After the job's hand-overs, so that the count
                    // reaches 0 only when no job is left to queue.
                    self.unfinished.fetch_sub(1, Ordering::AcqRel);
                    idle_polls = 0;
                }
            } else if self.unfinished.load(Ordering::Acquire) == 0 {
                return;
            } else if idle_polls < 1024 {
                idle_polls += 1;
                std::hint::spin_loop();
            } else {
                // More threads than free cores: let the one with the job run.
                std::thread::yield_now();
            }
        }
    }

    fn push(&self, job: Job<'a>) {
        self.ready.lock().expect("no job panicked").push_back(job);
        self.queued.fetch_add(1, Ordering::AcqRel);
    }

    fn add(&self, c: MoveCounts, phase: usize, job: usize, t: Instant) {
        *self.counts.lock().expect("no job panicked") += c;
        self.seconds[phase].lock().expect("no job panicked")[job] = t.elapsed().as_secs_f64();
    }

    /// A slab k: sweeps its two halves, then hands them on.
    fn run_a(&self, k: usize, mut lo: Half<'a>, mut hi: Half<'a>) {
        let t = Instant::now();
        let (mut view, ps, flags) = join(self.dims, &mut lo, Some(&mut hi));
        let c = sweep_slab(self.effects, &mut view, ps, flags, self.cx);
        self.add(c, 0, k, t);
        self.hand_on(2 * k, lo);
        self.hand_on(2 * k + 1, hi);
    }

    /// Parks half `h` for B job ⌈h / 2⌉ and queues that job if it was the
    /// last half missing.
    fn hand_on(&self, h: usize, half: Half<'a>) {
        *self.parked[h].lock().expect("no job panicked") = Some(half);
        let j = h.div_ceil(2);
        if self.missing[j].fetch_sub(1, Ordering::AcqRel) == 1 {
            self.push(Job::B(j));
        }
    }

    /// B slab j: the upper half of A slab j − 1 and the lower half of A
    /// slab j (one of them at the floor and at the top).
    fn run_b(&self, j: usize) {
        let t = Instant::now();
        let take = |h: usize| self.parked.get(h)?.lock().expect("no job panicked").take();
        let last = self.parked.len();
        let (lo, hi) = match j {
            0 => (take(0), None),
            _ if 2 * j == last => (take(2 * j - 1), None),
            _ => (take(2 * j - 1), take(2 * j)),
        };
        let mut lo = lo.expect("every half is parked before its job starts");
        let mut hi = hi;
        let (mut view, ps, flags) = join(self.dims, &mut lo, hi.as_mut());
        let c = sweep_slab(self.effects, &mut view, ps, flags, self.cx);
        self.add(c, 1, j, t);
    }
}

/// Sweeps phases A (slabs between `borders`) and B (slabs between their
/// midpoints) on the threads of `team`, B slabs starting as soon as their
/// two A neighbours are done. `z0` are the particles' step-start heights
/// (sorted), cutting the table into the slabs' ranges. `order` lists the A
/// slabs longest first. Returns the moves and each job's seconds.
#[allow(clippy::too_many_arguments)]
pub fn sweep_pipelined(
    team: &Team,
    dims: Dims,
    effects: Effects,
    cx: SweepContext,
    words: &mut [u64],
    particles: &mut [Particle],
    moved: &mut [bool],
    borders: &[u32],
    z0: &[i32],
    order: &[usize],
) -> (MoveCounts, [Vec<f64>; 2]) {
    let n = borders.len() - 1;
    // Half borders: a0, mid0, a1, mid1, ..., an.
    let mut cuts = Vec::with_capacity(2 * n + 1);
    for w in borders.windows(2) {
        cuts.extend([w[0], (w[0] + w[1]) / 2]);
    }
    cuts.push(borders[n]);
    let mut halves = Vec::with_capacity(2 * n);
    let (mut words, mut particles, mut moved, mut first) = (words, particles, moved, 0);
    for w in cuts.windows(2) {
        let end = z0.partition_point(|&z| (z as i64) < w[1] as i64);
        let (wd, wd_rest) = words.split_at_mut((w[1] - w[0]) as usize * dims.layer_words());
        let (p, p_rest) = particles.split_at_mut(end - first);
        let (f, f_rest) = moved.split_at_mut(end - first);
        (words, particles, moved, first) = (wd_rest, p_rest, f_rest, end);
        halves.push(Some(Half {
            z0: w[0],
            words: wd,
            particles: p,
            moved: f,
        }));
    }
    let jobs = order.iter().map(|&k| {
        let lo = halves[2 * k].take().expect("each slab once");
        let hi = halves[2 * k + 1].take().expect("each slab once");
        Job::A(k, lo, hi)
    });
    let ready: VecDeque<Job> = jobs.collect();
    let pipeline = Pipeline {
        dims,
        effects,
        cx,
        queued: AtomicUsize::new(ready.len()),
        ready: Mutex::new(ready),
        unfinished: AtomicUsize::new(2 * n + 1),
        abandoned: AtomicBool::new(false),
        parked: (0..2 * n).map(|_| Mutex::new(None)).collect(),
        missing: (0..=n)
            .map(|j| AtomicUsize::new(if j == 0 || j == n { 1 } else { 2 }))
            .collect(),
        counts: Mutex::new(MoveCounts::default()),
        seconds: [Mutex::new(vec![0.0; n]), Mutex::new(vec![0.0; n + 1])],
    };
    let p = &pipeline;
    team.run(&|_| p.work());
    let Pipeline {
        counts, seconds, ..
    } = pipeline;
    let [a, b] = seconds.map(|m| m.into_inner().expect("no job panicked"));
    (counts.into_inner().expect("no job panicked"), [a, b])
}
