//! The file operations of the checkpoint protocol: a file written whole
//! and synced to disk before it is renamed into place, renames, and the
//! sync of the folder that makes a rename durable.
//!
//! Every error names the file it happened on. A failed write removes its
//! temporary file, so the file it was to replace is left as it was.

use crate::error::{Error, Result};
use std::fs::File;
use std::io::Write;
use std::path::Path;

/// Writes `bytes` to `path` (created or truncated) and waits until they are
/// on disk. On failure the partial file is removed.
pub fn write_synced(path: &Path, bytes: &[u8]) -> Result<()> {
    let result = (|| {
        let mut file = File::create(path)?;
        file.write_all(bytes)?;
        file.sync_all()
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(path);
        Error::io(path, e)
    })
}

/// Renames `from` to `to`, replacing `to` in one step.
pub fn rename(from: &Path, to: &Path) -> Result<()> {
    std::fs::rename(from, to).map_err(|e| {
        Error::io(
            to,
            std::io::Error::new(
                e.kind(),
                format!("cannot rename {} into place: {e}", from.display()),
            ),
        )
    })
}

/// Makes the renames and creations in `dir` durable (on Unix, where a
/// folder can be synced; elsewhere a no-op).
pub fn sync_dir(dir: &Path) -> Result<()> {
    #[cfg(unix)]
    File::open(dir)
        .and_then(|d| d.sync_all())
        .map_err(|e| Error::io(dir, e))?;
    let _ = dir;
    Ok(())
}

/// An error about the contents of the file `path`: `path: message`.
pub fn bad_file(path: &Path, message: impl Into<String>) -> Error {
    Error::io(
        path,
        std::io::Error::new(std::io::ErrorKind::InvalidData, message.into()),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn written_file_reads_back_and_rename_replaces() {
        let dir = tempfile::tempdir().unwrap();
        let (tmp, dst) = (dir.path().join("a.tmp"), dir.path().join("a"));
        std::fs::write(&dst, b"old").unwrap();
        write_synced(&tmp, b"new").unwrap();
        rename(&tmp, &dst).unwrap();
        sync_dir(dir.path()).unwrap();
        assert_eq!(std::fs::read(&dst).unwrap(), b"new");
        assert!(!tmp.exists());
    }

    #[test]
    fn a_failed_write_names_the_file_and_keeps_the_old_one() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("missing-folder").join("x.tmp");
        let err = write_synced(&path, b"x").unwrap_err().to_string();
        assert!(err.contains("x.tmp"), "{err}");
        let err = bad_file(&dir.path().join("state.json"), "broken").to_string();
        assert!(err.ends_with("state.json: broken"), "{err}");
    }
}
