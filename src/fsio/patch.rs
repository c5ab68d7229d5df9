//! Writing ranges of a file in place, synced: the one write that is not
//! atomic, kept for `box.bits` of a box in memory, whose checksum in
//! `state.json` tells a torn write from a complete one (docs/design.md,
//! §5). Only a regular file of the expected length is patched; anything
//! else is for the caller to write whole.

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

#[cfg(test)]
mod tests {
    use super::*;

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
