//! The memory of this machine, for the checks made before anything large
//! is allocated: the box in memory, the particle table, the columns of the
//! fixed voxels, the drawn sizes. A leaf: it depends on the error type
//! and the particle record only.

use crate::error::{Error, Result};

/// `MemAvailable` from /proc/meminfo, if the system has it.
pub fn available() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// The most a run may take of `avail` bytes available: 80 % of it.
pub fn limit(avail: u64) -> u64 {
    avail / 10 * 8
}

/// An error ([`Error::Memory`]) when `bytes` for `what` exceed 80 % of the
/// memory available now; fine where the system does not say.
pub fn check(what: impl Into<String>, bytes: u64) -> Result<()> {
    match available() {
        Some(avail) if bytes > limit(avail) => Err(Error::Memory {
            what: what.into(),
            bytes,
            avail,
        }),
        _ => Ok(()),
    }
}

/// Bytes of memory `particles` particles take once all are in: the table
/// and the insertion schedule (one species index each).
pub fn particle_bytes(particles: u64) -> u64 {
    let each = std::mem::size_of::<crate::particle::Particle>() + std::mem::size_of::<u16>();
    particles.saturating_mul(each as u64)
}
