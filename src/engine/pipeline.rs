//! The phases of a step's decomposition ([`super::cells`]) without barriers
//! between them.
//!
//! The box is shared by the jobs as atomic words ([`crate::raw::atomic_words`]):
//! a job touches only the layers and rows of its cell, and no two jobs that
//! run at the same time share a half cell (half slab by half strip). A job
//! waits for the jobs of earlier phases that share a half cell with it:
//! when one ends, it counts itself off each job that comes next on each of
//! its half cells, and a job whose count reaches 0 joins the queue of ready
//! jobs. So a job of phase B starts as soon as the jobs of earlier phases
//! that share its layers and rows are done, while other jobs of those
//! phases still run: the threads that finish early take later jobs instead
//! of waiting at the end of a phase. Every job sees exactly the box it
//! would after a barrier (the counts' acquire and release order the
//! words), so the result is the same as the phases one after the other
//! (and the same on any number of threads). With slabs only, B slab j
//! starts when A slabs j − 1 and j are done.
//!
//! Each thread of the team ([`super::team`]) runs one loop that takes
//! ready jobs from the queue (the first phase's longest expected first,
//! then jobs as they become ready) and spins while none is ready, until
//! all are done. A first version spawned every job as a task of a thread
//! pool: each spawn could wake a sleeping thread, a thread that ran out of
//! jobs fell asleep, and the waits to wake them cost 20–75 µs at the start
//! of each step and up to 115 µs at its end, in steps of 2.5 ms
//! (`runs/scaling/scene.toml` on two threads).

use super::MoveCounts;
use super::cells::Decomposition;
use super::kernel::{Effects, SweepContext, sweep_slab};
use super::team::Team;
use crate::grid::{Dims, GridView};
use crate::particle::Particle;
use std::collections::VecDeque;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::time::Instant;

/// What a job works on besides the box: its particles and their flags.
struct Work<'a> {
    particles: &'a mut [Particle],
    moved: &'a mut [bool],
}

/// A job's place in the pipeline.
struct Link {
    /// Its phase.
    phase: usize,
    /// Its layers and rows.
    layers: (u32, u32),
    rows: (u32, u32),
    /// For each of its half cells, the next job that shares it.
    next: Vec<Option<usize>>,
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

/// The shared state of one step's pipelined phases.
struct Pipeline<'a> {
    dims: Dims,
    effects: Effects,
    cx: SweepContext<'a>,
    words: &'a [AtomicU64],
    links: Vec<Link>,
    work: Vec<Mutex<Option<Work<'a>>>>,
    /// Half cells each job still waits for.
    missing: Vec<AtomicUsize>,
    /// Jobs ready to run, in the order to take them.
    ready: Mutex<VecDeque<usize>>,
    /// Length of `ready`, read without the lock by threads looking for work.
    queued: AtomicUsize,
    /// Jobs not yet done.
    unfinished: AtomicUsize,
    /// Set when a job panicked: the other threads stop looking for work,
    /// and the scope passes the panic on.
    abandoned: AtomicBool,
    /// Each job's moves and seconds.
    done: Vec<Mutex<(MoveCounts, f64)>>,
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
                    self.run(job);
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

    fn push(&self, job: usize) {
        self.ready.lock().expect("no job panicked").push_back(job);
        self.queued.fetch_add(1, Ordering::AcqRel);
    }

    /// Runs job `j`, then counts it off the jobs that wait for it.
    fn run(&self, j: usize) {
        let t = Instant::now();
        let link = &self.links[j];
        let Work { particles, moved } = self.work[j]
            .lock()
            .expect("no job panicked")
            .take()
            .expect("each job once");
        let mut view = GridView::shared(self.dims, link.layers, link.rows, self.words);
        let c = sweep_slab(self.effects, &mut view, particles, moved, self.cx);
        *self.done[j].lock().expect("no job panicked") = (c, t.elapsed().as_secs_f64());
        for &next in link.next.iter().flatten() {
            if self.missing[next].fetch_sub(1, Ordering::AcqRel) == 1 {
                self.push(next);
            }
        }
    }
}

/// What [`sweep_phases`] measured: each phase's moves, and each job's
/// seconds, phase by phase.
pub struct Swept {
    pub counts: Vec<MoveCounts>,
    pub seconds: Vec<Vec<f64>>,
}

/// Sweeps the phases of `d` over the box `words` on the threads of `team`
/// (or this one), each job as soon as the jobs before it that share its
/// half cells are done. `particles` and `moved` are the table in the order of
/// `d.order`; `first` lists the jobs of the first phase in the order to
/// start them.
#[allow(clippy::too_many_arguments)]
pub fn sweep_phases(
    team: Option<&Team>,
    dims: Dims,
    effects: Effects,
    cx: SweepContext,
    words: &mut [u64],
    d: &Decomposition,
    particles: &mut [Particle],
    moved: &mut [bool],
    first: &[usize],
) -> Swept {
    let (zh, yh) = (d.z_halves.len() - 1, d.y_halves.len() - 1);
    let words = crate::raw::atomic_words(words);
    // The jobs in phase order, each linked to the next job on each of its
    // half cells.
    let mut links = Vec::new();
    // Per half cell, the last job so far on it, and its place there.
    let mut last_user: Vec<Option<(usize, usize)>> = vec![None; zh * yh];
    let mut missing = Vec::new();
    let mut work = Vec::new();
    let (mut ps, mut fs) = (particles, moved);
    let mut starts = Vec::with_capacity(d.phases.len());
    for (phase, p) in d.phases.iter().enumerate() {
        starts.push(links.len());
        for job in &p.jobs {
            let j = links.len();
            let mut halves = Vec::new();
            for h in job.halves.0.clone() {
                halves.extend(job.halves.1.clone().map(|k| h * yh + k));
            }
            let mut waits = 0;
            for (at, &half) in halves.iter().enumerate() {
                if let Some((prev, prev_at)) = last_user[half] {
                    let link: &mut Link = &mut links[prev];
                    link.next[prev_at] = Some(j);
                    waits += 1;
                }
                last_user[half] = Some((j, at));
            }
            missing.push(AtomicUsize::new(waits));
            links.push(Link {
                phase,
                layers: (job.z.start, job.z.end),
                rows: (job.y.start, job.y.end),
                next: vec![None; halves.len()],
            });
            let n = job.particles.len();
            let (p, p_rest) = std::mem::take(&mut ps).split_at_mut(n);
            let (f, f_rest) = std::mem::take(&mut fs).split_at_mut(n);
            (ps, fs) = (p_rest, f_rest);
            work.push(Mutex::new(Some(Work {
                particles: p,
                moved: f,
            })));
        }
    }
    // The first phase as asked, then whatever else waits for nothing.
    let mut ready: VecDeque<usize> = first.iter().copied().collect();
    let later = starts.get(1).copied().unwrap_or(links.len());
    ready.extend((later..links.len()).filter(|&j| missing[j].load(Ordering::Relaxed) == 0));
    let jobs = links.len();
    let pipeline = Pipeline {
        dims,
        effects,
        cx,
        words,
        links,
        work,
        missing,
        queued: AtomicUsize::new(ready.len()),
        ready: Mutex::new(ready),
        unfinished: AtomicUsize::new(jobs),
        abandoned: AtomicBool::new(false),
        done: (0..jobs).map(|_| Mutex::new(Default::default())).collect(),
    };
    let p = &pipeline;
    match team {
        Some(team) => team.run(&|_| p.work()),
        None => p.work(),
    }
    let mut counts = vec![MoveCounts::default(); d.phases.len()];
    let mut seconds = vec![Vec::new(); d.phases.len()];
    for (link, done) in pipeline.links.iter().zip(pipeline.done) {
        let (c, s) = done.into_inner().expect("no job panicked");
        counts[link.phase] += c;
        seconds[link.phase].push(s);
    }
    Swept { counts, seconds }
}
