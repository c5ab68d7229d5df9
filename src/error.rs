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
    /// The output folder cannot be used.
    #[error("output folder {path}: {message}")]
    Output { path: PathBuf, message: String },
    /// A file of a run folder (or one it names) holds what it cannot:
    /// truncated, damaged, or not of this run.
    #[error("{path}: {what}")]
    Corrupt { path: PathBuf, what: String },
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

    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, cause: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            cause,
        }
    }
}

/// Result with the library's error.
pub type Result<T> = std::result::Result<T, Error>;
