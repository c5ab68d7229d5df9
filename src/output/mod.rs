//! Writing a finished run's results into a folder: the particle table and
//! the solid-fraction profile as CSV, a JSON summary, and PNG pictures of a
//! vertical slice and of the height map.
//!
//! Every file is written as `NAME.tmp` beside its final place and renamed
//! into place only once complete and synced, so an interrupted write never
//! leaves a half file under the real name.

mod csv;
mod picture;
mod summary;

use crate::engine::{Engine, StopReason};
use crate::error::{Error, Result};
use crate::stats;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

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
}

/// The files a call of [`write_results`] wrote, in the order written.
#[derive(Debug, Clone, Default)]
pub struct Written {
    pub files: Vec<PathBuf>,
}

/// File names of the results.
pub const PARTICLES_CSV: &str = "particles.csv";
pub const PROFILE_CSV: &str = "profile.csv";
pub const SUMMARY_JSON: &str = "summary.json";
pub const SLICE_PNG: &str = "slice_xz.png";
pub const HEIGHTMAP_PNG: &str = "heightmap.png";

/// Writes every result of `engine`'s run into `dir` (created if missing).
pub fn write_results(dir: &Path, engine: &Engine, info: &RunInfo) -> Result<Written> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let grid = engine.grid();
    let heights = stats::height_map(grid);
    let margin = stats::bulk_margin(engine.scene(), engine.catalog().largest_extent());
    let bed = stats::bed_stats_from(grid, &heights, margin);
    let mut written = Written::default();
    let mut put = |name: &str,
                   body: &mut dyn FnMut(&mut BufWriter<File>) -> std::io::Result<()>|
     -> Result<()> {
        written.files.push(write_atomic(dir, name, body)?);
        Ok(())
    };
    put(PARTICLES_CSV, &mut |w| csv::write_particles(w, engine))?;
    put(PROFILE_CSV, &mut |w| {
        csv::write_profile(w, &stats::profile(grid))
    })?;
    put(SUMMARY_JSON, &mut |w| {
        serde_json::to_writer_pretty(&mut *w, &Summary::new(engine, info, bed.clone()))?;
        w.write_all(b"\n")
    })?;
    put(SLICE_PNG, &mut |w| picture::write_slice_xz(w, engine))?;
    put(HEIGHTMAP_PNG, &mut |w| {
        picture::write_height_map(w, grid.dims(), &heights)
    })?;
    sync_dir(dir)?;
    Ok(written)
}

/// Writes `dir/name` through `body`: first to `name.tmp`, synced, then
/// renamed into place. On failure the temporary file is removed and the
/// error names the file.
fn write_atomic(
    dir: &Path,
    name: &str,
    body: &mut dyn FnMut(&mut BufWriter<File>) -> std::io::Result<()>,
) -> Result<PathBuf> {
    let path = dir.join(name);
    let tmp = dir.join(format!("{name}.tmp"));
    let result = (|| {
        let mut w = BufWriter::new(File::create(&tmp)?);
        body(&mut w)?;
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        drop(file);
        std::fs::rename(&tmp, &path)
    })();
    match result {
        Ok(()) => Ok(path),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(Error::io(path, e))
        }
    }
}

/// Makes the renames durable (on Unix, where a folder can be synced).
fn sync_dir(dir: &Path) -> Result<()> {
    #[cfg(unix)]
    File::open(dir)
        .and_then(|d| d.sync_all())
        .map_err(|e| Error::io(dir, e))?;
    let _ = dir;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Scene;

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
        let mut engine = Engine::in_memory(Scene::parse(text).unwrap()).unwrap();
        let stop = engine.run(|_| {});
        let info = RunInfo {
            wall_seconds: 0.5,
            stop,
            backing: "memory".into(),
            threads: 1,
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
        let written = write_results(&out, &engine, &info).unwrap();
        assert_eq!(written.files.len(), 5);
        for f in &written.files {
            assert!(f.is_file(), "{f:?}");
        }

        // particles.csv: one row per particle, ids 0..n in order.
        let mut rdr = ::csv::Reader::from_path(out.join(PARTICLES_CSV)).unwrap();
        let header: Vec<String> = rdr.headers().unwrap().iter().map(String::from).collect();
        assert_eq!(
            header,
            [
                "id", "species", "name", "x", "y", "z", "cx", "cy", "cz", "voxels"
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
            voxel_sum += r[9].parse::<u64>().unwrap();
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

        // profile.csv: one row per layer.
        let mut rdr = ::csv::Reader::from_path(out.join(PROFILE_CSV)).unwrap();
        assert_eq!(rdr.headers().unwrap(), vec!["z", "solid_fraction"]);
        assert_eq!(rdr.records().count(), 40);

        // The pictures: 40 voxels scaled by 10 to 400 px.
        assert_eq!(
            png_size(&out.join(SLICE_PNG)),
            (400, 400, png::ColorType::Rgb)
        );
        assert_eq!(
            png_size(&out.join(HEIGHTMAP_PNG)),
            (400, 400, png::ColorType::Grayscale)
        );

        // No temporary file is left.
        for e in std::fs::read_dir(&out).unwrap() {
            let name = e.unwrap().file_name();
            assert!(!name.to_string_lossy().ends_with(".tmp"), "{name:?}");
        }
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
            write_results(&file, &engine, &info),
            Err(Error::Io { .. })
        ));
    }
}
