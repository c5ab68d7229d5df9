//! Slices of a packing: the owner of every `stride`-th voxel of a vertical
//! (x–z) or horizontal (x–y) plane, re-drawn from the particle table in
//! bands of layers ([`crate::stats::labels`]), never as a whole-box label
//! array; and the zoom or subsampling that fits a plane to a picture.

use crate::stats::labels::{self, ZIndex};
use crate::stats::{Packing, Region};

/// Long side, in px, that a small box's image is scaled up to (at most).
pub const TARGET: u32 = 1200;
/// Longest side, in voxels, shown voxel for voxel; longer ones are
/// subsampled.
pub const MAX_SIDE: u32 = 1200;
/// Cells of a band of a slice drawn at once.
const BAND_CELLS: usize = 1 << 20;

/// The whole-number zoom and the subsampling stride for an image of
/// `w × h` voxels: (px per voxel, voxels per px).
pub fn fit(w: u32, h: u32) -> (u32, u32) {
    let long = w.max(h).max(1);
    if long > MAX_SIDE {
        (1, long.div_ceil(MAX_SIDE))
    } else {
        ((TARGET / long).max(1), 1)
    }
}

/// Which plane a slice cuts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Plane {
    /// The vertical plane at `y`: x across, z up.
    Xz { y: u32 },
    /// The horizontal layer `z`: x across, y up.
    Xy { z: u32 },
}

/// The owners of a plane's voxels, every `stride`-th one along each axis:
/// table index + 1 (0 = void) of cell (i, j) at `cells[j·cols + i]`, row
/// j = 0 at the low end of the plane's vertical axis.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Sampled {
    pub plane: Plane,
    /// Voxels of the plane across and up.
    pub size: [u32; 2],
    pub stride: u32,
    pub cols: u32,
    pub rows: u32,
    pub cells: Vec<u32>,
}

/// Samples the plane `plane` of `packing` every `stride` voxels.
pub fn sample(packing: &Packing, index: &ZIndex, plane: Plane, stride: u32) -> Sampled {
    let d = packing.dims();
    let nv = match plane {
        Plane::Xz { .. } => d.nz,
        Plane::Xy { .. } => d.ny,
    };
    let stride = stride.max(1);
    let (cols, rows) = (d.nx.div_ceil(stride), nv.div_ceil(stride));
    let mut cells = vec![0u32; cols as usize * rows as usize];
    let nx = d.nx as usize;
    let band = (BAND_CELLS / nx).max(1) as u32;
    let mut buf = vec![0u32; band as usize * nx];
    for v0 in (0..nv).step_by(band as usize) {
        let v1 = (v0 + band).min(nv);
        let block = match plane {
            Plane::Xz { y } => Region {
                x: [0, d.nx],
                y: [y, y + 1],
                z: [v0, v1],
            },
            Plane::Xy { z } => Region {
                x: [0, d.nx],
                y: [v0, v1],
                z: [z, z + 1],
            },
        };
        let part = &mut buf[..(v1 - v0) as usize * nx];
        part.fill(0);
        labels::draw(packing, index, &block, part, |i, _| i as u32 + 1);
        for r in v0.div_ceil(stride)..rows {
            let v = r * stride;
            if v >= v1 {
                break;
            }
            for c in 0..cols {
                cells[(r * cols + c) as usize] =
                    part[(v - v0) as usize * nx + (c * stride) as usize];
            }
        }
    }
    Sampled {
        plane,
        size: [d.nx, nv],
        stride,
        cols,
        rows,
        cells,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::Engine;
    use crate::scene::Setup;

    #[test]
    fn fit_scales_small_boxes_and_subsamples_large_ones() {
        assert_eq!(fit(40, 40), (30, 1));
        assert_eq!(fit(160, 260), (4, 1));
        assert_eq!(fit(700, 20), (1, 1));
        assert_eq!(fit(1200, 5), (1, 1));
        assert_eq!(fit(1201, 5), (1, 2));
        assert_eq!(fit(10_000, 256), (1, 9));
        for n in 1..3000 {
            let (s, k) = fit(n, 1);
            assert!(n.div_ceil(k) * s <= MAX_SIDE.max(TARGET));
            assert!(n.div_ceil(k) * s >= TARGET.min(n) / 2, "{n}");
        }
    }

    /// The sampled slices agree with the box: a cell has an owner exactly
    /// when its voxel is solid, on periodic and walled boxes, and the
    /// owner is the particle the labels name.
    #[test]
    fn slices_match_the_box() {
        for (x, y) in [("periodic", "periodic"), ("wall", "wall")] {
            let text = format!(
                "seed = 3\n[box]\nnx = 24\nny = 20\nnz = 30\nx = \"{x}\"\ny = \"{y}\"\n[stop]\nmax_steps = 200\n\
                 [[species]]\nshape = \"cuboid\"\nsize = [7, 5, 3]\ncount = 30\n"
            );
            let mut engine = Engine::in_memory(Setup::parse(&text).unwrap()).unwrap();
            engine.run(|_| {});
            let packing = Packing::of_engine(&engine);
            let index = ZIndex::new(&packing);
            let g = engine.grid();
            let d = g.dims();
            for stride in [1, 2, 3] {
                for ys in [0, d.ny / 2, d.ny - 1] {
                    let s = sample(&packing, &index, Plane::Xz { y: ys }, stride);
                    assert_eq!(
                        (s.cols, s.rows),
                        (d.nx.div_ceil(stride), d.nz.div_ceil(stride))
                    );
                    for r in 0..s.rows {
                        for c in 0..s.cols {
                            let owned = s.cells[(r * s.cols + c) as usize] != 0;
                            assert_eq!(
                                owned,
                                g.get(c * stride, ys, r * stride),
                                "{x} ({c}, {ys}, {r})"
                            );
                        }
                    }
                }
                let zs = 4;
                let s = sample(&packing, &index, Plane::Xy { z: zs }, stride);
                let mut solid = 0;
                for r in 0..s.rows {
                    for c in 0..s.cols {
                        let owned = s.cells[(r * s.cols + c) as usize] != 0;
                        assert_eq!(owned, g.get(c * stride, r * stride, zs));
                        solid += owned as u32;
                    }
                }
                assert!(solid > 0);
            }
        }
    }
}
