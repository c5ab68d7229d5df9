//! The one place with `unsafe`: mapping the box file into memory.
//!
//! `MmapMut::map_mut` is unsafe because the mapping aliases a file that
//! another process could truncate or change under us. The box file is created
//! by this process in its own output folder, sized and its blocks reserved
//! before it is mapped, and nothing else is meant to write it during a run;
//! a truncation by someone else would raise SIGBUS, not corrupt memory we
//! think is valid. The byte view is cast to `u64` words with `bytemuck`,
//! which checks alignment (a map starts on a page boundary).

use fs4::FileExt;
use memmap2::MmapMut;
use std::fs::{File, OpenOptions};
use std::io;
use std::path::Path;

/// A file of `u64` words mapped read-write into memory.
pub struct MappedWords {
    map: MmapMut,
    _file: File,
}

impl MappedWords {
    /// Creates (or truncates) `path` to `words` zero words, reserves its
    /// blocks on disk so a full disk is an error now rather than a SIGBUS
    /// later, and maps it.
    pub fn create(path: &Path, words: usize) -> io::Result<MappedWords> {
        let bytes = (words as u64) * 8;
        let file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(true)
            .open(path)?;
        file.set_len(bytes)?;
        file.allocate(bytes)?;
        // SAFETY: see the module comment; the file is ours and sized above.
        let map = unsafe { MmapMut::map_mut(&file)? };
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
