//! A small SVG writer: the [`Surface`] of the vector pictures, written as
//! text. Rectangles and lines at the px coordinates of the PNG layout,
//! text in a monospace font stretched to the width the layout gave it (so
//! it fits where the bitmap font did), and an image of cells as one path
//! per colour of rectangles merged along rows and down columns (a slice
//! stays vector and small).

use super::canvas::{Anchor, text_width};
use super::style::{Rgb, WHITE};
use super::surface::{Drawing, Surface};
use embedded_graphics::mono_font::MonoFont;
use std::collections::BTreeMap;
use std::fmt::Write;

/// The font the SVG asks for: monospace, like the PNG's bitmap fonts.
const FONT_FAMILY: &str = "DejaVu Sans Mono, Menlo, Consolas, monospace";

/// An SVG document being drawn.
pub struct Svg {
    width: u32,
    body: String,
    clips: Vec<[i64; 4]>,
}

impl Svg {
    /// An SVG of `width × height` px on white.
    pub fn new(width: u32, height: u32) -> Svg {
        let mut body = String::new();
        let _ = write!(
            body,
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n\
             <svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" \
             width=\"{width}\" height=\"{height}\" viewBox=\"0 0 {width} {height}\" \
             font-family=\"{FONT_FAMILY}\">\n"
        );
        let mut svg = Svg {
            width,
            body,
            clips: Vec::new(),
        };
        svg.fill_rect(0, 0, width as i64, height as i64, WHITE);
        svg
    }

    /// The document's text.
    pub fn finish(mut self) -> String {
        self.body.push_str("</svg>\n");
        self.body
    }

    /// The id of the clip path of `rect`, defined on its first use.
    fn clip_id(&mut self, rect: [i64; 4]) -> usize {
        if let Some(k) = self.clips.iter().position(|&r| r == rect) {
            return k;
        }
        let [x0, y0, x1, y1] = rect;
        let k = self.clips.len();
        let _ = writeln!(
            self.body,
            "<clipPath id=\"clip{k}\"><rect x=\"{x0}\" y=\"{y0}\" width=\"{}\" height=\"{}\"/></clipPath>",
            x1 - x0,
            y1 - y0
        );
        self.clips.push(rect);
        k
    }

    /// A `<text>` element at `x` (left), baseline `y`, `attrs` added.
    fn text_element(
        &mut self,
        text: &str,
        font: &MonoFont<'_>,
        x: f64,
        y: f64,
        attrs: &str,
        c: Rgb,
    ) {
        let w = text_width(text, font);
        if w == 0 {
            return;
        }
        // A monospace glyph's advance is about 0.6 em: the size that sets
        // the characters at the bitmap font's width; textLength makes it
        // exact whatever font the viewer has.
        let size = font.character_size.width as f64 / 0.6;
        let _ = writeln!(
            self.body,
            "<text x=\"{}\" y=\"{}\" font-size=\"{}\" textLength=\"{w}\" \
             lengthAdjust=\"spacingAndGlyphs\" fill=\"{}\"{attrs}>{}</text>",
            num(x),
            num(y),
            num(size),
            hex(c),
            escape(text)
        );
    }
}

/// `d` drawn as an SVG document.
pub fn vector(d: &dyn Drawing) -> String {
    let (w, h) = d.size();
    let mut s = Svg::new(w, h);
    d.draw(&mut s);
    s.finish()
}

/// Writes `d` as SVG to `out`.
pub fn write_svg(d: &dyn Drawing, out: &mut dyn std::io::Write) -> std::io::Result<()> {
    out.write_all(vector(d).as_bytes())
}

/// `c` as `#rrggbb`.
fn hex(c: Rgb) -> String {
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

/// A coordinate with at most two decimals, without trailing zeros.
fn num(v: f64) -> String {
    let s = format!("{v:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}

/// `text` with XML's special characters escaped.
fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for ch in text.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c if (c as u32) < 0x20 => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

impl Surface for Svg {
    fn width(&self) -> i64 {
        self.width as i64
    }

    fn fill_rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, c: Rgb) {
        if x1 <= x0 || y1 <= y0 {
            return;
        }
        let _ = writeln!(
            self.body,
            "<rect x=\"{x0}\" y=\"{y0}\" width=\"{}\" height=\"{}\" fill=\"{}\" shape-rendering=\"crispEdges\"/>",
            x1 - x0,
            y1 - y0,
            hex(c)
        );
    }

    fn polyline(&mut self, points: &[[f64; 2]], thickness: u32, c: Rgb, clip: Option<[i64; 4]>) {
        let finite: Vec<[f64; 2]> = points
            .iter()
            .copied()
            .filter(|p| p[0].is_finite() && p[1].is_finite())
            .collect();
        if finite.is_empty() {
            return;
        }
        let clip = clip.map(|r| format!(" clip-path=\"url(#clip{})\"", self.clip_id(r)));
        // A pixel's centre lies half a px into it.
        let mut d = String::new();
        for (k, p) in finite.iter().enumerate() {
            let _ = write!(
                d,
                "{}{} {}",
                if k == 0 { "M" } else { " L" },
                num(p[0] + 0.5),
                num(p[1] + 0.5)
            );
        }
        if finite.len() == 1 {
            // A dot: a segment of no length with round caps.
            d.push_str(" h0");
        }
        let _ = writeln!(
            self.body,
            "<path d=\"{d}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{thickness}\" \
             stroke-linejoin=\"round\" stroke-linecap=\"round\"{}/>",
            hex(c),
            clip.unwrap_or_default()
        );
    }

    fn text(&mut self, text: &str, font: &MonoFont<'_>, x: i64, y: i64, anchor: Anchor, c: Rgb) {
        let w = text_width(text, font) as i64;
        let left = match anchor {
            Anchor::Left => x,
            Anchor::Centre => x - w / 2,
            Anchor::Right => x - w,
        };
        let baseline = (y + font.baseline as i64) as f64;
        self.text_element(text, font, left as f64, baseline, "", c);
    }

    fn text_vertical(&mut self, text: &str, font: &MonoFont<'_>, x: i64, y_centre: i64, c: Rgb) {
        // Turned about its baseline: the glyphs' tops face left, as on the
        // canvas.
        let w = text_width(text, font) as f64;
        let (bx, by) = ((x + font.baseline as i64) as f64, y_centre as f64);
        let turn = format!(
            " transform=\"translate({} {}) rotate(-90)\"",
            num(bx),
            num(by)
        );
        self.text_element(text, font, -w / 2.0, 0.0, &turn, c);
    }

    fn cells(&mut self, at: [i64; 2], size: [u32; 2], scale: u32, pixel: &dyn Fn(u32, u32) -> Rgb) {
        let [cols, rows] = size;
        // Runs of one colour along each row (from the top), a run carried
        // down while the next row has the same one.
        let mut paths: BTreeMap<Rgb, String> = BTreeMap::new();
        // The runs still open, by x: (run, its top row).
        let mut open: Vec<((u32, u32, Rgb), u32)> = Vec::new();
        let close =
            |paths: &mut BTreeMap<Rgb, String>, (x0, x1, c): (u32, u32, Rgb), y0: u32, y1| {
                let d = paths.entry(c).or_default();
                let _ = write!(d, "M{x0} {y0}h{}v{}h-{}z", x1 - x0, y1 - y0, x1 - x0);
            };
        let mut runs = Vec::new();
        for y in 0..rows {
            let row = rows - 1 - y;
            runs.clear();
            let mut x = 0;
            while x < cols {
                let c = pixel(x, row);
                let start = x;
                x += 1;
                while x < cols && pixel(x, row) == c {
                    x += 1;
                }
                runs.push((start, x, c));
            }
            // Both lists are in x order: a run open above goes on when
            // this row has the same one, and is closed (in x order) when
            // not.
            let mut next = Vec::with_capacity(runs.len());
            let mut k = 0;
            for &run in &runs {
                while k < open.len() && open[k].0.0 < run.0 {
                    close(&mut paths, open[k].0, open[k].1, y);
                    k += 1;
                }
                if k < open.len() && open[k].0 == run {
                    next.push((run, open[k].1));
                    k += 1;
                } else {
                    next.push((run, y));
                }
            }
            for &(run, top) in &open[k..] {
                close(&mut paths, run, top, y);
            }
            open = next;
        }
        for (run, top) in std::mem::take(&mut open) {
            close(&mut paths, run, top, rows);
        }
        let _ = writeln!(
            self.body,
            "<g transform=\"translate({} {}) scale({})\" shape-rendering=\"crispEdges\">",
            at[0],
            at[1],
            scale.max(1)
        );
        for (c, d) in paths {
            let _ = writeln!(self.body, "<path fill=\"{}\" d=\"{d}\"/>", hex(c));
        }
        self.body.push_str("</g>\n");
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::chart::style::{INK, LABEL_FONT};

    #[test]
    fn numbers_and_text_are_written_plainly() {
        assert_eq!(num(3.0), "3");
        assert_eq!(num(2.5), "2.5");
        assert_eq!(num(-0.001), "0");
        assert_eq!(escape("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
    }

    #[test]
    fn cells_merge_into_rectangles_of_one_colour() {
        let mut s = Svg::new(10, 10);
        // 4 × 3 cells: the left half red, the right half blue.
        let red = [255, 0, 0];
        let blue = [0, 0, 255];
        s.cells([2, 3], [4, 3], 2, &|i, _| if i < 2 { red } else { blue });
        s.text("x < 1", &LABEL_FONT, 5, 5, Anchor::Centre, INK);
        let text = s.finish();
        assert!(
            text.contains("<path fill=\"#ff0000\" d=\"M0 0h2v3h-2z\"/>"),
            "{text}"
        );
        assert!(
            text.contains("<path fill=\"#0000ff\" d=\"M2 0h2v3h-2z\"/>"),
            "{text}"
        );
        assert!(text.contains("translate(2 3) scale(2)"));
        assert!(text.contains(">x &lt; 1</text>"));
        assert!(text.ends_with("</svg>\n"));
    }
}
