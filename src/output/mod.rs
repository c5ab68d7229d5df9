//! Writing a run's results into a folder: the particle table, the
//! solid-fraction profiles, the per-particle measures, the coordination
//! numbers, the height map and the orientation histogram as CSV, a JSON
//! summary written last, figures of slices and of the height map
//! ([`picture`]), and charts of the profile, the coordination numbers
//! and the orientation histogram ([`chart`]), each as PNG, SVG or both
//! ([`chart::Formats`]). Every measure comes from
//! [`crate::stats::measure`], the same for `voxpack run` and
//! `voxpack stats`.
//!
//! Every file is written as `NAME.tmp` beside its final place and renamed
//! into place only once complete and synced, so an interrupted write never
//! leaves a half file under the real name.

pub mod chart;
mod csv;
pub mod heightmap;
pub mod orientation;
pub mod picture;
pub mod projection;
pub mod sizes;
mod summary;

use crate::engine::{Engine, StopReason};
use crate::error::{Error, Result};
use crate::fsio::atomic;
use crate::stats::{self, Measures, Packing, ZIndex};
use chart::{Drawing, Formats};
use picture::{ColourBy, Plane};
use rayon::prelude::*;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

pub use csv::{ParticleRow, particle_rows};
pub use summary::Summary;

/// What the caller knows about the run besides the engine's state.
#[derive(Debug, Clone)]
pub struct RunInfo {
    /// Wall-clock time of the run, in seconds.
    pub wall_seconds: f64,
    /// Why the run ended.
    pub stop: StopReason,
    /// Where the box lived, in words (e.g. "memory" or a file path).
    pub backing: String,
    /// Threads the run used.
    pub threads: usize,
    /// The builds that wrote the run's checkpoints, oldest first.
    pub builds: Vec<crate::provenance::Build>,
}

/// What the summary says of a run, finished or not: [`RunInfo`] where the
/// run may still be going (`voxpack stats` of a checkpoint) and its thread
/// count may not be known.
#[derive(Debug, Clone)]
pub struct RunFacts {
    pub wall_seconds: f64,
    /// Why the run ended; `None` while it goes on.
    pub stop: Option<StopReason>,
    pub backing: String,
    pub threads: Option<usize>,
    /// The builds that wrote the run's checkpoints, oldest first (empty
    /// for a folder of a build that did not record them).
    pub builds: Vec<crate::provenance::Build>,
}

impl From<&RunInfo> for RunFacts {
    fn from(i: &RunInfo) -> RunFacts {
        RunFacts {
            wall_seconds: i.wall_seconds,
            stop: Some(i.stop),
            backing: i.backing.clone(),
            threads: Some(i.threads),
            builds: i.builds.clone(),
        }
    }
}

/// The files a call of [`write_results`] wrote, in the order written, and
/// the packing fractions of its summary (for the caller's last line).
#[derive(Debug, Clone, Default)]
pub struct Written {
    pub files: Vec<PathBuf>,
    pub fractions: Fractions,
}

/// The packing fractions a run reports at its end (see
/// [`crate::stats::BedStats`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct Fractions {
    /// Solid over the voxels of the box (not fixed).
    pub box_fraction: f64,
    /// Solid fraction of the layers below the mean surface.
    pub bed_fraction: f64,
    /// Solid fraction of the bulk region; `None` when the margin leaves no
    /// region.
    pub bulk_fraction: Option<f64>,
}

impl Fractions {
    pub fn of(m: &Measures) -> Fractions {
        Fractions {
            box_fraction: m.bed.box_fraction,
            bed_fraction: m.bed.bed_fraction,
            bulk_fraction: m.bed.bulk.as_ref().map(|b| b.fraction),
        }
    }
}

/// File names of the results.
pub use crate::run::layout::{
    COORDINATION_CSV, COORDINATION_PNG, HEIGHTMAP_CSV, HEIGHTMAP_NPY, HEIGHTMAP_PNG,
    ORIENTATION_CSV, ORIENTATION_PNG, PARTICLE_STATS_CSV, PARTICLES_CSV, PROFILE_CSV, PROFILE_PNG,
    PROFILE_SPECIES_CSV, SLICE_PNG, SLICE_SPECIES_PNG, SLICE_XY_PNG, SLICE_XY_SPECIES_PNG,
    SUMMARY_JSON,
};

/// Writes every result of `engine`'s finished run into `dir` (created if
/// missing), measured with the scene's bulk margin.
pub fn write_results(
    dir: &Path,
    engine: &Engine,
    info: &RunInfo,
    formats: Formats,
) -> Result<Written> {
    let m = stats::measure(
        &Packing::of_engine(engine),
        &stats::Options::for_engine(engine),
    )?;
    write_measured(dir, engine, &RunFacts::from(info), &m, formats)
}

/// What a writer of results calls for each file: its name and the body
/// that writes it ([`write_atomic`] in [`write_measured`]).
pub(crate) type Put<'a> =
    dyn FnMut(&str, &mut dyn FnMut(&mut BufWriter<File>) -> std::io::Result<()>) -> Result<()> + 'a;

/// The SVG beside the picture `png_name` (`profile.png` -> `profile.svg`).
pub fn svg_name(png_name: &str) -> String {
    let stem = png_name.strip_suffix(".png").unwrap_or(png_name);
    format!("{stem}.svg")
}

/// Writes the picture `d` through `put` as `png_name` and/or its SVG
/// ([`svg_name`]), as `formats` says.
pub(crate) fn put_picture(
    put: &mut Put<'_>,
    formats: Formats,
    png_name: &str,
    d: &dyn Drawing,
) -> Result<()> {
    if formats.png() {
        put(png_name, &mut |w| chart::surface::write_png(d, w))?;
    }
    if formats.svg() {
        put(&svg_name(png_name), &mut |w| chart::svg::write_svg(d, w))?;
    }
    Ok(())
}

/// Each picture of `pictures` (name of its PNG, drawing) in `formats`, as
/// the files (name, bytes) to write in this order (each PNG before its
/// SVG), drawn on every core.
fn draw_all(
    pictures: &[(&str, Box<dyn Drawing + Sync + '_>)],
    formats: Formats,
) -> Result<Vec<(String, Vec<u8>)>> {
    let jobs: Vec<(usize, bool)> = (0..pictures.len())
        .flat_map(|i| {
            [(i, true), (i, false)]
                .into_iter()
                .filter(|&(_, png)| if png { formats.png() } else { formats.svg() })
        })
        .collect();
    jobs.par_iter()
        .map(|&(i, png)| {
            let (name, d) = &pictures[i];
            let mut bytes = Vec::new();
            let file = if png {
                chart::surface::write_png(d.as_ref(), &mut bytes)
                    .map_err(|e| Error::io(Path::new(name), e))?;
                name.to_string()
            } else {
                chart::svg::write_svg(d.as_ref(), &mut bytes)
                    .map_err(|e| Error::io(Path::new(name), e))?;
                svg_name(name)
            };
            Ok((file, bytes))
        })
        .collect()
}

/// The layer of the horizontal slice: the middle of the bulk region, or of
/// the bed below the mean surface without one.
pub fn slice_layer(m: &Measures, nz: u32) -> u32 {
    let z = match &m.bed.bulk {
        Some(b) => (b.z[0] + b.z[1]) / 2,
        None => (m.surface.mean / 2.0).floor().max(0.0) as u32,
    };
    z.min(nz.saturating_sub(1))
}

/// Writes the results of `engine`'s run, measured as `m`, into `dir`
/// (created if missing), the pictures in `formats`; `summary.json` comes
/// last, so that its presence means the others are complete.
pub fn write_measured(
    dir: &Path,
    engine: &Engine,
    info: &RunFacts,
    m: &Measures,
    formats: Formats,
) -> Result<Written> {
    write_measured_with(
        dir,
        engine,
        info,
        m,
        formats,
        heightmap::HeightMapFile::Auto,
    )
}

/// [`write_measured`] with the height map's data file chosen by
/// `heightmap` (see [`heightmap`]).
pub fn write_measured_with(
    dir: &Path,
    engine: &Engine,
    info: &RunFacts,
    m: &Measures,
    formats: Formats,
    heightmap: heightmap::HeightMapFile,
) -> Result<Written> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let packing = Packing::of_engine(engine);
    let d = packing.dims();
    let names: Vec<String> = engine
        .setup()
        .classes()
        .iter()
        .map(|c| c.name.clone())
        .collect();
    // Size classes drawn together as their scene species, when there are any.
    let grouped = sizes::by_scene_species(engine, m);
    let (gm, gnames, groups) = match &grouped {
        Some((gm, gnames, groups)) => (gm, gnames, Some(groups.as_slice())),
        None => (m, &names, None),
    };
    // The pictures' length unit: the scene's `[box] unit`, else voxels.
    let units = engine.setup().units();
    let unit = if units.is_voxels() {
        chart::LengthUnit::default()
    } else {
        chart::LengthUnit {
            name: units.unit.clone(),
            per_voxel: units.voxel_size,
        }
    };
    let mut written = Written::default();
    // With units given, every CSV table starts with a line saying what a
    // voxel is (see Units::csv_line).
    let units_line = engine.setup().units().csv_line();
    let mut put = |name: &str,
                   body: &mut dyn FnMut(&mut BufWriter<File>) -> std::io::Result<()>|
     -> Result<()> {
        let line = units_line.as_deref().filter(|_| name.ends_with(".csv"));
        let mut with_line = |w: &mut BufWriter<File>| {
            if let Some(line) = line {
                w.write_all(line.as_bytes())?;
            }
            body(w)
        };
        written.files.push(write_atomic(dir, name, &mut with_line)?);
        Ok(())
    };
    // The pictures are drawn on every core into memory while the tables
    // are written, then written in their order.
    let index = ZIndex::new(&packing);
    let planes = [
        (Plane::Xz { y: d.ny / 2 }, SLICE_PNG, SLICE_SPECIES_PNG),
        (
            Plane::Xy {
                z: slice_layer(m, d.nz),
            },
            SLICE_XY_PNG,
            SLICE_XY_SPECIES_PNG,
        ),
    ];
    let sampled: Vec<picture::Sampled> = planes
        .par_iter()
        .map(|&(plane, _, _)| {
            let (w, h) = match plane {
                Plane::Xz { .. } => (d.nx, d.nz),
                Plane::Xy { .. } => (d.nx, d.ny),
            };
            picture::sample(&packing, &index, plane, picture::fit(w, h).1)
        })
        .collect();
    drop(index);
    let open = |x, y| packing.fixed.is_none_or(|f| f.open(x, y));
    let mut pictures: Vec<(&str, Box<dyn Drawing + Sync + '_>)> = Vec::new();
    for ((_, by_id, by_species), sampled) in planes.iter().zip(&sampled) {
        for (name, by) in [(*by_id, ColourBy::Id), (*by_species, ColourBy::Species)] {
            let figure =
                picture::slice_figure_grouped(&packing, sampled, by, gnames, groups, &unit);
            pictures.push((name, Box::new(figure)));
        }
    }
    let figure = picture::height_figure_over(d, &m.heights, &m.surface, &open, &unit);
    pictures.push((HEIGHTMAP_PNG, Box::new(figure)));
    let chart = picture::profile_chart(gm, gnames, d, &unit);
    pictures.push((PROFILE_PNG, Box::new(chart)));
    // No chart without data: none of the coordination numbers of an empty
    // box, none of the orientation where no particle has a shape axis.
    if m.contacts.particles > 0 {
        let (_, bulk) = stats::contacts::coordination_counts(&packing, m);
        let chart = picture::coordination_chart(m, &bulk);
        pictures.push((COORDINATION_PNG, Box::new(chart)));
    }
    let tables = |put: &mut Put<'_>| -> Result<()> {
        put(PARTICLES_CSV, &mut |w| csv::write_particles(w, engine))?;
        put(PROFILE_CSV, &mut |w| csv::write_profile(w, &m.profile))?;
        put(PROFILE_SPECIES_CSV, &mut |w| {
            csv::write_species_profile(w, gm, gnames, d.nx as u64 * d.ny as u64)
        })?;
        put(PARTICLE_STATS_CSV, &mut |w| {
            csv::write_particle_stats(w, &packing, m)
        })?;
        put(COORDINATION_CSV, &mut |w| {
            csv::write_coordination(w, &packing, m, &names)
        })?;
        match heightmap::choose(heightmap, d.nx, d.ny) {
            heightmap::Chosen::Csv => put(HEIGHTMAP_CSV, &mut |w| {
                csv::write_height_map(w, &m.heights, d.nx)
            }),
            heightmap::Chosen::Npy => put(HEIGHTMAP_NPY, &mut |w| {
                heightmap::write_npy(w, &m.heights, d.nx, d.ny, d.nz)
            }),
            heightmap::Chosen::Nothing { .. } => Ok(()),
        }
    };
    let (written_tables, drawn) = std::thread::scope(|scope| {
        let drawing = scope.spawn(|| draw_all(&pictures, formats));
        (tables(&mut put), drawing.join())
    });
    written_tables?;
    let drawn =
        drawn.map_err(|_| Error::io(dir, std::io::Error::other("drawing the pictures failed")))?;
    for (file, bytes) in drawn? {
        put(&file, &mut |w| w.write_all(&bytes))?;
    }
    sizes::write(engine, &mut put, formats)?;
    let summary = Summary::new(engine, info, m);
    put(ORIENTATION_CSV, &mut |w| {
        orientation::write_csv(w, &summary.orientation)
    })?;
    if let Some(chart) = orientation::chart(&summary.orientation) {
        put_picture(&mut put, formats, ORIENTATION_PNG, &chart)?;
    }
    put(SUMMARY_JSON, &mut |w| {
        serde_json::to_writer_pretty(&mut *w, &summary)?;
        w.write_all(b"\n")
    })?;
    atomic::sync_dir(dir)?;
    written.fractions = Fractions::of(m);
    Ok(written)
}

/// Writes `dir/name` through `body` with [`atomic::write_atomic`].
fn write_atomic(
    dir: &Path,
    name: &str,
    body: &mut dyn FnMut(&mut BufWriter<File>) -> std::io::Result<()>,
) -> Result<PathBuf> {
    let path = dir.join(name);
    atomic::write_atomic(&path, body)?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Setup;
    use crate::stats::orientation;

    const SCENE: &str = r#"
seed = 7
[box]
nx = 40
ny = 40
nz = 40
[stop]
max_steps = 300
[[species]]
name = "latex"
shape = "sphere"
diameter = 6
count = 20
"#;

    fn run_scene(text: &str) -> (Engine, RunInfo) {
        let mut engine = Engine::in_memory(Setup::parse(text).unwrap()).unwrap();
        let stop = engine.run(|_| {});
        let info = RunInfo {
            wall_seconds: 0.5,
            stop,
            backing: "memory".into(),
            threads: 1,
            builds: Vec::new(),
        };
        (engine, info)
    }

    fn png_size(path: &Path) -> (u32, u32, png::ColorType) {
        let file = std::io::BufReader::new(File::open(path).unwrap());
        let mut reader = png::Decoder::new(file).read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        (info.width, info.height, info.color_type)
    }

    #[test]
    fn end_to_end_results_read_back() {
        let (engine, info) = run_scene(SCENE);
        let n = engine.particles().len();
        assert!(n > 0);
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("results");
        let written = write_results(&out, &engine, &info, Formats::Both).unwrap();
        // 7 pictures as PNG and SVG, 7 CSV tables and the summary; no
        // orientation chart: spheres have no shape axis.
        assert_eq!(written.files.len(), 22);
        assert!(!out.join(ORIENTATION_PNG).exists());
        assert!(!out.join(svg_name(ORIENTATION_PNG)).exists());
        for f in &written.files {
            assert!(f.is_file(), "{f:?}");
        }
        // The summary is written last: its presence means the rest is there.
        assert_eq!(written.files.last().unwrap(), &out.join(SUMMARY_JSON));

        // particles.csv: one row per particle, ids 0..n in order.
        let mut rdr = ::csv::Reader::from_path(out.join(PARTICLES_CSV)).unwrap();
        let header: Vec<String> = rdr.headers().unwrap().iter().map(String::from).collect();
        assert_eq!(
            header,
            [
                "id", "species", "name", "x", "y", "z", "cx", "cy", "cz", "qw", "qx", "qy", "qz",
                "voxels"
            ]
        );
        let rows: Vec<::csv::StringRecord> = rdr.records().map(|r| r.unwrap()).collect();
        assert_eq!(rows.len(), n);
        let mut voxel_sum = 0u64;
        for (i, r) in rows.iter().enumerate() {
            assert_eq!(r[0].parse::<usize>().unwrap(), i);
            assert_eq!(&r[2], "latex");
            for c in 6..8 {
                let v: f64 = r[c].parse().unwrap();
                assert!((0.0..40.0).contains(&v), "centroid {v} not wrapped");
            }
            // Spheres do not turn: the identity quaternion.
            let q: Vec<f64> = (9..13).map(|c| r[c].parse().unwrap()).collect();
            assert_eq!(q, [1.0, 0.0, 0.0, 0.0]);
            voxel_sum += r[13].parse::<u64>().unwrap();
        }

        // summary.json parses and agrees with the table and the box.
        let text = std::fs::read_to_string(out.join(SUMMARY_JSON)).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(v["bed"]["solid_voxels"].as_u64().unwrap(), voxel_sum);
        assert_eq!(voxel_sum, engine.grid().count_solid());
        assert_eq!(v["seed"], 7);
        assert_eq!(v["box"]["nx"], 40);
        assert_eq!(v["box"]["x"], "periodic");
        assert_eq!(v["steps"].as_u64().unwrap(), engine.step());
        assert_eq!(v["particles"]["inserted"].as_u64().unwrap(), n as u64);
        assert_eq!(v["particles"]["total"], 20);
        assert_eq!(v["species"][0]["name"], "latex");
        assert_eq!(
            v["moves"]["trials"].as_u64().unwrap(),
            engine.moves().trials
        );
        assert_eq!(v["stop"]["reason"], info.stop.to_string());
        assert!(
            ["settled", "max_steps", "box_full"].contains(&v["stop"]["kind"].as_str().unwrap())
        );
        assert_eq!(v["bed"]["bulk_margin"], 12);
        // Orientation: a sphere has no shape axis, so it is left out.
        let o = &v["orientation"];
        assert_eq!(o["all"]["particles"].as_u64().unwrap(), 0);
        assert_eq!(o["species"][0]["name"], "latex");
        assert_eq!(o["species"][0]["turns"], false);
        assert!(o["species"][0]["axis"].is_null());
        assert!(o["all"]["order_parameter_p2"].is_null());

        // profile.csv: one row per layer.
        let mut rdr = ::csv::Reader::from_path(out.join(PROFILE_CSV)).unwrap();
        assert_eq!(rdr.headers().unwrap(), vec!["z", "solid_fraction"]);
        assert_eq!(rdr.records().count(), 40);

        // The measures of the stats module: per particle, per coordination
        // number, per layer and per column.
        assert!(v["contacts"]["mean"].as_f64().unwrap() > 0.0);
        assert_eq!(v["contacts"]["particles"].as_u64().unwrap(), n as u64);
        let settled = v["particles"]["settled"].as_u64().unwrap();
        let moving = v["particles"]["still_moving"].as_u64().unwrap();
        assert_eq!(settled + moving, n as u64);
        assert_eq!(v["species"][0]["solid_voxels"].as_u64().unwrap(), voxel_sum);
        let rdr = ::csv::Reader::from_path(out.join(PARTICLE_STATS_CSV)).unwrap();
        assert_eq!(rdr.into_records().count(), n);
        let mut rdr = ::csv::Reader::from_path(out.join(COORDINATION_CSV)).unwrap();
        assert_eq!(
            rdr.headers().unwrap(),
            vec!["coordination", "latex", "total", "bulk"]
        );
        let total: u64 = rdr
            .records()
            .map(|r| r.unwrap()[2].parse::<u64>().unwrap())
            .sum();
        assert_eq!(total, n as u64);
        let heights = std::fs::read_to_string(out.join(HEIGHTMAP_CSV)).unwrap();
        assert_eq!(heights.lines().count(), 40);
        assert!(heights.lines().all(|l| l.split(',').count() == 40));

        // The pictures: 40 voxels scaled by 15 to 600 px, inside axes.
        for f in [
            SLICE_PNG,
            SLICE_SPECIES_PNG,
            SLICE_XY_PNG,
            SLICE_XY_SPECIES_PNG,
            HEIGHTMAP_PNG,
        ] {
            let (w, h, c) = png_size(&out.join(f));
            assert!(
                w >= 1200 && h >= 1200 && c == png::ColorType::Rgb,
                "{f}: {w} x {h}"
            );
        }
        for f in [PROFILE_PNG, COORDINATION_PNG] {
            assert_eq!(png_size(&out.join(f)), (1280, 800, png::ColorType::Rgb));
        }
        // Each SVG is well-formed and as large as its PNG.
        for f in [
            SLICE_PNG,
            SLICE_SPECIES_PNG,
            SLICE_XY_PNG,
            SLICE_XY_SPECIES_PNG,
            HEIGHTMAP_PNG,
            PROFILE_PNG,
            COORDINATION_PNG,
        ] {
            let text = std::fs::read_to_string(out.join(svg_name(f))).unwrap();
            let doc = roxmltree::Document::parse(&text).unwrap_or_else(|e| panic!("{f}: {e}"));
            let root = doc.root_element();
            let (w, h, _) = png_size(&out.join(f));
            assert_eq!(root.tag_name().name(), "svg");
            assert_eq!(root.attribute("width"), Some(w.to_string().as_str()), "{f}");
            assert_eq!(
                root.attribute("height"),
                Some(h.to_string().as_str()),
                "{f}"
            );
        }

        // No temporary file is left.
        for e in std::fs::read_dir(&out).unwrap() {
            let name = e.unwrap().file_name();
            assert!(!name.to_string_lossy().ends_with(".tmp"), "{name:?}");
        }
    }

    /// Platelets that turn (random entry, free turns) beside spheres that
    /// do not: the orientation outputs agree with each other and with the
    /// quaternions of the particle table.
    #[test]
    fn end_to_end_orientation_outputs_of_turning_particles() {
        let text = r#"
seed = 5
[box]
nx = 40
ny = 40
nz = 40
[stop]
max_steps = 300
[[species]]
name = "plates"
shape = "cuboid"
size = [10, 10, 2]
count = 30
[species.rotation]
step = 15
initial = "random"
[[species]]
name = "beads"
shape = "sphere"
diameter = 5
count = 10
"#;
        let (engine, info) = run_scene(text);
        let n = engine.particles().len();
        let plates = engine.particles().iter().filter(|p| p.species == 0).count();
        assert!(plates > 5 && n > plates, "{plates} plates of {n}");
        assert!(engine.catalog().rule(0).is_some());
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("results");
        write_results(&out, &engine, &info, Formats::Both).unwrap();

        // particles.csv: unit quaternions; the plates' body z axis (their
        // normal) binned from the quaternions gives the plates' histogram.
        let mut rdr = ::csv::Reader::from_path(out.join(PARTICLES_CSV)).unwrap();
        let rows: Vec<::csv::StringRecord> = rdr.records().map(|r| r.unwrap()).collect();
        assert_eq!(rows.len(), n);
        let bins = orientation::Bins::for_steps(
            (0..engine.setup().classes().len() as u16)
                .filter_map(|s| engine.catalog().rule(s).map(|r| r.lattice.step_deg)),
        );
        let mut from_table = vec![0u64; bins.len()];
        let mut turned = 0;
        for r in &rows {
            let [w, x, y, z]: [f64; 4] = std::array::from_fn(|k| r[9 + k].parse().unwrap());
            assert!(
                ((w * w + x * x + y * y + z * z) - 1.0).abs() < 1e-9,
                "{r:?}"
            );
            assert!(w >= 0.0);
            if &r[2] == "plates" {
                // Row z of the rotation's column z: 1 − 2(x² + y²).
                let cos = (1.0 - 2.0 * (x * x + y * y)).abs().min(1.0);
                from_table[bins.index(cos.acos().to_degrees())] += 1;
                turned += usize::from(w < 1.0 - 1e-12);
            } else {
                assert_eq!([w, x, y, z], [1.0, 0.0, 0.0, 0.0]);
            }
        }
        assert!(turned > plates / 2, "{turned} of {plates} plates turned");

        // orientation.csv: a row per bin; the species columns add up to
        // the total, and the totals to the particle count.
        let mut rdr = ::csv::Reader::from_path(out.join(ORIENTATION_CSV)).unwrap();
        assert_eq!(
            rdr.headers().unwrap(),
            vec!["angle_lo_deg", "angle_hi_deg", "plates", "beads", "total"]
        );
        let rows_of_bins: Vec<Vec<f64>> = rdr
            .records()
            .map(|r| r.unwrap().iter().map(|c| c.parse().unwrap()).collect())
            .collect();
        assert_eq!(rows_of_bins.len(), bins.len());
        let edges = bins.edges();
        let mut total = 0.0;
        for (k, b) in rows_of_bins.iter().enumerate() {
            assert_eq!((b[0], b[1]), (edges[k], edges[k + 1]));
            assert_eq!(b[2] + b[3], b[4]);
            assert_eq!(b[2], from_table[k] as f64, "bin {k}");
            total += b[4];
        }
        // Beads are spheres: no shape axis, never counted.
        assert_eq!(total, plates as f64);
        assert!(rows_of_bins.iter().all(|b| b[3] == 0.0));

        // summary.json: the orientation block.
        let text = std::fs::read_to_string(out.join(SUMMARY_JSON)).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        let o = &v["orientation"];
        // The plates turn on a 15 degree lattice: bins of 15 degrees.
        assert_eq!(o["bin_deg"], 15.0);
        assert_eq!(bins.width, 15.0);
        assert_eq!(o["bin_edges"].as_array().unwrap().len(), bins.len() + 1);
        assert_eq!(o["all"]["particles"].as_u64().unwrap(), plates as u64);
        let (sp, sb) = (&o["species"][0], &o["species"][1]);
        assert_eq!(
            (&sp["name"], &sp["turns"]),
            (&"plates".into(), &true.into())
        );
        assert_eq!(
            (&sb["name"], &sb["turns"]),
            (&"beads".into(), &false.into())
        );
        assert_eq!(sp["particles"].as_u64().unwrap(), plates as u64);
        assert_eq!(
            (&sp["axis"], &sp["axis_kind"]),
            (&"z".into(), &"normal".into())
        );
        assert!(sb["axis"].is_null() && sb["order_parameter_p2"].is_null());
        for s in [sp, &o["all"]] {
            let p2 = s["order_parameter_p2"].as_f64().unwrap();
            let mean = s["mean_angle_deg"].as_f64().unwrap();
            assert!(
                (-0.5..=1.0).contains(&p2) && (0.0..=90.0).contains(&mean),
                "{s}"
            );
            let h: u64 = s["histogram"]
                .as_array()
                .unwrap()
                .iter()
                .map(|c| c.as_u64().unwrap())
                .sum();
            assert_eq!(h, s["particles"].as_u64().unwrap());
        }

        // orientation.png decodes.
        assert_eq!(
            png_size(&out.join(ORIENTATION_PNG)),
            (1280, 800, png::ColorType::Rgb)
        );
    }

    #[test]
    fn failed_write_names_the_file_and_leaves_no_tmp() {
        let dir = tempfile::tempdir().unwrap();
        let err = write_atomic(dir.path(), "x.csv", &mut |w| {
            w.write_all(b"half")?;
            Err(std::io::Error::other("disk gone"))
        })
        .unwrap_err();
        match err {
            Error::Io { path, .. } => assert_eq!(path, dir.path().join("x.csv")),
            other => panic!("{other}"),
        }
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn output_folder_that_is_a_file_is_an_error() {
        let (engine, info) =
            run_scene(&SCENE.replace("count = 20", "count = 2").replace("300", "5"));
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("plain");
        std::fs::write(&file, b"x").unwrap();
        assert!(matches!(
            write_results(&file, &engine, &info, Formats::Both),
            Err(Error::Io { .. })
        ));
    }
}
