//! The shape files a run depends on (STL meshes, voxel maps): their sizes
//! and checksums when the run started, kept in its state, and checked when
//! it goes on. The particles in the box were drawn from these files, so a
//! run resumed with a changed file would go on with shapes that no longer
//! match its box.

use super::STATE_FILE;
use crate::error::{Error, Result};
use crate::fsio::checksum::crc32;
use crate::run::state::{FileSum, RunState};
use crate::scene::Scene;
use std::path::Path;

/// Size and CRC-32 of each shape file `scene` names (absolute paths after
/// parsing), each once, in scene order.
pub fn shape_sums(scene: &Scene) -> Result<Vec<FileSum>> {
    let mut sums: Vec<FileSum> = Vec::new();
    for path in scene.species.iter().filter_map(|s| s.file.as_deref()) {
        let file = path.display().to_string();
        if sums.iter().any(|s| s.file == file) {
            continue;
        }
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        sums.push(FileSum {
            file,
            bytes: bytes.len() as u64,
            crc32: crc32(&bytes),
        });
    }
    Ok(sums)
}

/// An error naming the first shape file that is not as `state` recorded
/// it. Folders of builds that recorded none pass.
pub fn check_shape_sums(state: &RunState) -> Result<()> {
    for expected in &state.shape_files {
        let path = Path::new(&expected.file);
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        let crc = crc32(&bytes);
        if bytes.len() as u64 != expected.bytes || crc != expected.crc32 {
            return Err(Error::corrupt(
                path,
                format!(
                    "changed since the run started ({} bytes, CRC-32 {crc}; {STATE_FILE} says {} bytes, CRC-32 {}): \
                     the particles in the box were drawn from the old shape, so the run goes on only with that file; put it back",
                    bytes.len(),
                    expected.bytes,
                    expected.crc32
                ),
            ));
        }
    }
    Ok(())
}
