//! The free volume of a box with fixed voxels (a container, a base; see
//! [`crate::fixed`]): fractions count particle voxels over the voxels that
//! are not fixed, the bulk region keeps off the container's wall and above
//! the base, and what touches the fixed voxels is counted apart from the
//! particle contacts. Without fixed voxels nothing here is called.

use super::count::{count_region, row};
use super::packing::{Packing, for_each_row};
use crate::fixed::{Cylinder, Fixed};
use crate::grid::Grid;
use serde::Serialize;
use std::ops::ControlFlow;

/// The voxels a measure keeps beside a box-aligned region: the columns
/// within a disc (or all), and in each column only those at least a margin
/// above the base (or all).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Columns<'a> {
    pub disc: Option<Cylinder>,
    /// The fixed voxels whose column tops the region keeps above, and by
    /// how many voxels.
    pub above: Option<(&'a Fixed, u32)>,
}

impl Columns<'_> {
    /// The columns of a bulk region: its disc and its margin above the base.
    pub fn of_bulk<'a>(b: &super::Bulk, fixed: Option<&'a Fixed>) -> Columns<'a> {
        Columns {
            disc: b
                .radius
                .zip(b.centre)
                .map(|(radius, centre)| Cylinder { centre, radius }),
            above: fixed.zip(b.above_base),
        }
    }

    pub fn keeps(&self, x: u32, y: u32) -> bool {
        self.disc.is_none_or(|c| c.holds(x, y))
    }

    /// The lowest layer kept in column (x, y).
    pub fn lowest(&self, x: u32, y: u32) -> u32 {
        self.above.map_or(0, |(f, m)| f.top(x, y).saturating_add(m))
    }

    /// Whether voxel (x, y, z) is kept (the region's bounds apart).
    pub fn holds(&self, x: u32, y: u32, z: u32) -> bool {
        self.keeps(x, y) && z >= self.lowest(x, y)
    }

    /// The bits of `bits` (bit `i` is voxel `x0 + i` of row `y`, layer
    /// `z`) it keeps.
    pub fn mask(&self, y: u32, z: u32, x0: u32, bits: u64) -> u64 {
        if self.disc.is_none() && self.above.is_none() {
            return bits;
        }
        let mut out = 0;
        let mut rest = bits;
        while rest != 0 {
            let b = rest.trailing_zeros();
            rest &= rest - 1;
            if self.holds(x0 + b, y, z) {
                out |= 1 << b;
            }
        }
        out
    }
}

/// Solid voxels (fixed ones included) of the region that `cols` keeps.
pub fn solid_in(grid: &Grid, x: [u32; 2], y: [u32; 2], z: [u32; 2], cols: &Columns) -> u64 {
    if cols.disc.is_none() && cols.above.is_none() {
        return count_region(grid, x, y, z);
    }
    let wpr = grid.dims().wpr;
    // Per row of the region, each column's lowest kept layer (MAX: none).
    let lows: Vec<Vec<u32>> = (y[0]..y[1])
        .map(|yy| {
            let mut l = vec![u32::MAX; wpr * 64];
            for xx in x[0]..x[1] {
                if cols.keeps(xx, yy) {
                    l[xx as usize] = cols.lowest(xx, yy);
                }
            }
            l
        })
        .collect();
    let mut n = 0;
    for zz in z[0]..z[1] {
        for (yy, l) in (y[0]..y[1]).zip(&lows) {
            let r = row(grid, yy, zz);
            for (w, chunk) in r.iter().zip(l.chunks(64)) {
                let mut m = 0u64;
                for (b, &lo) in chunk.iter().enumerate() {
                    m |= ((lo <= zz) as u64) << b;
                }
                n += (w & m).count_ones() as u64;
            }
        }
    }
    n
}

/// Voxels of the region that `cols` keeps.
pub fn cells_in(x: [u32; 2], y: [u32; 2], z: [u32; 2], cols: &Columns) -> u64 {
    let mut n = 0u64;
    for yy in y[0]..y[1] {
        for xx in x[0]..x[1] {
            if cols.keeps(xx, yy) {
                n += z[1].saturating_sub(z[0].max(cols.lowest(xx, yy))) as u64;
            }
        }
    }
    n
}

/// Particle voxels and free voxels of the region that `cols` keeps: the
/// fixed ones taken out of both.
pub fn free_counts(
    grid: &Grid,
    fixed: &Fixed,
    x: [u32; 2],
    y: [u32; 2],
    z: [u32; 2],
    cols: &Columns,
) -> (u64, u64) {
    let mut f = 0u64;
    for yy in y[0]..y[1] {
        for xx in x[0]..x[1] {
            if cols.keeps(xx, yy) {
                let lo = z[0].max(cols.lowest(xx, yy));
                f += fixed.top(xx, yy).min(z[1]).saturating_sub(lo) as u64;
            }
        }
    }
    (
        solid_in(grid, x, y, z, cols) - f,
        cells_in(x, y, z, cols) - f,
    )
}

/// What the fixed voxels are and what touches them.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FixedStats {
    /// Fixed voxels: outside the container and below the base.
    pub voxels: u64,
    /// Voxels of the box that are not fixed: what fractions count.
    pub free_voxels: u64,
    /// The container, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub container: Option<ContainerStats>,
    /// The base surface, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub base: Option<BaseStats>,
    /// Particles with a voxel face-adjacent to a fixed voxel (touching the
    /// container or the base; not counted as particle contacts).
    pub particles_touching: u64,
}

/// The container of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ContainerStats {
    pub shape: &'static str,
    pub diameter: f64,
    pub centre: [f64; 2],
    /// Columns inside it.
    pub columns: u64,
}

/// The base surface of a run, over the container's columns.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BaseStats {
    pub mean: f64,
    pub min: u32,
    pub max: u32,
    /// RMS of the base height about its mean (Sq of the substrate).
    pub sq: f64,
    /// Mean of (top surface − base) per column: the coating's thickness.
    pub coating_mean_thickness: f64,
    /// Columns with no particle above the base.
    pub bare_columns: u64,
}

/// The fixed voxels' statistics of `packing`, with its height map.
pub fn fixed_stats(packing: &Packing, fixed: &Fixed, heights: &[u32]) -> FixedStats {
    let d = packing.dims();
    let open: Vec<(u32, u32)> = (0..d.ny)
        .flat_map(|y| (0..d.nx).map(move |x| (x, y)))
        .filter(|&(x, y)| fixed.open(x, y))
        .collect();
    let container = fixed.cylinder().map(|c| ContainerStats {
        shape: "cylinder",
        diameter: 2.0 * c.radius,
        centre: c.centre,
        columns: open.len() as u64,
    });
    let base = fixed.has_base().then(|| {
        let n = open.len().max(1) as f64;
        let tops: Vec<u32> = open.iter().map(|&(x, y)| fixed.top(x, y)).collect();
        let mean = tops.iter().map(|&t| t as f64).sum::<f64>() / n;
        let var = tops.iter().map(|&t| (t as f64 - mean).powi(2)).sum::<f64>() / n;
        let thick: Vec<u32> = open
            .iter()
            .map(|&(x, y)| heights[(d.nx * y + x) as usize].saturating_sub(fixed.top(x, y)))
            .collect();
        BaseStats {
            mean,
            min: tops.iter().copied().min().unwrap_or(0),
            max: tops.iter().copied().max().unwrap_or(0),
            sq: var.sqrt(),
            coating_mean_thickness: thick.iter().map(|&t| t as f64).sum::<f64>() / n,
            bare_columns: thick.iter().filter(|&&t| t == 0).count() as u64,
        }
    });
    FixedStats {
        voxels: fixed.voxels(),
        free_voxels: d.voxels() - fixed.voxels(),
        container,
        base,
        particles_touching: touching(packing, fixed),
    }
}

/// Particles with a voxel that shares a face with a fixed voxel.
fn touching(packing: &Packing, fixed: &Fixed) -> u64 {
    let d = packing.dims();
    let is_fixed = |x: i64, y: i64, z: i64| {
        let wrap = |v: i64, n: u32, periodic: bool| {
            if periodic {
                Some(v.rem_euclid(n as i64) as u32)
            } else {
                (0..n as i64).contains(&v).then_some(v as u32)
            }
        };
        match (wrap(x, d.nx, d.periodic_x), wrap(y, d.ny, d.periodic_y)) {
            (Some(x), Some(y)) => z >= 0 && z < fixed.top(x, y) as i64,
            _ => false,
        }
    };
    let mut n = 0;
    for p in packing.particles {
        let hit = for_each_row(d, &packing.sprite(p).full, p.origin(), |y, z, x0, bits| {
            let mut rest = bits;
            while rest != 0 {
                let x = (x0 + rest.trailing_zeros()) as i64;
                rest &= rest - 1;
                let (y, z) = (y as i64, z as i64);
                let near = [
                    (x - 1, y, z),
                    (x + 1, y, z),
                    (x, y - 1, z),
                    (x, y + 1, z),
                    (x, y, z - 1),
                    (x, y, z + 1),
                ];
                if near.iter().any(|&(a, b, c)| is_fixed(a, b, c)) {
                    return ControlFlow::Break(());
                }
            }
            ControlFlow::Continue(())
        });
        n += hit.is_break() as u64;
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::Engine;
    use crate::scene::Setup;

    #[test]
    fn free_counts_leave_out_the_fixed_voxels() {
        let text = "[box]\nnx = 20\nny = 20\nnz = 12\nx = \"wall\"\ny = \"wall\"\n\
            [container]\nshape = \"cylinder\"\ndiameter = 16\n\
            [stop]\nmax_steps = 150\n\
            [[species]]\nshape = \"sphere\"\ndiameter = 4\ncount = 12\n";
        let mut e = Engine::in_memory(Setup::parse(text).unwrap()).unwrap();
        e.run(|_| {});
        let f = e.fixed().unwrap();
        let all = Columns::default();
        let (solid, free) = free_counts(e.grid(), f, [0, 20], [0, 20], [0, 12], &all);
        let particles: u64 = e.particles().iter().map(|p| e.sprite(p).voxels).sum();
        assert_eq!(solid, particles);
        assert_eq!(free, 20 * 20 * 12 - f.voxels());
        // Inside the disc nothing is fixed: the same counts with the mask.
        let disc = Columns {
            disc: f.cylinder(),
            above: None,
        };
        assert_eq!(
            free_counts(e.grid(), f, [0, 20], [0, 20], [0, 12], &disc),
            (solid, free)
        );
        let h = crate::stats::height_map(e.grid());
        let s = fixed_stats(&Packing::of_engine(&e), f, &h);
        assert_eq!(s.free_voxels, free);
        assert!(s.container.is_some() && s.base.is_none());
        // Every particle rests on the floor or against others; some touch
        // the cylinder's wall.
        assert!(s.particles_touching > 0 && s.particles_touching <= 12);
        assert_eq!(disc.mask(10, 0, 0, 1 << 10 | 1), 1 << 10);
        // Kept above the floor by 3 voxels (no base: the tops are 0 inside).
        let above = Columns {
            disc: f.cylinder(),
            above: Some((f, 3)),
        };
        assert_eq!(cells_in([0, 20], [0, 20], [0, 12], &above), free / 12 * 9);
        assert_eq!(above.mask(10, 2, 10, 1), 0);
        assert_eq!(above.mask(10, 3, 10, 1), 1);
    }
}
