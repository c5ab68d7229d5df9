//! The sprites of a run. A species that never turns has one sprite, with
//! its translation shells. A turning species has one sprite per orientation
//! it visits, re-voxelised from its reference (analytic shape, mesh or
//! voxel file; see [`crate::shape`]) at that orientation
//! (never from another map) when first needed, and kept in a cache that all
//! threads share. Sprites are pure functions of (species, orientation), so
//! what the cache holds never changes a result.
//!
//! The cache is a two-level table of `OnceLock`s indexed by orientation: a
//! lookup is two loads with no lock and no reference count; a miss builds
//! the sprite once (a thread racing for the same one waits for it). The
//! memory budget is enforced between steps, when nothing borrows a sprite:
//! over budget, the cache is emptied and refills on demand.

use crate::grid::Dims;
use crate::orient::RotationRule;
use crate::scene::Setup;
use crate::shape::ShapeSpec;
use crate::sprite::Sprite;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

/// Default memory budget of the rotated-sprite cache.
pub const DEFAULT_CACHE_BYTES: usize = 1 << 30;

/// Orientations per lazily allocated chunk of a table.
const CHUNK_BITS: u32 = 12;
/// Chunks in a table: orientation indices are below 2^27.
const CHUNKS: usize = 1 << (27 - CHUNK_BITS);

type Chunk = Box<[OnceLock<Box<Sprite>>]>;

/// The sprites of one turning species built so far, by orientation.
struct Table {
    chunks: Box<[OnceLock<Chunk>]>,
}

impl Table {
    /// A table for the orientations of `lattice`: only as many chunks as
    /// its largest index needs, so the many size classes of a turning
    /// species with a size distribution each keep a small table.
    fn new(lattice: &crate::orient::Lattice) -> Table {
        let top = lattice.n.saturating_sub(1);
        let largest = lattice.index([top, top, top]);
        let chunks = ((largest >> CHUNK_BITS) as usize + 1).min(CHUNKS);
        Table {
            chunks: (0..chunks).map(|_| OnceLock::new()).collect(),
        }
    }

    /// The sprite of `orient`, made by `build` (and announced to `built`)
    /// if it is not there yet.
    #[inline]
    fn get(
        &self,
        orient: u32,
        build: impl FnOnce() -> Sprite,
        built: impl FnOnce(&Sprite),
    ) -> &Sprite {
        // The hot path, a hit: two loads, kept apart from the building.
        if let Some(chunk) = self.chunks[(orient >> CHUNK_BITS) as usize].get()
            && let Some(s) = chunk[(orient & ((1 << CHUNK_BITS) - 1)) as usize].get()
        {
            return s;
        }
        self.build(orient, build, built)
    }

    /// [`Table::get`] on a miss.
    #[cold]
    #[inline(never)]
    fn build(
        &self,
        orient: u32,
        build: impl FnOnce() -> Sprite,
        built: impl FnOnce(&Sprite),
    ) -> &Sprite {
        let chunk = self.chunks[(orient >> CHUNK_BITS) as usize]
            .get_or_init(|| (0..1 << CHUNK_BITS).map(|_| OnceLock::new()).collect());
        let slot = &chunk[(orient & ((1 << CHUNK_BITS) - 1)) as usize];
        let mut fresh = false;
        let sprite = slot.get_or_init(|| {
            fresh = true;
            Box::new(build())
        });
        if fresh {
            built(sprite);
        }
        sprite
    }
}

/// How the cache has done so far.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct CacheStats {
    pub budget_bytes: usize,
    pub bytes: usize,
    pub peak_bytes: usize,
    /// Sprites in the cache now.
    pub sprites: usize,
    /// Sprites built since this process started the run.
    pub built: u64,
    /// Sprites dropped to keep within the budget.
    pub evictions: u64,
}

enum Entry {
    Fixed(Sprite),
    Turning {
        shape: ShapeSpec,
        rule: RotationRule,
        table: Table,
    },
}

/// Every species' sprites, and the reach of its particles in z and y.
pub struct Catalog {
    dims: Dims,
    entries: Vec<Entry>,
    /// Per species, the z offsets from the anchor that any orientation of
    /// the particle can cover, widened by the one voxel of a move.
    reach: Vec<(i64, i64)>,
    /// The same in y (for the sweep's strips, `engine/cells.rs`).
    reach_y: Vec<(i64, i64)>,
    budget: usize,
    bytes: AtomicUsize,
    peak: AtomicUsize,
    count: AtomicUsize,
    built: AtomicU64,
    evictions: u64,
}

impl Catalog {
    /// The sprites of `setup`'s classes in its box: a fixed class's sprite
    /// from its reference map, a turning class's table to fill on demand;
    /// `budget` bytes for the turned sprites.
    pub fn new(setup: &Setup, budget: usize) -> Catalog {
        let dims = setup.dims();
        let mut entries = Vec::new();
        let mut reach = Vec::new();
        let mut reach_y = Vec::new();
        for class in setup.classes() {
            match class.rule {
                None => {
                    let sprite = Sprite::new(&class.reference, &dims);
                    // A move shifts the sprite by at most one layer.
                    reach.push((sprite.full.lo[2] - 1, sprite.full.hi[2] + 1));
                    reach_y.push((sprite.full.lo[1] - 1, sprite.full.hi[1] + 1));
                    entries.push(Entry::Fixed(sprite));
                }
                Some(rule) => {
                    // Any orientation lies inside the bounding sphere about
                    // the reference box's centre; the margin of 2 covers the
                    // move and the voxel-centre rounding.
                    let shape = class.shape.clone();
                    let radius = shape.bounding_radius();
                    let about = |axis: usize| {
                        let centre = shape.extent()[axis].ceil().max(1.0) / 2.0;
                        (
                            (centre - radius).floor() as i64 - 2,
                            (centre + radius).ceil() as i64 + 2,
                        )
                    };
                    reach.push(about(2));
                    reach_y.push(about(1));
                    entries.push(Entry::Turning {
                        shape,
                        table: Table::new(&rule.lattice),
                        rule,
                    });
                }
            }
        }
        Catalog {
            dims,
            entries,
            reach,
            reach_y,
            budget,
            bytes: AtomicUsize::new(0),
            peak: AtomicUsize::new(0),
            count: AtomicUsize::new(0),
            built: AtomicU64::new(0),
            evictions: 0,
        }
    }

    /// Number of species.
    pub fn species(&self) -> usize {
        self.entries.len()
    }

    /// The rotation rule of `species`, if it turns.
    #[inline]
    pub fn rule(&self, species: u16) -> Option<&RotationRule> {
        match &self.entries[species as usize] {
            Entry::Fixed(_) => None,
            Entry::Turning { rule, .. } => Some(rule),
        }
    }

    /// The z offsets `[lo, hi)` from the anchor that a particle of
    /// `species` can touch in one step, in any orientation.
    #[inline]
    pub fn reach(&self, species: u16) -> (i64, i64) {
        self.reach[species as usize]
    }

    /// The y offsets `[lo, hi)` from the anchor that a particle of
    /// `species` can touch in one step, in any orientation.
    #[inline]
    pub fn reach_y(&self, species: u16) -> (i64, i64) {
        self.reach_y[species as usize]
    }

    /// The sprite of `species` at orientation `orient` (ignored for a fixed
    /// species).
    #[inline]
    pub fn get(&self, species: u16, orient: u32) -> &Sprite {
        match &self.entries[species as usize] {
            Entry::Fixed(s) => s,
            Entry::Turning { shape, rule, table } => table.get(
                orient,
                || {
                    Sprite::from_runs(
                        &shape.runs_rotated(&rule.lattice.matrix(orient)),
                        &self.dims,
                    )
                },
                |sprite| {
                    let size = sprite.bytes();
                    let now = self.bytes.fetch_add(size, Ordering::Relaxed) + size;
                    self.peak.fetch_max(now, Ordering::Relaxed);
                    self.count.fetch_add(1, Ordering::Relaxed);
                    self.built.fetch_add(1, Ordering::Relaxed);
                },
            ),
        }
    }

    /// Empties the cache if it holds more than its budget. It takes `&mut`,
    /// so no sprite is borrowed: the engine calls it between steps.
    pub fn enforce_budget(&mut self) {
        if *self.bytes.get_mut() <= self.budget {
            return;
        }
        for entry in &mut self.entries {
            if let Entry::Turning { table, rule, .. } = entry {
                *table = Table::new(&rule.lattice);
            }
        }
        self.evictions += *self.count.get_mut() as u64;
        *self.count.get_mut() = 0;
        *self.bytes.get_mut() = 0;
    }

    /// The cache's size and counters.
    pub fn stats(&self) -> CacheStats {
        CacheStats {
            budget_bytes: self.budget,
            bytes: self.bytes.load(Ordering::Relaxed),
            peak_bytes: self.peak.load(Ordering::Relaxed),
            sprites: self.count.load(Ordering::Relaxed),
            built: self.built.load(Ordering::Relaxed),
            evictions: self.evictions,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cache_builds_once_and_empties_over_budget() {
        let text = "[box]\nnx = 64\nny = 64\nnz = 64\n[[species]]\nshape = \"cuboid\"\nsize = [12, 6, 3]\ncount = 1\n\
                    [species.rotation]\nstep = 10\n";
        let setup = Setup::parse(text).unwrap();
        let mut catalog = Catalog::new(&setup, 5_000);
        let rule = *catalog.rule(0).unwrap();
        let a = catalog.get(0, rule.lattice.index([1, 2, 3])).voxels;
        assert_eq!(catalog.get(0, rule.lattice.index([1, 2, 3])).voxels, a);
        assert_eq!(catalog.stats().built, 1);
        for i in 0..30 {
            catalog.get(0, rule.lattice.index([i, 0, 0]));
        }
        let before = catalog.stats();
        assert!(before.bytes > 5_000, "{before:?}");
        catalog.enforce_budget();
        let after = catalog.stats();
        assert_eq!((after.sprites, after.bytes), (0, 0));
        assert_eq!(after.evictions, before.sprites as u64);
        // Rebuilt on demand, the same.
        assert_eq!(catalog.get(0, rule.lattice.index([1, 2, 3])).voxels, a);
    }
}
