//! Reserving the blocks of a memory-mapped box file, so that a full disk
//! is an error at the start rather than a SIGBUS on a later write.
//!
//! `fallocate` reserves them without writing or reading a byte. Where the
//! file system does not support it (some network and FUSE file systems,
//! older tmpfs), the file keeps its length (`set_len`, a sparse file) and
//! the disk's free space is checked against the bytes not yet allocated
//! instead: the run starts, and says that its blocks are not reserved, so
//! that another process filling the disk could still stop it later. Those
//! notes are kept for the command to print ([`take_notes`]).

use std::fs::File;
use std::io;
use std::os::unix::fs::MetadataExt;
use std::path::Path;
use std::sync::Mutex;

/// Notes of reservations that fell back, for the command to print.
static NOTES: Mutex<Vec<String>> = Mutex::new(Vec::new());

/// How a file's blocks were reserved.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reserved {
    /// By `fallocate`: every block is the file's.
    Blocks,
    /// Not reserved (the file system does not support `fallocate`); the
    /// disk had `free` bytes for the `missing` bytes not yet allocated.
    Checked { missing: u64, free: u64 },
}

/// Reserves `bytes` of blocks for `file` (at `path`, already `bytes` long).
pub fn reserve(file: &File, bytes: u64, path: &Path) -> io::Result<Reserved> {
    reserve_with(file, bytes, path, <File as fs4::FileExt>::allocate, |dir| {
        fs4::available_space(dir)
    })
}

/// [`reserve`] with the system calls given: `allocate` (fallocate) and
/// `free_space` (of the folder): the seam the tests use for a file system
/// without `fallocate`.
pub fn reserve_with(
    file: &File,
    bytes: u64,
    path: &Path,
    allocate: impl Fn(&File, u64) -> io::Result<()>,
    free_space: impl Fn(&Path) -> io::Result<u64>,
) -> io::Result<Reserved> {
    let err = match allocate(file, bytes) {
        Ok(()) => return Ok(Reserved::Blocks),
        Err(e) if unsupported(&e) => e,
        Err(e) => return Err(e),
    };
    let allocated = file.metadata()?.blocks() * 512;
    let missing = bytes.saturating_sub(allocated);
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let free = free_space(dir)?;
    if missing > free {
        return Err(io::Error::new(
            io::ErrorKind::StorageFull,
            format!(
                "the file system cannot reserve its blocks ({err}), and the disk has only {free} bytes \
                 free for the {missing} bytes of the box not yet on it"
            ),
        ));
    }
    let note = format!(
        "{}: the file system cannot reserve the box's blocks ({err}); the disk has {free} bytes free for \
         the {missing} not yet on it, checked now, but not held: a disk filled by another process \
         would stop the run later (SIGBUS) instead of now",
        path.display()
    );
    NOTES.lock().unwrap_or_else(|p| p.into_inner()).push(note);
    Ok(Reserved::Checked { missing, free })
}

/// Whether `e` says that the file system does not support `fallocate`.
fn unsupported(e: &io::Error) -> bool {
    // EOPNOTSUPP (95 on Linux) is Unsupported in std.
    e.kind() == io::ErrorKind::Unsupported || e.raw_os_error() == Some(95)
}

/// The notes of reservations that fell back since the last call.
pub fn take_notes() -> Vec<String> {
    std::mem::take(&mut *NOTES.lock().unwrap_or_else(|p| p.into_inner()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn no_fallocate(_: &File, _: u64) -> io::Result<()> {
        Err(io::Error::from_raw_os_error(95))
    }

    #[test]
    fn without_fallocate_the_free_space_is_checked_and_the_run_told() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("box.bits");
        let file = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(true)
            .open(&path)
            .unwrap();
        let bytes = 10 << 20;
        file.set_len(bytes).unwrap();
        take_notes();
        // Room enough: the run goes on, sparse, and says so.
        let r = reserve_with(&file, bytes, &path, no_fallocate, |_| Ok(1 << 40)).unwrap();
        assert_eq!(
            r,
            Reserved::Checked {
                missing: bytes,
                free: 1 << 40
            }
        );
        let notes = take_notes();
        assert_eq!(notes.len(), 1);
        assert!(
            notes[0].contains("cannot reserve the box's blocks"),
            "{notes:?}"
        );
        assert!(
            notes[0].contains(&format!("for the {bytes} not yet on it")),
            "{notes:?}"
        );
        assert_eq!(file.metadata().unwrap().len(), bytes);
        // Too little room: an error naming both sizes.
        let e = reserve_with(&file, bytes, &path, no_fallocate, |_| Ok(4096)).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::StorageFull);
        assert!(e.to_string().contains("only 4096 bytes free"), "{e}");
        assert!(take_notes().is_empty());
        // Blocks already on disk are not asked for again.
        std::fs::write(&path, vec![1u8; bytes as usize]).unwrap();
        let r = reserve_with(&file, bytes, &path, no_fallocate, |_| Ok(0)).unwrap();
        assert_eq!(
            r,
            Reserved::Checked {
                missing: 0,
                free: 0
            }
        );
        take_notes();
        // Any other failure of fallocate is the error it was.
        let full = |_: &File, _: u64| Err(io::Error::from_raw_os_error(28));
        let e = reserve_with(&file, bytes, &path, full, |_| Ok(1 << 40)).unwrap_err();
        assert_eq!(e.raw_os_error(), Some(28));
        // And the real call reserves here.
        assert_eq!(reserve(&file, bytes, &path).unwrap(), Reserved::Blocks);
    }
}
