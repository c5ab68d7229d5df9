//! A vector of zero words from the allocator's zeroed memory, without
//! writing it: large blocks come from the kernel as zero pages that take
//! no memory until written, so a rank's window of whole layers costs only
//! the rows it uses (`distributed/window.rs`). `vec![0; n]` does the same
//! but aborts the process when the allocation fails; this returns `None`.

use std::alloc::{Layout, alloc_zeroed};

/// `n` zero words, or `None` when the allocation fails.
pub fn zeroed_words(n: usize) -> Option<Vec<u64>> {
    if n == 0 {
        return Some(Vec::new());
    }
    let layout = Layout::array::<u64>(n).ok()?;
    // SAFETY: the layout has a non-zero size (n > 0); a null return is
    // handled. The memory is `n` zeroed, aligned `u64`s (every bit pattern
    // is a valid `u64`), allocated by the global allocator with the layout
    // of a `Vec<u64>` of capacity `n`, so the vector may own it.
    unsafe {
        let ptr = alloc_zeroed(layout) as *mut u64;
        if ptr.is_null() {
            return None;
        }
        Some(Vec::from_raw_parts(ptr, n, n))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_words_are_zero_and_owned() {
        let mut v = zeroed_words(1 << 20).unwrap();
        assert!(v.iter().all(|&w| w == 0));
        v[12345] = 7;
        v.push(1);
        assert_eq!((v[12345], v.len()), (7, (1 << 20) + 1));
        assert!(zeroed_words(0).unwrap().is_empty());
        assert!(zeroed_words(usize::MAX / 4).is_none());
    }
}
