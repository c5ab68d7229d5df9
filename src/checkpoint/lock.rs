//! The lock on a run folder: one voxpack process at a time writes a run
//! folder (`run`, `resume`), and `verify` reads it only while none does.
//!
//! An advisory lock (`flock`) on the folder itself: no extra file, and the
//! system drops it when the process ends however it ends, `kill -9`
//! included, so a crash never leaves a stale lock behind.

use crate::error::{Error, Result};
use std::fs::{File, TryLockError};
use std::path::Path;

/// A held lock on a run folder; released when dropped.
#[derive(Debug)]
pub struct DirLock {
    _dir: File,
}

impl DirLock {
    /// The exclusive lock, for writing the folder.
    pub fn exclusive(dir: &Path) -> Result<DirLock> {
        DirLock::take(dir, true)
    }

    /// A shared lock, for reading the folder while no one writes it.
    pub fn shared(dir: &Path) -> Result<DirLock> {
        DirLock::take(dir, false)
    }

    fn take(dir: &Path, exclusive: bool) -> Result<DirLock> {
        let file = File::open(dir).map_err(|e| Error::io(dir, e))?;
        let taken = if exclusive {
            file.try_lock()
        } else {
            file.try_lock_shared()
        };
        match taken {
            Ok(()) => Ok(DirLock { _dir: file }),
            Err(TryLockError::WouldBlock) => Err(Error::Output {
                path: dir.to_path_buf(),
                message: "is in use by another voxpack process (a run or resume of it); wait until it ends".into(),
            }),
            Err(TryLockError::Error(e)) => Err(Error::io(dir, e)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_writer_is_refused_until_the_first_lets_go() {
        let dir = tempfile::tempdir().unwrap();
        let first = DirLock::exclusive(dir.path()).unwrap();
        let err = DirLock::exclusive(dir.path()).unwrap_err().to_string();
        assert!(err.contains("in use by another voxpack process"), "{err}");
        assert!(DirLock::shared(dir.path()).is_err());
        drop(first);
        let a = DirLock::shared(dir.path()).unwrap();
        let _b = DirLock::shared(dir.path()).unwrap();
        assert!(DirLock::exclusive(dir.path()).is_err());
        drop(a);
    }
}
