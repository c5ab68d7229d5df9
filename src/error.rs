//! The library's error type: every failure a user can cause names the file,
//! key or value at fault and the limit it broke.

use std::path::PathBuf;

/// Errors returned by the voxpack library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read, written or created. The cause is part of
    /// the message and deliberately not a `source`, so that a printed error
    /// chain names it once.
    #[error("{path}: {cause}")]
    Io {
        path: PathBuf,
        cause: std::io::Error,
    },
    /// The scene file is not valid TOML or has keys of the wrong type or name.
    #[error("{path}: {message}")]
    SceneSyntax { path: PathBuf, message: String },
    /// A scene key has a value outside what it allows.
    #[error("scene key `{key}`: {message}")]
    SceneValue { key: String, message: String },
    /// The box does not fit the memory or disk it would live on.
    #[error("box of {bytes} bytes does not fit: {message}")]
    TooLarge { bytes: u64, message: String },
    /// A command-line option has a value outside what it allows.
    #[error("option `{option}`: {message}")]
    Option { option: String, message: String },
    /// A setting of the library (threads, slab limit, repeats, the bulk
    /// region, a memory budget) has a value outside what it allows or does
    /// not fit the box or the data. The library names the setting; a
    /// command line names its own flag for it (see [`Error::Option`]).
    #[error("{setting}: {message}")]
    Setting { setting: Setting, message: String },
    /// The output folder cannot be used.
    #[error("output folder {path}: {message}")]
    Output { path: PathBuf, message: String },
    /// A file of a run folder (or one it names) holds what it cannot:
    /// truncated, damaged, or not of this run.
    #[error("{path}: {what}")]
    Corrupt { path: PathBuf, what: String },
    /// The disk of a new run cannot hold the checkpoints of its box kept in
    /// memory: `need` bytes (two copies of the box and the table while one
    /// replaces the other), `free` available on the disk of `disk`.
    #[error(
        "box of {bytes} bytes does not fit: the checkpoints of a box in memory need {} on the disk of {} \
         (two copies of the box while one replaces the other), and only {} is free",
        crate::human::human_bytes(*need),
        disk.display(),
        crate::human::human_bytes(*free)
    )]
    CheckpointRoom {
        bytes: u64,
        need: u64,
        free: u64,
        disk: PathBuf,
    },
    /// A new run was asked for in a folder that holds one: `file` is the
    /// first of [`crate::run::layout::RUN_MARKERS`] found in it.
    #[error("output folder {path}: already holds a run ({file})")]
    UsedFolder { path: PathBuf, file: &'static str },
    /// Something other than the box (the particle table, the columns of
    /// the fixed voxels, the drawn sizes) needs more memory than a run may
    /// take: 80 % of `avail`, what is available now.
    #[error(
        "{what} needs {} of memory; only {} is available (the limit is 80 % of it)",
        crate::human::human_bytes(*bytes),
        crate::human::human_bytes(*avail)
    )]
    Memory {
        what: String,
        bytes: u64,
        avail: u64,
    },
    /// A new run was asked for in a folder that holds `file` of a run that
    /// stopped before its first checkpoint (no state file): there is
    /// nothing to resume, and nothing is removed for the user.
    #[error(
        "output folder {path}: holds {file} of a run stopped before its first checkpoint (no state.json), \
         so there is no checkpoint to resume; remove the folder (or its files) to start again, or choose \
         another output folder"
    )]
    NoCheckpoint { path: PathBuf, file: &'static str },
    /// The folder of a run is missing or not a folder; `exists` when
    /// something else is in its place.
    #[error("output folder {path}: {}", if *exists { "exists and is not a folder" } else { "is not a folder" })]
    NotAFolder { path: PathBuf, exists: bool },
    /// Writing a checkpoint failed at `step`; `last` is the step of the
    /// last complete checkpoint, which is left intact.
    #[error("checkpoint at step {step} failed: {cause}")]
    Checkpoint {
        step: u64,
        last: Option<u64>,
        dir: PathBuf,
        cause: Box<Error>,
    },
}

impl Error {
    /// A scene value error for `key`.
    pub fn value(key: impl Into<String>, message: impl Into<String>) -> Self {
        Error::SceneValue {
            key: key.into(),
            message: message.into(),
        }
    }

    /// An option error for `option` (e.g. `--threads`).
    pub fn option(option: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Option {
            option: option.into(),
            message: message.into(),
        }
    }

    /// A corrupt file `path`: `path: what`.
    pub fn corrupt(path: impl Into<PathBuf>, what: impl Into<String>) -> Self {
        Error::Corrupt {
            path: path.into(),
            what: what.into(),
        }
    }

    /// A setting error for `setting`.
    pub fn setting(setting: Setting, message: impl Into<String>) -> Self {
        Error::Setting {
            setting,
            message: message.into(),
        }
    }

    /// This error as one of the command-line option `option` when it is a
    /// [`Error::Setting`] of `setting`; any other error as it is.
    pub fn for_option(self, setting: Setting, option: &str) -> Self {
        match self {
            Error::Setting {
                setting: s,
                message,
            } if s == setting => Error::option(option, message),
            other => other,
        }
    }

    /// What a failed checkpoint ([`Error::Checkpoint`]) at `step` leaves,
    /// in words, before its cause: `resume` is how the caller's user goes
    /// on from the last complete checkpoint (a command, a call).
    pub fn checkpoint_words(step: u64, last: Option<u64>, resume: &str) -> String {
        match last {
            Some(s) => format!(
                "checkpoint at step {step} failed; the last complete checkpoint (step {s}) is intact: \
                 fix the cause and go on with {resume}"
            ),
            None => format!("checkpoint at step {step} failed; no checkpoint was complete yet"),
        }
    }

    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, cause: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            cause,
        }
    }
}

/// What an [`Error::Setting`] is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Setting {
    /// Threads of the sweep.
    Threads,
    /// The cap on slabs per phase.
    Slabs,
    /// Repeats of a scaling benchmark.
    Repeats,
    /// The bounds given for the bulk region.
    BulkRegion,
    /// The memory budget of the label slabs or of an export.
    MemoryBudget,
    /// The formats of an export.
    ExportFormat,
    /// The region of the box an export writes.
    ExportRegion,
    /// What an export writes per voxel (occupancy, labels, species).
    ExportData,
}

impl std::fmt::Display for Setting {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Setting::Threads => "threads",
            Setting::Slabs => "slabs",
            Setting::Repeats => "repeats",
            Setting::BulkRegion => "bulk region",
            Setting::MemoryBudget => "memory budget",
            Setting::ExportFormat => "export format",
            Setting::ExportRegion => "export region",
            Setting::ExportData => "export data",
        })
    }
}

/// Result with the library's error.
pub type Result<T> = std::result::Result<T, Error>;
