//! `voxpack run SCENE --out DIR`: pack a scene with a progress bar and write
//! the results.

use super::{BackingArg, RunArgs};
use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::Path;
use std::time::{Duration, Instant};
use voxpack::output::{RunInfo, write_results};
use voxpack::plan::{BOX_FILE, BackingChoice, Plan, human_bytes};
use voxpack::{Engine, Error, Grid, Scene};

/// Files whose presence marks a folder as holding a run.
const RUN_FILES: [&str; 5] = ["summary.json", "particles.csv", "profile.csv", "scene.toml", BOX_FILE];

pub fn run(args: RunArgs) -> anyhow::Result<()> {
    let mut scene = Scene::load(&args.scene)?;
    if let Some(seed) = args.seed {
        scene.seed = seed;
    }
    if let Some(max) = args.max_steps {
        scene.stop.max_steps = max;
        scene.validate()?;
    }
    let threads = args.threads.unwrap_or_else(default_threads);
    if threads == 0 {
        return Err(Error::value("--threads", "0; at least 1").into());
    }
    if args.slabs == Some(0) {
        return Err(Error::value("--slabs", "0; at least 1").into());
    }
    let plan = Plan::new(&scene)?;
    refuse_used_folder(&args.out)?;
    let choice = match args.backing {
        BackingArg::Auto => BackingChoice::Auto,
        BackingArg::Memory => BackingChoice::Memory,
        BackingArg::Mmap => BackingChoice::Mmap,
    };
    let backing = plan.backing(choice, args.mmap_above_mib.saturating_mul(1 << 20), &args.out);
    // Check against the disk the folder will be on before creating it, so a
    // refused run leaves nothing behind.
    plan.check_fits(&backing, existing_ancestor(&args.out))?;
    std::fs::create_dir_all(&args.out).map_err(|e| Error::io(&args.out, e))?;
    let scene_copy = args.out.join("scene.toml");
    let text = toml::to_string_pretty(&scene).context("serialising the scene")?;
    std::fs::write(&scene_copy, text).map_err(|e| Error::io(&scene_copy, e))?;

    let grid = Grid::new(plan.dims, &backing)?;
    let backing_name = if grid.is_mapped() { "mmap" } else { "memory" };
    let mut engine = Engine::new(scene, grid)?;
    engine.set_threads(threads)?;
    engine.set_slab_limit(args.slabs);
    let bar = progress_bar(args.quiet, plan.particles);
    let start = Instant::now();
    let mut last_draw = Instant::now();
    let footprint = plan.dims.nx as f64 * plan.dims.ny as f64;
    let stop = engine.run(|e| {
        if last_draw.elapsed() < Duration::from_millis(200) {
            return;
        }
        last_draw = Instant::now();
        let inserted = e.particles().len() as u64;
        let solid: u64 = e.particles().iter().map(|p| e.sprites()[p.species as usize].voxels).sum();
        // A uniform bed of height H has its mean centroid at H / 2.
        let phi = solid as f64 / (footprint * 2.0 * e.mean_height()).max(1.0);
        bar.set_position(inserted);
        bar.set_message(format!("step {}  phi~{:.3}", e.step(), phi));
    });
    let wall = start.elapsed().as_secs_f64();
    bar.finish_and_clear();
    let info = RunInfo {
        wall_seconds: wall,
        stop,
        backing: backing_name.to_string(),
        threads,
    };
    write_results(&args.out, &engine, &info)?;
    engine.grid().save(&args.out.join(BOX_FILE))?;
    let moves = engine.moves();
    println!(
        "packed {} of {} particles in {} steps ({}) in {:.1} s on {} thread(s), {:.0} trial moves/s ({:.2} % serialised), box {} ({}); results in {}",
        engine.particles().len(),
        plan.particles,
        engine.step(),
        stop,
        wall,
        threads,
        moves.trials as f64 / wall.max(1e-9),
        100.0 * moves.serial as f64 / moves.trials.max(1) as f64,
        human_bytes(plan.dims.bytes()),
        backing_name,
        args.out.display()
    );
    Ok(())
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
    for name in RUN_FILES {
        if out.join(name).exists() {
            return Err(Error::Output {
                path: out.to_path_buf(),
                message: format!("already holds a run ({name}); choose another --out or remove it"),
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
    let style = ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} particles in  {msg}")
        .expect("the template is valid")
        .progress_chars("=> ");
    bar.set_style(style);
    bar
}
