//! The sprites of a run. A species that never turns has one sprite, with
//! its translation shells. A turning species has one sprite per orientation
//! it visits, re-voxelised from its analytic reference at that orientation
//! (never from another map) when first needed, and kept in a cache that all
//! threads share, within a memory budget. Sprites are pure functions of
//! (species, orientation), so what the cache holds never changes a result.

use crate::error::Result;
use crate::grid::Dims;
use crate::orient::RotationRule;
use crate::scene::Scene;
use crate::shape::ShapeSpec;
use crate::sprite::Sprite;
use std::collections::HashMap;
use std::ops::Deref;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, RwLock};

/// Default memory budget of the rotated-sprite cache.
pub const DEFAULT_CACHE_BYTES: usize = 1 << 30;

/// Shards of the cache, so threads rarely wait on one lock.
const SHARDS: usize = 64;

/// The sprite of a particle: borrowed for a fixed species, shared for a
/// turning one.
pub enum SpriteRef<'a> {
    Fixed(&'a Sprite),
    Cached(Arc<Sprite>),
}

impl Deref for SpriteRef<'_> {
    type Target = Sprite;
    fn deref(&self) -> &Sprite {
        match self {
            SpriteRef::Fixed(s) => s,
            SpriteRef::Cached(s) => s,
        }
    }
}

/// How the cache has done so far.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct CacheStats {
    pub budget_bytes: usize,
    pub bytes: usize,
    pub peak_bytes: usize,
    pub sprites: usize,
    pub hits: u64,
    pub misses: u64,
    pub evictions: u64,
}

enum Entry {
    Fixed(Sprite),
    Turning {
        shape: ShapeSpec,
        rule: RotationRule,
        shards: Vec<RwLock<HashMap<u32, Arc<Sprite>>>>,
    },
}

/// Every species' sprites, and the reach of its particles in z.
pub struct Catalog {
    dims: Dims,
    entries: Vec<Entry>,
    /// Per species, the z offsets from the anchor that any orientation of
    /// the particle can cover, widened by the one voxel of a move.
    reach: Vec<(i64, i64)>,
    budget: usize,
    bytes: AtomicUsize,
    peak: AtomicUsize,
    count: AtomicUsize,
    hits: AtomicU64,
    misses: AtomicU64,
    evictions: AtomicU64,
}

impl Catalog {
    /// The sprites of a validated scene in a box of `dims`.
    pub fn new(scene: &Scene, dims: Dims, budget: usize) -> Result<Catalog> {
        let mut entries = Vec::new();
        let mut reach = Vec::new();
        for i in 0..scene.species.len() {
            let shape = scene.shape_spec(i)?;
            match scene.rotation_rule(i)? {
                None => {
                    let sprite = Sprite::new(&shape.voxelise(), &dims);
                    reach.push((sprite.full.lo[2] - 1, sprite.full.hi[2] + 1));
                    entries.push(Entry::Fixed(sprite));
                }
                Some(rule) => {
                    // Any orientation lies inside the bounding sphere about
                    // the reference box's centre.
                    let centre = shape.extent()[2].ceil().max(1.0) / 2.0;
                    let radius = shape.extent().iter().map(|e| e * e).sum::<f64>().sqrt() / 2.0;
                    reach.push(((centre - radius).floor() as i64 - 2, (centre + radius).ceil() as i64 + 2));
                    let shards = (0..SHARDS).map(|_| RwLock::new(HashMap::new())).collect();
                    entries.push(Entry::Turning { shape, rule, shards });
                }
            }
        }
        Ok(Catalog {
            dims,
            entries,
            reach,
            budget,
            bytes: AtomicUsize::new(0),
            peak: AtomicUsize::new(0),
            count: AtomicUsize::new(0),
            hits: AtomicU64::new(0),
            misses: AtomicU64::new(0),
            evictions: AtomicU64::new(0),
        })
    }

    /// The largest extent along any axis of any particle in any orientation.
    pub fn largest_extent(&self) -> u32 {
        self.entries
            .iter()
            .map(|e| match e {
                Entry::Fixed(s) => s.extent.into_iter().max().unwrap_or(0),
                Entry::Turning { shape, .. } => {
                    shape.extent().iter().map(|e| e * e).sum::<f64>().sqrt().ceil() as u32
                }
            })
            .max()
            .unwrap_or(0)
    }

    /// Number of species.
    pub fn species(&self) -> usize {
        self.entries.len()
    }

    /// The rotation rule of `species`, if it turns.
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

    /// The sprite of `species` at orientation `orient` (ignored for a fixed
    /// species).
    #[inline]
    pub fn get(&self, species: u16, orient: u32) -> SpriteRef<'_> {
        match &self.entries[species as usize] {
            Entry::Fixed(s) => SpriteRef::Fixed(s),
            Entry::Turning { shape, rule, shards } => {
                SpriteRef::Cached(self.cached(shape, rule, &shards[orient as usize % SHARDS], orient))
            }
        }
    }

    fn cached(
        &self,
        shape: &ShapeSpec,
        rule: &RotationRule,
        shard: &RwLock<HashMap<u32, Arc<Sprite>>>,
        orient: u32,
    ) -> Arc<Sprite> {
        if let Some(s) = shard.read().expect("no thread panics holding the lock").get(&orient) {
            self.hits.fetch_add(1, Ordering::Relaxed);
            return Arc::clone(s);
        }
        self.misses.fetch_add(1, Ordering::Relaxed);
        let runs = shape.runs_rotated(&rule.lattice.matrix(orient));
        let sprite = Arc::new(Sprite::from_runs(&runs, &self.dims));
        let size = sprite.bytes();
        let mut map = shard.write().expect("no thread panics holding the lock");
        if let Some(s) = map.get(&orient) {
            return Arc::clone(s);
        }
        if self.bytes.load(Ordering::Relaxed) + size > self.budget && !map.is_empty() {
            // Over budget: drop this shard's sprites (those in use live on
            // in their particles' hands until the move is done).
            let freed: usize = map.values().map(|s| s.bytes()).sum();
            self.bytes.fetch_sub(freed, Ordering::Relaxed);
            self.count.fetch_sub(map.len(), Ordering::Relaxed);
            self.evictions.fetch_add(map.len() as u64, Ordering::Relaxed);
            map.clear();
        }
        map.insert(orient, Arc::clone(&sprite));
        let now = self.bytes.fetch_add(size, Ordering::Relaxed) + size;
        self.peak.fetch_max(now, Ordering::Relaxed);
        self.count.fetch_add(1, Ordering::Relaxed);
        sprite
    }

    /// The cache's size and counters.
    pub fn stats(&self) -> CacheStats {
        CacheStats {
            budget_bytes: self.budget,
            bytes: self.bytes.load(Ordering::Relaxed),
            peak_bytes: self.peak.load(Ordering::Relaxed),
            sprites: self.count.load(Ordering::Relaxed),
            hits: self.hits.load(Ordering::Relaxed),
            misses: self.misses.load(Ordering::Relaxed),
            evictions: self.evictions.load(Ordering::Relaxed),
        }
    }
}
