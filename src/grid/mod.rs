//! The bit-packed box: 1 bit per voxel on `u64` words, x fastest, each row
//! `(y, z)` padded to whole words, so that a z-layer — and so a slab of
//! layers — is one contiguous run of words:
//! `word(x, y, z) = (z·ny + y)·words_per_row + x/64`, bit `x % 64`.
//!
//! The words live in memory or in a memory-mapped file; both give the same
//! `&mut [u64]` and every operation goes through [`GridView`], a window of
//! whole z-layers that a thread can own.
//!
//! What a view tests and draws is row segments ([`Seg`], [`SegList`], in
//! `segments.rs`), the grid's addressing unit; sprites are built of them.
//! A mapped box is created or opened only under the exclusive lock of the
//! run folder its file lies in ([`DirLock`]), which the soundness of the
//! map relies on.

use crate::error::{Error, Result};
use crate::fsio::lock::DirLock;
use crate::raw::MappedWords;
pub use crate::raw::join_adjacent;
use std::path::{Path, PathBuf};

mod segments;
mod surface;

pub use segments::{Seg, SegList, Uncovered};
pub use surface::height_map;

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

/// The whole box.
pub struct Grid {
    dims: Dims,
    store: Store,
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
        Ok(Grid { dims, store })
    }

    /// An empty in-memory box.
    pub fn in_memory(dims: Dims) -> Grid {
        Grid {
            dims,
            store: Store::Memory(vec![0; dims.total_words()]),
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
        })
    }

    pub fn dims(&self) -> Dims {
        self.dims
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
        let dims = self.dims;
        GridView::new(dims, 0, self.words_mut())
    }

    /// Whether voxel (x, y, z) is solid.
    pub fn get(&self, x: u32, y: u32, z: u32) -> bool {
        let (w, b) = self.dims.locate(x, y, z);
        self.words()[w] >> b & 1 == 1
    }

    /// Sets voxel (x, y, z) solid or void.
    pub fn put(&mut self, x: u32, y: u32, z: u32, solid: bool) {
        let (w, b) = self.dims.locate(x, y, z);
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

/// A window of whole z-layers `[z0, z0 + layers)` of the box, owning its
/// words for the time of a sweep. Coordinates passed in are absolute.
pub struct GridView<'a> {
    dims: Dims,
    z0: u32,
    words: &'a mut [u64],
}

impl<'a> GridView<'a> {
    /// A view of the layers starting at `z0` held in `words`.
    pub fn new(dims: Dims, z0: u32, words: &'a mut [u64]) -> GridView<'a> {
        debug_assert_eq!(words.len() % dims.layer_words(), 0);
        GridView { dims, z0, words }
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
        self.z0 + (self.words.len() / self.dims.layer_words()) as u32
    }

    /// The view's words and the index of the word of offset 0 of the row
    /// of `origin`, when voxels `lo..hi` from `origin` stay inside the box
    /// on x and y (no wrapping) and inside the view's layers; `None`
    /// otherwise. The seam for a pass over segments of another kind than
    /// [`SegList`]'s (the one-pass move of `engine::motion`).
    #[inline]
    pub fn unwrapped(
        &mut self,
        lo: [i64; 3],
        hi: [i64; 3],
        origin: [i64; 3],
    ) -> Option<(&mut [u64], i64)> {
        let d = self.dims;
        let [ox, oy, oz] = origin;
        let inside = ox + lo[0] >= 0
            && ox + hi[0] <= d.nx as i64
            && oy + lo[1] >= 0
            && oy + hi[1] <= d.ny as i64
            && oz + lo[2] >= self.z0 as i64
            && oz + hi[2] <= self.z1() as i64;
        let base = ((oz - self.z0 as i64) * d.ny as i64 + oy) * d.wpr as i64;
        inside.then_some((&mut *self.words, base))
    }

    /// Whether any voxel of `segs` placed at `origin` is solid.
    #[inline]
    pub fn hits(&mut self, segs: &SegList, origin: [i64; 3]) -> bool {
        self.visit(segs, origin, |w, m| *w & m != 0)
    }

    /// Makes every voxel of `segs` at `origin` solid.
    #[inline]
    pub fn draw(&mut self, segs: &SegList, origin: [i64; 3]) {
        self.visit(segs, origin, |w, m| {
            *w |= m;
            false
        });
    }

    /// Makes every voxel of `segs` at `origin` void.
    #[inline]
    pub fn erase(&mut self, segs: &SegList, origin: [i64; 3]) {
        self.visit(segs, origin, |w, m| {
            *w &= !m;
            false
        });
    }

    /// Flips every voxel of `segs` at `origin`: solid to void, void to
    /// solid.
    #[inline]
    pub fn flip(&mut self, segs: &SegList, origin: [i64; 3]) {
        self.visit(segs, origin, |w, m| {
            *w ^= m;
            false
        });
    }

    /// Calls `f(word, mask)` for each box word the segments touch at
    /// `origin` (wrapping periodic axes), until `f` returns true. The
    /// segments must lie within the view's layers.
    #[inline(always)]
    fn visit(
        &mut self,
        segs: &SegList,
        origin: [i64; 3],
        f: impl FnMut(&mut u64, u64) -> bool,
    ) -> bool {
        self.visit_mapped(segs, origin, |s| s.bits, f)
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
        self.visit_mapped(segs, origin, bits_of, |w, m| *w & m != 0)
    }

    /// [`GridView::visit`] with each segment's bits given by `bits_of`,
    /// called once per segment in order.
    #[inline(always)]
    fn visit_mapped(
        &mut self,
        segs: &SegList,
        origin: [i64; 3],
        mut bits_of: impl FnMut(&Seg) -> u64,
        mut f: impl FnMut(&mut u64, u64) -> bool,
    ) -> bool {
        let d = self.dims;
        let (nx, ny) = (d.nx as i64, d.ny as i64);
        let [ox, oy, oz] = origin;
        debug_assert!(oz + segs.lo[2] >= self.z0 as i64 && oz + segs.hi[2] <= self.z1() as i64);
        let inside = ox + segs.lo[0] >= 0
            && ox + segs.hi[0] <= nx
            && oy + segs.lo[1] >= 0
            && oy + segs.hi[1] <= ny;
        let wpr = d.wpr as i64;
        if inside {
            let base = ((oz - self.z0 as i64) * ny + oy) * wpr;
            for s in &segs.segs {
                let bits = bits_of(s);
                if bits == 0 {
                    continue;
                }
                let x = ox + s.x as i64;
                let idx = (base + s.row_off + (x >> 6)) as usize;
                let sh = (x & 63) as u32;
                if f(&mut self.words[idx], bits << sh) {
                    return true;
                }
                // The part that spills into the next word; 0 when sh = 0.
                let hi = (bits >> 1) >> (63 - sh);
                if hi != 0 && f(&mut self.words[idx + 1], hi) {
                    return true;
                }
            }
            return false;
        }
        // Wrapping on y only: the same with the row moved by a layer where
        // it wraps (no segment can wrap twice).
        let x_inside = ox + segs.lo[0] >= 0 && ox + segs.hi[0] <= nx;
        if x_inside && oy + segs.lo[1] >= -ny && oy + segs.hi[1] <= 2 * ny {
            let base = ((oz - self.z0 as i64) * ny + oy) * wpr;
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
                if f(&mut self.words[idx], bits << sh) {
                    return true;
                }
                let hi = (bits >> 1) >> (63 - sh);
                if hi != 0 && f(&mut self.words[idx + 1], hi) {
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
            let z = oz + s.dz as i64 - self.z0 as i64;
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
                if f(&mut self.words[idx], bits << sh) {
                    return true;
                }
                let hi = (bits >> 1) >> (63 - sh);
                if hi != 0 && f(&mut self.words[idx + 1], hi) {
                    return true;
                }
            }
        }
        false
    }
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
