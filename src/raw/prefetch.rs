//! A hint to the processor to bring a cache line in before it is read.
//!
//! The sweep's settled-bed trial waits mostly on two loads from memory: the
//! particle's hints (kept by id, so scattered against the visiting order)
//! and the box word it tests. Their addresses are known a few particles
//! ahead, and a prefetch lets those loads overlap the trials in between.

/// Asks for the cache line holding `*r` (a no-op where the target has no
/// prefetch instruction). It never faults and changes no value: only when
/// the line arrives.
#[inline(always)]
pub fn prefetch<T>(r: &T) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        // SAFETY: `r` is a valid reference, and a prefetch reads nothing
        // the program sees (it cannot fault even on an invalid address).
        unsafe { _mm_prefetch::<_MM_HINT_T0>((r as *const T).cast::<i8>()) };
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = r;
}
