//! Random streams keyed by what they are for, never by thread: a run's
//! result depends on the scene and the seed only.
//!
//! Every stream id of a run is listed here, so that no two uses can share
//! one by accident (see docs/design.md, "Determinism"). A stream is the
//! generator of `(seed, id, step)`:
//!
//! | id | what it draws | step |
//! |---|---|---|
//! | a particle id (< 2^32) | that particle's trial moves | the time step |
//! | a particle id (< 2^32) | its initial orientation, once ([`entry_stream`]) | `u64::MAX` |
//! | [`INSERTION_STREAM`] | the entry positions | the time step |
//! | [`SCHEDULE_STREAM`] | the order in which species enter | 0 |
//! | [`SIZE_STREAM`] | a species' particle sizes | the species' index |
//! | [`FUZZ_STREAM`] | the fuzzer's mutations (tests/common/fuzz), never a run's | the mutant's index |

use rand_xoshiro::Xoshiro256PlusPlus;
use rand_xoshiro::rand_core::{Rng, SeedableRng};

/// Stream id of the insertion positions (particle ids are below 2^32).
pub const INSERTION_STREAM: u64 = 1 << 40;
/// Stream id of the order in which species enter.
pub const SCHEDULE_STREAM: u64 = (1 << 40) + 1;
/// Stream id of the size draws (one stream per species index).
pub const SIZE_STREAM: u64 = (1 << 40) + 16;
/// Stream id of the mutation fuzzer (one stream per mutant index): listed
/// here so that no run's stream can ever share it.
pub const FUZZ_STREAM: u64 = (1 << 41) + 17;

fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The generator of stream `id` at `step` of a run with `seed`.
pub fn stream(seed: u64, id: u64, step: u64) -> Xoshiro256PlusPlus {
    let key = splitmix64(splitmix64(splitmix64(seed) ^ id) ^ step);
    Xoshiro256PlusPlus::seed_from_u64(key)
}

/// The stream of what particle `id` gets once, when it enters (its initial
/// orientation): step `u64::MAX`, which no run reaches.
pub fn entry_stream(seed: u64, id: u32) -> Xoshiro256PlusPlus {
    stream(seed, id as u64, u64::MAX)
}

/// A uniform number in `[0, 1)` from the top 53 bits of a draw.
pub fn unit_f64(rng: &mut impl Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// A uniform integer in `0..n` (n > 0), by multiply-shift; its bias is
/// below n / 2^64.
pub fn below(rng: &mut impl Rng, n: u64) -> u64 {
    ((rng.next_u64() as u128 * n as u128) >> 64) as u64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_differ_by_every_key_and_repeat() {
        let a = stream(1, 2, 3).next_u64();
        assert_eq!(a, stream(1, 2, 3).next_u64());
        assert_ne!(a, stream(2, 2, 3).next_u64());
        assert_ne!(a, stream(1, 3, 3).next_u64());
        assert_ne!(a, stream(1, 2, 4).next_u64());
    }

    #[test]
    fn below_and_unit_stay_in_range() {
        let mut r = stream(7, 0, 0);
        for _ in 0..10_000 {
            assert!(below(&mut r, 37) < 37);
            let u = unit_f64(&mut r);
            assert!((0.0..1.0).contains(&u));
        }
    }
}
