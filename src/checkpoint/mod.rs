//! Run folders as checkpoints (DESIGN §6): the folder of a run holds
//! everything needed to go on after an interruption or a crash, and to
//! check that nothing in it was lost or damaged.
//!
//! | file | what |
//! |---|---|
//! | `box.bits` | the box words (memory-mapped, or written whole at each checkpoint) |
//! | `particles.bin` | the particle table ([`table`]) |
//! | `scene.toml` | the scene as run (its shape files stay where they are; their checksums are in the state, [`shapes`]) |
//! | `state.json` | step, counters, settings and checksums of the others ([`state`]) |
//!
//! [`save`] writes a checkpoint that is complete or absent, [`open_run`]
//! reads the last complete one back (re-drawing a box that ran ahead of
//! it), [`verify`] checks a folder without changing it, and the folder's
//! lock ([`crate::fsio::lock::DirLock`]) keeps two processes from writing
//! one folder.
//!
//! The files are little-endian; voxpack runs on little-endian machines.

mod checksum;
mod load;
mod save;
mod schedule;
mod shapes;
pub mod state;
mod surface;
pub mod table;
mod verify;

use crate::error::Error;
use std::path::Path;

pub use checksum::{crc32, crc32_file, crc32_words};
pub use load::{Resumed, open_run};
pub use save::{RunMeta, Saved, save};
pub use schedule::Schedule;
pub use shapes::shape_sums;
pub use state::{BackingKind, FileSum, RunState};
pub use surface::read_run_surface;
pub use verify::{Check, Report, verify};
// The file steps of the protocol (they live in `fsio`), still named here by
// the callers outside this module that have not moved to `fsio`.
pub use crate::fsio::atomic::{rename, sync_dir, write_synced};

/// The state file, renamed into place last.
pub const STATE_FILE: &str = "state.json";
/// The particle table.
pub const TABLE_FILE: &str = "particles.bin";
/// The table of a checkpoint not yet renamed into place.
pub const TABLE_NEXT: &str = "particles.bin.next";
/// The scene as run.
pub const SCENE_FILE: &str = "scene.toml";

/// An error about the contents of the file `path`: `path: message`.
pub fn bad_file(path: &Path, message: impl Into<String>) -> Error {
    Error::io(
        path,
        std::io::Error::new(std::io::ErrorKind::InvalidData, message.into()),
    )
}

#[cfg(test)]
mod tests {
    #[test]
    fn bad_file_names_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let err = super::bad_file(&dir.path().join("state.json"), "broken").to_string();
        assert!(err.ends_with("state.json: broken"), "{err}");
    }
}
