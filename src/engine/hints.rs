//! What the sweep remembers of each particle's last trials, to try its
//! next one faster: whether its last trial was accepted (it is falling:
//! the one-pass move suits it), and for each of the twelve moves of the
//! rule (±1 on x and y, −1, 0 or +1 on z) which segment of its leading
//! shell blocked the last trial that way (for a turning particle, whose
//! trials test a turned footprint each time, which voxel did:
//! [`Hints::turn_blocker`]).
//!
//! A hint never changes an outcome, only which equivalent test runs first:
//! a blocking segment is tested again before the whole shell (in a settled
//! bed what blocked a move last time mostly still does, and one segment
//! then rejects the trial instead of a scan of about 24), and any segment
//! found void sends the trial on to the full test. So hints are not saved
//! with a checkpoint, and a stale one (another thread's particle sharing a
//! word, a resumed run starting without them) costs time only. They are
//! kept per particle id, read and written only while that particle makes
//! its trial, by the job that moves it.

use std::sync::atomic::{AtomicU64, Ordering};

/// Moves of the rule with a memory slot: x and y ±1, z −1, 0 or +1.
const SLOTS: usize = 12;
/// The blocking segments of one particle: twelve 16-bit indices in three
/// words.
const WORDS_PER_PARTICLE: usize = SLOTS.div_ceil(4);
/// No segment remembered.
const NONE: u16 = u16::MAX;

/// The sweep's hints for every particle id.
#[derive(Debug, Default)]
pub struct Hints {
    /// One bit per id: whether its last trial was accepted.
    falling: Vec<AtomicU64>,
    /// Per id, the blocking segment of each move (see [`slot`]).
    blockers: Vec<AtomicU64>,
}

impl Hints {
    /// Room for ids below `particles`; new ones enter falling, with no
    /// blocking segment known.
    pub fn grow(&mut self, particles: usize) {
        let words = particles.div_ceil(64);
        if self.falling.len() < words {
            self.falling.resize_with(words, || AtomicU64::new(!0));
        }
        let slots = particles * WORDS_PER_PARTICLE;
        if self.blockers.len() < slots {
            self.blockers.resize_with(slots, || AtomicU64::new(!0));
        }
    }

    /// Whether the last trial of `id` was accepted (false for an id beyond
    /// the hints: [`Hints::grow`] makes room for those that enter).
    #[inline]
    pub fn was_falling(&self, id: u32) -> bool {
        self.falling
            .get(id as usize / 64)
            .is_some_and(|w| w.load(Ordering::Relaxed) & 1 << (id % 64) != 0)
    }

    /// Records whether the trial of `id` was accepted, given what
    /// [`Hints::was_falling`] said. Another slab's particle may share the
    /// word: the bit is set or cleared atomically, and only when it changes.
    #[inline]
    pub fn set_falling(&self, id: u32, was: bool, accepted: bool) {
        if accepted == was {
            return;
        }
        if let Some(w) = self.falling.get(id as usize / 64) {
            let bit = 1u64 << (id % 64);
            if accepted {
                w.fetch_or(bit, Ordering::Relaxed);
            } else {
                w.fetch_and(!bit, Ordering::Relaxed);
            }
        }
    }

    /// The segment of the leading shell of move `d` that blocked the last
    /// trial of `id` that way, if one is remembered.
    #[inline]
    pub fn blocker(&self, id: u32, d: [i64; 3]) -> Option<usize> {
        let (word, shift) = self.place(id, d)?;
        let k = (word.load(Ordering::Relaxed) >> shift) as u16;
        (k != NONE).then_some(k as usize)
    }

    /// Remembers segment `k` as blocking move `d` of `id` (an index too
    /// large to hold is not remembered).
    #[inline]
    pub fn set_blocker(&self, id: u32, d: [i64; 3], k: usize) {
        if let Some((word, shift)) = self.place(id, d)
            && k < NONE as usize
        {
            // Only this particle's trial writes its words.
            let old = word.load(Ordering::Relaxed);
            let new = old & !(0xffff << shift) | (k as u64) << shift;
            word.store(new, Ordering::Relaxed);
        }
    }

    /// The voxel (from the anchor) that blocked the last turning trial of
    /// `id` by move `d`, if one is remembered, for a particle whose sprite
    /// starts at `lo` (a turning particle's slots hold voxels, not segment
    /// indices: its trials test a different sprite each time).
    #[inline]
    pub fn turn_blocker(&self, id: u32, d: [i64; 3], lo: [i64; 3]) -> Option<[i64; 3]> {
        let (word, shift) = self.place(id, d)?;
        let code = (word.load(Ordering::Relaxed) >> shift) as u16;
        (code != NONE).then(|| std::array::from_fn(|a| (code >> (5 * a) & 31) as i64 + lo[a] - 1))
    }

    /// Remembers voxel `v` (from the anchor) as blocking move `d` of the
    /// turning particle `id`, whose sprite starts at `lo`; a voxel outside
    /// `lo - 1 ..= lo + 30` on any axis is not remembered (5 bits an axis).
    #[inline]
    pub fn set_turn_blocker(&self, id: u32, d: [i64; 3], v: [i64; 3], lo: [i64; 3]) {
        let e: [i64; 3] = std::array::from_fn(|a| v[a] - lo[a] + 1);
        if e.iter().all(|&e| (0..32).contains(&e)) {
            self.set_blocker(id, d, (e[0] | e[1] << 5 | e[2] << 10) as usize);
        }
    }

    /// Asks the cache for the hints of `id` (both lines its three words
    /// may straddle, and its falling bit), which a trial a few particles
    /// later reads: kept by id, they lie scattered against the visiting
    /// order, and in a bed larger than the cache each read is a miss.
    #[inline]
    pub fn prefetch(&self, id: u32) {
        let at = id as usize * WORDS_PER_PARTICLE;
        if let (Some(first), Some(last)) = (
            self.blockers.get(at),
            self.blockers.get(at + WORDS_PER_PARTICLE - 1),
        ) {
            crate::raw::prefetch(first);
            crate::raw::prefetch(last);
        }
        if let Some(w) = self.falling.get(id as usize / 64) {
            crate::raw::prefetch(w);
        }
    }

    /// The word and bit offset of the slot of move `d` of `id`.
    #[inline]
    fn place(&self, id: u32, d: [i64; 3]) -> Option<(&AtomicU64, u32)> {
        let s = slot(d)?;
        let word = self
            .blockers
            .get(id as usize * WORDS_PER_PARTICLE + s / 4)?;
        Some((word, (s % 4) as u32 * 16))
    }
}

/// The slot of move `d`, if it is one of the rule's twelve.
#[inline]
fn slot(d: [i64; 3]) -> Option<usize> {
    let xy = match (d[0], d[1]) {
        (-1, -1) => 0,
        (-1, 1) => 1,
        (1, -1) => 2,
        (1, 1) => 3,
        _ => return None,
    };
    (-1..=1)
        .contains(&d[2])
        .then(|| xy * 3 + (d[2] + 1) as usize)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_move_of_each_particle_has_its_own_slot() {
        let mut h = Hints::default();
        h.grow(130);
        let moves: Vec<[i64; 3]> = [-1, 1]
            .into_iter()
            .flat_map(|x| {
                [-1, 1]
                    .into_iter()
                    .flat_map(move |y| (-1..=1).map(move |z| [x, y, z]))
            })
            .collect();
        assert_eq!(moves.len(), SLOTS);
        for id in [0u32, 1, 63, 64, 129] {
            for (i, &d) in moves.iter().enumerate() {
                assert_eq!(h.blocker(id, d), None);
                h.set_blocker(id, d, 500 * id as usize + i);
            }
        }
        for id in [0u32, 1, 63, 64, 129] {
            for (i, &d) in moves.iter().enumerate() {
                assert_eq!(h.blocker(id, d), Some(500 * id as usize + i));
            }
        }
        // Moves outside the rule, indices too large and unknown ids are
        // not remembered.
        h.set_blocker(2, [0, 1, -1], 5);
        assert_eq!(h.blocker(2, [0, 1, -1]), None);
        h.set_blocker(3, [1, 1, 1], 70_000);
        assert_eq!(h.blocker(3, [1, 1, 1]), None);
        assert_eq!(h.blocker(500, [1, 1, 1]), None);
        // A prefetch of any id, known or not, changes nothing.
        for id in [0, 129, 130, 500, u32::MAX] {
            h.prefetch(id);
        }
        assert_eq!(h.blocker(129, [1, 1, 1]), Some(500 * 129 + 11));
        // A turning particle's slots hold voxels near its sprite.
        let lo = [-12, -3, 0];
        assert_eq!(h.turn_blocker(120, [1, -1, 0], lo), None);
        h.set_turn_blocker(120, [1, -1, 0], [-13, 27, 5], lo);
        assert_eq!(h.turn_blocker(120, [1, -1, 0], lo), Some([-13, 27, 5]));
        h.set_turn_blocker(120, [1, -1, 1], [-14, 0, 0], lo);
        h.set_turn_blocker(120, [1, -1, 1], [0, 29, 0], lo);
        assert_eq!(h.turn_blocker(120, [1, -1, 1], lo), None);
        // Falling bits: new ids fall; a change is recorded, in its word only.
        assert!(h.was_falling(64) && !h.was_falling(10_000));
        h.set_falling(64, true, false);
        assert!(!h.was_falling(64) && h.was_falling(65) && h.was_falling(63));
        h.set_falling(64, false, true);
        assert!(h.was_falling(64));
    }
}
