//! What charts and figures draw on: the few operations of the one layout
//! ([`Surface`]), done by the raster [`Canvas`] (PNG, here) and by the
//! vector `Svg` (SVG, in [`super::svg`]), so that both formats come from
//! the same drawing code; and [`Drawing`], a picture that can draw itself
//! on either.

use super::canvas::{Anchor, Canvas};
use super::style::{Rgb, WHITE};
use embedded_graphics::mono_font::MonoFont;
use std::io::{self, Write};

/// A drawing surface in px, (0, 0) at the top left; every length is in
/// the px of the PNG, so the SVG has the same layout.
pub trait Surface {
    /// The surface's width in px.
    fn width(&self) -> i64;
    /// Fills `x0..x1 × y0..y1` (half-open).
    fn fill_rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, c: Rgb);
    /// A polyline `thickness` px wide through `points` (pixel centres at
    /// whole numbers), clipped to `clip` (`x0, y0, x1, y1`) when given; a
    /// single point is a dot.
    fn polyline(&mut self, points: &[[f64; 2]], thickness: u32, c: Rgb, clip: Option<[i64; 4]>);
    /// `text` with its top at `y`, placed at `x` by `anchor`.
    fn text(&mut self, text: &str, font: &MonoFont<'_>, x: i64, y: i64, anchor: Anchor, c: Rgb);
    /// `text` turned a quarter turn anticlockwise, its left edge at `x`,
    /// centred on `y_centre`.
    fn text_vertical(&mut self, text: &str, font: &MonoFont<'_>, x: i64, y_centre: i64, c: Rgb);
    /// An image of `cols × rows` cells, each `scale` px square, its top
    /// left at (`left`, `top`); `pixel(col, row)` counts rows from the
    /// bottom.
    fn cells(&mut self, at: [i64; 2], size: [u32; 2], scale: u32, pixel: &dyn Fn(u32, u32) -> Rgb);
}

/// A picture that lays itself out and draws on any [`Surface`].
pub trait Drawing {
    /// Its size in px.
    fn size(&self) -> (u32, u32);
    /// Draws it on `s`, which is [`Self::size`] large and white.
    fn draw(&self, s: &mut dyn Surface);
}

/// `d` drawn on a canvas.
pub fn raster(d: &dyn Drawing) -> Canvas {
    let (w, h) = d.size();
    let mut c = Canvas::new(w, h, WHITE);
    d.draw(&mut c);
    c
}

/// The picture formats to write.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Formats {
    Png,
    Svg,
    Both,
}

impl Default for Formats {
    /// Both: the PNG for a look in any viewer and for the scripts that read
    /// it, the SVG for a paper.
    fn default() -> Formats {
        Formats::Both
    }
}

impl Formats {
    pub fn png(self) -> bool {
        self != Formats::Svg
    }

    pub fn svg(self) -> bool {
        self != Formats::Png
    }
}

/// Writes `d` as PNG to `out`.
pub fn write_png(d: &dyn Drawing, mut out: &mut dyn Write) -> io::Result<()> {
    raster(d).write_png(&mut out)
}

impl Surface for Canvas {
    fn width(&self) -> i64 {
        self.width as i64
    }

    fn fill_rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, c: Rgb) {
        Canvas::fill_rect(self, x0, y0, x1, y1, c);
    }

    fn polyline(&mut self, points: &[[f64; 2]], thickness: u32, c: Rgb, clip: Option<[i64; 4]>) {
        if let [p] = points {
            self.line(*p, *p, thickness, c, clip);
        }
        for w in points.windows(2) {
            self.line(w[0], w[1], thickness, c, clip);
        }
    }

    fn text(&mut self, text: &str, font: &MonoFont<'_>, x: i64, y: i64, anchor: Anchor, c: Rgb) {
        Canvas::text(self, text, font, x, y, anchor, c);
    }

    fn text_vertical(&mut self, text: &str, font: &MonoFont<'_>, x: i64, y_centre: i64, c: Rgb) {
        Canvas::text_vertical(self, text, font, x, y_centre, c);
    }

    fn cells(&mut self, at: [i64; 2], size: [u32; 2], scale: u32, pixel: &dyn Fn(u32, u32) -> Rgb) {
        let [cols, rows] = size;
        let scale = scale.max(1);
        // Each cell's colour once, for its `scale` × `scale` px.
        let mut line = Vec::with_capacity(cols as usize);
        for r in 0..rows {
            let row = rows - 1 - r;
            line.clear();
            line.extend((0..cols).map(|i| pixel(i, row)));
            for j in (r * scale) as i64..((r + 1) * scale) as i64 {
                for i in 0..(cols * scale) as i64 {
                    self.set(at[0] + i, at[1] + j, line[i as usize / scale as usize]);
                }
            }
        }
    }
}
