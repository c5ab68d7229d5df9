//! Run folders as checkpoints (docs/design.md, §5): the folder of a run holds
//! everything needed to go on after an interruption or a crash, and to
//! check that nothing in it was lost or damaged.
//!
//! | file | what |
//! |---|---|
//! | `box.bits` | the box words (memory-mapped; or, for a box in memory, written whole at the first checkpoint and then in place, the layers that changed); not written by a table-only checkpoint, whose state names the step it is from |
//! | `particles.bin` | the particle table ([`table`]) |
//! | `scene.toml` | the scene as run (its shape files stay where they are; their checksums are in the state, [`shapes`]) |
//! | `state.json` | step, counters, settings and checksums of the others ([`state`]) |
//!
//! [`save`] writes a checkpoint that is complete or absent, with the box
//! or table-only ([`BoxWrite`]), [`open_run`] reads the last complete one
//! back (drawing the box from the table), [`verify`] checks a folder without changing it, and the folder's
//! lock ([`crate::fsio::lock::DirLock`]) keeps two processes from writing
//! one folder.
//!
//! The files are little-endian; voxpack runs on little-endian machines.

mod blocks;
mod load;
mod save;
mod schedule;
mod shapes;
pub mod table;
mod verify;

pub use crate::fsio::checksum::{crc32, crc32_file, crc32_words};
pub use crate::run::state::{self, BackingKind, FileSum, RunState};
pub use load::{Resumed, open_run};
pub use save::{BoxWrite, RunMeta, Saved, save};
pub use schedule::Schedule;
pub use shapes::shape_sums;
pub use verify::{Check, DEFAULT_BUDGET, Report, verify, verify_within};

/// The checkpoint's file names (kept here too for existing callers).
pub use crate::run::layout::{SCENE_FILE, STATE_FILE, TABLE_FILE, TABLE_NEXT};
