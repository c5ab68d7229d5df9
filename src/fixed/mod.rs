//! Fixed voxels: solid voxels set in the box before the first particle and
//! owned by none, which the packer treats like any other solid voxel. Two
//! scene sections make them:
//!
//! | section | fixes |
//! |---|---|
//! | [`container`] `[container]` | every column outside a vertical cylinder, floor to top |
//! | [`base`] `[base]` | every column from the floor up to a surface (a height map or an earlier run's top) |
//!
//! Both fix each column `(x, y)` from `z = 0` up to a height, so [`Fixed`]
//! is one height per column (`top`): voxels `z < top(x, y)` are fixed. A
//! trial move already tests the box, so a container or a base costs nothing
//! per trial; a scene without either has no [`Fixed`] at all.
//!
//! The invariant of a run becomes: the box equals the fixed voxels together
//! with every particle re-drawn from the table
//! ([`crate::engine::Engine::redrawn`]).

pub mod base;
pub mod container;

pub use base::{BASE_FILE, BaseSource, BaseSpec, RawMap};
pub use container::{ContainerSpec, Cylinder};

use crate::error::{Error, Result};
use crate::grid::{Dims, Grid};

/// The fixed voxels of a scene: per column the height below which every
/// voxel is fixed.
#[derive(Debug, Clone, PartialEq)]
pub struct Fixed {
    nx: u32,
    ny: u32,
    nz: u32,
    /// At `nx·y + x`: voxels `z < tops[..]` are fixed; `nz` outside the
    /// container.
    tops: Vec<u32>,
    cylinder: Option<Cylinder>,
    /// Whether a base surface is part of it.
    base: bool,
    /// Highest base surface over the container's columns.
    base_max: u32,
    voxels: u64,
}

impl Fixed {
    /// The fixed voxels of the box `b` with a `container` and a base
    /// surface of `heights` (one per column at `nx·y + x`); `None` with
    /// neither.
    pub fn new(
        b: &Dims,
        container: Option<&ContainerSpec>,
        heights: Option<&[u32]>,
    ) -> Result<Option<Fixed>> {
        if container.is_none() && heights.is_none() {
            return Ok(None);
        }
        let cylinder = container.map(|c| c.cylinder(b)).transpose()?;
        let (nx, ny) = (b.nx as usize, b.ny as usize);
        if let Some(h) = heights
            && h.len() != nx * ny
        {
            return Err(Error::value(
                "base",
                format!(
                    "the surface holds {} heights; the box has {nx} x {ny} columns",
                    h.len()
                ),
            ));
        }
        let what = if container.is_some() {
            "container"
        } else {
            "base"
        };
        let mut tops = column_heights(what, b.nx as u64 * b.ny as u64)?;
        tops.resize(nx * ny, 0u32);
        let mut base_max = 0;
        for y in 0..b.ny {
            for x in 0..b.nx {
                let i = y as usize * nx + x as usize;
                if cylinder.is_some_and(|c| !c.holds(x, y)) {
                    tops[i] = b.nz;
                } else if let Some(h) = heights {
                    tops[i] = h[i].min(b.nz);
                    base_max = base_max.max(h[i]);
                }
            }
        }
        let fixed = Fixed {
            nx: b.nx,
            ny: b.ny,
            nz: b.nz,
            voxels: tops.iter().map(|&t| t as u64).sum(),
            tops,
            cylinder,
            base: heights.is_some(),
            base_max,
        };
        Ok(Some(fixed))
    }

    /// An error unless every particle fits in the container and above the
    /// base with a voxel to move; `reaches` gives, per size class, its
    /// scene species and its extent in any orientation it can take.
    pub fn check_room(&self, reaches: impl IntoIterator<Item = (usize, [u32; 3])>) -> Result<()> {
        for (i, e) in reaches {
            if let Some(c) = self.cylinder {
                let wide = e[0].max(e[1]);
                if wide as f64 + 2.0 > 2.0 * c.radius {
                    return Err(Error::value(
                        "container.diameter",
                        format!(
                            "{} voxels; species[{i}] is {wide} voxels wide, so the cylinder needs a diameter of at least {}",
                            2.0 * c.radius,
                            wide + 2
                        ),
                    ));
                }
            }
            // In u64: a base height near u32::MAX must not wrap past it.
            let need = self.base_max as u64 + e[2] as u64 + 1;
            if self.base && need > self.nz as u64 {
                return Err(Error::value(
                    "base",
                    format!(
                        "the surface reaches z = {}, and species[{i}] is {} voxels tall: box.nz must be at least {} \
                         (it is {})",
                        self.base_max, e[2], need, self.nz
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Height below which column (x, y) is fixed.
    pub fn top(&self, x: u32, y: u32) -> u32 {
        self.tops[y as usize * self.nx as usize + x as usize]
    }

    /// Every column's fixed height, at `nx·y + x`.
    pub fn tops(&self) -> &[u32] {
        &self.tops
    }

    /// Whether column (x, y) lies inside the container (all columns when
    /// there is none): the columns that particles can reach.
    pub fn open(&self, x: u32, y: u32) -> bool {
        self.cylinder.is_none_or(|c| c.holds(x, y))
    }

    pub fn cylinder(&self) -> Option<Cylinder> {
        self.cylinder
    }

    /// Whether a base surface is part of the fixed voxels.
    pub fn has_base(&self) -> bool {
        self.base
    }

    /// The highest base surface inside the container (0 without a base).
    pub fn base_max(&self) -> u32 {
        self.base_max
    }

    /// Fixed voxels in all.
    pub fn voxels(&self) -> u64 {
        self.voxels
    }

    /// The columns `[lo, hi)` along x and y where particles enter: the
    /// container's bounding square, or `None` (the whole box).
    pub fn entry_window(&self) -> Option<[[u32; 2]; 2]> {
        self.cylinder.map(|c| [c.span(0), c.span(1)])
    }

    /// Sets every fixed voxel in `grid` (a box of the scene's size).
    pub fn draw(&self, grid: &mut Grid) {
        let d = grid.dims();
        let (nx, ny, wpr) = (self.nx as usize, self.ny as usize, d.wpr);
        let zmax = self.tops.iter().copied().max().unwrap_or(0).min(self.nz);
        let words = grid.words_mut();
        for z in 0..zmax {
            for y in 0..ny {
                let row = (z as usize * ny + y) * wpr;
                let tops = &self.tops[y * nx..(y + 1) * nx];
                for (w, chunk) in tops.chunks(64).enumerate() {
                    let mut bits = 0u64;
                    for (b, &t) in chunk.iter().enumerate() {
                        bits |= ((t > z) as u64) << b;
                    }
                    words[row + w] |= bits;
                }
            }
        }
    }

    /// Fixed voxels in the region `x × y × z` (half-open ranges), counting
    /// only the columns `keep` accepts.
    pub fn count_in(
        &self,
        x: [u32; 2],
        y: [u32; 2],
        z: [u32; 2],
        keep: impl Fn(u32, u32) -> bool,
    ) -> u64 {
        let mut n = 0;
        for yy in y[0]..y[1] {
            for xx in x[0]..x[1] {
                if keep(xx, yy) {
                    let t = self.top(xx, yy);
                    n += t.min(z[1]).saturating_sub(z[0]) as u64;
                }
            }
        }
        n
    }

    /// Fixed voxels in each layer, bottom first.
    pub fn layers(&self) -> Vec<u64> {
        let mut at = vec![0u64; self.nz as usize + 1];
        for &t in &self.tops {
            at[t.min(self.nz) as usize] += 1;
        }
        // Layer z holds the columns whose top lies above it.
        let mut out = vec![0u64; self.nz as usize];
        let mut above = 0;
        for z in (0..self.nz as usize).rev() {
            above += at[z + 1];
            out[z] = above;
        }
        out
    }

    /// What is fixed, in words (for `voxpack check` and reports); `base` is
    /// the scene's `[base]`.
    pub fn describe(&self, base: Option<&BaseSpec>) -> Vec<String> {
        let mut lines = Vec::new();
        if let Some(c) = self.cylinder {
            let open = self.tops.iter().filter(|&&t| t < self.nz).count();
            lines.push(format!(
                "container  a cylinder of diameter {} about (x, y) = ({}, {}): {open} of {} columns inside; \
                 particles enter over its bounding square",
                2.0 * c.radius,
                c.centre[0],
                c.centre[1],
                self.tops.len()
            ));
        }
        if let Some(base) = base {
            let inside: Vec<u32> = (0..self.ny)
                .flat_map(|y| (0..self.nx).map(move |x| (x, y)))
                .filter(|&(x, y)| self.open(x, y))
                .map(|(x, y)| self.top(x, y))
                .collect();
            let mean = inside.iter().map(|&t| t as f64).sum::<f64>() / inside.len().max(1) as f64;
            let min = inside.iter().copied().min().unwrap_or(0);
            lines.push(format!(
                "base       {}: heights {min}..{} voxels, mean {mean:.2}",
                base.source.clone().unwrap_or_else(|| base.describe()),
                self.base_max
            ));
        }
        lines.push(format!(
            "fixed      {} voxels = {:.3} of the box, set before the first particle; fractions count the other {}",
            self.voxels,
            self.voxels as f64 / (self.nx as f64 * self.ny as f64 * self.nz as f64),
            self.nx as u64 * self.ny as u64 * self.nz as u64 - self.voxels
        ));
        lines
    }
}

/// Writes the base `heights` read by `spec` into the run folder `dir` as
/// [`BASE_FILE`], and returns the spec that reads that copy (with its
/// CRC-32), for the folder's scene copy.
pub fn store_base(
    spec: &BaseSpec,
    heights: &[u32],
    nx: u32,
    dir: &std::path::Path,
) -> Result<BaseSpec> {
    let (stored, text) = spec.stored(heights, nx);
    crate::fsio::atomic::write_atomic(&dir.join(BASE_FILE), |w| {
        std::io::Write::write_all(w, text.as_bytes())
    })?;
    Ok(stored)
}

/// An empty vector with room for one height per column of a box of
/// `columns` columns, its memory checked before it is allocated (a box of
/// 2^30 x 72 columns asked for 309 GB); an error names the scene key
/// `what`.
pub fn column_heights(what: &str, columns: u64) -> Result<Vec<u32>> {
    let bytes = columns.saturating_mul(4);
    crate::memory::check(
        format!("the column heights of the fixed voxels ({columns} columns of 4 bytes)"),
        bytes,
    )
    .map_err(|e| Error::value(what, e.to_string()))?;
    let mut v = Vec::new();
    v.try_reserve_exact(columns as usize).map_err(|_| {
        Error::value(
            what,
            format!("cannot allocate the column heights of the fixed voxels ({bytes} bytes)"),
        )
    })?;
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Scene, Setup};

    const SCENE: &str = "[box]\nnx = 20\nny = 12\nnz = 10\nx = \"wall\"\ny = \"wall\"\n\
        [container]\nshape = \"cylinder\"\ndiameter = 10\n\
        [[species]]\nshape = \"sphere\"\ndiameter = 4\ncount = 1\n";

    fn setup(text: &str) -> crate::Result<Setup> {
        Setup::new(Scene::parse(text)?)
    }

    #[test]
    fn a_cylinder_fixes_the_columns_outside_it() {
        let setup = setup(SCENE).unwrap();
        let f = setup.fixed().unwrap();
        assert_eq!(f.top(10, 6), 0);
        assert_eq!(f.top(0, 0), 10);
        assert_eq!(f.entry_window(), Some([[5, 15], [1, 11]]));
        let mut g = Grid::in_memory(setup.dims());
        f.draw(&mut g);
        assert_eq!(g.count_solid(), f.voxels());
        for (x, y, z) in [(0, 0, 0), (19, 11, 9), (4, 6, 5)] {
            assert!(g.get(x, y, z), "({x}, {y}, {z})");
        }
        assert!(!g.get(10, 6, 3));
        assert_eq!(f.layers(), vec![f.voxels() / 10; 10]);
        assert_eq!(
            f.count_in([0, 20], [0, 12], [2, 5], |_, _| true),
            3 * f.voxels() / 10
        );
        assert!(f.describe(None)[0].contains("cylinder of diameter 10"));
    }

    #[test]
    fn a_scene_without_either_has_no_fixed_voxels() {
        let setup = setup(&SCENE.replace("[container]\nshape = \"cylinder\"\ndiameter = 10\n", ""))
            .unwrap();
        assert!(setup.fixed().is_none());
    }

    #[test]
    fn particles_must_fit_the_container() {
        let e = setup(&SCENE.replace("diameter = 4", "diameter = 9"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("container.diameter")
                && e.contains("species[0] is 9 voxels wide")
                && e.contains("at least 11"),
            "{e}"
        );
    }

    #[test]
    fn a_base_near_the_top_of_u32_does_not_wrap_past_the_room_check() {
        let dims = Dims::new(8, 8, 30, true, true);
        let heights = vec![u32::MAX; 64];
        let f = Fixed::new(&dims, None, Some(&heights)).unwrap().unwrap();
        let e = f.check_room([(0, [4, 4, 4])]).unwrap_err();
        assert!(
            matches!(e, Error::SceneValue { ref key, .. } if key == "base"),
            "{e}"
        );
    }

    #[test]
    fn a_container_over_more_columns_than_memory_is_refused_before_allocating() {
        // 72 x 2^30 columns: 309 GB of column heights.
        let text = "[box]\nnx = 72\nny = 1073741824\nnz = 40\n[container]\nshape = \"cylinder\"\ndiameter = 40\n\
                    [[species]]\nshape = \"sphere\"\ndiameter = 4\ncount = 1\n";
        let e = setup(text).unwrap_err();
        assert!(
            matches!(e, Error::SceneValue { ref key, .. } if key == "container"),
            "{e}"
        );
        assert!(e.to_string().contains("of memory"), "{e}");
    }
}
