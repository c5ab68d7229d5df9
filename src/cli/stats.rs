//! `voxpack stats DIR`: measures a finished or checkpointed run folder
//! again (packing fractions, the bulk region, the profile, the surface,
//! contacts, settled particles, orientation), rewrites its results
//! (`summary.json`, the CSV tables, the pictures) and prints a short
//! report.

use super::common::{FiguresArg, one_line};
use anyhow::Context;
use std::path::PathBuf;
use voxpack::output;
use voxpack::output::heightmap::{self, HeightMapFile};
use voxpack::run::RunFolder;
use voxpack::stats::{self, BulkChoice, Options, Packing, RegionSpec};

#[derive(clap::Args)]
pub struct StatsArgs {
    /// The run folder (the --out of `voxpack run`), finished or stopped at
    /// a checkpoint.
    pub dir: PathBuf,
    /// Distance of the bulk region from the floor, a wall and the mean
    /// surface height, in voxels. Default: the scene's
    /// `[output] bulk_margin`, else twice the largest particle extent.
    #[arg(long, value_name = "VOXELS")]
    pub bulk_margin: Option<u32>,
    /// Bounds of the bulk region, half-open, in voxels; an axis or a bound
    /// left out follows the margin rule (e.g. `:,:,20:120` fixes z only).
    #[arg(long, value_name = "X0:X1,Y0:Y1,Z0:Z1")]
    pub bulk: Option<String>,
    /// Memory for the contact count, in MiB: the index of the particles'
    /// owners (about 32 bytes per particle), else, when that does not fit,
    /// label blocks: slabs of layers when two layers of 4-byte labels fit,
    /// else bands of rows (at least three rows of two layers). Default: 64,
    /// or those three rows when they need more (as `voxpack run` does).
    #[arg(long, value_name = "MIB")]
    pub memory_mib: Option<u64>,
    /// The height map's data file: `auto` writes heightmap.csv up to 2^24
    /// columns (nx x ny) and none above (heightmap.png is always drawn);
    /// `csv` or `npy` (heightmap.npy, 1 to 4 bytes per column) whatever the
    /// area; `none` none.
    #[arg(long, value_enum, value_name = "FILE", default_value_t = HeightMapArg::Auto)]
    pub heightmap: HeightMapArg,
    /// Measure and print the report, but write no file.
    #[arg(long)]
    pub no_write: bool,
    /// Print the measures as one JSON document on stdout (the summary that
    /// `summary.json` holds, and the files written).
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

/// `stats --heightmap`.
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum HeightMapArg {
    Auto,
    Csv,
    Npy,
    None,
}

impl From<HeightMapArg> for HeightMapFile {
    fn from(a: HeightMapArg) -> HeightMapFile {
        match a {
            HeightMapArg::Auto => HeightMapFile::Auto,
            HeightMapArg::Csv => HeightMapFile::Csv,
            HeightMapArg::Npy => HeightMapFile::Npy,
            HeightMapArg::None => HeightMapFile::Off,
        }
    }
}

/// What `stats --json` prints.
#[derive(serde::Serialize)]
struct StatsReport<'a> {
    dir: String,
    step: u64,
    finished: bool,
    /// The files written, in order; `null` under `--no-write`.
    written: Option<Vec<String>>,
    summary: &'a output::Summary,
}

pub fn stats(args: StatsArgs) -> anyhow::Result<()> {
    measure_folder(args).map_err(one_line)
}

fn measure_folder(args: StatsArgs) -> anyhow::Result<()> {
    let dir = &args.dir;
    RunFolder::expect_folder(dir)?;
    // Parse the options before anything is read.
    let given = match &args.bulk {
        Some(text) => RegionSpec::parse("--bulk", text)?,
        None => RegionSpec::default(),
    };
    let folder = RunFolder::open(dir)?;
    // --no-write changes nothing in the folder, not even a repair.
    let resumed = if args.no_write {
        folder.load_unchanged()?
    } else {
        folder.load()?
    };
    for note in &resumed.notes {
        eprintln!("note: {note}");
    }
    let engine = resumed.engine;
    let state = resumed.state;
    let mut opts = Options::for_engine(&engine);
    if let Some(m) = args.bulk_margin {
        opts.bulk.margin = m;
    }
    opts.bulk = BulkChoice {
        margin: opts.bulk.margin,
        given,
    };
    if let Some(mib) = args.memory_mib {
        opts.memory_bytes = mib.saturating_mul(1 << 20);
    }
    let packing = Packing::of_engine(&engine);
    let m = stats::measure(&packing, &opts)?;
    let dims = engine.grid().dims();
    let names: Vec<String> = engine
        .setup()
        .classes()
        .iter()
        .map(|c| c.name.clone())
        .collect();
    // The results written, with or without `--json`.
    let write = |facts: &_| {
        output::write_measured_with(
            dir,
            &engine,
            facts,
            &m,
            args.figures.into(),
            args.heightmap.into(),
        )
        .with_context(|| format!("writing the results into {}", dir.display()))
    };
    if args.json {
        let facts = folder.facts(&engine, &state);
        let written = if args.no_write {
            None
        } else {
            let w = write(&facts)?;
            Some(w.files.iter().map(|f| f.display().to_string()).collect())
        };
        return super::json::print(&StatsReport {
            dir: dir.display().to_string(),
            step: engine.step(),
            finished: engine.stop_reason().is_some(),
            written,
            summary: &output::Summary::new(&engine, &facts, &m),
        });
    }
    let status = match engine.stop_reason() {
        Some(stop) => format!("finished: {stop}"),
        None => "not finished: measured at its last checkpoint".to_string(),
    };
    say!(
        "{}: step {} ({status}), {} of {} particles in, box {} x {} x {} ({}, {})",
        dir.display(),
        engine.step(),
        engine.particles().len(),
        engine.setup().total_particles(),
        dims.nx,
        dims.ny,
        dims.nz,
        if dims.periodic_x {
            "x periodic"
        } else {
            "x walls"
        },
        if dims.periodic_y {
            "y periodic"
        } else {
            "y walls"
        },
    );
    // Size classes are reported as their scene species.
    let grouped = output::sizes::by_scene_species(&engine, &m);
    let (gm, gnames) = match &grouped {
        Some((gm, gnames, _)) => (gm, gnames),
        None => (&m, &names),
    };
    for line in stats::report::lines(gm, gnames, dims) {
        say!("{line}");
    }
    for line in output::sizes::report_lines(&engine) {
        say!("{line}");
    }
    let o = voxpack::stats::orientation::of_engine(&engine).all;
    match (o.order_parameter_p2, o.mean_angle_deg) {
        (Some(s), Some(a)) => say!(
            "orientation (shape axis to z): {} particles, order parameter S = {s:.3}, mean angle {a:.1}°",
            o.particles
        ),
        _ => say!("orientation: no particle has a shape axis (spheres and cubes are left out)"),
    }
    if args.no_write {
        say!("--no-write: nothing written");
        return Ok(());
    }
    let facts = folder.facts(&engine, &state);
    let written = write(&facts)?;
    if matches!(args.heightmap, HeightMapArg::Auto)
        && let Some(note) = heightmap::skipped_note(dims.nx, dims.ny, dims.nz)
    {
        eprintln!("note: {note}");
    }
    say!(
        "wrote {} files into {} (summary.json, CSV tables, pictures)",
        written.files.len(),
        dir.display()
    );
    Ok(())
}
