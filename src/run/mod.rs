//! A run folder and the session that packs into it, as library concepts:
//! what `voxpack run`, `resume`, `stats`, `export` and `verify` share, and
//! what a caller other than the command line (a Python package, an MPI
//! driver) builds on.
//!
//! - [`layout`]: every file name of a run folder (a leaf).
//! - [`state`]: the format of `state.json` (below everything but the
//!   engine's saved counters, so that a scene can read an earlier run's).
//! - [`folder`]: [`RunFolder`], a folder created for a new run or opened
//!   for an existing one, with its lock held.
//! - [`start`]: a new run from a loaded scene (the one place where the
//!   scene, its plan and the engine are built).
//! - [`session`]: [`Session`] and [`drive`], the loop that steps a run,
//!   writes its checkpoints, stops on an [`Interrupt`] and writes the
//!   results; progress goes to a [`Progress`] the caller supplies.
//! - [`status`]: what a session's progress shows ([`Status`], [`Rate`]).
//! - [`threads`]: the thread count a run takes when none is given.
//! - [`bench`]: the scaling benchmark over thread counts.
//!
//! Nothing here prints or exits the process: what a user should see comes
//! back as values, errors or calls of the caller's [`Progress`].

pub mod bench;
pub mod folder;
pub mod layout;
pub mod session;
pub mod start;
pub mod state;
pub mod status;
pub mod threads;

pub use folder::RunFolder;
pub use session::{Interrupt, Outcome, Progress, Session, drive};
pub use status::{Rate, Settle, Status};
