//! The bit-packed box: 1 bit per voxel on `u64` words, x fastest, each row
//! `(y, z)` padded to whole words, so that a z-layer — and so a slab of
//! layers — is one contiguous run of words:
//! `word(x, y, z) = (z·ny + y)·words_per_row + x/64`, bit `x % 64`.
//!
//! The words live in memory or in a memory-mapped file; both give the same
//! `&mut [u64]` and every operation goes through [`GridView`], a window of
//! whole z-layers that a thread can own, or of the rows of some layers of a
//! box that the sweep's jobs share as atomic words (a strip's rows are not
//! one run of words).
//!
//! What a view tests and draws is row segments ([`Seg`], [`SegList`], in
//! `segments.rs`), the grid's addressing unit; sprites are built of them.
//! A mapped box is created or opened only under the exclusive lock of the
//! run folder its file lies in ([`DirLock`]), which the soundness of the
//! map relies on.

use crate::error::{Error, Result};
use crate::fsio::lock::DirLock;
use crate::raw::MappedWords;
pub use crate::raw::{atomic_words, join_adjacent};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

mod segments;
mod surface;

pub use segments::{RowIndex, Seg, SegList, Uncovered};
pub use surface::{height_map, height_map_over};

/// Box size, row padding and boundaries: everything needed to address a
/// voxel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Dims {
    pub nx: u32,
    pub ny: u32,
    pub nz: u32,
    /// Words per row: `ceil(nx / 64)`.
    pub wpr: usize,
    pub periodic_x: bool,
    pub periodic_y: bool,
}

impl Dims {
    pub fn new(nx: u32, ny: u32, nz: u32, periodic_x: bool, periodic_y: bool) -> Dims {
        Dims {
            nx,
            ny,
            nz,
            wpr: (nx as usize).div_ceil(64),
            periodic_x,
            periodic_y,
        }
    }

    /// Words in one z-layer.
    pub fn layer_words(&self) -> usize {
        self.ny as usize * self.wpr
    }

    /// Words in the whole box.
    pub fn total_words(&self) -> usize {
        self.layer_words() * self.nz as usize
    }

    /// Bytes of the box: 1 bit per voxel plus row padding.
    pub fn bytes(&self) -> u64 {
        self.total_words() as u64 * 8
    }

    /// Voxels in the box.
    pub fn voxels(&self) -> u64 {
        self.nx as u64 * self.ny as u64 * self.nz as u64
    }

    /// Index of the word holding voxel (x, y, z) and the bit within it.
    pub fn locate(&self, x: u32, y: u32, z: u32) -> (usize, u32) {
        let row = (z as usize * self.ny as usize + y as usize) * self.wpr;
        (row + x as usize / 64, x % 64)
    }
}

/// Where the box words are kept.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Backing {
    /// A `Vec<u64>` in memory.
    Memory,
    /// A file memory-mapped read-write.
    Mapped(PathBuf),
}

enum Store {
    Memory(Vec<u64>),
    Mapped(MappedWords),
}

/// The whole box, or (for a rank of a distributed run) a window of its
/// whole layers from `z0` on.
pub struct Grid {
    dims: Dims,
    store: Store,
    /// First layer held: 0 for the whole box.
    z0: u32,
}

impl Grid {
    /// An empty box with the given backing. A mapped box's file must lie in
    /// the run folder whose exclusive `lock` the caller holds (see
    /// [`DirLock::check_holds`]): the map is sound only while no one else
    /// writes the file. An in-memory box needs no lock.
    pub fn new(dims: Dims, backing: &Backing, lock: Option<&DirLock>) -> Result<Grid> {
        let words = dims.total_words();
        let store = match backing {
            Backing::Memory => {
                let mut v = Vec::new();
                v.try_reserve_exact(words).map_err(|_| Error::TooLarge {
                    bytes: dims.bytes(),
                    message: "memory allocation failed; use the memory-mapped backing".into(),
                })?;
                v.resize(words, 0);
                Store::Memory(v)
            }
            Backing::Mapped(path) => {
                let lock = lock.ok_or_else(|| Error::Output {
                    path: path.clone(),
                    message: "cannot be memory-mapped without holding its run folder's lock".into(),
                })?;
                Store::Mapped(MappedWords::create(path, words, lock)?)
            }
        };
        Ok(Grid { dims, store, z0: 0 })
    }

    /// An empty in-memory box.
    pub fn in_memory(dims: Dims) -> Grid {
        Grid {
            dims,
            store: Store::Memory(vec![0; dims.total_words()]),
            z0: 0,
        }
    }

    /// The box of an existing run folder's file `path`, memory-mapped
    /// read-write with its contents kept. The file must hold exactly the
    /// words of `dims`; the error says its size and the size needed. The
    /// caller holds the folder's exclusive `lock` ([`DirLock::check_holds`]).
    pub fn open_mapped(dims: Dims, path: &Path, lock: &DirLock) -> Result<Grid> {
        let store = MappedWords::open(path, dims.total_words(), lock)?;
        Ok(Grid {
            dims,
            store: Store::Mapped(store),
            z0: 0,
        })
    }

    /// The box of an existing run folder's file `path`, mapped privately
    /// (copy-on-write: read from the file as touched, never written to it),
    /// for a command that only reads the folder. The file must hold exactly
    /// the words of `dims`. The caller holds the folder's exclusive `lock`.
    pub fn open_private(dims: Dims, path: &Path, lock: &DirLock) -> Result<Grid> {
        let store = MappedWords::open_private(path, dims.total_words(), lock)?;
        Ok(Grid {
            dims,
            store: Store::Mapped(store),
            z0: 0,
        })
    }

    /// An empty box memory-mapped to a new *sparse* file `path`: its blocks
    /// are not reserved, so only the pages written take disk space. For
    /// tests of boxes larger than a disk would hold; a run uses
    /// [`Grid::new`], which reserves them. The caller holds the folder's
    /// exclusive `lock` ([`DirLock::check_holds`]).
    pub fn create_sparse(dims: Dims, path: &Path, lock: &DirLock) -> Result<Grid> {
        let store = MappedWords::create_sparse(path, dims.total_words(), lock)?;
        Ok(Grid {
            dims,
            store: Store::Mapped(store),
            z0: 0,
        })
    }

    /// An empty in-memory window of the box's layers `[z0, z1)`: its words
    /// are those layers only, and its views address them by absolute z.
    /// The words are the allocator's zeroed memory, not written: a page no
    /// one writes (the rows of a window that a rank does not hold) takes no
    /// memory.
    pub fn window(dims: Dims, z0: u32, z1: u32) -> Result<Grid> {
        debug_assert!(z0 <= z1 && z1 <= dims.nz);
        let words = (z1 - z0) as usize * dims.layer_words();
        let v = crate::raw::zeroed_words(words).ok_or_else(|| Error::TooLarge {
            bytes: words as u64 * 8,
            message: "memory allocation failed for this rank's layers".into(),
        })?;
        Ok(Grid {
            dims,
            store: Store::Memory(v),
            z0,
        })
    }

    pub fn dims(&self) -> Dims {
        self.dims
    }

    /// First layer held (0 unless a [`Grid::window`]).
    pub fn z0(&self) -> u32 {
        self.z0
    }

    /// Whether the words are memory-mapped.
    pub fn is_mapped(&self) -> bool {
        matches!(self.store, Store::Mapped(_))
    }

    pub fn words(&self) -> &[u64] {
        match &self.store {
            Store::Memory(v) => v,
            Store::Mapped(m) => m.words(),
        }
    }

    pub fn words_mut(&mut self) -> &mut [u64] {
        match &mut self.store {
            Store::Memory(v) => v,
            Store::Mapped(m) => m.words_mut(),
        }
    }

    /// A view of the whole box.
    pub fn view(&mut self) -> GridView<'_> {
        let (dims, z0) = (self.dims, self.z0);
        GridView::new(dims, z0, self.words_mut())
    }

    /// Whether voxel (x, y, z) is solid.
    pub fn get(&self, x: u32, y: u32, z: u32) -> bool {
        let (w, b) = self.dims.locate(x, y, z - self.z0);
        self.words()[w] >> b & 1 == 1
    }

    /// Sets voxel (x, y, z) solid or void.
    pub fn put(&mut self, x: u32, y: u32, z: u32, solid: bool) {
        let (w, b) = self.dims.locate(x, y, z - self.z0);
        let word = &mut self.words_mut()[w];
        if solid {
            *word |= 1 << b;
        } else {
            *word &= !(1 << b);
        }
    }

    /// Solid voxels in the whole box.
    pub fn count_solid(&self) -> u64 {
        self.words().iter().map(|w| w.count_ones() as u64).sum()
    }

    /// Writes the words to `path` as little-endian `u64`. A mapped box is
    /// flushed to its own file instead when `path` is that file.
    pub fn save(&self, path: &Path) -> Result<()> {
        match &self.store {
            Store::Mapped(m) => m.flush().map_err(|e| Error::io(path, e)),
            Store::Memory(v) => {
                let bytes: &[u8] = bytemuck::cast_slice(v);
                std::fs::write(path, bytes).map_err(|e| Error::io(path, e))
            }
        }
    }
}

/// A window of the box for the time of a sweep: whole z-layers `[z0, z1)`
/// owned as one run of words, or the rows `[y0, y1)` of those layers of a
/// box shared as atomic words with jobs that touch other rows or layers at
/// the same time (a strip, `engine/cells.rs`). Coordinates passed in are
/// absolute.
pub struct GridView<'a> {
    dims: Dims,
    z0: u32,
    z1: u32,
    words: Window<'a>,
}

/// The words a view works on.
enum Window<'a> {
    /// Whole layers `z0..z1`, one after the other, owned.
    Layers(&'a mut [u64]),
    /// The box from layer `base` on (0: the whole box) as atomic words, of
    /// which the view may touch rows `y0..y1` of layers `z0..z1`.
    Shared {
        base: u32,
        y0: u32,
        y1: u32,
        words: &'a [AtomicU64],
    },
}

/// A view's words as [`GridView::unwrapped`] lends them.
pub enum RawWords<'v> {
    /// Whole layers, owned.
    Owned(&'v mut [u64]),
    /// The box shared with other jobs as atomic words (see
    /// [`GridView::shared`]).
    Shared(&'v [AtomicU64]),
}

/// Reading and flipping box words one at a time, on owned or shared words
/// (a shared word is touched by no other job meanwhile: relaxed loads and
/// stores).
pub trait RowWords {
    fn load(&self, idx: usize) -> u64;
    fn xor(&mut self, idx: usize, mask: u64);
}

impl RowWords for &mut [u64] {
    #[inline(always)]
    fn load(&self, idx: usize) -> u64 {
        self[idx]
    }

    #[inline(always)]
    fn xor(&mut self, idx: usize, mask: u64) {
        self[idx] ^= mask;
    }
}

impl RowWords for &[AtomicU64] {
    #[inline(always)]
    fn load(&self, idx: usize) -> u64 {
        self[idx].load(Ordering::Relaxed)
    }

    #[inline(always)]
    fn xor(&mut self, idx: usize, mask: u64) {
        let w = &self[idx];
        w.store(w.load(Ordering::Relaxed) ^ mask, Ordering::Relaxed);
    }
}

impl<'a> GridView<'a> {
    /// A view of the layers starting at `z0` held in `words`.
    pub fn new(dims: Dims, z0: u32, words: &'a mut [u64]) -> GridView<'a> {
        debug_assert_eq!(words.len() % dims.layer_words(), 0);
        let z1 = z0 + (words.len() / dims.layer_words()) as u32;
        GridView {
            dims,
            z0,
            z1,
            words: Window::Layers(words),
        }
    }

    /// A view of rows `y0..y1` of layers `z0..z1` of the box `words` (from
    /// layer 0, shared: [`crate::raw::atomic_words`]). What it tests and
    /// draws must lie inside those layers and, unless the rows are all of
    /// them, inside those rows without wrapping in y (a job's particles
    /// do); anything else panics. Jobs sharing the box at the same time
    /// must touch disjoint words for the result not to depend on timing.
    pub fn shared(
        dims: Dims,
        layers: (u32, u32),
        rows: (u32, u32),
        words: &'a [AtomicU64],
    ) -> GridView<'a> {
        GridView::shared_from(dims, 0, layers, rows, words)
    }

    /// [`GridView::shared`] over words that hold the layers from `base` on
    /// (a rank's window of the box, [`Grid::window`]).
    pub fn shared_from(
        dims: Dims,
        base: u32,
        (z0, z1): (u32, u32),
        (y0, y1): (u32, u32),
        words: &'a [AtomicU64],
    ) -> GridView<'a> {
        assert!(base <= z0 && z0 <= z1);
        assert!((z1 - base) as usize * dims.layer_words() <= words.len());
        assert!(y0 < y1 && y1 <= dims.ny);
        GridView {
            dims,
            z0,
            z1,
            words: Window::Shared {
                base,
                y0,
                y1,
                words,
            },
        }
    }

    pub fn dims(&self) -> Dims {
        self.dims
    }

    /// First layer of the view.
    pub fn z0(&self) -> u32 {
        self.z0
    }

    /// One past the last layer of the view.
    pub fn z1(&self) -> u32 {
        self.z1
    }

    /// The view's words and the index of the word of offset 0 of the row
    /// of `origin`, when voxels `lo..hi` from `origin` stay inside the box
    /// on x, inside the view's rows (the whole box's without wrapping) and
    /// inside the view's layers; `None` otherwise. The seam for a pass over
    /// segments of another kind than [`SegList`]'s (the one-pass move of
    /// `engine::motion`), on owned or shared words alike.
    #[inline]
    pub fn unwrapped(
        &mut self,
        lo: [i64; 3],
        hi: [i64; 3],
        origin: [i64; 3],
    ) -> Option<(RawWords<'_>, i64)> {
        let d = self.dims;
        let [ox, oy, oz] = origin;
        let (y0, y1, first) = match &self.words {
            Window::Layers(_) => (0, d.ny, self.z0),
            Window::Shared { base, y0, y1, .. } => (*y0, *y1, *base),
        };
        let inside = ox + lo[0] >= 0
            && ox + hi[0] <= d.nx as i64
            && oy + lo[1] >= y0 as i64
            && oy + hi[1] <= y1 as i64
            && oz + lo[2] >= self.z0 as i64
            && oz + hi[2] <= self.z1 as i64;
        if !inside {
            return None;
        }
        let base = ((oz - first as i64) * d.ny as i64 + oy) * d.wpr as i64;
        let words = match &mut self.words {
            Window::Layers(words) => RawWords::Owned(words),
            Window::Shared { words, .. } => RawWords::Shared(words),
        };
        Some((words, base))
    }

    /// The index of the word holding voxel `v` and its bit, wrapped on
    /// periodic axes, when `v` lies inside the view's rows and layers;
    /// `None` otherwise.
    #[inline]
    fn word_of(&self, v: [i64; 3]) -> Option<(usize, u32)> {
        let d = self.dims;
        let wrap = |v: i64, n: u32, periodic: bool| {
            if periodic { v.rem_euclid(n as i64) } else { v }
        };
        let (x, y, z) = (
            wrap(v[0], d.nx, d.periodic_x),
            wrap(v[1], d.ny, d.periodic_y),
            v[2],
        );
        let (y0, y1, first) = match &self.words {
            Window::Layers(_) => (0, d.ny, self.z0),
            Window::Shared { base, y0, y1, .. } => (*y0, *y1, *base),
        };
        let inside = (0..d.nx as i64).contains(&x)
            && (y0 as i64..y1 as i64).contains(&y)
            && (self.z0 as i64..self.z1 as i64).contains(&z);
        inside.then(|| {
            let idx = ((z - first as i64) * d.ny as i64 + y) * d.wpr as i64 + (x >> 6);
            (idx as usize, (x & 63) as u32)
        })
    }

    /// Whether voxel `v` is solid, wrapped on periodic axes; `None` when it
    /// lies outside the view's rows and layers.
    #[inline]
    pub fn solid_at(&self, v: [i64; 3]) -> Option<bool> {
        let (idx, bit) = self.word_of(v)?;
        let word = match &self.words {
            Window::Layers(words) => *words.get(idx)?,
            Window::Shared { words, .. } => words.get(idx)?.load(Ordering::Relaxed),
        };
        Some(word >> bit & 1 == 1)
    }

    /// [`GridView::hits_mapped`], and where: a solid voxel among the tested
    /// ones of the first segment found solid, from `origin` (lowest x
    /// first), if the test hit.
    #[inline]
    pub fn first_hit_mapped(
        &mut self,
        segs: &SegList,
        origin: [i64; 3],
        mut bits_of: impl FnMut(&Seg) -> u64,
    ) -> Option<[i64; 3]> {
        // The segment being tested, with its tested bits: the last one
        // asked for is the one that hit.
        let last = std::cell::Cell::new((0u64, [0i64; 3]));
        let hit = self.hits_mapped(segs, origin, |s| {
            let bits = bits_of(s);
            last.set((bits, [s.x as i64, s.dy as i64, s.dz as i64]));
            bits
        });
        if !hit {
            return None;
        }
        let (mut bits, at) = last.get();
        while bits != 0 {
            let v = [at[0] + bits.trailing_zeros() as i64, at[1], at[2]];
            if self.solid_at([origin[0] + v[0], origin[1] + v[1], origin[2] + v[2]]) == Some(true) {
                return Some(v);
            }
            bits &= bits - 1;
        }
        // Not reached: the segment hit, so one of its tested voxels is solid.
        Some(at)
    }

    /// Whether any voxel of `segs` placed at `origin` is solid.
    #[inline]
    pub fn hits(&mut self, segs: &SegList, origin: [i64; 3]) -> bool {
        self.visit::<false>(segs, origin, |w, m| *w & m != 0)
    }

    /// Makes every voxel of `segs` at `origin` solid.
    #[inline]
    pub fn draw(&mut self, segs: &SegList, origin: [i64; 3]) {
        self.visit::<true>(segs, origin, |w, m| {
            *w |= m;
            false
        });
    }

    /// Makes every voxel of `segs` at `origin` solid; returns whether any
    /// was already (one pass for [`GridView::hits`] then
    /// [`GridView::draw`]).
    #[inline]
    pub fn draw_hits(&mut self, segs: &SegList, origin: [i64; 3]) -> bool {
        let mut hit = false;
        self.visit::<true>(segs, origin, |w, m| {
            hit |= *w & m != 0;
            *w |= m;
            false
        });
        hit
    }

    /// Makes every voxel of `segs` at `origin` solid if none of them is,
    /// in one pass that tests and sets each word in turn; on a collision
    /// the words set so far are cleared again (their voxels were void), so
    /// the box is as before. Whether it drew: the outcome and the box of
    /// [`GridView::hits`] then [`GridView::draw`].
    #[inline]
    pub fn draw_if_clear(&mut self, segs: &SegList, origin: [i64; 3]) -> bool {
        let mut drawn = 0usize;
        let hit = self.visit::<true>(segs, origin, |w, m| {
            if *w & m != 0 {
                return true;
            }
            *w |= m;
            drawn += 1;
            false
        });
        if hit {
            // The same words in the same order: the first `drawn` of them.
            self.visit::<true>(segs, origin, |w, m| {
                if drawn == 0 {
                    return true;
                }
                *w &= !m;
                drawn -= 1;
                false
            });
        }
        !hit
    }

    /// Makes every voxel of `segs` at `origin` void.
    #[inline]
    pub fn erase(&mut self, segs: &SegList, origin: [i64; 3]) {
        self.visit::<true>(segs, origin, |w, m| {
            *w &= !m;
            false
        });
    }

    /// Flips every voxel of `segs` at `origin`: solid to void, void to
    /// solid.
    #[inline]
    pub fn flip(&mut self, segs: &SegList, origin: [i64; 3]) {
        self.visit::<true>(segs, origin, |w, m| {
            *w ^= m;
            false
        });
    }

    /// Calls `f(word, mask)` for each box word the segments touch at
    /// `origin` (wrapping periodic axes), until `f` returns true; `WRITE`
    /// when `f` may change a word. The segments must lie within the view's
    /// layers.
    #[inline(always)]
    fn visit<const WRITE: bool>(
        &mut self,
        segs: &SegList,
        origin: [i64; 3],
        f: impl FnMut(&mut u64, u64) -> bool,
    ) -> bool {
        self.visit_mapped::<WRITE>(segs, origin, |s| s.bits, f)
    }

    /// Whether any voxel of `bits_of(seg)`, for the segments of `segs` in
    /// order, placed at `origin`, is solid. `bits_of` may drop voxels of a
    /// segment (returning 0 skips it): a turn tests only the voxels its old
    /// footprint does not cover (see `SegList::uncovered`).
    #[inline]
    pub fn hits_mapped(
        &mut self,
        segs: &SegList,
        origin: [i64; 3],
        bits_of: impl FnMut(&Seg) -> u64,
    ) -> bool {
        self.visit_mapped::<false>(segs, origin, bits_of, |w, m| *w & m != 0)
    }

    /// [`GridView::visit`] with each segment's bits given by `bits_of`,
    /// called once per segment in order.
    #[inline(always)]
    fn visit_mapped<const WRITE: bool>(
        &mut self,
        segs: &SegList,
        origin: [i64; 3],
        bits_of: impl FnMut(&Seg) -> u64,
        f: impl FnMut(&mut u64, u64) -> bool,
    ) -> bool {
        let d = self.dims;
        let [_, oy, oz] = origin;
        let inside_z = oz + segs.lo[2] >= self.z0 as i64 && oz + segs.hi[2] <= self.z1 as i64;
        match &mut self.words {
            Window::Layers(words) => {
                debug_assert!(inside_z);
                visit_words::<WRITE>(d, self.z0, &mut **words, segs, origin, bits_of, f)
            }
            Window::Shared {
                base,
                y0,
                y1,
                words,
            } => {
                assert!(inside_z, "a job's particle reaches past its layers");
                let whole = (*y0, *y1) == (0, d.ny);
                assert!(
                    whole || (oy + segs.lo[1] >= *y0 as i64 && oy + segs.hi[1] <= *y1 as i64),
                    "a strip's particle reaches past its rows"
                );
                visit_words::<WRITE>(d, *base, *words, segs, origin, bits_of, f)
            }
        }
    }
}

/// Box words a view reads and writes one at a time.
trait Words {
    /// `f(word, mask)` on word `idx`, which `f` changes only if `WRITE`;
    /// returns what `f` does.
    fn apply<const WRITE: bool>(
        &mut self,
        idx: usize,
        mask: u64,
        f: &mut impl FnMut(&mut u64, u64) -> bool,
    ) -> bool;
}

impl Words for &mut [u64] {
    #[inline(always)]
    fn apply<const WRITE: bool>(
        &mut self,
        idx: usize,
        mask: u64,
        f: &mut impl FnMut(&mut u64, u64) -> bool,
    ) -> bool {
        f(&mut self[idx], mask)
    }
}

impl Words for &[AtomicU64] {
    /// A relaxed load, and a relaxed store if `f` writes: no other job
    /// touches the word meanwhile.
    #[inline(always)]
    fn apply<const WRITE: bool>(
        &mut self,
        idx: usize,
        mask: u64,
        f: &mut impl FnMut(&mut u64, u64) -> bool,
    ) -> bool {
        let word = &self[idx];
        let mut value = word.load(Ordering::Relaxed);
        let stop = f(&mut value, mask);
        if WRITE {
            word.store(value, Ordering::Relaxed);
        }
        stop
    }
}

/// Calls `f(word, mask)` for each box word the segments touch at `origin`
/// (wrapping periodic axes), until `f` returns true, in `words`, whose
/// first word is that of layer `z0`. The segments must lie within the
/// layers `words` holds.
#[inline(always)]
fn visit_words<const WRITE: bool>(
    d: Dims,
    z0: u32,
    mut words: impl Words,
    segs: &SegList,
    origin: [i64; 3],
    mut bits_of: impl FnMut(&Seg) -> u64,
    mut f: impl FnMut(&mut u64, u64) -> bool,
) -> bool {
    let (nx, ny) = (d.nx as i64, d.ny as i64);
    let [ox, oy, oz] = origin;
    let inside = ox + segs.lo[0] >= 0
        && ox + segs.hi[0] <= nx
        && oy + segs.lo[1] >= 0
        && oy + segs.hi[1] <= ny;
    let wpr = d.wpr as i64;
    if inside {
        let base = ((oz - z0 as i64) * ny + oy) * wpr;
        for s in &segs.segs {
            let bits = bits_of(s);
            if bits == 0 {
                continue;
            }
            let x = ox + s.x as i64;
            let idx = (base + s.row_off + (x >> 6)) as usize;
            let sh = (x & 63) as u32;
            if words.apply::<WRITE>(idx, bits << sh, &mut f) {
                return true;
            }
            // The part that spills into the next word; 0 when sh = 0.
            let hi = (bits >> 1) >> (63 - sh);
            if hi != 0 && words.apply::<WRITE>(idx + 1, hi, &mut f) {
                return true;
            }
        }
        return false;
    }
    // Wrapping on y only: the same with the row moved by a layer where
    // it wraps (no segment can wrap twice).
    let x_inside = ox + segs.lo[0] >= 0 && ox + segs.hi[0] <= nx;
    if x_inside && oy + segs.lo[1] >= -ny && oy + segs.hi[1] <= 2 * ny {
        let base = ((oz - z0 as i64) * ny + oy) * wpr;
        let layer = ny * wpr;
        for s in &segs.segs {
            let bits = bits_of(s);
            if bits == 0 {
                continue;
            }
            let y = oy + s.dy as i64;
            let wrap = if y < 0 {
                layer
            } else if y >= ny {
                -layer
            } else {
                0
            };
            let x = ox + s.x as i64;
            let idx = (base + s.row_off + wrap + (x >> 6)) as usize;
            let sh = (x & 63) as u32;
            if words.apply::<WRITE>(idx, bits << sh, &mut f) {
                return true;
            }
            let hi = (bits >> 1) >> (63 - sh);
            if hi != 0 && words.apply::<WRITE>(idx + 1, hi, &mut f) {
                return true;
            }
        }
        return false;
    }
    // Wrapping. A list that spans at most one box length each way (every
    // sprite of a valid scene) wraps with one division per list and a
    // compare per segment; any other by a division per segment.
    let short = segs.lo[0] >= -nx && segs.hi[0] <= nx && segs.lo[1] >= -ny && segs.hi[1] <= ny;
    let (x0, y0) = (ox.rem_euclid(nx), oy.rem_euclid(ny));
    // `v` in `-n..2n` into `0..n`.
    let once = |v: i64, n: i64| {
        if v < 0 {
            v + n
        } else if v >= n {
            v - n
        } else {
            v
        }
    };
    for s in &segs.segs {
        let seg_bits = bits_of(s);
        if seg_bits == 0 {
            continue;
        }
        let (x, y) = if short {
            (once(x0 + s.x as i64, nx), once(y0 + s.dy as i64, ny))
        } else {
            (
                (ox + s.x as i64).rem_euclid(nx),
                (oy + s.dy as i64).rem_euclid(ny),
            )
        };
        let z = oz + s.dz as i64 - z0 as i64;
        let row = (z * ny + y) * wpr;
        let width = 64 - seg_bits.leading_zeros() as i64;
        let pieces = if x + width <= nx {
            [(x, seg_bits), (0, 0)]
        } else {
            let n1 = (nx - x) as u32;
            [(x, seg_bits & ((1u64 << n1) - 1)), (0, seg_bits >> n1)]
        };
        for (x, bits) in pieces {
            if bits == 0 {
                continue;
            }
            let idx = (row + (x >> 6)) as usize;
            let sh = (x & 63) as u32;
            if words.apply::<WRITE>(idx, bits << sh, &mut f) {
                return true;
            }
            let hi = (bits >> 1) >> (63 - sh);
            if hi != 0 && words.apply::<WRITE>(idx + 1, hi, &mut f) {
                return true;
            }
        }
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{below, stream};
    use crate::shape::ShapeSpec;
    use crate::sprite::Sprite;

    /// The voxels of `segs` at `origin`, wrapped on x and y, one by one.
    fn voxels_of(d: &Dims, segs: &SegList, origin: [i64; 3]) -> Vec<(u32, u32, u32)> {
        let mut out = Vec::new();
        for s in &segs.segs {
            for b in 0..64 {
                if s.bits >> b & 1 == 1 {
                    let x = (origin[0] + s.x as i64 + b).rem_euclid(d.nx as i64);
                    let y = (origin[1] + s.dy as i64).rem_euclid(d.ny as i64);
                    out.push((x as u32, y as u32, (origin[2] + s.dz as i64) as u32));
                }
            }
        }
        out.sort_unstable();
        out
    }

    #[test]
    fn draw_if_clear_equals_hits_then_draw_with_wrapping() {
        let mut rng = stream(12, 0, 0);
        let (mut drew, mut refused) = (0, 0);
        for (nx, ny, periodic) in [(100, 37, true), (70, 40, false)] {
            let dims = Dims::new(nx, ny, 30, periodic, periodic);
            let sprite = Sprite::new(&ShapeSpec::Sphere { diameter: 9.0 }.voxelise(), &dims);
            for trial in 0..200 {
                let mut grid = Grid::in_memory(dims);
                // Clutter of single voxels, denser trial by trial.
                for _ in 0..trial * 3 {
                    let (x, y, z) = (
                        below(&mut rng, nx as u64),
                        below(&mut rng, ny as u64),
                        below(&mut rng, 30),
                    );
                    grid.put(x as u32, y as u32, z as u32, true);
                }
                let mut span = |n: u32| {
                    if periodic {
                        below(&mut rng, 3 * n as u64) as i64 - n as i64
                    } else {
                        below(&mut rng, (n - 9) as u64) as i64
                    }
                };
                let (ox, oy) = (span(nx), span(ny));
                let origin = [ox, oy, below(&mut rng, 20) as i64];
                let mut reference = Grid::in_memory(dims);
                reference.words_mut().copy_from_slice(grid.words());
                let clear = !reference.view().hits(&sprite.full, origin);
                if clear {
                    reference.view().draw(&sprite.full, origin);
                    drew += 1;
                } else {
                    refused += 1;
                }
                assert_eq!(grid.view().draw_if_clear(&sprite.full, origin), clear);
                assert_eq!(grid.words(), reference.words(), "{origin:?}");
            }
        }
        assert!(drew > 50 && refused > 50, "{drew} {refused}");
    }

    #[test]
    fn draw_hits_flip_and_erase_match_voxel_by_voxel_with_wrapping() {
        let mut rng = stream(11, 0, 0);
        // Boxes narrower and wider than a word, and one just one voxel
        // larger than the sprites (the smallest a scene allows).
        for (nx, ny) in [(100, 37), (128, 64), (70, 90), (67, 18)] {
            let dims = Dims::new(nx, ny, 40, true, true);
            for spec in [
                ShapeSpec::Sphere { diameter: 16.0 },
                ShapeSpec::Cuboid {
                    size: [66.0, 3.0, 2.0],
                },
                ShapeSpec::Ellipsoid {
                    size: [9.0, 5.0, 3.0],
                },
            ] {
                let sprite = Sprite::new(&spec.voxelise(), &dims);
                let lists = std::iter::once(&sprite.full)
                    .chain(&sprite.lead)
                    .chain(&sprite.trail)
                    .chain(&sprite.change);
                for list in lists.filter(|l| !l.segs.is_empty()) {
                    for _ in 0..3 {
                        // Origins well outside 0..n too, to take every path.
                        let ox = below(&mut rng, 3 * nx as u64) as i64 - nx as i64;
                        let oy = below(&mut rng, 3 * ny as u64) as i64 - ny as i64;
                        let oz = 1 - list.lo[2] + below(&mut rng, 20) as i64;
                        let origin = [ox, oy, oz];
                        let want = voxels_of(&dims, list, origin);
                        let mut grid = Grid::in_memory(dims);
                        grid.view().draw(list, origin);
                        assert_eq!(
                            grid.count_solid(),
                            want.len() as u64,
                            "{spec:?} at {origin:?}"
                        );
                        assert!(
                            want.iter().all(|&(x, y, z)| grid.get(x, y, z)),
                            "{spec:?} at {origin:?}"
                        );
                        // A single solid voxel is hit exactly when it is one of the list's.
                        for _ in 0..20 {
                            let mut probe = Grid::in_memory(dims);
                            let v = if below(&mut rng, 2) == 0 {
                                want[below(&mut rng, want.len() as u64) as usize]
                            } else {
                                let x = below(&mut rng, nx as u64) as u32;
                                let y = below(&mut rng, ny as u64) as u32;
                                (x, y, (oz + list.lo[2]) as u32 + below(&mut rng, 3) as u32)
                            };
                            probe.put(v.0, v.1, v.2, true);
                            let hit = probe.view().hits(list, origin);
                            assert_eq!(
                                hit,
                                want.binary_search(&v).is_ok(),
                                "{spec:?} at {origin:?}, {v:?}"
                            );
                        }
                        grid.view().flip(list, origin);
                        assert_eq!(grid.count_solid(), 0);
                        grid.view().flip(list, origin);
                        grid.view().erase(list, origin);
                        assert_eq!(grid.count_solid(), 0);
                    }
                }
            }
        }
    }
}
