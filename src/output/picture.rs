//! PNG pictures of a packing, each a figure with a title, axes with ticks
//! in voxels and axis titles: vertical (x–z) and horizontal (x–y) slices
//! with each particle in its own colour (by id) or in its species' colour
//! (with a legend), and the height map of the top surface with a colour
//! bar; and the charts of the solid-fraction profile along z and of the
//! coordination numbers ([`super::plot`]).
//!
//! A small box is scaled up by a whole factor so the picture's long side
//! is about [`TARGET`] px; a box longer than [`MAX_SIDE`] voxels is shown
//! every `stride`-th voxel (nearest sample), so a picture never needs more
//! than about `MAX_SIDE²` samples. Slices are re-drawn from the particle
//! table in bands of layers ([`crate::stats::labels`]), never as a
//! whole-box label array.

use super::plot::{
    Anchor, Canvas, Chart, INK, LABEL_FONT, PALETTE, Rgb, TICK_FONT, TITLE_FONT, Ticks, WHITE,
    text_width,
};
use crate::grid::Dims;
use crate::stats::labels::{self, ZIndex};
use crate::stats::{Measures, Packing, Region, Surface};

/// Long side, in px, that a small box's image is scaled up to (at most).
pub const TARGET: u32 = 600;
/// Longest side, in voxels, shown voxel for voxel; longer ones are
/// subsampled.
pub const MAX_SIDE: u32 = 1200;
/// Cells of a band of a slice drawn at once.
const BAND_CELLS: usize = 1 << 20;

const PAD: i64 = 10;
const GAP: i64 = 6;
const TICK_LEN: i64 = 5;
/// Width of the colour bar and of a legend swatch, in px.
const BAR_W: i64 = 16;
/// Colour of void voxels in a slice.
const VOID: Rgb = [0, 0, 0];
/// Colour of fixed voxels (container, base) in a slice, and of the columns
/// outside a container in the height map.
pub const FIXED: Rgb = [128, 128, 128];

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

/// A bright colour for particle `id`, from a hash of it, so that particles
/// with neighbouring ids get unrelated colours.
pub fn colour(id: u32) -> Rgb {
    // splitmix64 finaliser
    let mut h = (id as u64).wrapping_add(0x9e37_79b9_7f4a_7c15);
    h = (h ^ (h >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    h = (h ^ (h >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    h ^= h >> 31;
    let hue = (h & 0xffff) as f64 / 65536.0 * 6.0;
    let sat = 0.5 + 0.5 * ((h >> 16) & 0xff) as f64 / 255.0;
    let val = 0.65 + 0.35 * ((h >> 24) & 0xff) as f64 / 255.0;
    let c = val * sat;
    let x = c * (1.0 - (hue % 2.0 - 1.0).abs());
    let (r, g, b) = match hue as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = val - c;
    [r, g, b].map(|v| ((v + m) * 255.0).round() as u8)
}

/// The colour of species `s` (the chart palette, repeating after 10).
pub fn species_colour(s: u16) -> Rgb {
    PALETTE[s as usize % PALETTE.len()]
}

/// The viridis colour map at `t` in 0..=1 (matplotlib's, linear between
/// its tenths).
pub fn viridis(t: f64) -> Rgb {
    const STOPS: [Rgb; 11] = [
        [68, 1, 84],
        [72, 36, 117],
        [65, 68, 135],
        [53, 95, 141],
        [42, 120, 142],
        [33, 145, 140],
        [34, 168, 132],
        [68, 191, 112],
        [122, 209, 81],
        [189, 223, 38],
        [253, 231, 37],
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let f = t * 10.0;
    let i = (f.floor() as usize).min(9);
    let u = f - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    std::array::from_fn(|k| (a[k] as f64 + u * (b[k] as f64 - a[k] as f64)).round() as u8)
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

/// A colour bar beside a figure's image.
struct ColourBar {
    lo: f64,
    hi: f64,
    label: String,
}

/// A picture of `cols × rows` cells (each `scale` px square) with axes in
/// voxels over `size`, a title, and a legend or a colour bar on the right.
struct Figure<'a> {
    title: String,
    x_label: String,
    y_label: String,
    /// Voxels across and up that the image spans.
    size: [u32; 2],
    cols: u32,
    rows: u32,
    scale: u32,
    /// Colour of cell (col, row from the bottom).
    pixel: &'a dyn Fn(u32, u32) -> Rgb,
    legend: Vec<(Rgb, String)>,
    bar: Option<ColourBar>,
}

impl Figure<'_> {
    fn render(&self) -> Canvas {
        let font_h =
            |f: &embedded_graphics::mono_font::MonoFont<'_>| f.character_size.height as i64;
        let (img_w, img_h) = (
            (self.cols * self.scale) as i64,
            (self.rows * self.scale) as i64,
        );
        let x_ticks = Ticks::new(
            0.0,
            self.size[0] as f64,
            (img_w / 80).clamp(2, 10) as usize,
            None,
            false,
        );
        let y_ticks = Ticks::new(
            0.0,
            self.size[1] as f64,
            (img_h / 60).clamp(2, 10) as usize,
            None,
            false,
        );
        let y_tick_w = y_ticks.widest_label(&TICK_FONT);
        let left = PAD + font_h(&LABEL_FONT) + GAP + y_tick_w + GAP / 2 + TICK_LEN + 1;
        let top = PAD + font_h(&TITLE_FONT) + GAP;
        let bottom = 1 + TICK_LEN + GAP / 2 + font_h(&TICK_FONT) + GAP + font_h(&LABEL_FONT) + PAD;
        let bar_ticks = self
            .bar
            .as_ref()
            .map(|b| Ticks::new(b.lo, b.hi, (img_h / 60).clamp(2, 8) as usize, None, false));
        let right_extra = if let (Some(_), Some(t)) = (&self.bar, &bar_ticks) {
            let w = t.widest_label(&TICK_FONT);
            2 * GAP + BAR_W + TICK_LEN + GAP / 2 + w + GAP + font_h(&LABEL_FONT)
        } else if !self.legend.is_empty() {
            let w = self
                .legend
                .iter()
                .map(|(_, n)| text_width(n, &LABEL_FONT))
                .max()
                .unwrap_or(0) as i64;
            2 * GAP + BAR_W + GAP + w
        } else {
            let last = x_ticks
                .values()
                .last()
                .map_or(0, |&v| text_width(&x_ticks.label(v), &TICK_FONT))
                as i64;
            last / 2
        };
        let line_h = font_h(&LABEL_FONT) + 4;
        let mut width = left + img_w + right_extra + PAD;
        width = width.max(2 * PAD + text_width(&self.title, &TITLE_FONT) as i64);
        let mut height = top + img_h + bottom;
        height = height.max(top + self.legend.len() as i64 * line_h + PAD);
        let mut c = Canvas::new(width as u32, height as u32, WHITE);

        // The image, top row first.
        for j in 0..img_h {
            let row = self.rows - 1 - (j as u32 / self.scale);
            for i in 0..img_w {
                c.set(left + i, top + j, (self.pixel)(i as u32 / self.scale, row));
            }
        }
        // Axes, ticks, labels.
        let (ax_row, ax_col) = (top + img_h, left - 1);
        c.fill_rect(ax_col, top, ax_col + 1, ax_row + 1, INK);
        c.fill_rect(ax_col, ax_row, left + img_w, ax_row + 1, INK);
        let px = |v: f64| left + (v / self.size[0].max(1) as f64 * img_w as f64).round() as i64;
        let py =
            |v: f64| top + img_h - (v / self.size[1].max(1) as f64 * img_h as f64).round() as i64;
        for v in x_ticks.values() {
            let col = px(v).min(left + img_w - 1);
            c.fill_rect(col, ax_row + 1, col + 1, ax_row + 1 + TICK_LEN, INK);
            c.text(
                &x_ticks.label(v),
                &TICK_FONT,
                col,
                ax_row + 1 + TICK_LEN + GAP / 2,
                Anchor::Centre,
                INK,
            );
        }
        let tick_h = font_h(&TICK_FONT);
        for v in y_ticks.values() {
            let row = py(v).clamp(top, top + img_h - 1);
            c.fill_rect(ax_col - TICK_LEN, row, ax_col, row + 1, INK);
            c.text(
                &y_ticks.label(v),
                &TICK_FONT,
                ax_col - TICK_LEN - GAP / 2,
                row - tick_h / 2,
                Anchor::Right,
                INK,
            );
        }
        c.text(
            &self.title,
            &TITLE_FONT,
            width / 2,
            PAD,
            Anchor::Centre,
            INK,
        );
        c.text(
            &self.x_label,
            &LABEL_FONT,
            left + img_w / 2,
            ax_row + 1 + TICK_LEN + GAP / 2 + tick_h + GAP,
            Anchor::Centre,
            INK,
        );
        c.text_vertical(&self.y_label, &LABEL_FONT, PAD, top + img_h / 2, INK);

        let x0 = left + img_w + 2 * GAP;
        if let (Some(bar), Some(t)) = (&self.bar, &bar_ticks) {
            let span = (bar.hi - bar.lo).max(f64::MIN_POSITIVE);
            for j in 0..img_h {
                let v = bar.hi - (j as f64 + 0.5) / img_h as f64 * span;
                c.fill_rect(
                    x0,
                    top + j,
                    x0 + BAR_W,
                    top + j + 1,
                    viridis((v - bar.lo) / span),
                );
            }
            let bx = x0 + BAR_W;
            for v in t.values() {
                let row = (top + img_h - ((v - bar.lo) / span * img_h as f64).round() as i64)
                    .clamp(top, top + img_h - 1);
                c.fill_rect(bx, row, bx + TICK_LEN, row + 1, INK);
                c.text(
                    &t.label(v),
                    &TICK_FONT,
                    bx + TICK_LEN + GAP / 2,
                    row - tick_h / 2,
                    Anchor::Left,
                    INK,
                );
            }
            let w = t.widest_label(&TICK_FONT);
            c.text_vertical(
                &bar.label,
                &LABEL_FONT,
                bx + TICK_LEN + GAP / 2 + w + GAP,
                top + img_h / 2,
                INK,
            );
        } else {
            for (k, (colour, name)) in self.legend.iter().enumerate() {
                let y = top + k as i64 * line_h;
                c.fill_rect(x0, y + 2, x0 + BAR_W, y + line_h - 2, *colour);
                c.text(
                    name,
                    &LABEL_FONT,
                    x0 + BAR_W + GAP,
                    y + 1,
                    Anchor::Left,
                    INK,
                );
            }
        }
        c
    }
}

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
pub fn slice_figure(packing: &Packing, s: &Sampled, by: ColourBy, names: &[String]) -> Canvas {
    slice_figure_grouped(packing, s, by, names, None)
}

/// [`slice_figure`] with the species coloured by group: `group[species]`
/// indexes `names` (the size classes of one scene species share its colour).
pub fn slice_figure_grouped(
    packing: &Packing,
    s: &Sampled,
    by: ColourBy,
    names: &[String],
    group: Option<&[u16]>,
) -> Canvas {
    let (scale, _) = fit(s.cols, s.rows);
    let (what, x_label, y_label) = match s.plane {
        Plane::Xz { y } => (
            format!("Vertical slice at y = {y}"),
            "x (voxels)",
            "z (voxels, up)",
        ),
        Plane::Xy { z } => (
            format!("Horizontal slice at z = {z}"),
            "x (voxels)",
            "y (voxels)",
        ),
    };
    let particles = packing.particles;
    // A void cell may be a fixed voxel: the container's or the base's.
    let fixed_at = |i: u32, j: u32| {
        let (a, b) = (i * s.stride, j * s.stride);
        packing.fixed.is_some_and(|f| match s.plane {
            Plane::Xz { y } => b < f.top(a, y),
            Plane::Xy { z } => z < f.top(a, b),
        })
    };
    let pixel = |i: u32, j: u32| match s.cells[(j * s.cols + i) as usize] {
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
    let legend = match by {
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
        x_label: x_label.into(),
        y_label: y_label.into(),
        size: s.size,
        cols: s.cols,
        rows: s.rows,
        scale,
        pixel: &pixel,
        legend,
        bar: None,
    }
    .render()
}

/// The figure of the height map `heights` of a box of `d`, coloured from
/// its lowest to its highest column.
pub fn height_figure(d: Dims, heights: &[u32], surface: &Surface) -> Canvas {
    height_figure_over(d, heights, surface, &|_, _| true)
}

/// [`height_figure`] with the columns that `open` refuses (outside a
/// container) in grey.
pub fn height_figure_over(
    d: Dims,
    heights: &[u32],
    surface: &Surface,
    open: &dyn Fn(u32, u32) -> bool,
) -> Canvas {
    let (scale, stride) = fit(d.nx, d.ny);
    let (cols, rows) = (d.nx.div_ceil(stride), d.ny.div_ceil(stride));
    let (mut lo, mut hi) = (surface.min as f64, surface.max as f64);
    if hi <= lo {
        (lo, hi) = ((lo - 1.0).max(0.0), lo + 1.0);
    }
    let pixel = |i: u32, j: u32| {
        let (x, y) = (i * stride, j * stride);
        if !open(x, y) {
            return FIXED;
        }
        let h = heights[(y * d.nx + x) as usize] as f64;
        viridis((h - lo) / (hi - lo))
    };
    Figure {
        title: format!(
            "Top surface: mean height {:.1}, Sq {:.2} (about a plane {:.2}) voxels",
            surface.mean, surface.sq, surface.sq_plane
        ),
        x_label: "x (voxels)".into(),
        y_label: "y (voxels)".into(),
        size: [d.nx, d.ny],
        cols,
        rows,
        scale,
        pixel: &pixel,
        legend: Vec::new(),
        bar: Some(ColourBar {
            lo,
            hi,
            label: "height of the highest solid voxel (voxels)".into(),
        }),
    }
    .render()
}

/// The chart of the solid fraction per layer along z: all particles, each
/// species when there are several, the bulk region's z bounds and the mean
/// surface height.
pub fn profile_chart(m: &Measures, names: &[String], d: Dims) -> Chart {
    let nz = m.profile.len();
    let edges: Vec<f64> = (0..=nz).map(|z| z as f64).collect();
    let mut chart = Chart::new(
        format!(
            "Solid fraction along z: box {:.3}, bulk {}",
            m.bed.box_fraction,
            m.bed
                .bulk
                .as_ref()
                .map_or("-".to_string(), |b| format!("{:.3}", b.fraction))
        ),
        "height z (voxels above the floor)",
        "solid fraction of the layer",
    )
    .x_range(0.0, nz as f64)
    .y_range(0.0, 1.0)
    .y_tick_step(0.1)
    .steps(&edges, &m.profile)
    .name("all particles")
    .colour(INK);
    if m.species.len() > 1 {
        for (k, s) in m.species.iter().enumerate() {
            let values: Vec<f64> = s
                .layers
                .iter()
                .enumerate()
                .map(|(z, &v)| m.layer_fraction(v, z, d))
                .collect();
            chart = chart
                .steps(&edges, &values)
                .name(names.get(k).cloned().unwrap_or_default())
                .colour(species_colour(k as u16));
        }
    }
    if let Some(b) = &m.bed.bulk {
        for (k, z) in b.z.iter().enumerate() {
            chart = chart
                .line(&[[*z as f64, 0.0], [*z as f64, 1.0]])
                .colour([150, 150, 150]);
            if k == 0 {
                chart = chart.name(format!("bulk region z {}:{}", b.z[0], b.z[1]));
            }
        }
    }
    let s = m.surface.mean;
    chart
        .line(&[[s, 0.0], [s, 1.0]])
        .colour([214, 39, 40])
        .name(format!("mean surface {s:.1}"))
}

/// The chart of the coordination numbers: all particles as bars, those in
/// the bulk region (`bulk[k]` with k contacts) as an outline.
pub fn coordination_chart(m: &Measures, bulk: &[u64]) -> Chart {
    let c = &m.contacts;
    let k = c.distribution.len().max(1);
    let edges: Vec<f64> = (0..=k).map(|i| i as f64 - 0.5).collect();
    let mut values: Vec<f64> = c.distribution.iter().map(|&v| v as f64).collect();
    values.resize(k, 0.0);
    let f = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.2}"));
    let mut chart = Chart::new(
        format!(
            "Coordination numbers: mean {} (bulk {}), {} particles",
            f(c.mean),
            f(m.bulk_coordination.mean),
            c.particles
        ),
        "contacts per particle (other particles sharing a voxel face)",
        "particles (count)",
    )
    .x_range(-0.5, k as f64 - 0.5)
    .bars(&edges, &values)
    .colour([160, 174, 192])
    .name("all particles");
    if k <= 25 {
        chart = chart.x_tick_step(1.0);
    }
    if m.bulk_coordination.particles > 0 {
        let mut b: Vec<f64> = bulk.iter().map(|&v| v as f64).collect();
        b.resize(k, 0.0);
        chart = chart
            .steps(&edges, &b)
            .name("centroid in the bulk region")
            .colour(PALETTE[0]);
    }
    chart
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::Engine;
    use crate::scene::Setup;

    #[test]
    fn fit_scales_small_boxes_and_subsamples_large_ones() {
        assert_eq!(fit(40, 40), (15, 1));
        assert_eq!(fit(160, 260), (2, 1));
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

    #[test]
    fn colours_are_bright_and_differ_between_neighbours() {
        for id in 0..1000 {
            let (a, b) = (colour(id), colour(id + 1));
            assert!(a.iter().any(|&c| c >= 160), "{id}: {a:?}");
            let dist: i32 = a
                .iter()
                .zip(b)
                .map(|(&p, q)| (p as i32 - q as i32).abs())
                .sum();
            assert!(dist > 0, "{id}");
        }
        assert_eq!(viridis(0.0), [68, 1, 84]);
        assert_eq!(viridis(1.0), [253, 231, 37]);
        assert_eq!(viridis(f64::NAN), [68, 1, 84]);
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

    #[test]
    fn figures_have_axes_a_title_and_their_image() {
        let text = "seed = 3\n[box]\nnx = 30\nny = 20\nnz = 30\n[stop]\nmax_steps = 200\n\
                    [[species]]\nshape = \"cuboid\"\nsize = [7, 5, 3]\ncount = 30\n";
        let mut engine = Engine::in_memory(Setup::parse(text).unwrap()).unwrap();
        engine.run(|_| {});
        let packing = Packing::of_engine(&engine);
        let index = ZIndex::new(&packing);
        let s = sample(&packing, &index, Plane::Xz { y: 10 }, 1);
        let c = slice_figure(&packing, &s, ColourBy::Species, &["blocks".into()]);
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
        let c = height_figure(engine.grid().dims(), &h, &sf);
        assert!(c.pixels.contains(&viridis(1.0)));
    }
}
