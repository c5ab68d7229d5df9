//! The memory of this machine, for the checks made before anything large
//! is allocated: the box in memory, the particle table, the columns of the
//! fixed voxels, the drawn sizes. A leaf: it depends on the error type
//! and the particle record only.

use crate::error::{Error, Result};

/// The memory this process may still take: `MemAvailable` from
/// /proc/meminfo, or less where its address-space limit (`ulimit -v`,
/// `prlimit --as`) leaves less room above what it has mapped already;
/// `None` where the system says neither. Past that limit an allocation
/// fails and the process aborts, so it is checked like the machine's
/// memory.
pub fn available() -> Option<u64> {
    let read = |p: &str| std::fs::read_to_string(p).ok();
    let meminfo = read("/proc/meminfo").and_then(|t| mem_available(&t));
    let room = match (read("/proc/self/limits"), read("/proc/self/status")) {
        (Some(l), Some(s)) => address_space_room(&l, &s),
        _ => None,
    };
    match (meminfo, room) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    }
}

/// `MemAvailable` of a /proc/meminfo text, in bytes.
fn mem_available(meminfo: &str) -> Option<u64> {
    let line = meminfo.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Bytes left under the soft address-space limit of a /proc/self/limits
/// text, above the `VmSize` of a /proc/self/status text; `None` when
/// unlimited.
fn address_space_room(limits: &str, status: &str) -> Option<u64> {
    let line = limits
        .lines()
        .find(|l| l.starts_with("Max address space"))?;
    let soft: u64 = line["Max address space".len()..]
        .split_whitespace()
        .next()?
        .parse()
        .ok()?;
    let vm = status.lines().find(|l| l.starts_with("VmSize:"))?;
    let kib: u64 = vm.split_whitespace().nth(1)?.parse().ok()?;
    Some(soft.saturating_sub(kib * 1024))
}

/// The most a run may take of `avail` bytes available: 80 % of it.
pub fn limit(avail: u64) -> u64 {
    avail / 10 * 8
}

/// An error ([`Error::Memory`]) when `bytes` for `what` exceed 80 % of the
/// memory available now ([`available`]); fine where the system does not
/// say.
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

#[cfg(test)]
mod tests {
    use super::*;

    const LIMITS: &str = "Limit                     Soft Limit           Hard Limit           Units\n\
                          Max data size             unlimited            unlimited            bytes\n\
                          Max address space         2147483648           unlimited            bytes\n";

    #[test]
    fn the_address_space_limit_bounds_what_is_available() {
        let status = "Name:\tvoxpack\nVmPeak:\t  200000 kB\nVmSize:\t  100000 kB\n";
        assert_eq!(
            address_space_room(LIMITS, status),
            Some(2147483648 - 100000 * 1024)
        );
        let unlimited = LIMITS.replace("2147483648 ", "unlimited  ");
        assert_eq!(address_space_room(&unlimited, status), None);
        let meminfo = "MemTotal:       24000000 kB\nMemAvailable:   23000000 kB\n";
        assert_eq!(mem_available(meminfo), Some(23000000 * 1024));
    }

    #[test]
    fn this_process_sees_its_memory() {
        // On Linux MemAvailable is always there; whatever the limit, the
        // figure is at most it.
        if let Some(a) = available() {
            let text = std::fs::read_to_string("/proc/meminfo").unwrap();
            assert!(a <= mem_available(&text).unwrap());
        }
    }
}
