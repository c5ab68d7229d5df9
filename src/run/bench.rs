//! The scaling benchmark behind `voxpack bench-scaling`: the same packing
//! at each thread count, timed in rounds, checked for identical results,
//! and projected to more cores with Amdahl's law and from the jobs the
//! decomposition offered (`engine/available.rs`); rendered as a Markdown
//! table and a CSV file.

use super::start;
use crate::engine::available::{Available, PROJECTED_THREADS};
use crate::error::{Error, Result, Setting};
use crate::particle::Particle;
use crate::scene::Setup;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What to measure.
#[derive(Debug, Clone)]
pub struct Request {
    /// Thread counts, each at least 1.
    pub threads: Vec<usize>,
    /// Rounds; the median wall time is reported.
    pub repeats: usize,
    /// Most slabs per phase (`None`: chosen from the state).
    pub slabs: Option<usize>,
    /// Also time N independent one-thread packings run at once.
    pub ceiling: bool,
}

/// What the benchmark has just done, for the caller to show.
#[derive(Debug, Clone, Copy)]
pub enum Event {
    /// Round `round` of `repeats` packed on `threads` threads in `wall`
    /// seconds and `steps` steps.
    Packed {
        round: usize,
        repeats: usize,
        threads: usize,
        wall: f64,
        steps: u64,
    },
    /// Round `round` of `repeats` ran `threads` independent one-thread
    /// copies at once in `wall` seconds.
    Copies {
        round: usize,
        repeats: usize,
        threads: usize,
        wall: f64,
    },
}

/// One thread count's measurement.
#[derive(Debug, Clone)]
pub struct Row {
    pub threads: usize,
    /// The median of `walls`.
    pub wall: f64,
    /// Wall time of each round.
    pub walls: Vec<f64>,
    pub serialised: f64,
    pub serial_time: f64,
    /// Busy share of the threads inside the parallel phases.
    pub balance: Option<f64>,
    pub identical: bool,
    /// Speedup of `threads` independent one-thread copies run at once: the
    /// most any decomposition can gain on this machine.
    pub ceiling: Option<f64>,
    /// The jobs the steps' decompositions offered (last round).
    pub available: Available,
}

/// Packs `setup` as `req` asks, telling `progress` of each
/// packing, and returns one row per thread count.
pub fn measure(setup: &Setup, req: &Request, progress: &mut dyn FnMut(Event)) -> Result<Vec<Row>> {
    if req.threads.is_empty() || req.threads.contains(&0) {
        return Err(Error::setting(
            Setting::Threads,
            "a list of thread counts >= 1, e.g. 1,2,4",
        ));
    }
    let max = crate::limits::MAX_THREADS;
    if let Some(t) = req.threads.iter().find(|&&t| t > max) {
        return Err(Error::setting(
            Setting::Threads,
            format!("{t}; at most {max}"),
        ));
    }
    if req.repeats == 0 {
        return Err(Error::setting(Setting::Repeats, "0; at least 1"));
    }
    // Rounds, each running every thread count once, so that a machine
    // that speeds up or slows down over minutes affects all counts alike.
    let n = req.threads.len();
    let mut walls = vec![Vec::new(); n];
    let mut copies = vec![Vec::new(); n];
    let mut identical = vec![true; n];
    // The last round's counters (the box itself is not kept).
    let mut last = vec![None; n];
    let mut reference: Option<(Vec<u64>, Vec<Particle>)> = None;
    for round in 1..=req.repeats {
        for (i, &threads) in req.threads.iter().enumerate() {
            let mut engine = start::in_memory(setup)?;
            engine.set_threads(threads)?;
            engine.set_slab_limit(req.slabs);
            let start = Instant::now();
            engine.run(|_| {});
            let wall = start.elapsed().as_secs_f64();
            walls[i].push(wall);
            let mut particles = engine.particles().to_vec();
            particles.sort_by_key(|p| p.id);
            let result = (engine.grid().words().to_vec(), particles);
            match &reference {
                None => reference = Some(result),
                Some(r) => identical[i] &= *r == result,
            }
            progress(Event::Packed {
                round,
                repeats: req.repeats,
                threads,
                wall,
                steps: engine.step(),
            });
            last[i] = Some((engine.moves(), engine.timing(), engine.available()));
            if req.ceiling && threads > 1 {
                let t = independent_copies(setup, threads);
                progress(Event::Copies {
                    round,
                    repeats: req.repeats,
                    threads,
                    wall: t,
                });
                copies[i].push(t);
            }
        }
    }
    let mut rows = Vec::new();
    for (i, &threads) in req.threads.iter().enumerate() {
        let (moves, timing, available) = last[i].expect("repeats >= 1");
        rows.push(Row {
            threads,
            wall: median(&walls[i]),
            walls: walls[i].clone(),
            serialised: moves.serial as f64 / moves.trials.max(1) as f64,
            serial_time: 1.0 - timing.parallel / timing.total.max(1e-12),
            balance: (threads > 1 && timing.parallel > 0.0)
                .then(|| timing.jobs / (threads as f64 * timing.parallel)),
            identical: identical[i],
            ceiling: (!copies[i].is_empty()).then(|| median(&copies[i])),
            available,
        });
    }
    // The ceiling compares with the one-thread time, which the first row
    // holds when it is 1.
    let one = rows.iter().find(|r| r.threads == 1).map(|r| r.wall);
    for r in &mut rows {
        r.ceiling = match (r.ceiling, one) {
            (Some(t), Some(one)) => Some(r.threads as f64 * one / t),
            _ => None,
        };
    }
    Ok(rows)
}

/// Writes `table` (the Markdown of [`render`]) as `scaling.md` and the
/// rows as `scaling.csv` into `dir` (created if missing); returns the two
/// paths.
pub fn write_files(dir: &Path, table: &str, rows: &[Row]) -> Result<(PathBuf, PathBuf)> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let md = dir.join("scaling.md");
    use std::io::Write as _;
    crate::fsio::atomic::write_atomic(&md, |w| w.write_all(table.as_bytes()))?;
    let csv = dir.join("scaling.csv");
    crate::fsio::atomic::write_atomic(&csv, |w| w.write_all(render_csv(rows).as_bytes()))?;
    Ok((md, csv))
}

/// Seconds `copies` independent one-thread packings of `setup` take when
/// run at once.
fn independent_copies(setup: &Setup, copies: usize) -> f64 {
    let start = Instant::now();
    std::thread::scope(|scope| {
        for _ in 0..copies {
            scope.spawn(move || {
                let mut e = start::in_memory(setup).expect("the setup is valid");
                e.run(|_| {});
            });
        }
    });
    start.elapsed().as_secs_f64()
}

/// The median of `xs` (the upper one of an even count), which is not empty.
fn median(xs: &[f64]) -> f64 {
    let mut v = xs.to_vec();
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Amdahl's law: the speedup on `n` cores of work with serial fraction `s`.
fn amdahl(s: f64, n: f64) -> f64 {
    1.0 / (s + (1.0 - s) / n)
}

/// The Markdown report of `rows`, measured on the scene file `scene` in
/// `repeats` rounds.
pub fn render(scene: &Path, repeats: usize, rows: &[Row]) -> String {
    let base = rows[0].wall * rows[0].threads as f64;
    let mut s = String::new();
    let _ = writeln!(s, "# Scaling of {}\n", scene.display());
    let _ = writeln!(
        s,
        "machine: {} cores ({}); {} rounds, each running every thread count once (median wall time)\n",
        std::thread::available_parallelism().map_or(0, |n| n.get()),
        cpu_model(),
        repeats
    );
    let _ = writeln!(
        s,
        "| threads | wall s | speedup | efficiency | moves serialised | serial time | phase balance | identical | machine ceiling |"
    );
    let _ = writeln!(s, "|---:|---:|---:|---:|---:|---:|---:|:---:|---:|");
    for r in rows {
        // Speedup against the first row scaled to one thread.
        let speedup = base / r.wall;
        let _ = writeln!(
            s,
            "| {} | {:.3} | {:.2} | {:.2} | {:.3} % | {:.2} % | {} | {} | {} |",
            r.threads,
            r.wall,
            speedup,
            speedup / r.threads as f64,
            100.0 * r.serialised,
            100.0 * r.serial_time,
            r.balance
                .map_or("-".to_string(), |b| format!("{:.0} %", 100.0 * b)),
            if r.identical { "yes" } else { "NO" },
            r.ceiling.map_or("-".to_string(), |c| format!("{c:.2}"))
        );
    }
    // Ratios within a round pair runs minutes apart at most.
    if let Some(one) = rows.iter().find(|r| r.threads == 1) {
        for r in rows.iter().filter(|r| r.threads > 1) {
            let mut paired: Vec<f64> = one.walls.iter().zip(&r.walls).map(|(a, b)| a / b).collect();
            let listed: Vec<String> = paired.iter().map(|x| format!("{x:.2}")).collect();
            paired.sort_by(f64::total_cmp);
            let _ = writeln!(
                s,
                "\nspeedup at {} threads round by round (one-thread wall / {}-thread wall of the same round): {} (median {:.2})",
                r.threads,
                r.threads,
                listed.join(", "),
                paired[paired.len() / 2]
            );
        }
    }
    if rows.iter().any(|r| r.ceiling.is_some()) {
        let _ = writeln!(
            s,
            "\nmachine ceiling: the speedup of N independent one-thread packings run at once over one alone (N x t1 / t); no decomposition can beat it on this machine. Phase balance: the slab jobs' summed time over threads x the parallel phases' wall time (100 % = no thread ever waited inside a phase)."
        );
    }
    let first = &rows[0];
    let _ = writeln!(
        s,
        "\nAmdahl projection of the speedup, from the serialised moves ({:.3} %) and from the measured serial time at {} thread(s) ({:.2} %):\n",
        100.0 * first.serialised,
        first.threads,
        100.0 * first.serial_time
    );
    let _ = writeln!(s, "| cores | from moves | from time |");
    let _ = writeln!(s, "|---:|---:|---:|");
    for n in [8.0, 16.0, 64.0] {
        let _ = writeln!(
            s,
            "| {} | {:.1} | {:.1} |",
            n,
            amdahl(first.serialised, n),
            amdahl(first.serial_time, n)
        );
    }
    s.push_str(&render_available(first));
    s
}

/// The parallelism the decomposition offered in the run of `row`, and
/// what it allows with that run's serial time.
fn render_available(row: &Row) -> String {
    let a = &row.available;
    let mut s = String::new();
    let trials = (a.parallel_trials + a.single_trials + a.remainder_trials).max(1) as f64;
    let _ = writeln!(
        s,
        "\nParallelism available (the same on any thread count): {:.1} independent jobs per phase on average \
         ({} phases in {} steps, {:.0} % of the steps cut into strips as well as slabs); \
         moves in phases of two or more jobs {:.3} %, in phases of one job {:.3} %, in the serial remainder {:.3} %; \
         job balance (mean job over the largest, in trial moves, per phase) {:.0} %.\n",
        a.jobs_per_phase(),
        a.phases,
        a.steps,
        100.0 * a.strip_steps as f64 / a.steps.max(1) as f64,
        100.0 * a.parallel_trials as f64 / trials,
        100.0 * a.single_trials as f64 / trials,
        100.0 * a.remainder_trials as f64 / trials,
        100.0 * a.evenness()
    );
    let projected = a.projected(row.serial_time);
    let _ = writeln!(
        s,
        "Projection from the jobs: each phase's jobs scheduled onto T threads by their trial moves (largest first, to the least loaded), the measured serial time of the {}-thread run ({:.2} %: sort, insertion, decomposition, serial remainder) kept serial; no overlap of phases assumed:\n",
        row.threads,
        100.0 * row.serial_time
    );
    let _ = writeln!(s, "| threads | projected speedup |");
    let _ = writeln!(s, "|---:|---:|");
    for (t, p) in PROJECTED_THREADS.iter().zip(projected) {
        let _ = writeln!(s, "| {t} | {p:.1} |");
    }
    s
}

/// The CSV table of `rows`.
pub fn render_csv(rows: &[Row]) -> String {
    let base = rows[0].wall * rows[0].threads as f64;
    let mut s = String::from(
        "threads,wall_seconds,speedup,efficiency,serialised_fraction,serial_time_fraction,phase_balance,identical,machine_ceiling,jobs_per_phase,job_balance,projected_2,projected_16,projected_64\n",
    );
    for r in rows {
        let speedup = base / r.wall;
        let p = r.available.projected(r.serial_time);
        let _ = writeln!(
            s,
            "{},{:.6},{:.4},{:.4},{:.6},{:.6},{},{},{},{:.2},{:.4},{:.2},{:.2},{:.2}",
            r.threads,
            r.wall,
            speedup,
            speedup / r.threads as f64,
            r.serialised,
            r.serial_time,
            r.balance.map_or(String::new(), |b| format!("{b:.4}")),
            r.identical,
            r.ceiling.map_or(String::new(), |c| format!("{c:.4}")),
            r.available.jobs_per_phase(),
            r.available.evenness(),
            p[0],
            p[1],
            p[2]
        );
    }
    s
}

/// The CPU model from /proc/cpuinfo, or "unknown CPU".
fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into())
}
