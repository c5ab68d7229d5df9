//! Trial moves in a settled bed, the inner loop of a packing.
//!
//! For spheres of diameter 8, 16 and 32 voxels a bed a few particle layers
//! deep is packed with the library (`Engine::in_memory` + `run`), then
//! copied into a fresh box and swept the way the engine sweeps it: the
//! particles in sweep order, each drawing its move (`MoveRule::draw`) and
//! trying it with `motion::try_shell_move`. At d = 16 the naive
//! remove-test-redraw (`motion::try_naive_move`) is measured beside it as
//! the baseline. Before timing, a few sweeps check that both movers leave
//! the same box and particles.
//!
//! In a settled bed almost every trial is rejected, most after a few
//! segments. The group `trial_move_accepted` times the other end: one
//! sphere in free space moved back and forth, so that every trial is
//! accepted (the whole leading shell tested, then the box updated).
//!
//! One criterion iteration is one trial move (throughput 1 element), so the
//! time criterion prints is the time per trial and the throughput is moves
//! per second. Sorting the particles into sweep order between sweeps is not
//! timed. After criterion, a summary prints the median over whole sweeps of
//! the time per trial, for every bed that was benchmarked.
//!
//! Run: `cargo bench --bench trial_move` (a filter such as `-- shell/d16`
//! benchmarks only that one). With `TRIAL_MOVE_FIXED=shell` (or `naive`,
//! `free`, `free-naive`) the binary makes a fixed number of trials at d = 16
//! instead, for instruction counts under callgrind (see `fixed_work`).

use criterion::{Criterion, Throughput};
use std::cell::{Cell, OnceCell};
use std::hint::black_box;
use std::time::{Duration, Instant};
use voxpack::bench::{MoveRule, try_naive_move, try_shell_move};
use voxpack::{Dims, Engine, Grid, GridView, Particle, Setup, ShapeSpec, Sprite};

/// Sphere diameters benchmarked.
const DIAMETERS: [u32; 3] = [8, 16, 32];
/// Particles in each bed.
const PARTICLES: u32 = 300;
/// Sweeps timed one by one for the summary's median.
const SUMMARY_SWEEPS: usize = 101;

/// The scene of the bed of spheres of diameter `d`: a periodic box 8·d
/// wide, in which 300 spheres make a bed about four layers deep.
fn bed_scene(d: u32) -> String {
    let (n, nz) = (8 * d, 8 * d);
    format!(
        r#"
seed = 2009
rebound = 0.1
[box]
nx = {n}
ny = {n}
nz = {nz}
x = "periodic"
y = "periodic"
[insertion]
per_event = 8
every = {every}
attempts = 40
give_up_after = 1000
[stop]
max_steps = 20000
settle_window = 200
settle_tolerance = 0.05
[[species]]
shape = "sphere"
diameter = {d}
count = {PARTICLES}
"#,
        every = 3 * d
    )
}

/// A settled bed: the engine that packed it, which keeps the sprites and
/// the rule's parameters.
struct Bed {
    d: u32,
    engine: Engine,
    rule: MoveRule,
}

impl Bed {
    fn build(d: u32) -> Bed {
        let setup = Setup::parse(&bed_scene(d)).expect("bench scene is valid");
        let rule = MoveRule {
            seed: setup.scene().seed,
            rebound: setup.scene().rebound,
            kick: 0.0,
        };
        let t = Instant::now();
        let mut engine = Engine::in_memory(setup).expect("bench scene fits in memory");
        let reason = engine.run(|_| {});
        let dims = engine.grid().dims();
        println!(
            "bed d={d}: box {}x{}x{}, {} particles, {reason} after {} steps ({} trials), \
             mean height {:.1}, packed in {:.2} s",
            dims.nx,
            dims.ny,
            dims.nz,
            engine.particles().len(),
            engine.step(),
            engine.moves().trials,
            engine.mean_height(),
            t.elapsed().as_secs_f64()
        );
        let bed = Bed { d, engine, rule };
        bed.check_shell_equals_naive();
        bed
    }

    /// The shell move and the naive move must leave the same box and the
    /// same particles, sweep after sweep.
    fn check_shell_equals_naive(&self) {
        let (mut shell, mut naive) = (Sweeper::new(self), Sweeper::new(self));
        let n = shell.particles.len() as u64;
        let a = shell.trials(self, 20 * n, try_shell_move);
        let b = naive.trials(self, 20 * n, try_naive_move);
        assert_eq!(a.1, b.1, "d={}: accepted moves differ", self.d);
        assert_eq!(
            shell.particles, naive.particles,
            "d={}: particles differ",
            self.d
        );
        assert!(
            shell.grid.words() == naive.grid.words(),
            "d={}: boxes differ",
            self.d
        );
    }
}

/// A private copy of a bed's box and particles that trial moves change.
struct Sweeper {
    grid: Grid,
    particles: Vec<Particle>,
    step: u64,
    /// Next particle of the current sweep.
    next: usize,
}

impl Sweeper {
    fn new(bed: &Bed) -> Sweeper {
        let src = bed.engine.grid();
        let mut grid = Grid::in_memory(src.dims());
        grid.words_mut().copy_from_slice(src.words());
        Sweeper {
            grid,
            particles: bed.engine.particles().to_vec(),
            step: bed.engine.step(),
            next: 0,
        }
    }

    /// Makes `n` trial moves with `mover`, continuing the sweep where the
    /// last call left it. Returns the time spent in the moves (sorting into
    /// sweep order at the start of each sweep is not counted) and the
    /// number accepted.
    fn trials<M>(&mut self, bed: &Bed, mut n: u64, mover: M) -> (Duration, u64)
    where
        M: Fn(&mut GridView, &Sprite, &mut Particle, [i64; 3]) -> bool,
    {
        let (engine, rule) = (&bed.engine, bed.rule);
        let mut time = Duration::ZERO;
        let mut accepted = 0;
        while n > 0 {
            if self.next == self.particles.len() {
                self.next = 0;
                self.step += 1;
            }
            if self.next == 0 {
                self.particles.sort_unstable_by(Particle::sweep_order);
            }
            let end = (self.next + n as usize).min(self.particles.len());
            let step = self.step;
            let mut view = self.grid.view();
            let t = Instant::now();
            for p in &mut self.particles[self.next..end] {
                let d = rule.draw(p.id, step);
                let sprite = engine.sprite(p);
                accepted += mover(&mut view, sprite, p, d) as u64;
            }
            time += t.elapsed();
            n -= (end - self.next) as u64;
            self.next = end;
        }
        (time, black_box(accepted))
    }
}

/// One sphere alone in free space, moved back and forth: every trial is
/// accepted, the slowest path of a move (the whole shell is tested, then
/// drawn and erased).
struct Free {
    grid: Grid,
    sprite: Sprite,
    particle: Particle,
    rule: MoveRule,
    k: u64,
}

impl Free {
    fn new(d: u32) -> Free {
        let dims = Dims::new(4 * d, 4 * d, 4 * d, true, true);
        let sprite = Sprite::new(&ShapeSpec::Sphere { diameter: d as f64 }.voxelise(), &dims);
        let mut grid = Grid::in_memory(dims);
        let particle = Particle {
            id: 0,
            species: 0,
            orient: 0,
            pos: [d as i32; 3],
        };
        grid.view().draw(&sprite.full, particle.origin());
        let rule = MoveRule {
            seed: 1,
            rebound: 1.0,
            kick: 0.0,
        };
        Free {
            grid,
            sprite,
            particle,
            rule,
            k: 0,
        }
    }

    /// `n` trial moves: a drawn move, then its reverse, and so on.
    fn trials<M>(&mut self, n: u64, mover: M) -> (Duration, u64)
    where
        M: Fn(&mut GridView, &Sprite, &mut Particle, [i64; 3]) -> bool,
    {
        let mut view = self.grid.view();
        let mut accepted = 0;
        let t = Instant::now();
        for _ in 0..n {
            let d = self.rule.draw(0, self.k / 2);
            let d = if self.k.is_multiple_of(2) {
                d
            } else {
                d.map(|v| -v)
            };
            accepted += mover(&mut view, &self.sprite, &mut self.particle, d) as u64;
            self.k += 1;
        }
        let time = t.elapsed();
        assert_eq!(accepted, n, "a move in free space was rejected");
        (time, black_box(accepted))
    }
}

/// Median, over whole sweeps, of the time per trial move in nanoseconds.
fn median_ns_per_trial<M>(bed: &Bed, mover: M) -> (f64, f64)
where
    M: Fn(&mut GridView, &Sprite, &mut Particle, [i64; 3]) -> bool + Copy,
{
    let mut s = Sweeper::new(bed);
    let n = s.particles.len() as u64;
    s.trials(bed, 5 * n, mover); // warm-up
    let mut per_trial = Vec::with_capacity(SUMMARY_SWEEPS);
    let mut accepted = 0;
    for _ in 0..SUMMARY_SWEEPS {
        let (t, a) = s.trials(bed, n, mover);
        per_trial.push(t.as_secs_f64() * 1e9 / n as f64);
        accepted += a;
    }
    per_trial.sort_by(f64::total_cmp);
    let rate = accepted as f64 / (SUMMARY_SWEEPS as u64 * n) as f64;
    (per_trial[SUMMARY_SWEEPS / 2], rate)
}

/// The same for the sphere in free space, in batches of `PARTICLES` trials.
fn free_median_ns_per_trial<M>(d: u32, mover: M) -> f64
where
    M: Fn(&mut GridView, &Sprite, &mut Particle, [i64; 3]) -> bool + Copy,
{
    let mut f = Free::new(d);
    let n = PARTICLES as u64;
    f.trials(5 * n, mover);
    let mut per_trial: Vec<f64> = (0..SUMMARY_SWEEPS)
        .map(|_| f.trials(n, mover).0.as_secs_f64() * 1e9 / n as f64)
        .collect();
    per_trial.sort_by(f64::total_cmp);
    per_trial[SUMMARY_SWEEPS / 2]
}

/// `n` trial moves of one kind at d = 16, as one function callgrind can
/// count: `shell` or `naive` in the bed, `free` (all accepted).
#[inline(never)]
fn fixed_work(bed: &Bed, what: &str, n: u64) -> u64 {
    match what {
        "shell" => Sweeper::new(bed).trials(bed, n, try_shell_move).1,
        "naive" => Sweeper::new(bed).trials(bed, n, try_naive_move).1,
        "free" => Free::new(16).trials(n, try_shell_move).1,
        "free-naive" => Free::new(16).trials(n, try_naive_move).1,
        other => panic!("TRIAL_MOVE_FIXED={other}: one of shell, naive, free, free-naive"),
    }
}

fn main() {
    // A fixed amount of work for instruction counts under callgrind, e.g.
    // `TRIAL_MOVE_FIXED=shell valgrind --tool=callgrind
    //  --toggle-collect='trial_move::fixed_work*' <bench binary>`.
    if let Ok(what) = std::env::var("TRIAL_MOVE_FIXED") {
        let sweeps =
            std::env::var("TRIAL_MOVE_SWEEPS").map_or(100, |s| s.parse().expect("a number"));
        let bed = Bed::build(16);
        let n = sweeps * bed.engine.particles().len() as u64;
        let accepted = fixed_work(&bed, &what, n);
        println!("{what}: {n} trials, {accepted} accepted");
        return;
    }
    let args: Vec<String> = std::env::args().collect();
    let benchmarking = args.iter().any(|a| a == "--bench") && !args.iter().any(|a| a == "--list");
    let mut c = Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4))
        .configure_from_args();
    let beds: [OnceCell<Bed>; 3] = Default::default();
    let bed = |i: usize| beds[i].get_or_init(|| Bed::build(DIAMETERS[i]));

    let mut group = c.benchmark_group("trial_move");
    group.throughput(Throughput::Elements(1));
    for (i, d) in DIAMETERS.into_iter().enumerate() {
        group.bench_function(format!("shell/d{d}"), |b| {
            let bed = bed(i);
            let mut s = Sweeper::new(bed);
            b.iter_custom(|iters| s.trials(bed, iters, try_shell_move).0);
        });
    }
    group.bench_function("naive/d16", |b| {
        let bed = bed(1);
        let mut s = Sweeper::new(bed);
        b.iter_custom(|iters| s.trials(bed, iters, try_naive_move).0);
    });
    group.finish();

    let accepted_run = Cell::new(false);
    let mut group = c.benchmark_group("trial_move_accepted");
    group.throughput(Throughput::Elements(1));
    group.bench_function("shell/d16", |b| {
        accepted_run.set(true);
        let mut f = Free::new(16);
        b.iter_custom(|iters| f.trials(iters, try_shell_move).0);
    });
    group.bench_function("naive/d16", |b| {
        accepted_run.set(true);
        let mut f = Free::new(16);
        b.iter_custom(|iters| f.trials(iters, try_naive_move).0);
    });
    group.finish();
    c.final_summary();

    if !benchmarking {
        return;
    }
    println!("\nmedian over {SUMMARY_SWEEPS} sweeps, ns per trial move (one core), settled bed:");
    println!(
        "{:>4} {:>8} {:>12} {:>14} {:>9}",
        "d", "mover", "ns/trial", "moves/s", "accepted"
    );
    let mut shell16 = None;
    for (i, cell) in beds.iter().enumerate() {
        let Some(bed) = cell.get() else { continue };
        let mut rows = vec![("shell", median_ns_per_trial(bed, try_shell_move))];
        if i == 1 {
            rows.push(("naive", median_ns_per_trial(bed, try_naive_move)));
        }
        for (name, (ns, rate)) in rows {
            println!(
                "{:>4} {:>8} {:>12.1} {:>14.3e} {:>8.1}%",
                bed.d,
                name,
                ns,
                1e9 / ns,
                100.0 * rate
            );
            match (i, name) {
                (1, "shell") => shell16 = Some(ns),
                (1, "naive") => {
                    if let Some(s) = shell16 {
                        println!("d=16: naive / shell = {:.2}x", ns / s);
                    }
                }
                _ => {}
            }
        }
    }
    if accepted_run.get() {
        let (shell, naive) = (
            free_median_ns_per_trial(16, try_shell_move),
            free_median_ns_per_trial(16, try_naive_move),
        );
        println!(
            "every move accepted (one sphere in free space), median over {SUMMARY_SWEEPS} batches of {PARTICLES}:"
        );
        println!(
            "{:>4} {:>8} {:>12.1} {:>14.3e} {:>8.1}%",
            16,
            "shell",
            shell,
            1e9 / shell,
            100.0
        );
        println!(
            "{:>4} {:>8} {:>12.1} {:>14.3e} {:>8.1}%",
            16,
            "naive",
            naive,
            1e9 / naive,
            100.0
        );
        println!("d=16, accepted: naive / shell = {:.2}x", naive / shell);
    }
}
