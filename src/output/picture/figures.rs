//! The figures of a packing: slices with each particle in its own colour
//! or in its species' colour (with a legend), and the height map of the
//! top surface with a colour bar.

use super::colours::{FIXED, VOID, colour, species_colour, viridis};
use super::slice::{Plane, Sampled, fit};
use crate::grid::Dims;
use crate::output::chart::figure::WALL;
use crate::output::chart::{ColourBar, Figure, LengthUnit, Rgb, Walls};
use crate::stats::{Packing, Surface};

/// How a slice colours its particles.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColourBy {
    /// Each particle its own colour (hashed from its id).
    Id,
    /// Each species its colour, with a legend.
    Species,
}

/// The figure of the slice `s` of `packing`; `names` are the species'
/// names.
pub fn slice_figure<'a>(
    packing: &'a Packing<'a>,
    s: &'a Sampled,
    by: ColourBy,
    names: &[String],
) -> Figure<'a> {
    slice_figure_grouped(packing, s, by, names, None, &LengthUnit::default())
}

/// [`slice_figure`] with the species coloured by group: `group[species]`
/// indexes `names` (the size classes of one scene species share its
/// colour); axes in `unit`. The box's walls are drawn on the slice's
/// edges, and the solid floor on a vertical slice's bottom edge.
pub fn slice_figure_grouped<'a>(
    packing: &'a Packing<'a>,
    s: &'a Sampled,
    by: ColourBy,
    names: &[String],
    group: Option<&'a [u16]>,
    unit: &LengthUnit,
) -> Figure<'a> {
    let (scale, _) = fit(s.cols, s.rows);
    let d = packing.dims();
    let (what, x_label, y_label, walls) = match s.plane {
        Plane::Xz { y } => (
            format!("Vertical slice at {}", unit.at("y", y)),
            unit.axis("x", ""),
            unit.axis("z", "up"),
            Walls {
                left: !d.periodic_x,
                right: !d.periodic_x,
                bottom: true,
                top: false,
            },
        ),
        Plane::Xy { z } => (
            format!("Horizontal slice at {}", unit.at("z", z)),
            unit.axis("x", ""),
            unit.axis("y", ""),
            Walls {
                left: !d.periodic_x,
                right: !d.periodic_x,
                bottom: !d.periodic_y,
                top: !d.periodic_y,
            },
        ),
    };
    let particles = packing.particles;
    // A void cell may be a fixed voxel: the container's or the base's.
    let fixed_at = move |i: u32, j: u32| {
        let (a, b) = (i * s.stride, j * s.stride);
        packing.fixed.is_some_and(|f| match s.plane {
            Plane::Xz { y } => b < f.top(a, y),
            Plane::Xy { z } => z < f.top(a, b),
        })
    };
    let pixel = move |i: u32, j: u32| match s.cells[(j * s.cols + i) as usize] {
        0 if fixed_at(i, j) => FIXED,
        0 => VOID,
        l => {
            let p = &particles[(l - 1) as usize];
            match by {
                ColourBy::Id => colour(p.id),
                ColourBy::Species => {
                    species_colour(group.map_or(p.species, |g| g[p.species as usize]))
                }
            }
        }
    };
    let mut legend = match by {
        ColourBy::Id => Vec::new(),
        ColourBy::Species => {
            let mut l: Vec<(Rgb, String)> = names
                .iter()
                .enumerate()
                .map(|(k, n)| (species_colour(k as u16), n.clone()))
                .collect();
            l.push((VOID, "void".into()));
            if packing.fixed.is_some() {
                l.push((FIXED, "fixed (container, base)".into()));
            }
            l
        }
    };
    if walls.any() {
        legend.push((WALL, wall_words(&walls)));
    }
    let sub = if s.stride > 1 {
        format!(", every {}th voxel", s.stride)
    } else {
        String::new()
    };
    Figure {
        title: format!(
            "{what}: particles by {}{sub}",
            if by == ColourBy::Id { "id" } else { "species" }
        ),
        x_label,
        y_label,
        span: s.size.map(|v| unit.length(v as f64)),
        walls,
        cols: s.cols,
        rows: s.rows,
        scale,
        pixel: Box::new(pixel),
        legend,
        bar: None,
    }
}

/// The figure of the height map `heights` of a box of `d`, coloured from
/// its lowest to its highest column.
pub fn height_figure<'a>(d: Dims, heights: &'a [u32], surface: &Surface) -> Figure<'a> {
    height_figure_over(d, heights, surface, &|_, _| true, &LengthUnit::default())
}

/// What the dark bars of `walls` are, for the legend.
fn wall_words(walls: &Walls) -> String {
    if walls.bottom && !walls.top && walls.left == walls.right {
        if walls.left {
            "walls, floor".into()
        } else {
            "floor".into()
        }
    } else {
        "wall".into()
    }
}

/// [`height_figure`] with the columns that `open` refuses (outside a
/// container) in grey.
pub fn height_figure_over<'a>(
    d: Dims,
    heights: &'a [u32],
    surface: &Surface,
    open: &'a (dyn Fn(u32, u32) -> bool + Sync),
    unit: &LengthUnit,
) -> Figure<'a> {
    let (scale, stride) = fit(d.nx, d.ny);
    let (cols, rows) = (d.nx.div_ceil(stride), d.ny.div_ceil(stride));
    let (mut lo, mut hi) = (surface.min as f64, surface.max as f64);
    if hi <= lo {
        (lo, hi) = ((lo - 1.0).max(0.0), lo + 1.0);
    }
    let pixel = move |i: u32, j: u32| {
        let (x, y) = (i * stride, j * stride);
        if !open(x, y) {
            return FIXED;
        }
        let h = heights[(y * d.nx + x) as usize] as f64;
        viridis((h - lo) / (hi - lo))
    };
    Figure {
        title: format!(
            "Top surface: mean height {:.1}, Sq {:.2} (about a plane {:.2}) {}",
            unit.length(surface.mean),
            unit.length(surface.sq),
            unit.length(surface.sq_plane),
            unit.name
        ),
        x_label: unit.axis("x", ""),
        y_label: unit.axis("y", ""),
        span: [unit.length(d.nx as f64), unit.length(d.ny as f64)],
        walls: Walls {
            left: !d.periodic_x,
            right: !d.periodic_x,
            bottom: !d.periodic_y,
            top: !d.periodic_y,
        },
        cols,
        rows,
        scale,
        pixel: Box::new(pixel),
        legend: Vec::new(),
        bar: Some(ColourBar {
            lo: unit.length(lo),
            hi: unit.length(hi),
            label: format!("height of the highest solid voxel ({})", unit.name),
            map: viridis,
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::Engine;
    use crate::output::chart::{Canvas, INK};
    use crate::output::picture::slice::sample;
    use crate::scene::Setup;
    use crate::stats::ZIndex;

    #[test]
    fn figures_have_axes_a_title_and_their_image() {
        let text = "seed = 3\n[box]\nnx = 30\nny = 20\nnz = 30\n[stop]\nmax_steps = 200\n\
                    [[species]]\nshape = \"cuboid\"\nsize = [7, 5, 3]\ncount = 30\n";
        let mut engine = Engine::in_memory(Setup::parse(text).unwrap()).unwrap();
        engine.run(|_| {});
        let packing = Packing::of_engine(&engine);
        let index = ZIndex::new(&packing);
        let s = sample(&packing, &index, Plane::Xz { y: 10 }, 1);
        let c = slice_figure(&packing, &s, ColourBy::Species, &["blocks".into()]).render();
        // 30 voxels at 20 px each, plus the borders.
        assert!(
            c.width > 600 && c.height > 600,
            "{} x {}",
            c.width,
            c.height
        );
        let inked = c.pixels.iter().filter(|p| **p == INK).count();
        assert!(inked > 300, "{inked}");
        // The species colour and void both appear.
        assert!(c.pixels.contains(&species_colour(0)));
        assert!(c.pixels.contains(&VOID));
        let h = crate::stats::height_map(engine.grid());
        let sf = crate::stats::surface::surface(&h, 30);
        let c = height_figure(engine.grid().dims(), &h, &sf).render();
        assert!(c.pixels.contains(&viridis(1.0)));
    }

    /// Rows of `c` holding at least `n` pixels of the wall colour in a
    /// run, and columns likewise.
    fn wall_lines(c: &Canvas, n: usize) -> (usize, usize) {
        let at = |x: u32, y: u32| c.pixels[(y * c.width + x) as usize] == WALL;
        let rows = (0..c.height)
            .filter(|&y| (0..c.width).filter(|&x| at(x, y)).count() >= n)
            .count();
        let cols = (0..c.width)
            .filter(|&x| (0..c.height).filter(|&y| at(x, y)).count() >= n)
            .count();
        (rows, cols)
    }

    #[test]
    fn walls_and_the_floor_are_drawn_on_slices_and_periodic_sides_are_not() {
        for (x, walled) in [("periodic", false), ("wall", true)] {
            let text = format!(
                "seed = 3\n[box]\nnx = 30\nny = 20\nnz = 30\nx = \"{x}\"\n[stop]\nmax_steps = 50\n\
                 [[species]]\nshape = \"sphere\"\ndiameter = 5\ncount = 10\n"
            );
            let mut engine = Engine::in_memory(Setup::parse(&text).unwrap()).unwrap();
            engine.run(|_| {});
            let packing = Packing::of_engine(&engine);
            let index = ZIndex::new(&packing);
            let s = sample(&packing, &index, Plane::Xz { y: 10 }, 1);
            let c = slice_figure(&packing, &s, ColourBy::Id, &[]).render();
            let (rows, cols) = wall_lines(&c, 300);
            // The floor: a bar across the bottom (3 px); the walls: a bar
            // up each side, only when x is walled.
            assert_eq!(rows, 3, "{x}");
            assert_eq!(cols, if walled { 6 } else { 0 }, "{x}");
            let s = sample(&packing, &index, Plane::Xy { z: 2 }, 1);
            let c = slice_figure(&packing, &s, ColourBy::Id, &[]).render();
            assert_eq!(wall_lines(&c, 300), (0, if walled { 6 } else { 0 }), "{x}");
        }
    }
}
