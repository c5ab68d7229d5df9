//! The lock on a run folder: one voxpack process at a time writes a run
//! folder (`run`, `resume`), and `verify` reads it only while none does.
//!
//! An advisory lock (`flock`) on the folder itself: no extra file, and the
//! system drops it when the process ends however it ends, `kill -9`
//! included, so a crash never leaves a stale lock behind.
//!
//! The memory-mapped box relies on it: mapping a file is sound only while
//! no one else writes or truncates it, so the constructors of a mapped
//! [`crate::Grid`] take the exclusive lock of the folder the file lies in
//! ([`DirLock::check_holds`]).

use crate::error::{Error, Result};
use std::fs::{File, TryLockError};
use std::path::{Path, PathBuf};

/// A held lock on a run folder; released when dropped.
#[derive(Debug)]
pub struct DirLock {
    _dir: File,
    /// The folder, canonical (symbolic links resolved).
    path: PathBuf,
    exclusive: bool,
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
        let path = dir.canonicalize().map_err(|e| Error::io(dir, e))?;
        let taken = if exclusive {
            file.try_lock()
        } else {
            file.try_lock_shared()
        };
        match taken {
            Ok(()) => Ok(DirLock {
                _dir: file,
                path,
                exclusive,
            }),
            Err(TryLockError::WouldBlock) => Err(Error::Output {
                path: dir.to_path_buf(),
                message: "is in use by another voxpack process (a run or resume of it); wait until it ends".into(),
            }),
            Err(TryLockError::Error(e)) => Err(Error::io(dir, e)),
        }
    }

    /// The locked folder (canonical).
    pub fn dir(&self) -> &Path {
        &self.path
    }

    /// Whether this lock is exclusive (held for writing the folder).
    pub fn is_exclusive(&self) -> bool {
        self.exclusive
    }

    /// Checks that this lock is exclusive and that `file` (which need not
    /// exist yet) lies directly in the locked folder, symbolic links
    /// resolved: what mapping `file` into memory needs (no one else writes
    /// or truncates it while we hold the lock). An error naming `file`
    /// if not.
    pub fn check_holds(&self, file: &Path) -> Result<()> {
        let refuse = |why: String| {
            Err(Error::Output {
                path: file.to_path_buf(),
                message: format!("cannot be memory-mapped: {why}"),
            })
        };
        if !self.exclusive {
            return refuse(format!(
                "the lock held on {} is shared, not exclusive",
                self.path.display()
            ));
        }
        // An existing file is resolved itself (it may be a link to
        // elsewhere); a new one by its folder.
        let folder = match file.canonicalize() {
            Ok(real) => real.parent().map(Path::to_path_buf),
            Err(_) => {
                let parent = match file.parent() {
                    Some(p) if !p.as_os_str().is_empty() => p,
                    _ => Path::new("."),
                };
                parent.canonicalize().ok()
            }
        };
        match folder {
            Some(f) if f == self.path => Ok(()),
            _ => refuse(format!(
                "it does not lie in the locked run folder {}",
                self.path.display()
            )),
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

    #[test]
    fn only_an_exclusive_lock_holds_files_of_its_own_folder() {
        let (dir, other) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
        let lock = DirLock::exclusive(dir.path()).unwrap();
        let inside = dir.path().join("box.bits");
        lock.check_holds(&inside).unwrap();
        std::fs::write(&inside, b"").unwrap();
        lock.check_holds(&inside).unwrap();
        let err = lock
            .check_holds(&other.path().join("box.bits"))
            .unwrap_err();
        assert!(
            err.to_string()
                .contains("does not lie in the locked run folder"),
            "{err}"
        );
        let nested = dir.path().join("sub");
        std::fs::create_dir(&nested).unwrap();
        assert!(lock.check_holds(&nested.join("box.bits")).is_err());
        drop(lock);
        let shared = DirLock::shared(dir.path()).unwrap();
        let err = shared.check_holds(&inside).unwrap_err();
        assert!(err.to_string().contains("shared, not exclusive"), "{err}");
    }
}
