//! Lending a mutable run of box words to several threads at once as atomic
//! words, what the unstable `AtomicU64::from_mut_slice` of the standard
//! library does.
//!
//! The sweep's jobs of a step (`engine/cells.rs`) that run at the same time
//! touch disjoint words, but those of a strip are not one run of memory:
//! they are the same rows of every layer, between other jobs' rows. Shared
//! as `AtomicU64`, each job reads and writes its own words with relaxed
//! loads and stores (plain moves on x86-64 and AArch64), the order between
//! jobs that share words comes from the pipeline's acquire and release of
//! its counters, and no access can be a data race whatever a job does.

use std::sync::atomic::AtomicU64;

/// `words` as atomic words for as long as the borrow lasts.
pub fn atomic_words(words: &mut [u64]) -> &[AtomicU64] {
    const {
        assert!(std::mem::size_of::<AtomicU64>() == std::mem::size_of::<u64>());
        assert!(std::mem::align_of::<AtomicU64>() == std::mem::align_of::<u64>());
    }
    // SAFETY: `AtomicU64` has the size of `u64` and, as asserted, the same
    // alignment, so the slice's memory holds `words.len()` valid atomics
    // (every bit pattern is a valid `u64`); the exclusive borrow means no
    // other reference reaches that memory while the shared atomic one
    // lives, so all accesses go through atomics.
    unsafe { &*(words as *mut [u64] as *const [AtomicU64]) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::Ordering;

    #[test]
    fn the_atomic_words_are_the_words() {
        let mut v: Vec<u64> = (0..8).collect();
        let a = atomic_words(&mut v);
        assert_eq!(a.len(), 8);
        a[3].store(42, Ordering::Relaxed);
        assert_eq!(a[5].load(Ordering::Relaxed), 5);
        assert_eq!(v[3], 42);
    }
}
