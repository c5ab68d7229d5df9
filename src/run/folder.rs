//! A run folder with its lock held: created for a new run (after the
//! checks that a refused run leaves nothing behind) or opened for one that
//! exists (refused while another process writes it). `run`, `resume`,
//! `stats`, `export` and `verify` all reach their folder through it.

use super::layout::{RUN_MARKERS, SCENE_FILE, STATE_FILE, SUMMARY_JSON};
use crate::checkpoint::{self, FileSum, Report, Resumed, RunState};
use crate::engine::Engine;
use crate::error::{Error, Result};
use crate::fsio::atomic::write_atomic;
use crate::fsio::lock::DirLock;
use crate::grid::Backing;
use crate::output::RunFacts;
use crate::plan::Plan;
use crate::scene::Scene;
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// A run folder this process holds the lock of (exclusive to write it,
/// shared to read it); the lock goes when it is dropped.
#[derive(Debug)]
pub struct RunFolder {
    dir: PathBuf,
    lock: DirLock,
}

impl RunFolder {
    /// Refuses `dir` for a new run: something that is not a folder, or a
    /// folder that holds the files of a run ([`Error::NotAFolder`],
    /// [`Error::UsedFolder`]). A missing folder is fine.
    pub fn refuse_used(dir: &Path) -> Result<()> {
        if dir.exists() && !dir.is_dir() {
            return Err(Error::NotAFolder {
                path: dir.to_path_buf(),
                exists: true,
            });
        }
        match RUN_MARKERS.into_iter().find(|name| dir.join(name).exists()) {
            // Without a state the folder holds no checkpoint to resume:
            // saying "resume" would send the user to a dead end.
            Some(file) if !dir.join(STATE_FILE).exists() => Err(Error::NoCheckpoint {
                path: dir.to_path_buf(),
                file,
            }),
            Some(file) => Err(Error::UsedFolder {
                path: dir.to_path_buf(),
                file,
            }),
            None => Ok(()),
        }
    }

    /// Creates `dir` for a new run of `plan` whose box lives in `backing`,
    /// and takes its lock. The box and its checkpoints are checked against
    /// the disk the folder will be on before anything is created, so a
    /// refused run leaves nothing behind. The caller has called
    /// [`RunFolder::refuse_used`].
    pub fn create(dir: &Path, plan: &Plan, backing: &Backing) -> Result<RunFolder> {
        let disk = existing_ancestor(dir);
        plan.check_fits(backing, disk)?;
        check_disk_for_checkpoints(plan, backing, disk)?;
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        let lock = DirLock::exclusive(dir)?;
        Ok(RunFolder {
            dir: dir.to_path_buf(),
            lock,
        })
    }

    /// Opens the existing run folder `dir` and takes its lock (refused
    /// while another process holds it).
    pub fn open(dir: &Path) -> Result<RunFolder> {
        RunFolder::expect_folder(dir)?;
        let lock = DirLock::exclusive(dir)?;
        Ok(RunFolder {
            dir: dir.to_path_buf(),
            lock,
        })
    }

    /// Opens the existing run folder `dir` to read it: a shared lock, so
    /// readers go together but not while a run writes it.
    pub fn open_shared(dir: &Path) -> Result<RunFolder> {
        RunFolder::expect_folder(dir)?;
        let lock = DirLock::shared(dir)?;
        Ok(RunFolder {
            dir: dir.to_path_buf(),
            lock,
        })
    }

    /// Refuses `dir` as an existing run folder when it is not a folder
    /// ([`Error::NotAFolder`]); [`RunFolder::open`] checks this first, and
    /// a caller may check it before its other arguments.
    pub fn expect_folder(dir: &Path) -> Result<()> {
        if dir.is_dir() {
            return Ok(());
        }
        Err(Error::NotAFolder {
            path: dir.to_path_buf(),
            exists: false,
        })
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.dir
    }

    /// The lock held on the folder (a memory map of its box needs it).
    pub fn lock(&self) -> &DirLock {
        &self.lock
    }

    /// Writes the scene copy [`SCENE_FILE`] (whole, then renamed into
    /// place) and returns its size and checksum.
    pub fn write_scene(&self, scene: &Scene) -> Result<FileSum> {
        let text = toml::to_string_pretty(scene).map_err(|e| Error::Output {
            path: self.dir.clone(),
            message: format!("serialising the scene: {e}"),
        })?;
        write_atomic(&self.dir.join(SCENE_FILE), |w| w.write_all(text.as_bytes()))?;
        Ok(FileSum {
            file: SCENE_FILE.into(),
            bytes: text.len() as u64,
            crc32: checkpoint::crc32(text.as_bytes()),
        })
    }

    /// The run at its last complete checkpoint (a box that ran ahead of
    /// it is re-drawn; the notes say what was repaired).
    pub fn load(&self) -> Result<Resumed> {
        checkpoint::open_run(&self.dir, &self.lock, true)
    }

    /// The run at its last complete checkpoint, with nothing in the folder
    /// changed (a box that ran ahead of it is re-drawn in memory only, a
    /// pending table read where it is; the notes say so).
    pub fn load_unchanged(&self) -> Result<Resumed> {
        checkpoint::open_run(&self.dir, &self.lock, false)
    }

    /// Checks the folder without changing it: one finding per check.
    pub fn verify(&self) -> Result<Report> {
        checkpoint::verify(&self.dir)
    }

    /// [`RunFolder::verify`] with at most `budget` bytes of the box in
    /// memory at once (blocks of rows, at least one per thread).
    pub fn verify_within(&self, budget: u64) -> Result<Report> {
        checkpoint::verify_within(&self.dir, budget)
    }

    /// The facts of the run in the folder, at the checkpoint `state` that
    /// `engine` was opened at, for its results written again: what the
    /// summary already in the folder says that the folder does not keep
    /// elsewhere (the run's thread count, and its wall time when it
    /// measured the same step: the checkpoint's wall time ends before the
    /// results were written), else the checkpoint's.
    pub fn facts(&self, engine: &Engine, state: &RunState) -> RunFacts {
        let (threads, wall) = earlier_summary(&self.dir, engine.step());
        RunFacts {
            wall_seconds: wall.unwrap_or(state.wall_seconds),
            stop: engine.stop_reason(),
            backing: state.backing.name().to_string(),
            threads,
            builds: state.builds.clone(),
        }
    }

    /// Whether the folder holds the results of its finished run.
    pub fn has_results(&self) -> bool {
        self.dir.join(SUMMARY_JSON).is_file()
    }
}

/// The thread count and (when it measured `step`) the wall time of the
/// summary in `dir`, where there is one that reads.
fn earlier_summary(dir: &Path, step: u64) -> (Option<usize>, Option<f64>) {
    let Some(v) = std::fs::read_to_string(dir.join(SUMMARY_JSON))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
    else {
        return (None, None);
    };
    let threads = v["threads"].as_u64().map(|t| t as usize);
    let wall = (v["steps"].as_u64() == Some(step))
        .then(|| v["wall_seconds"].as_f64())
        .flatten();
    (threads, wall)
}

/// A box kept in memory is written to the folder at each checkpoint, as a
/// temporary file beside the last one: the disk must hold two of it.
fn check_disk_for_checkpoints(plan: &Plan, backing: &Backing, dir: &Path) -> Result<()> {
    if *backing != Backing::Memory {
        return Ok(());
    }
    let table = checkpoint::table::HEADER_BYTES as u64
        + plan.particles * checkpoint::table::RECORD_BYTES as u64;
    let need = 2 * plan.dims.bytes() + 2 * table;
    let free = fs4::available_space(dir).map_err(|e| Error::io(dir, e))?;
    if need > free {
        return Err(Error::CheckpointRoom {
            bytes: plan.dims.bytes(),
            need,
            free,
            disk: dir.to_path_buf(),
        });
    }
    Ok(())
}

/// The nearest folder at or above `path` that exists.
fn existing_ancestor(path: &Path) -> &Path {
    path.ancestors()
        .find(|p| p.is_dir())
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}
