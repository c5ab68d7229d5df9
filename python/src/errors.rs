//! The library's errors as Python exceptions: each kind of
//! [`voxpack::Error`] raises one class of `voxpack._errors` (defined in
//! Python, so that `SceneError` can also be a `ValueError` and
//! `FileError` an `OSError`) with the one-line message the command line
//! prints, its hints in Python's words (`out=` for `--out`,
//! `voxpack.resume(...)` for `voxpack resume`).

use pyo3::prelude::*;
use std::path::Path;
use voxpack::Error;

/// The Python class name and the message of `e`.
fn class_and_message(e: &Error) -> (&'static str, String) {
    let class = match e {
        Error::SceneSyntax { .. } | Error::SceneValue { .. } => "SceneError",
        Error::Setting { .. } | Error::Option { .. } => "SettingError",
        Error::Corrupt { .. } => "CorruptFileError",
        Error::Output { .. }
        | Error::UsedFolder { .. }
        | Error::NoCheckpoint { .. }
        | Error::NotAFolder { .. }
        | Error::Checkpoint { .. } => "RunFolderError",
        Error::TooLarge { .. } | Error::Memory { .. } | Error::CheckpointRoom { .. } => {
            "TooLargeError"
        }
        Error::Io { .. } => "FileError",
    };
    let hint = match e {
        Error::Checkpoint {
            step,
            last,
            dir,
            cause,
        } => {
            let words = Error::checkpoint_words(*step, *last, &resume_call(dir));
            return (class, format!("{words}: {cause}"));
        }
        Error::UsedFolder { path, .. } => format!(
            "; choose another out= or remove it (to go on with it: {})",
            resume_call(path)
        ),
        Error::NotAFolder { exists: false, .. } => {
            " (give the out= folder of a voxpack.run)".to_string()
        }
        Error::CheckpointRoom { .. } => "; use another out=, or out=None to pack in memory".into(),
        // The plan's advice names the command line's flag.
        Error::TooLarge { .. } => {
            let line = e.to_string().replace(
                "; use --backing mmap",
                "; give out=FOLDER, where a box over 1 GiB is memory-mapped from the folder",
            );
            return (class, line);
        }
        _ => String::new(),
    };
    (class, format!("{e}{hint}"))
}

/// `voxpack.resume('DIR')`, for a message to copy.
pub fn resume_call(dir: &Path) -> String {
    format!("voxpack.resume({})", py_str(&dir.display().to_string()))
}

/// `s` as a Python string literal.
fn py_str(s: &str) -> String {
    let escaped = s.replace('\\', "\\\\").replace('\'', "\\'");
    format!("'{escaped}'")
}

/// The exception of `e`: its class from `voxpack._errors`, its message,
/// and `path` / `key` attributes where the error names them.
pub fn to_py(e: Error) -> PyErr {
    let (class, message) = class_and_message(&e);
    Python::attach(|py| match make(py, class, &message, &e) {
        Ok(err) => err,
        // The package is broken if its own module is missing: say what
        // was to be raised all the same.
        Err(_) => pyo3::exceptions::PyRuntimeError::new_err(message),
    })
}

fn make(py: Python<'_>, class: &str, message: &str, e: &Error) -> PyResult<PyErr> {
    let cls = py.import("voxpack._errors")?.getattr(class)?;
    let value = cls.call1((message,))?;
    let (path, key) = match e {
        Error::Io { path, .. }
        | Error::SceneSyntax { path, .. }
        | Error::Output { path, .. }
        | Error::Corrupt { path, .. }
        | Error::UsedFolder { path, .. }
        | Error::NoCheckpoint { path, .. }
        | Error::NotAFolder { path, .. } => (Some(path.display().to_string()), None),
        Error::Checkpoint { dir, .. } => (Some(dir.display().to_string()), None),
        Error::SceneValue { key, .. } => (None, Some(key.clone())),
        Error::Option { option, .. } => (None, Some(option.clone())),
        Error::Setting { setting, .. } => (None, Some(setting.to_string())),
        _ => (None, None),
    };
    value.setattr("path", path)?;
    value.setattr("key", key)?;
    Ok(PyErr::from_value(value))
}

/// Results of the library as Python results.
pub trait OrRaise<T> {
    fn or_raise(self) -> PyResult<T>;
}

impl<T> OrRaise<T> for voxpack::Result<T> {
    fn or_raise(self) -> PyResult<T> {
        self.map_err(to_py)
    }
}
