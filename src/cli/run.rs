//! `voxpack run SCENE --out DIR`: pack a scene with a progress bar,
//! checkpointing into DIR, and write the results. Also the session loop
//! that `voxpack resume` shares: steps, checkpoints when due, Ctrl-C, the
//! final checkpoint and the results.

use super::{BackingArg, CheckpointArgs, RunArgs};
use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};
use voxpack::checkpoint::{self, DirLock, FileSum, RunMeta, Schedule};
use voxpack::output::{RunInfo, SUMMARY_JSON, write_results};
use voxpack::plan::{BackingChoice, Plan, human_bytes};
use voxpack::run::layout::RUN_MARKERS;
use voxpack::scene::CheckpointSpec;
use voxpack::{Backing, Engine, Error, Grid, Scene};

/// Exit code of a run stopped by Ctrl-C (SIGINT) or SIGTERM after its
/// checkpoint: 128 + SIGINT, as shells report an interrupted command.
pub const EXIT_INTERRUPTED: i32 = 130;

pub fn run(args: RunArgs) -> anyhow::Result<()> {
    run_scene(args).map_err(one_line)
}

/// An error as one line: the chain of causes joined by `: `, leaving out a
/// cause whose text its parent already ends with (a file error says its
/// I/O cause itself, and `{:#}` would say it twice).
pub fn one_line(e: anyhow::Error) -> anyhow::Error {
    let mut line = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if line.ends_with(&text) {
            continue;
        }
        if !line.is_empty() {
            line.push_str(": ");
        }
        line.push_str(&text);
    }
    anyhow::Error::msg(line)
}

fn run_scene(args: RunArgs) -> anyhow::Result<()> {
    let interrupt = Interrupt::install()?;
    let mut scene = Scene::load(&args.scene)?;
    if let Some(seed) = args.seed {
        scene.seed = seed;
    }
    if let Some(max) = args.max_steps {
        scene.stop.max_steps = max;
    }
    scene.checkpoint = checkpoint_spec(&scene.checkpoint, &args.checkpoints)?;
    scene.validate()?;
    let threads = threads_arg(args.threads)?;
    if args.slabs == Some(0) {
        return Err(Error::option("--slabs", "0; at least 1").into());
    }
    let plan = Plan::new(&scene)?;
    for w in &scene.warnings {
        eprintln!("warning: {w}");
    }
    refuse_used_folder(&args.out)?;
    let choice = match args.backing {
        BackingArg::Auto => BackingChoice::Auto,
        BackingArg::Memory => BackingChoice::Memory,
        BackingArg::Mmap => BackingChoice::Mmap,
    };
    let backing = plan.backing(
        choice,
        args.mmap_above_mib.saturating_mul(1 << 20),
        &args.out,
    );
    // Check against the disk the folder will be on before creating it, so a
    // refused run leaves nothing behind.
    let disk = existing_ancestor(&args.out);
    plan.check_fits(&backing, disk)?;
    check_disk_for_checkpoints(&plan, &backing, disk)?;
    std::fs::create_dir_all(&args.out).map_err(|e| Error::io(&args.out, e))?;
    let _lock = DirLock::exclusive(&args.out)?;
    // The base surface goes into the folder too, so it resumes on its own.
    voxpack::fixed::store_base(&mut scene, &args.out)?;
    let scene_copy = args.out.join(checkpoint::SCENE_FILE);
    let text = toml::to_string_pretty(&scene).context("serialising the scene")?;
    let scene_tmp = args.out.join(format!("{}.tmp", checkpoint::SCENE_FILE));
    checkpoint::write_synced(&scene_tmp, text.as_bytes())?;
    checkpoint::rename(&scene_tmp, &scene_copy)?;
    let scene_file = FileSum {
        file: checkpoint::SCENE_FILE.into(),
        bytes: text.len() as u64,
        crc32: checkpoint::crc32(text.as_bytes()),
    };

    let shape_files = checkpoint::shape_sums(&scene)?;
    let grid = Grid::new(plan.dims, &backing)?;
    let schedule = Schedule::new(scene.checkpoint.every_steps, scene.checkpoint.every_seconds);
    let mut engine = Engine::new(scene, grid)?;
    engine.set_threads(threads)?;
    engine.set_slab_limit(args.slabs);
    engine.set_cache_budget(args.sprite_cache_mib.saturating_mul(1 << 20))?;
    let meta = RunMeta {
        settle_rule: true,
        slab_limit: args.slabs,
        scene_file,
        shape_files,
        wall_seconds: 0.0,
        checkpoints: 0,
    };
    let mut session = Session::new(
        args.out.clone(),
        engine,
        meta,
        schedule,
        threads,
        args.quiet,
        None,
    );
    // The folder is a checkpoint from the start: a run killed at any later
    // instant can be resumed.
    session.checkpoint()?;
    drive(session, &interrupt)
}

/// The scene's checkpoint intervals with the flags' overrides, checked.
pub fn checkpoint_spec(
    scene: &CheckpointSpec,
    flags: &CheckpointArgs,
) -> voxpack::Result<CheckpointSpec> {
    let spec = CheckpointSpec {
        every_steps: flags.checkpoint_steps.unwrap_or(scene.every_steps),
        every_seconds: flags.checkpoint_seconds.unwrap_or(scene.every_seconds),
    };
    let key = if flags.checkpoint_seconds.is_some() {
        "--checkpoint-seconds"
    } else {
        "checkpoint.every_seconds"
    };
    spec.validate(key)?;
    Ok(spec)
}

/// `--threads`, or all cores; 0 is an error.
pub fn threads_arg(threads: Option<usize>) -> voxpack::Result<usize> {
    let threads = threads.unwrap_or_else(default_threads);
    if threads == 0 {
        return Err(Error::option("--threads", "0; at least 1"));
    }
    let cores = default_threads();
    if threads > cores {
        // The sweep's threads wait by spinning: more of them than cores
        // take turns on the cores instead of working side by side.
        eprintln!(
            "note: --threads {threads} is more than the {cores} core(s) here;              the sweep will be slower than with {cores}"
        );
    }
    Ok(threads)
}

/// A box kept in memory is written to the folder at each checkpoint, as a
/// temporary file beside the last one: the disk must hold two of it.
fn check_disk_for_checkpoints(plan: &Plan, backing: &Backing, dir: &Path) -> voxpack::Result<()> {
    if *backing != Backing::Memory {
        return Ok(());
    }
    let table = checkpoint::table::HEADER_BYTES as u64
        + plan.particles * checkpoint::table::RECORD_BYTES as u64;
    let need = 2 * plan.dims.bytes() + 2 * table;
    let free = fs4::available_space(dir).map_err(|e| Error::io(dir, e))?;
    if need > free {
        return Err(Error::TooLarge {
            bytes: plan.dims.bytes(),
            message: format!(
                "the checkpoints of a box in memory need {} on the disk of {} (two copies of the box while one \
                 replaces the other), and only {} is free; use --backing mmap or another --out",
                human_bytes(need),
                dir.display(),
                human_bytes(free)
            ),
        });
    }
    Ok(())
}

/// Counts Ctrl-C (SIGINT), SIGTERM and SIGHUP. The first asks the session
/// to finish its step, write a checkpoint and stop; the second stops at
/// once (the last complete checkpoint still counts).
pub struct Interrupt {
    count: Arc<AtomicUsize>,
}

impl Interrupt {
    /// Installs the handler (once per process).
    pub fn install() -> anyhow::Result<Interrupt> {
        let count = Arc::new(AtomicUsize::new(0));
        let c = Arc::clone(&count);
        ctrlc::set_handler(move || {
            if c.fetch_add(1, Ordering::SeqCst) == 0 {
                eprintln!("\ninterrupted: finishing the step and writing a checkpoint (interrupt again to stop at once)");
            } else {
                eprintln!("\ninterrupted again: stopping now; the last complete checkpoint is kept");
                std::process::exit(EXIT_INTERRUPTED);
            }
        })
        .context("installing the Ctrl-C handler")?;
        Ok(Interrupt { count })
    }

    fn requested(&self) -> bool {
        self.count.load(Ordering::SeqCst) > 0
    }
}

/// A run being stepped in this process: the engine, its folder and what its
/// checkpoints need.
pub struct Session {
    dir: PathBuf,
    engine: Engine,
    meta: RunMeta,
    schedule: Schedule,
    threads: usize,
    quiet: bool,
    /// Step of the last checkpoint written or read.
    saved_step: Option<u64>,
    /// Seconds each checkpoint of this session took.
    costs: Vec<f64>,
    start: Instant,
    /// Wall-clock seconds of earlier sessions.
    wall_before: f64,
}

impl Session {
    /// A session of `engine` in `dir`; `saved_step` is the step of the
    /// checkpoint it was resumed from.
    pub fn new(
        dir: PathBuf,
        engine: Engine,
        meta: RunMeta,
        schedule: Schedule,
        threads: usize,
        quiet: bool,
        saved_step: Option<u64>,
    ) -> Session {
        let wall_before = meta.wall_seconds;
        Session {
            dir,
            engine,
            meta,
            schedule,
            threads,
            quiet,
            saved_step,
            costs: Vec::new(),
            start: Instant::now(),
            wall_before,
        }
    }

    fn wall(&self) -> f64 {
        self.wall_before + self.start.elapsed().as_secs_f64()
    }

    /// Writes a checkpoint now.
    pub fn checkpoint(&mut self) -> anyhow::Result<()> {
        self.meta.wall_seconds = self.wall();
        let step = self.engine.step();
        match checkpoint::save(&self.dir, &self.engine, &self.meta) {
            Ok(saved) => {
                self.meta.checkpoints = saved.state.checkpoints;
                self.costs.push(saved.seconds);
                self.saved_step = Some(step);
                self.schedule.written();
                Ok(())
            }
            Err(e) => {
                let last = match self.saved_step {
                    Some(s) => format!(
                        "the last complete checkpoint (step {s}) is intact: fix the cause and go on with `voxpack resume {}`",
                        shell_word(&self.dir)
                    ),
                    None => "no checkpoint was complete yet".to_string(),
                };
                Err(anyhow::Error::new(e)
                    .context(format!("checkpoint at step {step} failed; {last}")))
            }
        }
    }

    /// Mean and largest seconds per checkpoint, in words.
    fn cost_line(&self) -> String {
        if self.costs.is_empty() {
            return "no checkpoint written this session".into();
        }
        let mean = self.costs.iter().sum::<f64>() / self.costs.len() as f64;
        let max = self.costs.iter().cloned().fold(0.0, f64::max);
        format!(
            "{} checkpoint(s) this session, {:.3} s each on average (max {:.3} s; box {}, {} backing)",
            self.costs.len(),
            mean,
            max,
            human_bytes(self.engine.grid().dims().bytes()),
            self.backing_name()
        )
    }

    fn backing_name(&self) -> &'static str {
        if self.engine.grid().is_mapped() {
            "mmap"
        } else {
            "memory"
        }
    }
}

/// Steps `session` to its stop rule, writing checkpoints when due and on
/// Ctrl-C, then the final checkpoint and the results.
pub fn drive(mut s: Session, interrupt: &Interrupt) -> anyhow::Result<()> {
    let total = s.engine.scene().total_particles();
    let bar = progress_bar(s.quiet, total);
    let (mut last_draw, mut draw_every) = (Instant::now(), Duration::from_millis(200));
    let dims = s.engine.grid().dims();
    let footprint = dims.nx as f64 * dims.ny as f64;
    while s.engine.stop_reason().is_none() {
        s.engine.step_once();
        let step = s.engine.step();
        if interrupt.requested() {
            bar.finish_and_clear();
            s.checkpoint()?;
            eprintln!(
                "stopped at step {step}: checkpoint written in {:.3} s; go on with:\n  voxpack resume {}",
                s.costs.last().copied().unwrap_or(0.0),
                shell_word(&s.dir)
            );
            eprintln!("{}", s.cost_line());
            std::process::exit(EXIT_INTERRUPTED);
        }
        if s.schedule.due(step) {
            s.checkpoint()?;
        }
        // The bar's figures read the whole table: skipped when no one sees
        // them, and drawn at most once per 50 times what they cost, so that
        // a million particles do not hold up the step.
        if !bar.is_hidden() && last_draw.elapsed() >= draw_every {
            let t = Instant::now();
            let e = &s.engine;
            let inserted = e.particles().len() as u64;
            let solid: u64 = e.particles().iter().map(|p| e.sprite(p).voxels).sum();
            // A uniform bed of height H has its mean centroid at H / 2.
            let phi = solid as f64 / (footprint * 2.0 * e.mean_height()).max(1.0);
            bar.set_position(inserted);
            let saved = s.saved_step.map_or("-".to_string(), |k| k.to_string());
            bar.set_message(format!("step {step}  phi~{phi:.3}  checkpoint@{saved}"));
            draw_every = (t.elapsed() * 50).max(Duration::from_millis(200));
            last_draw = Instant::now();
        }
    }
    bar.finish_and_clear();
    let stop = s
        .engine
        .stop_reason()
        .expect("the loop ends when the run stops");
    if s.saved_step != Some(s.engine.step()) {
        s.checkpoint()?;
    }
    let wall = s.wall();
    let info = RunInfo {
        wall_seconds: wall,
        stop,
        backing: s.backing_name().to_string(),
        threads: s.threads,
    };
    write_results(&s.dir, &s.engine, &info)?;
    let moves = s.engine.moves();
    say!(
        "packed {} of {} particles in {} steps ({}) in {:.1} s on {} thread(s), {:.0} trial moves/s ({:.2} % serialised), box {} ({}); results in {}",
        s.engine.particles().len(),
        total,
        s.engine.step(),
        stop,
        wall,
        s.threads,
        moves.trials as f64 / wall.max(1e-9),
        100.0 * moves.serial as f64 / moves.trials.max(1) as f64,
        human_bytes(dims.bytes()),
        s.backing_name(),
        s.dir.display()
    );
    say!("{}", s.cost_line());
    for line in voxpack::output::sizes::report_lines(&s.engine) {
        say!("{line}");
    }
    Ok(())
}

/// Whether the folder already holds the results of its finished run.
pub fn has_results(dir: &Path) -> bool {
    dir.join(SUMMARY_JSON).is_file()
}

/// `path` as one shell word (quoted when it needs to be), for a command to
/// copy.
pub fn shell_word(path: &Path) -> String {
    let s = path.display().to_string();
    let plain = !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "/._-+,:@%=".contains(c));
    if plain {
        s
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

/// All cores the system reports.
pub fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// The nearest folder at or above `path` that exists.
fn existing_ancestor(path: &Path) -> &Path {
    path.ancestors()
        .find(|p| p.is_dir())
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

/// Refuses a folder that already holds the files of a run.
fn refuse_used_folder(out: &Path) -> voxpack::Result<()> {
    if out.exists() && !out.is_dir() {
        return Err(Error::Output {
            path: out.to_path_buf(),
            message: "exists and is not a folder".into(),
        });
    }
    for name in RUN_MARKERS {
        if out.join(name).exists() {
            return Err(Error::Output {
                path: out.to_path_buf(),
                message: format!(
                    "already holds a run ({name}); choose another --out or remove it (to go on with it: voxpack resume {})",
                    shell_word(out)
                ),
            });
        }
    }
    Ok(())
}

fn progress_bar(quiet: bool, total: u64) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(total);
    let style = ProgressStyle::with_template(
        "{elapsed_precise} [{bar:30}] {pos}/{len} particles in  {msg}",
    )
    .expect("the template is valid")
    .progress_chars("=> ");
    bar.set_style(style);
    bar
}
