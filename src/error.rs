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
    /// A setting of a measure or an export does not fit the box or the
    /// data. The library names the setting; the command line, which knows
    /// the option that gave it, turns it into [`Error::Option`] with
    /// [`Error::for_option`].
    #[error("{setting}: {message}")]
    Setting { setting: Setting, message: String },
    /// The output folder cannot be used.
    #[error("output folder {path}: {message}")]
    Output { path: PathBuf, message: String },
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
    /// The bounds given for the bulk region.
    BulkRegion,
    /// The memory budget of the label slabs or of an export.
    MemoryBudget,
}

impl std::fmt::Display for Setting {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Setting::BulkRegion => "bulk region",
            Setting::MemoryBudget => "memory budget",
        })
    }
}

/// Result with the library's error.
pub type Result<T> = std::result::Result<T, Error>;
