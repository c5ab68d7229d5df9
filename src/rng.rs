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
use rand_xoshiro::rand_core::{Rng, SeedableRng, TryRng, utils};
use std::convert::Infallible;

/// Stream id of the insertion positions (particle ids are below 2^32).
pub const INSERTION_STREAM: u64 = 1 << 40;
/// Stream id of the order in which species enter.
pub const SCHEDULE_STREAM: u64 = (1 << 40) + 1;
/// Stream id of the size draws (one stream per species index).
pub const SIZE_STREAM: u64 = (1 << 40) + 16;
/// Stream id of the mutation fuzzer (one stream per mutant index): listed
/// here so that no run's stream can ever share it.
pub const FUZZ_STREAM: u64 = (1 << 41) + 17;

/// SplitMix64's increment (the golden ratio in 64 bits).
const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;

fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(GOLDEN);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The key that seeds stream `id` at `step` of a run with `seed`.
#[inline]
fn stream_key(seed: u64, id: u64, step: u64) -> u64 {
    splitmix64(splitmix64(splitmix64(seed) ^ id) ^ step)
}

/// The generator of stream `id` at `step` of a run with `seed`.
pub fn stream(seed: u64, id: u64, step: u64) -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(stream_key(seed, id, step))
}

/// [`stream`]`(seed, id, step)` as a particle's trial draws from it: the
/// same numbers, but each of the generator's four state words is mixed
/// only when a draw needs it. Seeding mixes all four (SplitMix64 outputs
/// `k = 1..4` of the key: word `k - 1` is `splitmix64(key + (k - 1) *
/// GOLDEN)`), while xoshiro256++'s first number reads words 0 and 3 only
/// and its second also word 1; a trial without kicks or turns draws one
/// or two. From the third draw on it is the whole generator.
#[derive(Debug, Clone)]
pub struct TrialStream {
    key: u64,
    s0: u64,
    s3: u64,
    drawn: u32,
    /// The whole generator, past the two draws, once a third is asked for.
    rest: Option<Xoshiro256PlusPlus>,
}

impl TrialStream {
    /// Stream `id` at `step` of a run with `seed`.
    #[inline]
    pub fn new(seed: u64, id: u64, step: u64) -> TrialStream {
        let key = stream_key(seed, id, step);
        TrialStream {
            key,
            s0: word(key, 0),
            s3: word(key, 3),
            drawn: 0,
            rest: None,
        }
    }

    #[inline]
    fn word(&self, k: u64) -> u64 {
        word(self.key, k)
    }

    #[cold]
    fn third_on(&mut self) -> u64 {
        let key = self.key;
        let rest = self.rest.get_or_insert_with(|| {
            let mut seed = [0u8; 32];
            for (k, chunk) in seed.chunks_exact_mut(8).enumerate() {
                chunk.copy_from_slice(&word(key, k as u64).to_le_bytes());
            }
            // Not all zero: the four words mix four different inputs.
            let mut full = Xoshiro256PlusPlus::from_seed(seed);
            full.next_u64();
            full.next_u64();
            full
        });
        rest.next_u64()
    }
}

/// State word `k` of the generator seeded with `key`.
#[inline]
fn word(key: u64, k: u64) -> u64 {
    splitmix64(key.wrapping_add(k.wrapping_mul(GOLDEN)))
}

/// xoshiro256++'s output of words 0 and 3.
#[inline]
fn plusplus(s0: u64, s3: u64) -> u64 {
    s0.wrapping_add(s3).rotate_left(23).wrapping_add(s0)
}

impl TryRng for TrialStream {
    type Error = Infallible;

    #[inline]
    fn try_next_u32(&mut self) -> Result<u32, Infallible> {
        Ok((self.try_next_u64()? >> 32) as u32)
    }

    #[inline]
    fn try_next_u64(&mut self) -> Result<u64, Infallible> {
        let n = self.drawn;
        self.drawn = n.saturating_add(1);
        Ok(match n {
            0 => plusplus(self.s0, self.s3),
            1 => {
                // Words 0 and 3 after one step of xoshiro256 (words 1 and 2
                // after it are not needed for this output).
                let s1 = self.word(1);
                let t = self.s3 ^ s1;
                plusplus(self.s0 ^ t, t.rotate_left(45))
            }
            _ => self.third_on(),
        })
    }

    #[inline]
    fn try_fill_bytes(&mut self, dest: &mut [u8]) -> Result<(), Infallible> {
        utils::fill_bytes_via_next_word(dest, || self.try_next_u64())
    }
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
    fn the_trial_stream_draws_the_numbers_of_the_stream() {
        let mut bytes = [0u8; 20];
        for (seed, id, step) in [
            (0, 0, 0),
            (1, 2, 3),
            (7, 12_345, 99_999),
            (u64::MAX, 1 << 31, 5),
        ] {
            let mut full = stream(seed, id, step);
            let mut lazy = TrialStream::new(seed, id, step);
            for _ in 0..12 {
                assert_eq!(lazy.next_u64(), full.next_u64(), "{seed} {id} {step}");
            }
            // Bytes and halves come from the same numbers too.
            let (mut full, mut lazy) = (stream(seed, id, step), TrialStream::new(seed, id, step));
            assert_eq!(lazy.next_u32(), full.next_u32());
            let mut expected = [0u8; 20];
            full.fill_bytes(&mut expected);
            lazy.fill_bytes(&mut bytes);
            assert_eq!(bytes, expected);
        }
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
