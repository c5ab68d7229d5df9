//! Writing ranges of a file in place, synced: the one write that is not
//! atomic, kept for `box.bits` of a box in memory, whose checksum in
//! `state.json` tells a torn write from a complete one (docs/design.md,
//! §5). Only a regular file of the expected length is patched; anything
//! else is for the caller to write whole, which [`write_sparse_synced`]
//! does without writing the runs of zero words (a new box is nearly all
//! of them).

use crate::error::{Error, Result};
use std::fs::OpenOptions;
use std::io::{Seek, SeekFrom, Write};
use std::ops::Range;
use std::path::Path;

/// Whether `path` is a regular file (not a link) of `len` bytes, which
/// [`patch_synced`] may write in place.
pub fn patchable(path: &Path, len: u64) -> bool {
    std::fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_file() && m.len() == len)
}

/// Writes `bytes[r]` at offset `r.start` of the file `path` for each range
/// `r` of `ranges`, then syncs the file's data. The file keeps its length.
pub fn patch_synced(path: &Path, bytes: &[u8], ranges: &[Range<usize>]) -> Result<()> {
    let result = (|| {
        let mut file = OpenOptions::new().write(true).open(path)?;
        for r in ranges {
            file.seek(SeekFrom::Start(r.start as u64))?;
            file.write_all(&bytes[r.clone()])?;
        }
        file.sync_data()
    })();
    result.map_err(|e| Error::io(path, e))
}

/// Writes `bytes[..end]` at the start of the file `path`, which holds
/// `bytes.len()` bytes of unknown contents, and makes the rest of it zero
/// without writing it (the file cut to `end` bytes and extended again: a
/// hole), then syncs it: `bytes`, all but its first `end` zero, in place
/// (no second file beside it, no rename).
pub fn rewrite_prefix_synced(path: &Path, bytes: &[u8], end: usize) -> Result<()> {
    debug_assert!(bytes[end..].iter().all(|&b| b == 0));
    let result = (|| {
        let mut file = OpenOptions::new().write(true).open(path)?;
        file.write_all(&bytes[..end])?;
        file.set_len(end as u64)?;
        file.set_len(bytes.len() as u64)?;
        file.sync_all()
    })();
    result.map_err(|e| Error::io(path, e))
}

/// Bytes of zero words left unwritten at a time (a hole of the file).
const HOLE_BYTES: usize = 1 << 20;

/// Creates `path` holding `words` as little-endian bytes, writing only the
/// pieces of [`HOLE_BYTES`] that are not all zero (the others are holes,
/// which read as zeros and take no disk), then syncs it. The same bytes as
/// writing them all; on a file system without holes the same blocks.
pub fn write_sparse_synced(path: &Path, words: &[u64]) -> Result<()> {
    let bytes: &[u8] = bytemuck::cast_slice(words);
    let result = (|| {
        let mut file = OpenOptions::new()
            .write(true)
            .create(true)
            .truncate(true)
            .open(path)?;
        file.set_len(bytes.len() as u64)?;
        let per = HOLE_BYTES / 8;
        for (i, piece) in words.chunks(per).enumerate() {
            if piece.iter().all(|&w| w == 0) {
                continue;
            }
            let at = i * HOLE_BYTES;
            file.seek(SeekFrom::Start(at as u64))?;
            file.write_all(&bytes[at..at + piece.len() * 8])?;
        }
        file.sync_all()
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(path);
        Error::io(path, e)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sparse_write_holds_the_same_bytes_and_leaves_zeros_unwritten() {
        use std::os::unix::fs::MetadataExt;
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("box");
        // 8 MiB of zeros with words set in the second and the last piece
        // (which is short).
        let mut words = vec![0u64; (8 << 20) / 8 + 5];
        words[HOLE_BYTES / 8 + 3] = 7;
        let last = words.len() - 1;
        words[last] = u64::MAX;
        write_sparse_synced(&path, &words).unwrap();
        let back = std::fs::read(&path).unwrap();
        assert_eq!(back, bytemuck::cast_slice::<u64, u8>(&words));
        // Two pieces written, 1 MiB and 40 bytes (in blocks): far less
        // than the file's length where the file system keeps holes.
        let blocks = std::fs::metadata(&path).unwrap().blocks() * 512;
        assert!(blocks < 3 * HOLE_BYTES as u64, "{blocks} bytes allocated");
        // Written over a file that held other bytes: those are gone.
        std::fs::write(&path, vec![9u8; 100]).unwrap();
        write_sparse_synced(&path, &words[..10]).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), vec![0u8; 80]);
    }

    #[test]
    fn a_prefix_is_written_in_place_and_the_rest_made_zero() {
        use std::os::unix::fs::MetadataExt;
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("f");
        std::fs::write(&path, vec![7u8; 3 << 20]).unwrap();
        let inode = std::fs::metadata(&path).unwrap().ino();
        let mut new = vec![0u8; 3 << 20];
        new[..5].copy_from_slice(&[1, 0, 2, 0, 3]);
        rewrite_prefix_synced(&path, &new, 5).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), new);
        assert_eq!(std::fs::metadata(&path).unwrap().ino(), inode);
    }

    #[test]
    fn ranges_are_written_in_place_and_the_rest_is_kept() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("f");
        std::fs::write(&path, [0u8; 10]).unwrap();
        assert!(patchable(&path, 10));
        assert!(!patchable(&path, 11));
        assert!(!patchable(&dir.path().join("none"), 10));
        let new = [1u8, 2, 3, 4, 5, 6, 7, 8, 9, 10];
        patch_synced(&path, &new, &[1..3, 7..10]).unwrap();
        assert_eq!(
            std::fs::read(&path).unwrap(),
            [0, 2, 3, 0, 0, 0, 0, 8, 9, 10]
        );
    }
}
