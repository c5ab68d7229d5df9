//! A figure: an image of cells (a slice, a height map), each cell a square
//! of whole px, inside axes in voxels with a title, and a legend or a
//! colour bar on its right; laid out and framed by [`super::layout`],
//! drawn as PNG or SVG ([`super::surface`]).

use super::canvas::{Anchor, Canvas, text_width};
use super::layout::{Area, Margins, Tick, Titles, draw_axes};
use super::style::{GAP, INK, LABEL_FONT, PAD, Rgb, TICK_FONT, TICK_LEN, TITLE_FONT};
use super::surface::{self, Drawing, Surface};
use super::ticks::Ticks;
use embedded_graphics::mono_font::MonoFont;

/// Width of the colour bar and of a legend swatch, in px.
const BAR_W: i64 = 16;

/// A colour bar beside a figure's image.
pub struct ColourBar {
    pub lo: f64,
    pub hi: f64,
    pub label: String,
    /// The colour of a value, from 0 at `lo` to 1 at `hi`.
    pub map: fn(f64) -> Rgb,
}

/// The edges of a figure's image that are walls (solid), drawn as dark
/// bars along them.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Walls {
    pub left: bool,
    pub right: bool,
    pub bottom: bool,
    pub top: bool,
}

impl Walls {
    pub fn any(&self) -> bool {
        self.left || self.right || self.bottom || self.top
    }
}

/// The colour of a wall on a figure: light, against the black void and
/// the mid grey of fixed voxels.
pub const WALL: Rgb = [225, 225, 225];

/// Thickness of a wall's bar, in px: thin, since it lies over the edge
/// cells (at most half a cell of a scale of 6 px and more).
const WALL_W: i64 = 3;

/// A picture of `cols × rows` cells (each `scale` px square) with axes
/// over `span`, a title, and a legend or a colour bar on the right.
pub struct Figure<'a> {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// Lengths across and up that the image spans, in the axes' unit.
    pub span: [f64; 2],
    /// Edges drawn as walls.
    pub walls: Walls,
    pub cols: u32,
    pub rows: u32,
    pub scale: u32,
    /// Colour of cell (col, row from the bottom).
    pub pixel: Box<dyn Fn(u32, u32) -> Rgb + Sync + 'a>,
    pub legend: Vec<(Rgb, String)>,
    pub bar: Option<ColourBar>,
}

/// Where a figure's parts go: its size, the image's corner and size,
/// the ticks of its axes and of its colour bar.
struct Placed {
    width: i64,
    height: i64,
    left: i64,
    top: i64,
    img_w: i64,
    img_h: i64,
    x_ticks: Ticks,
    y_ticks: Ticks,
    bar_ticks: Option<Ticks>,
    line_h: i64,
}

fn font_h(f: &MonoFont<'_>) -> i64 {
    f.character_size.height as i64
}

impl Figure<'_> {
    /// Draws the figure on a canvas.
    pub fn render(&self) -> Canvas {
        surface::raster(self)
    }

    /// The figure as an SVG document.
    pub fn svg(&self) -> String {
        super::svg::vector(self)
    }

    /// Lays the figure out.
    fn place(&self) -> Placed {
        let (img_w, img_h) = (
            (self.cols * self.scale) as i64,
            (self.rows * self.scale) as i64,
        );
        let x_ticks = Ticks::new(
            0.0,
            self.span[0],
            (img_w / 80).clamp(2, 10) as usize,
            None,
            false,
        );
        let y_ticks = Ticks::new(
            0.0,
            self.span[1],
            (img_h / 60).clamp(2, 10) as usize,
            None,
            false,
        );
        let y_tick_w = y_ticks.widest_label(&TICK_FONT);
        let Margins { left, top, bottom } = Margins::new(&self.titles(), y_tick_w);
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
        Placed {
            width,
            height,
            left,
            top,
            img_w,
            img_h,
            x_ticks,
            y_ticks,
            bar_ticks,
            line_h,
        }
    }

    fn titles(&self) -> Titles<'_> {
        Titles {
            title: &self.title,
            x_label: &self.x_label,
            y_label: &self.y_label,
        }
    }
}

impl Drawing for Figure<'_> {
    fn size(&self) -> (u32, u32) {
        let p = self.place();
        (p.width as u32, p.height as u32)
    }

    fn draw(&self, c: &mut dyn Surface) {
        let Placed {
            left,
            top,
            img_w,
            img_h,
            x_ticks,
            y_ticks,
            bar_ticks,
            line_h,
            ..
        } = self.place();
        c.cells([left, top], [self.cols, self.rows], self.scale, &self.pixel);
        // Walls over the image's edge cells, inside the axes.
        let (right, bottom) = (left + img_w, top + img_h);
        let w = WALL_W.min(self.scale as i64 / 2).max(1);
        let walls = &self.walls;
        for (on, x0, y0, x1, y1) in [
            (walls.left, left, top, left + w, bottom),
            (walls.right, right - w, top, right, bottom),
            (walls.bottom, left, bottom - w, right, bottom),
            (walls.top, left, top, right, top + w),
        ] {
            if on {
                c.fill_rect(x0, y0, x1, y1, WALL);
            }
        }
        // Axes, ticks, labels, titles.
        let span = |k: usize| self.span[k].max(f64::MIN_POSITIVE);
        let px = |v: f64| left + (v / span(0) * img_w as f64).round() as i64;
        let py = |v: f64| top + img_h - (v / span(1) * img_h as f64).round() as i64;
        let x_axis: Vec<Tick> = x_ticks
            .values()
            .into_iter()
            .map(|v| Tick {
                at: px(v).min(left + img_w - 1),
                label: x_ticks.label(v),
            })
            .collect();
        let y_axis: Vec<Tick> = y_ticks
            .values()
            .into_iter()
            .map(|v| Tick {
                at: py(v).clamp(top, top + img_h - 1),
                label: y_ticks.label(v),
            })
            .collect();
        let area = Area {
            left,
            top,
            width: img_w,
            height: img_h,
        };
        draw_axes(c, &area, &x_axis, &y_axis, &self.titles());
        let tick_h = font_h(&TICK_FONT);

        let x0 = left + img_w + 2 * GAP;
        if let (Some(bar), Some(t)) = (&self.bar, &bar_ticks) {
            let span = (bar.hi - bar.lo).max(f64::MIN_POSITIVE);
            let shade = |_: u32, row: u32| {
                let v = bar.lo + (row as f64 + 0.5) / img_h as f64 * span;
                (bar.map)((v - bar.lo) / span)
            };
            c.cells([x0, top], [BAR_W as u32, img_h as u32], 1, &shade);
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
    }
}
