//! Writing files so that a crash or an error never leaves a half file under
//! the real name: a file is written whole beside its place (as `NAME.tmp`),
//! synced to disk, and only then renamed over `NAME`; syncing the folder
//! makes the rename durable.
//!
//! [`write_atomic`] does the whole sequence for one file. [`AtomicFile`] is
//! the same sequence in steps, for callers that write several files and
//! rename them together ([`AtomicFile::finish`], then [`Synced::rename`]).
//! [`write_synced`], [`rename`] and [`sync_dir`] are the single steps, for
//! protocols that order them themselves (the checkpoint).
//!
//! Every error names the file it happened on. A failed write removes its
//! temporary file, so the file it was to replace is left as it was.
//!
//! Only a regular file (or nothing) is ever replaced: a path naming a
//! symbolic link is followed, and the file it names is written (the link
//! stays); a path naming (or linking to) anything else, a device such as
//! `/dev/null`, a FIFO, a socket or a folder, is refused before anything
//! is created ([`target`]).

use crate::error::{Error, Result};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// The temporary file beside `path` that is renamed over it: `path.tmp`.
pub fn tmp_path(path: &Path) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(".tmp");
    PathBuf::from(s)
}

/// Links a path may go through before [`target`] gives up (as Linux's
/// `ELOOP`).
const MAX_LINKS: usize = 40;

/// The file that writing `path` replaces: `path` itself when it is a
/// regular file or nothing; the file a symbolic link names (followed link
/// by link), when that is a regular file or nothing. Anything else (a
/// device, a FIFO, a socket, a folder) is refused with an error naming
/// `path` and what it is.
pub fn target(path: &Path) -> Result<PathBuf> {
    let mut at = path.to_path_buf();
    for _ in 0..=MAX_LINKS {
        let meta = match std::fs::symlink_metadata(&at) {
            Ok(m) => m,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(at),
            Err(e) => return Err(Error::io(path, e)),
        };
        let ty = meta.file_type();
        if ty.is_file() {
            return Ok(at);
        }
        if !ty.is_symlink() {
            let via = if at == path {
                String::new()
            } else {
                format!(" (the symbolic link leads to {})", at.display())
            };
            return Err(Error::io(
                path,
                std::io::Error::new(
                    std::io::ErrorKind::InvalidInput,
                    format!(
                        "is not a regular file but {}{via}; only a regular file (or nothing) is replaced",
                        kind_of(&ty)
                    ),
                ),
            ));
        }
        let link = std::fs::read_link(&at).map_err(|e| Error::io(path, e))?;
        at = match at.parent() {
            Some(dir) if link.is_relative() => dir.join(link),
            _ => link,
        };
    }
    Err(Error::io(
        path,
        std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("more than {MAX_LINKS} symbolic links in a row"),
        ),
    ))
}

/// What a file that is not a regular file is, in words.
fn kind_of(ty: &std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if ty.is_char_device() {
            return "a character device";
        }
        if ty.is_block_device() {
            return "a block device";
        }
        if ty.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if ty.is_socket() {
            return "a socket";
        }
    }
    if ty.is_dir() {
        "a folder"
    } else {
        "a special file"
    }
}

/// Writes `path` through `body`: first to `path.tmp` beside it, synced,
/// then renamed into place. On failure the temporary file is removed and
/// the error names `path`. A symbolic link is followed ([`target`]).
pub fn write_atomic(
    path: &Path,
    body: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
) -> Result<()> {
    let real = target(path)?;
    let tmp = tmp_path(&real);
    let result = (|| {
        let mut w = BufWriter::new(File::create(&tmp)?);
        body(&mut w)?;
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        drop(file);
        std::fs::rename(&tmp, &real)
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(path, e)
    })
}

/// A file being written to `path.tmp`, to be renamed to `path` once whole.
/// Dropped before [`AtomicFile::finish`], it removes its temporary file.
#[derive(Debug)]
pub struct AtomicFile {
    path: PathBuf,
    tmp: PathBuf,
    out: Option<BufWriter<File>>,
}

impl AtomicFile {
    /// Creates `path.tmp` (truncating it), written through a buffer of
    /// `capacity` bytes. The error names `path`. A symbolic link is
    /// followed ([`target`]).
    pub fn create(path: &Path, capacity: usize) -> Result<AtomicFile> {
        let real = target(path)?;
        let tmp = tmp_path(&real);
        let file = File::create(&tmp).map_err(|e| Error::io(path, e))?;
        Ok(AtomicFile {
            path: real,
            tmp,
            out: Some(BufWriter::with_capacity(capacity, file)),
        })
    }

    /// The final name of the file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Writes `bytes`; the error names the final name.
    pub fn write_all(&mut self, bytes: &[u8]) -> Result<()> {
        match &mut self.out {
            Some(out) => out.write_all(bytes).map_err(|e| Error::io(&self.path, e)),
            None => Ok(()),
        }
    }

    /// The buffered file itself, for a writer that seeks (a TIFF encoder
    /// goes back to link its pages); the caller names the file in errors.
    pub fn writer(&mut self) -> &mut BufWriter<File> {
        // `out` is taken only by `finish`, which consumes the file.
        self.out
            .as_mut()
            .expect("an AtomicFile is open until finished")
    }

    /// Flushes the file and waits until it is on disk, not yet renamed.
    pub fn finish(mut self) -> Result<Synced> {
        let path = std::mem::take(&mut self.path);
        let tmp = std::mem::take(&mut self.tmp);
        let out = self.out.take();
        let synced = Synced { path, tmp };
        if let Some(out) = out {
            let file = out
                .into_inner()
                .map_err(|e| Error::io(&synced.path, e.into_error()))?;
            file.sync_all().map_err(|e| Error::io(&synced.path, e))?;
        }
        Ok(synced)
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.out.take().is_some() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// A temporary file written whole and synced, waiting to be renamed over
/// its final name. Dropped before [`Synced::rename`], it removes itself.
#[derive(Debug)]
pub struct Synced {
    path: PathBuf,
    tmp: PathBuf,
}

impl Synced {
    /// Writes `bytes` to `path.tmp` and waits until they are on disk. A
    /// symbolic link is followed ([`target`]).
    pub fn write(path: &Path, bytes: &[u8]) -> Result<Synced> {
        let real = target(path)?;
        let tmp = tmp_path(&real);
        write_synced(&tmp, bytes)?;
        Ok(Synced { path: real, tmp })
    }

    /// The final name of the file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Renames the file into place; the error names the final name.
    pub fn rename(mut self) -> Result<PathBuf> {
        let tmp = std::mem::take(&mut self.tmp);
        let path = std::mem::take(&mut self.path);
        std::fs::rename(&tmp, &path).map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            Error::io(&path, e)
        })?;
        Ok(path)
    }
}

impl Drop for Synced {
    fn drop(&mut self) {
        if !self.tmp.as_os_str().is_empty() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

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

/// Renames `from` to `to`, replacing `to` in one step; `to` must be a
/// regular file or nothing (a run folder's files are never links).
pub fn rename(from: &Path, to: &Path) -> Result<()> {
    if let Ok(meta) = std::fs::symlink_metadata(to)
        && !meta.file_type().is_file()
    {
        let _ = std::fs::remove_file(from);
        return Err(Error::io(
            to,
            std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!(
                    "is not a regular file but {}; it is not replaced",
                    if meta.file_type().is_symlink() {
                        "a symbolic link"
                    } else {
                        kind_of(&meta.file_type())
                    }
                ),
            ),
        ));
    }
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
    }

    #[test]
    fn write_atomic_replaces_whole_or_not_at_all() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("x.csv");
        std::fs::write(&path, b"old").unwrap();
        let err = write_atomic(&path, |w| {
            w.write_all(b"half")?;
            Err(std::io::Error::other("disk gone"))
        })
        .unwrap_err();
        match err {
            Error::Io { path: p, .. } => assert_eq!(p, path),
            other => panic!("{other}"),
        }
        assert_eq!(std::fs::read(&path).unwrap(), b"old");
        assert!(!tmp_path(&path).exists());
        write_atomic(&path, |w| w.write_all(b"new")).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"new");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn files_in_steps_are_renamed_together_or_removed() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (dir.path().join("a"), dir.path().join("b"));
        let mut fa = AtomicFile::create(&a, 16).unwrap();
        fa.write_all(b"aa").unwrap();
        assert_eq!(fa.path(), a);
        let sa = fa.finish().unwrap();
        let sb = Synced::write(&b, b"bb").unwrap();
        assert!(!a.exists() && !b.exists());
        assert_eq!(sa.rename().unwrap(), a);
        assert_eq!(sb.rename().unwrap(), b);
        assert_eq!(std::fs::read(&a).unwrap(), b"aa");
        assert_eq!(std::fs::read(&b).unwrap(), b"bb");
        // Dropped unfinished or unrenamed: no temporary file is left.
        drop(AtomicFile::create(&dir.path().join("c"), 16).unwrap());
        drop(Synced::write(&dir.path().join("d"), b"d").unwrap());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
    }
}
