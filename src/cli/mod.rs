//! The command line: clap definitions and one short driver per
//! subcommand over the library's [`voxpack::run`]; `common` holds the
//! flag handling the drivers share and `drive` the terminal side of a
//! session (Ctrl-C, the progress bar, the closing lines).

/// `println!` for the commands' reports: a reader that closed the pipe
/// (`voxpack check scene.toml | head -1`) silences the rest of the
/// report instead of a panic. Every result is in files anyway.
macro_rules! say {
    ($($t:tt)*) => {
        $crate::cli::write_out(format_args!($($t)*), true)
    };
}

/// `print!` with the same care as [`say!`].
macro_rules! say_part {
    ($($t:tt)*) => {
        $crate::cli::write_out(format_args!($($t)*), false)
    };
}

mod bench_scaling;
mod check;
mod common;
#[cfg(feature = "mpi")]
pub mod distributed;
mod drive;
mod exit;
mod export;
mod json;
mod progress;
mod resume;
mod run;
mod shape;
mod stats;
mod verify;

use clap::{Parser, Subcommand, ValueEnum};
use common::FiguresArg;
use std::io::Write as _;
use std::path::PathBuf;

/// Writes `text` (and a newline) to standard output. Write errors are
/// dropped: the one expected is a closed pipe, after which there is no one
/// left to tell.
pub fn write_out(text: std::fmt::Arguments, newline: bool) {
    let mut out = std::io::stdout().lock();
    let _ = out
        .write_fmt(text)
        .and_then(|()| {
            if newline {
                out.write_all(b"\n")
            } else {
                Ok(())
            }
        })
        .and_then(|()| out.flush());
}

/// Packs arbitrarily shaped voxel particles in large bit-packed boxes.
#[derive(Parser)]
#[command(name = "voxpack", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand)]
pub enum Command {
    /// Packs a scene and writes the results into an output folder.
    Run(RunArgs),
    /// Validates a scene and prints what it will do (voxels, memory, shapes).
    Check(CheckArgs),
    /// Continues an interrupted run from the last checkpoint in its folder,
    /// or extends a finished one (--steps, --until).
    Resume(ResumeArgs),
    /// Checks a run folder: re-draws every particle into an empty box and
    /// compares it with box.bits bit for bit, checks that no particles
    /// overlap and that every file matches the checksums of state.json.
    Verify(VerifyArgs),
    /// Packs the same scene at several thread counts and reports wall time,
    /// speedup, efficiency, serialised moves, identical results and the
    /// Amdahl projection to more cores.
    BenchScaling(BenchScalingArgs),
    /// Measures a run folder again and rewrites its results: packing
    /// fraction and porosity, per species and in a bulk region, the profile
    /// along z, the top surface and its roughness, contacts, settled
    /// particles, orientation.
    ///
    /// DIR is the --out folder of a `voxpack run`, finished or stopped at a
    /// checkpoint (it is read as `voxpack resume` reads it; refused while a
    /// run writes it). Writes summary.json, particle_stats.csv,
    /// coordination.csv, profile.csv, profile_species.csv, heightmap.csv,
    /// particles.csv, orientation.csv and the pictures (slice_xz*.png,
    /// slice_xy*.png, heightmap.png, profile.png, coordination.png,
    /// orientation.png, each also as .svg: see --figures) into DIR, and
    /// prints a short report. The numbers
    /// are the ones `voxpack run` writes at its end; the bulk region can be
    /// chosen here (--bulk-margin, --bulk). Fractions count voxels.
    /// Contacts: two particles touch when a voxel of one shares a face with
    /// a voxel of the other. Settled: none of the particle's four downward
    /// moves is free in the box.
    Stats(stats::StatsArgs),
    /// Exports the box of a run folder, or a region of it, for ParaView,
    /// Fiji/ImageJ, 3D Slicer (raw + .nhdr + .mhd, legacy .vtk) and NumPy
    /// (.npy).
    ///
    /// Values: occupancy (u8, 1 solid), labels (u32, particle id + 1) or
    /// species (u8, species index + 1); 0 is void. x fastest, then y, then
    /// z; little-endian (legacy VTK: big-endian, as it requires). In NumPy,
    /// `np.load("DIR/occupancy.npy")` has the shape (nz, ny, nx): a[z, y, x].
    /// In ParaView, open DIR/occupancy.nhdr, .mhd or .vtk. Streamed slab by
    /// slab within --memory-mib, whatever the box's size; files appear only
    /// when complete, and existing files are not replaced without
    /// --overwrite. Legacy VTK is refused above 2^26 voxels.
    Export(export::ExportArgs),
    /// Measures one shape and draws its three projections, to check it
    /// before a long run: voxel count, equivalent-sphere diameter, bounding
    /// box, principal lengths and aspect ratios, surface area, sphericity.
    ///
    /// SPEC is a scene file (pick the species with --species), a shape
    /// file (.stl, .npy, .nhdr, .nrrd; --scale voxels per unit), or a
    /// species' keys inline, e.g.
    /// 'shape = "union", parts = [{shape = "sphere", diameter = 8, at = [0, 0, -5]}, {shape = "sphere", diameter = 8, at = [0, 0, 5]}]'.
    Shape(shape::ShapeArgs),
}

/// Where the box words live.
#[derive(Clone, Copy, ValueEnum)]
pub enum BackingArg {
    /// Memory-mapped file above --mmap-above-mib, memory below.
    Auto,
    /// A vector in memory.
    Memory,
    /// A memory-mapped file `box.bits` in the output folder.
    Mmap,
}

#[derive(clap::Args)]
pub struct RunArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// Output folder; created if missing, refused if it holds another run.
    #[arg(long, short)]
    pub out: PathBuf,
    /// Overrides the scene's seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Overrides the scene's stop.max_steps.
    #[arg(long)]
    pub max_steps: Option<u64>,
    /// Where the box words live.
    #[arg(long, value_enum, default_value_t = BackingArg::Auto)]
    pub backing: BackingArg,
    /// Under --backing auto, boxes larger than this many MiB are mapped.
    #[arg(long, default_value_t = 1024)]
    pub mmap_above_mib: u64,
    /// Worker threads for the sweep (default: as many as the jobs, slabs x
    /// strips, the bed can hold, at most all cores; one when nearly every move would
    /// be serialised; `run` says what it chose and why). The result
    /// does not depend on it. Waiting threads spin, so more threads than
    /// cores run slower.
    #[arg(long, short = 'j')]
    pub threads: Option<usize>,
    /// Most slabs per phase, and slabs only, no strips (default: slabs and
    /// strips chosen from the state; 1 = the serial reference sweep, which
    /// gives another, equally valid packing).
    #[arg(long)]
    pub slabs: Option<usize>,
    #[command(flatten)]
    pub checkpoints: CheckpointArgs,
    /// Memory budget of the cache of turned sprites, in MiB; over it the
    /// cache is emptied between steps and refills on demand.
    #[arg(long, default_value_t = 1024)]
    pub sprite_cache_mib: usize,
    #[command(flatten)]
    pub report: ReportArgs,
}

/// How `run` and `resume` report.
#[derive(clap::Args)]
pub struct ReportArgs {
    /// Print nothing but errors (and, on stderr, warnings and notes of
    /// repairs to the folder): no progress, no report. The exit code says
    /// how the run ended.
    #[arg(long, short)]
    pub quiet: bool,
    /// With stderr not a terminal (a batch job's log), one status line
    /// every S seconds instead of the bar, and one at the end.
    #[arg(long, value_name = "S", default_value_t = 60.0)]
    pub log_every: f64,
    /// Print the report as one JSON document on stdout (no progress).
    #[arg(long)]
    pub json: bool,
    /// Formats of the pictures written with the results (slices, height
    /// map, profile, coordination, orientation, sizes): `png`, `svg` or
    /// `both`. Default both: the PNG opens in any viewer and is what
    /// scripts of earlier versions read, the SVG (same layout, vector
    /// text and lines) is what a paper or a slide needs, and together
    /// they stay small beside the run's other files.
    #[arg(long, value_enum, value_name = "FORMAT", default_value_t = FiguresArg::Both)]
    pub figures: FiguresArg,
}

/// How often a run writes a checkpoint; each flag overrides the scene's
/// `[checkpoint]` key of the same name.
#[derive(clap::Args)]
pub struct CheckpointArgs {
    /// Checkpoint every N steps (0: not by steps). Overrides
    /// checkpoint.every_steps.
    #[arg(long, value_name = "N")]
    pub checkpoint_steps: Option<u64>,
    /// Checkpoint every S seconds of wall-clock time (0: not by time).
    /// Overrides checkpoint.every_seconds.
    #[arg(long, value_name = "S")]
    pub checkpoint_seconds: Option<f64>,
    /// Write the box (box.bits with its CRC-32) at every K-th checkpoint
    /// of those intervals too (0: at none). The box is always written at
    /// the run's first and last checkpoints and at an interrupt; the
    /// others hold the particle table and the state, and opening the
    /// folder re-draws the box from the table. No scene key.
    #[arg(long, value_name = "K", default_value_t = 0)]
    pub box_every: u64,
}

#[derive(clap::Args)]
pub struct ResumeArgs {
    /// The run folder (the --out of `voxpack run`).
    pub dir: PathBuf,
    /// Worker threads (default: chosen as for `run`). The result does not depend on
    /// it. Waiting threads spin, so more threads than cores run slower.
    #[arg(long, short = 'j')]
    pub threads: Option<usize>,
    /// Extends the run by N steps past its current step (the settled rule
    /// is then off; see the README).
    #[arg(long, value_name = "N", conflicts_with = "until")]
    pub steps: Option<u64>,
    /// Extends (or ends) the run at step N in all (the settled rule is then
    /// off; see the README).
    #[arg(long, value_name = "N")]
    pub until: Option<u64>,
    /// Checkpoint intervals for this session (the scene copy is left as it
    /// is).
    #[command(flatten)]
    pub checkpoints: CheckpointArgs,
    #[command(flatten)]
    pub report: ReportArgs,
}

#[derive(clap::Args)]
pub struct VerifyArgs {
    /// The run folder.
    pub dir: PathBuf,
    /// Most memory the box takes while it is compared, in MiB: blocks of
    /// its rows, two per thread (the file's and the re-drawn); the
    /// particle table and an index of 4 bytes per particle come on top.
    #[arg(long, value_name = "MIB", default_value_t = 256)]
    pub memory_mib: u64,
    /// Print the checks as one JSON document on stdout.
    #[arg(long)]
    pub json: bool,
}

#[derive(clap::Args)]
pub struct CheckArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// Print the plan as one JSON document on stdout.
    #[arg(long)]
    pub json: bool,
}

#[derive(clap::Args)]
pub struct BenchScalingArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// Thread counts to run, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    pub threads: Vec<usize>,
    /// Overrides the scene's stop.max_steps.
    #[arg(long)]
    pub max_steps: Option<u64>,
    /// Runs per thread count; the median wall time is reported.
    #[arg(long, default_value_t = 3)]
    pub repeats: usize,
    /// Most slabs per phase, and slabs only, no strips (default: slabs and
    /// strips chosen from the state).
    #[arg(long)]
    pub slabs: Option<usize>,
    /// Also time N independent one-thread packings run at once, for the
    /// speedup ceiling of the machine itself.
    #[arg(long)]
    pub ceiling: bool,
    /// Folder to write scaling.md and scaling.csv into.
    #[arg(long, short)]
    pub out: Option<PathBuf>,
}

impl Cli {
    /// Whether the command prints its report as JSON (`--json`), and so
    /// its error too.
    pub fn json(&self) -> bool {
        match &self.command {
            Command::Run(a) => a.report.json,
            Command::Resume(a) => a.report.json,
            Command::Verify(a) => a.json,
            Command::Check(a) => a.json,
            Command::Stats(a) => a.json,
            Command::Shape(a) => a.json,
            Command::BenchScaling(_) | Command::Export(_) => false,
        }
    }
}

/// Reports the error `e` that ends the command: one line on stderr, and
/// with `--json` also a JSON document on stdout.
pub fn report_error(e: &anyhow::Error, json: bool) -> i32 {
    let line = format!("{e:#}");
    eprintln!("error: {line}");
    if json {
        let _ = json::print(&json::ErrorReport {
            error: &line,
            exit_code: exit::EXIT_FAILURE,
        });
    }
    exit::EXIT_FAILURE
}

/// Runs the parsed command line.
pub fn dispatch(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Run(args) => run::run(args),
        Command::Check(args) => check::check(args),
        Command::Resume(args) => resume::resume(args),
        Command::Verify(args) => verify::verify(args),
        Command::BenchScaling(args) => bench_scaling::bench_scaling(args),
        Command::Stats(args) => stats::stats(args),
        Command::Export(args) => export::export(args),
        Command::Shape(args) => shape::shape(args),
    }
}
