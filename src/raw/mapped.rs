//! Mapping the box file into memory, and joining two adjacent mutable
//! slices back into one ([`join_adjacent`]).
//!
//! `MmapMut::map_mut` is unsafe because the mapping aliases a file that
//! another process could truncate or change under us. Every constructor
//! here takes the exclusive lock of a run folder ([`DirLock`]) and refuses a
//! file that does not lie directly in that folder
//! ([`DirLock::check_holds`]), so while the map lives no other voxpack
//! process opens the folder to write (`run`, `resume`, `stats`, `export`
//! take the exclusive lock, `verify` a shared one). The box file is
//! created by this process, sized and its blocks reserved before it is
//! mapped (or, on resume, opened after its length is checked and its
//! blocks reserved). The lock is advisory: a process other than voxpack
//! could still truncate the file, which would raise SIGBUS, not corrupt
//! memory we think is valid. The byte view is cast to `u64` words with
//! `bytemuck`, which checks alignment (a map starts on a page boundary).

use crate::error::{Error, Result};
use crate::fsio::lock::DirLock;
use memmap2::{Advice, MmapMut, MmapOptions};
use std::fs::{File, OpenOptions};
use std::io;
use std::path::Path;

/// An error unless `file` holds exactly `bytes` bytes: every page of a map
/// of it then lies inside the file.
fn check_len(file: &File, bytes: u64) -> io::Result<()> {
    let len = file.metadata()?.len();
    if len != bytes {
        return Err(io::Error::new(
            io::ErrorKind::InvalidData,
            format!(
                "{len} bytes, but the box of the scene needs {bytes} bytes \
                 (the file is truncated or belongs to another box)"
            ),
        ));
    }
    Ok(())
}

/// Tells the kernel that a map larger than the memory available is read
/// and written at random: a page fault then brings in that page, not the
/// read-around window of the disk's readahead (8 MiB on some virtual
/// disks), which in a box beyond memory filled it with pages nobody
/// touched (evicting the ones in use) and made each fault cost
/// milliseconds. A box that fits keeps the default: its read-around pages
/// stay cached, and the checkpoint's sequential CRC passes fault less.
fn random_access(map: &MmapMut) -> io::Result<()> {
    let beyond = crate::memory::available()
        .is_some_and(|avail| map.len() as u64 > crate::memory::limit(avail));
    if beyond {
        map.advise(Advice::Random)?;
    }
    Ok(())
}

/// A file of `u64` words mapped read-write into memory.
pub struct MappedWords {
    map: MmapMut,
    _file: File,
}

impl MappedWords {
    /// Creates (or truncates) `path` to `words` zero words, reserves its
    /// blocks on disk so a full disk is an error now rather than a SIGBUS
    /// later, and maps it. `path` must lie in the folder of `lock`.
    pub fn create(path: &Path, words: usize, lock: &DirLock) -> Result<MappedWords> {
        MappedWords::create_with(path, words, true, lock)
    }

    /// Creates (or truncates) `path` to `words` zero words *without*
    /// reserving its blocks (a sparse file: only the pages written take
    /// disk space), and maps it. A full disk then shows as SIGBUS on a
    /// write, so runs use [`MappedWords::create`]; this is for tests of
    /// boxes larger than the disk would hold reserved. `path` must lie in
    /// the folder of `lock`.
    pub fn create_sparse(path: &Path, words: usize, lock: &DirLock) -> Result<MappedWords> {
        MappedWords::create_with(path, words, false, lock)
    }

    fn create_with(
        path: &Path,
        words: usize,
        reserve: bool,
        lock: &DirLock,
    ) -> Result<MappedWords> {
        lock.check_holds(path)?;
        MappedWords::create_file(path, words, reserve).map_err(|e| Error::io(path, e))
    }

    /// [`MappedWords::create_with`] once the lock is checked.
    fn create_file(path: &Path, words: usize, reserve: bool) -> io::Result<MappedWords> {
        let bytes = (words as u64) * 8;
        let file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(true)
            .open(path)?;
        file.set_len(bytes)?;
        if reserve {
            // Where fallocate is not supported, the free space is checked
            // instead and the run told (`fsio::reserve`).
            crate::fsio::reserve::reserve(&file, bytes, path)?;
        }
        // SAFETY: see the module comment; the file is ours, in the folder
        // whose exclusive lock the caller holds (checked by `create_with`),
        // and sized above.
        let map = unsafe { MmapMut::map_mut(&file)? };
        random_access(&map)?;
        Ok(MappedWords { map, _file: file })
    }

    /// Maps the existing box file `path` of a run folder read-write, after
    /// checking that it holds exactly `words` words. Its contents are kept.
    /// `path` must lie in the folder of `lock`.
    pub fn open(path: &Path, words: usize, lock: &DirLock) -> Result<MappedWords> {
        lock.check_holds(path)?;
        MappedWords::open_file(path, words).map_err(|e| Error::io(path, e))
    }

    /// [`MappedWords::open`] once the lock is checked.
    fn open_file(path: &Path, words: usize) -> io::Result<MappedWords> {
        let bytes = (words as u64) * 8;
        let file = OpenOptions::new().read(true).write(true).open(path)?;
        check_len(&file, bytes)?;
        // The blocks of a file we did not just create may be missing (a
        // sparse copy); reserving them now keeps a full disk an error here
        // rather than a SIGBUS on a later write. Blocks already there cost
        // nothing (and where fallocate is not supported, the free space is
        // checked instead).
        crate::fsio::reserve::reserve(&file, bytes, path)?;
        // SAFETY: see the module comment. The file is a run folder's box,
        // which only one voxpack process at a time opens (the caller holds
        // the folder's exclusive lock, checked by `open`), and its length
        // was checked just above, so every page of the map lies inside the
        // file.
        let map = unsafe { MmapMut::map_mut(&file)? };
        random_access(&map)?;
        Ok(MappedWords { map, _file: file })
    }

    /// Maps the existing box file `path` of a run folder *privately*
    /// (copy-on-write), after checking that it holds exactly `words` words:
    /// its pages are read from the file as they are touched, and a write
    /// would go to a private copy of the page, never to the file. For
    /// commands that only read a folder (`stats --no-write`): the box is
    /// not copied into memory and the file cannot change. Nothing is
    /// reserved (nothing is written). `path` must lie in the folder of
    /// `lock`.
    pub fn open_private(path: &Path, words: usize, lock: &DirLock) -> Result<MappedWords> {
        lock.check_holds(path)?;
        MappedWords::open_private_file(path, words).map_err(|e| Error::io(path, e))
    }

    /// [`MappedWords::open_private`] once the lock is checked.
    fn open_private_file(path: &Path, words: usize) -> io::Result<MappedWords> {
        let bytes = (words as u64) * 8;
        let file = OpenOptions::new().read(true).open(path)?;
        check_len(&file, bytes)?;
        // SAFETY: see the module comment. The file is a run folder's box,
        // which only one voxpack process at a time opens to write (the
        // caller holds the folder's exclusive lock, checked by
        // `open_private`), and its length was checked just above, so every
        // page of the map lies inside the file. The map is private: what
        // this process writes stays in its own copies of the pages.
        let map = unsafe { MmapOptions::new().map_copy(&file)? };
        Ok(MappedWords { map, _file: file })
    }

    /// The words of the file.
    pub fn words(&self) -> &[u64] {
        bytemuck::cast_slice(&self.map[..])
    }

    /// The words of the file, writable.
    pub fn words_mut(&mut self) -> &mut [u64] {
        bytemuck::cast_slice_mut(&mut self.map[..])
    }

    /// Writes dirty pages back to the file and waits for it.
    pub fn flush(&self) -> io::Result<()> {
        self.map.flush()
    }
}

/// The slice covering `a` and then `b`, which must lie next to each other
/// in memory (`b` starting where `a` ends); `None` if they do not.
///
/// The parallel sweep splits the box words (and the particle table) into
/// half slabs and hands each slab job the two halves it covers; a job of the
/// second phase covers the upper half of one first-phase slab and the lower
/// half of the next, which `split_at_mut` cannot give back as one slice.
///
/// Sound because both borrows are exclusive for `'a`, so nothing else can
/// reach either part while the joined slice lives, and adjacency is checked
/// first, so the joined slice covers exactly their memory, which comes from
/// one allocation (the halves were split from one slice). Zero-sized types
/// are refused, since any two of their slices "touch".
pub fn join_adjacent<'a, T>(a: &'a mut [T], b: &'a mut [T]) -> Option<&'a mut [T]> {
    if std::mem::size_of::<T>() == 0 {
        return None;
    }
    // Comparing addresses is safe; only the rebuild below is not.
    if a.as_ptr().wrapping_add(a.len()) != b.as_ptr() {
        return None;
    }
    let len = a.len() + b.len();
    // SAFETY: see above: `a` and `b` are exclusive, adjacent parts of one
    // allocation, and the result borrows both for `'a`.
    Some(unsafe { std::slice::from_raw_parts_mut(a.as_mut_ptr(), len) })
}

#[cfg(test)]
mod join_tests {
    use super::join_adjacent;

    #[test]
    fn joins_only_neighbours() {
        let mut v: Vec<u64> = (0..10).collect();
        let (a, rest) = v.split_at_mut(4);
        let (b, c) = rest.split_at_mut(3);
        assert!(join_adjacent(&mut *a, &mut *c).is_none());
        assert!(join_adjacent(&mut *b, &mut *a).is_none());
        let ab = join_adjacent(a, b).unwrap();
        assert_eq!(ab, &[0, 1, 2, 3, 4, 5, 6]);
        ab[6] = 60;
        assert_eq!(v[6], 60);
    }
}
