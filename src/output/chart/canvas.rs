//! An RGB canvas in memory: pixels, filled rectangles, lines, text
//! (straight and turned a quarter turn), and its PNG encoding.

use super::style::{BLACK, Rgb, WHITE};
use embedded_graphics::mono_font::{MonoFont, MonoTextStyle};
use embedded_graphics::pixelcolor::Rgb888;
use embedded_graphics::prelude::*;
use embedded_graphics::text::{Baseline, Text};
use std::convert::Infallible;
use std::io::{self, Write};

/// An RGB image in memory, row by row from the top left. It is an
/// `embedded-graphics` [`DrawTarget`], so its text and primitives draw on
/// it; pixels outside it are dropped.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Canvas {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<Rgb>,
}

/// Where a text is placed horizontally relative to its `x`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Anchor {
    Left,
    Centre,
    Right,
}

impl Canvas {
    /// A canvas of `width × height` px filled with `background`.
    pub fn new(width: u32, height: u32, background: Rgb) -> Canvas {
        Canvas {
            width,
            height,
            pixels: vec![background; width as usize * height as usize],
        }
    }

    /// The pixel at (x, y), `None` outside.
    pub fn get(&self, x: i64, y: i64) -> Option<Rgb> {
        self.index(x, y).map(|i| self.pixels[i])
    }

    /// Sets the pixel at (x, y); outside the canvas nothing happens.
    pub fn set(&mut self, x: i64, y: i64, c: Rgb) {
        if let Some(i) = self.index(x, y) {
            self.pixels[i] = c;
        }
    }

    fn index(&self, x: i64, y: i64) -> Option<usize> {
        ((0..self.width as i64).contains(&x) && (0..self.height as i64).contains(&y))
            .then(|| y as usize * self.width as usize + x as usize)
    }

    /// Fills the pixels `x0..x1 × y0..y1` (half-open, clipped).
    pub fn fill_rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, c: Rgb) {
        let (x0, x1) = (x0.max(0), x1.min(self.width as i64));
        let (y0, y1) = (y0.max(0), y1.min(self.height as i64));
        for y in y0..y1 {
            for x in x0..x1 {
                self.set(x, y, c);
            }
        }
    }

    /// A straight line `thickness` px wide from (x0, y0) to (x1, y1),
    /// in px coordinates (pixel centres at whole numbers), clipped to
    /// `clip` (`x0, y0, x1, y1` half-open) when given.
    pub fn line(
        &mut self,
        from: [f64; 2],
        to: [f64; 2],
        thickness: u32,
        c: Rgb,
        clip: Option<[i64; 4]>,
    ) {
        let (dx, dy) = (to[0] - from[0], to[1] - from[1]);
        let n = dx.abs().max(dy.abs()).ceil().max(1.0) as i64;
        let t = thickness.max(1) as i64;
        for k in 0..=n {
            let f = k as f64 / n as f64;
            let (x, y) = (
                (from[0] + f * dx).round() as i64,
                (from[1] + f * dy).round() as i64,
            );
            for oy in -(t - 1) / 2..=t / 2 {
                for ox in -(t - 1) / 2..=t / 2 {
                    let (px, py) = (x + ox, y + oy);
                    if clip
                        .is_none_or(|[x0, y0, x1, y1]| px >= x0 && px < x1 && py >= y0 && py < y1)
                    {
                        self.set(px, py, c);
                    }
                }
            }
        }
    }

    /// Draws `text` in `font` with its top at `y`, placed at `x` by
    /// `anchor`.
    pub fn text(
        &mut self,
        text: &str,
        font: &MonoFont<'_>,
        x: i64,
        y: i64,
        anchor: Anchor,
        c: Rgb,
    ) {
        let w = text_width(text, font) as i64;
        let left = match anchor {
            Anchor::Left => x,
            Anchor::Centre => x - w / 2,
            Anchor::Right => x - w,
        };
        let style = MonoTextStyle::new(font, Rgb888::new(c[0], c[1], c[2]));
        let pos = Point::new(left as i32, y as i32);
        // Drawing on a canvas cannot fail.
        let _ = Text::with_baseline(text, pos, style, Baseline::Top).draw(self);
    }

    /// Draws `text` turned a quarter turn anticlockwise (read from bottom
    /// to top), its left edge at `x`, centred on `y_centre`.
    pub fn text_vertical(
        &mut self,
        text: &str,
        font: &MonoFont<'_>,
        x: i64,
        y_centre: i64,
        c: Rgb,
    ) {
        let (w, h) = (text_width(text, font), font.character_size.height);
        if w == 0 {
            return;
        }
        let mut tile = Canvas::new(w, h, WHITE);
        tile.text(text, font, 0, 0, Anchor::Left, BLACK);
        let top = y_centre - w as i64 / 2;
        for j in 0..h as i64 {
            for i in 0..w as i64 {
                if tile.get(i, j) == Some(BLACK) {
                    // Column i of the text becomes row w-1-i; row j column j.
                    self.set(x + j, top + (w as i64 - 1 - i), c);
                }
            }
        }
    }

    /// Writes the canvas as an 8-bit RGB PNG.
    pub fn write_png(&self, out: &mut impl Write) -> io::Result<()> {
        let mut enc = png::Encoder::new(out, self.width, self.height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header()?;
        writer.write_image_data(self.pixels.as_flattened())?;
        writer.finish()?;
        Ok(())
    }
}

impl OriginDimensions for Canvas {
    fn size(&self) -> Size {
        Size::new(self.width, self.height)
    }
}

impl DrawTarget for Canvas {
    type Color = Rgb888;
    type Error = Infallible;

    fn draw_iter<I>(&mut self, pixels: I) -> std::result::Result<(), Infallible>
    where
        I: IntoIterator<Item = Pixel<Rgb888>>,
    {
        for Pixel(p, c) in pixels {
            self.set(p.x as i64, p.y as i64, [c.r(), c.g(), c.b()]);
        }
        Ok(())
    }
}

/// Width in px of `text` set in `font`.
pub fn text_width(text: &str, font: &MonoFont<'_>) -> u32 {
    let n = text.chars().count() as u32;
    if n == 0 {
        0
    } else {
        n * font.character_size.width + (n - 1) * font.character_spacing
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::chart::style::LABEL_FONT;

    #[test]
    fn labels_render_pixels_where_they_belong() {
        let mut c = Canvas::new(200, 60, WHITE);
        c.text("", &LABEL_FONT, 10, 10, Anchor::Left, BLACK);
        assert!(c.pixels.iter().all(|&p| p == WHITE));
        c.text("57.3°", &LABEL_FONT, 100, 10, Anchor::Centre, BLACK);
        let w = text_width("57.3°", &LABEL_FONT) as i64;
        let cw = LABEL_FONT.character_size.width as i64;
        let ch = LABEL_FONT.character_size.height as i64;
        assert_eq!(w, 5 * cw);
        let inked: Vec<(i64, i64)> = (0..60)
            .flat_map(|y| (0..200).map(move |x| (x, y)))
            .filter(|&(x, y)| c.get(x, y) == Some(BLACK))
            .collect();
        assert!(inked.len() > 20, "{}", inked.len());
        for (x, y) in inked {
            assert!(
                (100 - w / 2..100 + w / 2 + 1).contains(&x) && (10..10 + ch).contains(&y),
                "({x}, {y})"
            );
        }
        // A turned label is taller than wide.
        let mut v = Canvas::new(40, 200, WHITE);
        v.text_vertical("count", &LABEL_FONT, 5, 100, BLACK);
        let ys: Vec<i64> = (0..200)
            .filter(|&y| (0..40).any(|x| v.get(x, y) == Some(BLACK)))
            .collect();
        let xs: Vec<i64> = (0..40)
            .filter(|&x| (0..200).any(|y| v.get(x, y) == Some(BLACK)))
            .collect();
        assert!(
            ys.len() > 25 && xs.len() <= 13,
            "{} rows, {} columns",
            ys.len(),
            xs.len()
        );
    }
}
