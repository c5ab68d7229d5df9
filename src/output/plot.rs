//! A small chart renderer: bar charts (histograms) and line or step charts
//! (profiles) on an RGB canvas, with axes, ticks with numeric labels, axis
//! titles and a title, written as PNG.
//!
//! Text uses the bitmap mono fonts of `embedded-graphics` (ISO 8859-1, so
//! `°`, `µ` and `±` render; a character outside it shows as `?`), drawn
//! through [`Canvas`]'s `DrawTarget`. No system font and no font file is
//! read.
//!
//! ```no_run
//! use voxpack::output::plot::Chart;
//! Chart::new("Counts", "angle (°)", "particles")
//!     .x_range(0.0, 90.0)
//!     .x_tick_step(10.0)
//!     .bars(&[0.0, 30.0, 60.0, 90.0], &[4.0, 9.0, 2.0])
//!     .write_png(std::path::Path::new("out/counts.png"))
//!     .unwrap();
//! ```

use crate::error::Result;
use embedded_graphics::mono_font::{MonoFont, MonoTextStyle, iso_8859_1};
use embedded_graphics::pixelcolor::Rgb888;
use embedded_graphics::prelude::*;
use embedded_graphics::text::{Baseline, Text};
use std::convert::Infallible;
use std::io::{self, Write};
use std::path::Path;

/// An RGB colour.
pub type Rgb = [u8; 3];

pub const WHITE: Rgb = [255, 255, 255];
pub const BLACK: Rgb = [0, 0, 0];
/// Axes, ticks and text.
pub const INK: Rgb = [30, 30, 30];
/// Grid lines behind the data.
pub const GRID: Rgb = [225, 225, 225];

/// Series colours, in the order series are added (Tableau 10).
pub const PALETTE: [Rgb; 10] = [
    [31, 119, 180],
    [255, 127, 14],
    [44, 160, 44],
    [214, 39, 40],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [127, 127, 127],
    [188, 189, 34],
    [23, 190, 207],
];

/// The title's font.
pub const TITLE_FONT: MonoFont<'static> = iso_8859_1::FONT_9X15_BOLD;
/// The axis titles' and the legend's font.
pub const LABEL_FONT: MonoFont<'static> = iso_8859_1::FONT_7X13;
/// The tick labels' font.
pub const TICK_FONT: MonoFont<'static> = iso_8859_1::FONT_6X10;

/// Length of a tick mark outside the axis, in px.
const TICK_LEN: i64 = 5;
/// Empty border around everything, in px.
const PAD: i64 = 10;
/// Space between neighbouring pieces (tick label and axis title, …), in px.
const GAP: i64 = 6;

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

/// The ticks of an axis over `lo..=hi`: its bounds and step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ticks {
    pub lo: f64,
    pub hi: f64,
    pub step: f64,
}

impl Ticks {
    /// Ticks over `lo..=hi`, about `target` of them, at a step of 1, 2 or 5
    /// times a power of ten (or exactly `step`, when given). With `widen`
    /// the bounds grow outward to whole steps. An empty or inverted range
    /// is widened to a unit one.
    pub fn new(lo: f64, hi: f64, target: usize, step: Option<f64>, widen: bool) -> Ticks {
        let (mut lo, mut hi) = if lo.is_finite() && hi.is_finite() {
            (lo, hi)
        } else {
            (0.0, 1.0)
        };
        if hi <= lo {
            if lo == 0.0 {
                hi = 1.0;
            } else {
                let d = lo.abs() * 0.5;
                (lo, hi) = (lo - d, hi + d);
            }
        }
        let step = match step {
            Some(s) if s > 0.0 && s.is_finite() => s,
            _ => nice_step((hi - lo) / target.max(1) as f64),
        };
        if widen {
            lo = (lo / step + 1e-9).floor() * step;
            hi = (hi / step - 1e-9).ceil() * step;
        }
        Ticks { lo, hi, step }
    }

    /// The tick values: the multiples of the step within the bounds.
    pub fn values(&self) -> Vec<f64> {
        let first = (self.lo / self.step - 1e-9).ceil() as i64;
        let last = (self.hi / self.step + 1e-9).floor() as i64;
        (first..=last).map(|k| k as f64 * self.step).collect()
    }

    /// Width in pixels of the widest tick label in `font`.
    pub fn widest_label(&self, font: &MonoFont<'_>) -> i64 {
        self.values()
            .iter()
            .map(|&v| text_width(&self.label(v), font))
            .max()
            .unwrap_or(0) as i64
    }

    /// The label of tick value `v`: as many decimals as the step needs.
    pub fn label(&self, v: f64) -> String {
        let decimals = (0..=9)
            .find(|&d| {
                let s = self.step * 10f64.powi(d);
                (s - s.round()).abs() < 1e-6 * s.max(1.0)
            })
            .unwrap_or(9) as usize;
        let v = if v.abs() < self.step * 1e-9 { 0.0 } else { v };
        format!("{v:.decimals$}")
    }
}

/// 1, 2 or 5 times a power of ten, the first at least `raw`.
fn nice_step(raw: f64) -> f64 {
    if !(raw > 0.0 && raw.is_finite()) {
        return 1.0;
    }
    let mag = 10f64.powf(raw.log10().floor());
    let f = raw / mag;
    let n = if f <= 1.0 + 1e-9 {
        1.0
    } else if f <= 2.0 + 1e-9 {
        2.0
    } else if f <= 5.0 + 1e-9 {
        5.0
    } else {
        10.0
    };
    n * mag
}

#[derive(Debug, Clone)]
enum Data {
    /// Bin `i` spans `edges[i]..edges[i + 1]` with height `values[i]`.
    Bars { edges: Vec<f64>, values: Vec<f64> },
    /// A polyline through the points.
    Line { points: Vec<[f64; 2]> },
}

#[derive(Debug, Clone)]
struct Series {
    data: Data,
    colour: Rgb,
    name: Option<String>,
}

/// A chart: a title, axis titles (with units), data series, and optional
/// fixed ranges and tick steps; rendered to a [`Canvas`] or PNG. Ranges not
/// given follow the data (bars always include 0) and widen to whole ticks.
#[derive(Debug, Clone)]
pub struct Chart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// Size of the picture in px.
    pub width: u32,
    pub height: u32,
    pub x_range: Option<(f64, f64)>,
    pub y_range: Option<(f64, f64)>,
    pub x_tick_step: Option<f64>,
    pub y_tick_step: Option<f64>,
    series: Vec<Series>,
}

/// Where the plot area lies on the canvas, and its axes' ticks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// Left column and top row of the plot area, in px.
    pub left: i64,
    pub top: i64,
    /// Size of the plot area, in px.
    pub width: i64,
    pub height: i64,
    pub x: Ticks,
    pub y: Ticks,
}

impl Frame {
    /// The px column of data value `x` (fractional).
    pub fn px(&self, x: f64) -> f64 {
        self.left as f64 + (x - self.x.lo) / (self.x.hi - self.x.lo) * (self.width - 1) as f64
    }

    /// The px row of data value `y` (fractional; larger values higher up).
    pub fn py(&self, y: f64) -> f64 {
        (self.top + self.height - 1) as f64
            - (y - self.y.lo) / (self.y.hi - self.y.lo) * (self.height - 1) as f64
    }

    /// The row of the x axis line (just below the plot area).
    pub fn x_axis_row(&self) -> i64 {
        self.top + self.height
    }

    /// The column of the y axis line (just left of the plot area).
    pub fn y_axis_column(&self) -> i64 {
        self.left - 1
    }

    fn clip(&self) -> [i64; 4] {
        [
            self.left,
            self.top,
            self.left + self.width,
            self.top + self.height,
        ]
    }
}

impl Chart {
    /// An empty chart of 640 × 400 px.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Chart {
        Chart {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            width: 640,
            height: 400,
            x_range: None,
            y_range: None,
            x_tick_step: None,
            y_tick_step: None,
            series: Vec::new(),
        }
    }

    /// Sets the picture's size in px.
    pub fn size(mut self, width: u32, height: u32) -> Chart {
        (self.width, self.height) = (width, height);
        self
    }

    /// Fixes the x axis to `lo..=hi`.
    pub fn x_range(mut self, lo: f64, hi: f64) -> Chart {
        self.x_range = Some((lo, hi));
        self
    }

    /// Fixes the y axis to `lo..=hi`.
    pub fn y_range(mut self, lo: f64, hi: f64) -> Chart {
        self.y_range = Some((lo, hi));
        self
    }

    /// Puts an x tick at every multiple of `step`.
    pub fn x_tick_step(mut self, step: f64) -> Chart {
        self.x_tick_step = Some(step);
        self
    }

    /// Puts a y tick at every multiple of `step`.
    pub fn y_tick_step(mut self, step: f64) -> Chart {
        self.y_tick_step = Some(step);
        self
    }

    /// Adds a bar series: bar `i` spans `edges[i]..edges[i + 1]` with
    /// height `values[i]` (a histogram).
    ///
    /// # Panics
    /// If `edges.len() != values.len() + 1`.
    pub fn bars(self, edges: &[f64], values: &[f64]) -> Chart {
        assert_eq!(
            edges.len(),
            values.len() + 1,
            "a bar chart needs one more edge than values"
        );
        self.push(Data::Bars {
            edges: edges.to_vec(),
            values: values.to_vec(),
        })
    }

    /// Adds a line series through `points` (x, y), in order.
    pub fn line(self, points: &[[f64; 2]]) -> Chart {
        self.push(Data::Line {
            points: points.to_vec(),
        })
    }

    /// Adds a step line: `values[i]` held over `edges[i]..edges[i + 1]`
    /// (a histogram's outline, or a per-layer profile).
    ///
    /// # Panics
    /// If `edges.len() != values.len() + 1`.
    pub fn steps(self, edges: &[f64], values: &[f64]) -> Chart {
        assert_eq!(
            edges.len(),
            values.len() + 1,
            "a step line needs one more edge than values"
        );
        let mut points = Vec::with_capacity(2 * values.len());
        for (i, &v) in values.iter().enumerate() {
            points.push([edges[i], v]);
            points.push([edges[i + 1], v]);
        }
        self.push(Data::Line { points })
    }

    /// Names the last series added; named series are listed in a legend.
    pub fn name(mut self, name: impl Into<String>) -> Chart {
        if let Some(s) = self.series.last_mut() {
            s.name = Some(name.into());
        }
        self
    }

    /// Sets the colour of the last series added (default: the next colour
    /// of [`PALETTE`]).
    pub fn colour(mut self, colour: Rgb) -> Chart {
        if let Some(s) = self.series.last_mut() {
            s.colour = colour;
        }
        self
    }

    fn push(mut self, data: Data) -> Chart {
        let colour = PALETTE[self.series.len() % PALETTE.len()];
        self.series.push(Series {
            data,
            colour,
            name: None,
        });
        self
    }

    /// The range of the data along x and along y (bars include 0).
    fn data_bounds(&self) -> ([f64; 2], [f64; 2]) {
        let (mut x, mut y) = (
            [f64::INFINITY, f64::NEG_INFINITY],
            [f64::INFINITY, f64::NEG_INFINITY],
        );
        let take = |b: &mut [f64; 2], v: f64| {
            if v.is_finite() {
                b[0] = b[0].min(v);
                b[1] = b[1].max(v);
            }
        };
        for s in &self.series {
            match &s.data {
                Data::Bars { edges, values } => {
                    edges.iter().for_each(|&e| take(&mut x, e));
                    values.iter().for_each(|&v| take(&mut y, v));
                    take(&mut y, 0.0);
                }
                Data::Line { points } => {
                    for p in points {
                        take(&mut x, p[0]);
                        take(&mut y, p[1]);
                    }
                }
            }
        }
        (x, y)
    }

    /// Where the plot area and the ticks go.
    pub fn frame(&self) -> Frame {
        let (dx, dy) = self.data_bounds();
        let (xw, yw) = (self.x_range.is_none(), self.y_range.is_none());
        let (x0, x1) = self.x_range.unwrap_or((dx[0], dx[1]));
        let (y0, y1) = self.y_range.unwrap_or((dy[0], dy[1]));
        let (tw, th) = (self.width as i64, self.height as i64);
        let x = Ticks::new(
            x0,
            x1,
            (tw / 70).clamp(2, 12) as usize,
            self.x_tick_step,
            xw,
        );
        let y = Ticks::new(
            y0,
            y1,
            (th / 50).clamp(2, 10) as usize,
            self.y_tick_step,
            yw,
        );
        let font_h = |f: &MonoFont<'_>| f.character_size.height as i64;
        let y_tick_w = y.widest_label(&TICK_FONT);
        let x_last_w = x
            .values()
            .last()
            .map_or(0, |&v| text_width(&x.label(v), &TICK_FONT)) as i64;
        let top = PAD
            + if self.title.is_empty() {
                font_h(&TICK_FONT) / 2
            } else {
                font_h(&TITLE_FONT) + GAP
            };
        let left =
            PAD + if self.y_label.is_empty() {
                0
            } else {
                font_h(&LABEL_FONT) + GAP
            } + y_tick_w
                + GAP / 2
                + TICK_LEN
                + 1;
        let bottom = 1
            + TICK_LEN
            + GAP / 2
            + font_h(&TICK_FONT)
            + if self.x_label.is_empty() {
                0
            } else {
                GAP + font_h(&LABEL_FONT)
            }
            + PAD;
        let right = PAD.max(x_last_w / 2 + GAP);
        Frame {
            left,
            top,
            width: (tw - left - right).max(2),
            height: (th - top - bottom).max(2),
            x,
            y,
        }
    }

    /// Draws the chart.
    pub fn render(&self) -> Canvas {
        let mut c = Canvas::new(self.width, self.height, WHITE);
        let f = self.frame();
        let clip = Some(f.clip());
        let (right, bottom) = (f.left + f.width, f.top + f.height);

        // Grid lines at the y ticks, behind the data.
        for v in f.y.values() {
            let row = f.py(v).round() as i64;
            c.fill_rect(f.left, row, right, row + 1, GRID);
        }

        for s in &self.series {
            match &s.data {
                Data::Bars { edges, values } => {
                    let base = f.py(0.0f64.clamp(f.y.lo, f.y.hi));
                    for (i, &v) in values.iter().enumerate() {
                        if !v.is_finite() {
                            continue;
                        }
                        let (a, b) = (f.px(edges[i]), f.px(edges[i + 1]));
                        let (mut x0, mut x1) = (a.min(b).round() as i64, a.max(b).round() as i64);
                        if x1 - x0 >= 4 {
                            // A pixel of air between neighbouring bars.
                            (x0, x1) = (x0 + 1, x1 - 1);
                        }
                        let top = f.py(v.clamp(f.y.lo, f.y.hi));
                        let (y0, y1) = (top.min(base).round() as i64, top.max(base).round() as i64);
                        c.fill_rect(
                            x0.max(f.left),
                            y0.max(f.top),
                            (x1 + 1).min(right),
                            (y1 + 1).min(bottom),
                            s.colour,
                        );
                    }
                }
                Data::Line { points } => {
                    for w in points.windows(2) {
                        if w.iter().all(|p| p[0].is_finite() && p[1].is_finite()) {
                            let a = [f.px(w[0][0]), f.py(w[0][1])];
                            let b = [f.px(w[1][0]), f.py(w[1][1])];
                            c.line(a, b, 2, s.colour, clip);
                        }
                    }
                    if let [p] = points.as_slice() {
                        c.line(
                            [f.px(p[0]), f.py(p[1])],
                            [f.px(p[0]), f.py(p[1])],
                            3,
                            s.colour,
                            clip,
                        );
                    }
                }
            }
        }

        // Axes, ticks and tick labels.
        let (ax_row, ax_col) = (f.x_axis_row(), f.y_axis_column());
        c.fill_rect(ax_col, f.top, ax_col + 1, ax_row + 1, INK);
        c.fill_rect(ax_col, ax_row, right, ax_row + 1, INK);
        let tick_h = TICK_FONT.character_size.height as i64;
        for v in f.x.values() {
            let col = f.px(v).round() as i64;
            c.fill_rect(col, ax_row + 1, col + 1, ax_row + 1 + TICK_LEN, INK);
            c.text(
                &f.x.label(v),
                &TICK_FONT,
                col,
                ax_row + 1 + TICK_LEN + GAP / 2,
                Anchor::Centre,
                INK,
            );
        }
        for v in f.y.values() {
            let row = f.py(v).round() as i64;
            c.fill_rect(ax_col - TICK_LEN, row, ax_col, row + 1, INK);
            let x = ax_col - TICK_LEN - GAP / 2;
            c.text(
                &f.y.label(v),
                &TICK_FONT,
                x,
                row - tick_h / 2,
                Anchor::Right,
                INK,
            );
        }

        // Titles.
        if !self.title.is_empty() {
            c.text(
                &self.title,
                &TITLE_FONT,
                self.width as i64 / 2,
                PAD,
                Anchor::Centre,
                INK,
            );
        }
        if !self.x_label.is_empty() {
            let y = ax_row + 1 + TICK_LEN + GAP / 2 + tick_h + GAP;
            c.text(
                &self.x_label,
                &LABEL_FONT,
                f.left + f.width / 2,
                y,
                Anchor::Centre,
                INK,
            );
        }
        if !self.y_label.is_empty() {
            c.text_vertical(&self.y_label, &LABEL_FONT, PAD, f.top + f.height / 2, INK);
        }

        self.legend(&mut c, &f);
        c
    }

    /// The named series' swatches and names, in a top corner of the plot.
    fn legend(&self, c: &mut Canvas, f: &Frame) {
        let named: Vec<&Series> = self.series.iter().filter(|s| s.name.is_some()).collect();
        if named.is_empty() {
            return;
        }
        let line_h = LABEL_FONT.character_size.height as i64 + 3;
        let swatch = 14;
        let text_w = named
            .iter()
            .map(|s| text_width(s.name.as_deref().unwrap_or(""), &LABEL_FONT))
            .max()
            .unwrap_or(0) as i64;
        let (w, h) = (
            GAP + swatch + GAP + text_w + GAP,
            GAP + named.len() as i64 * line_h + GAP / 2,
        );
        // The top corner (right, left, or the middle) that hides the least
        // of the data.
        let y0 = f.top + GAP;
        let hidden = |x0: i64| {
            (y0..y0 + h)
                .flat_map(|y| (x0..x0 + w).map(move |x| (x, y)))
                .filter(|&(x, y)| c.get(x, y).is_some_and(|p| p != WHITE && p != GRID))
                .count()
        };
        let x0 = [
            f.left + f.width - w - GAP,
            f.left + GAP,
            f.left + (f.width - w) / 2,
        ]
        .into_iter()
        .min_by_key(|&x| hidden(x))
        .unwrap_or(f.left);
        c.fill_rect(x0, y0, x0 + w, y0 + h, WHITE);
        for (x, y) in [(x0, y0), (x0, y0 + h - 1)] {
            c.fill_rect(x, y, x + w, y + 1, GRID);
        }
        for x in [x0, x0 + w - 1] {
            c.fill_rect(x, y0, x + 1, y0 + h, GRID);
        }
        for (k, s) in named.iter().enumerate() {
            let y = y0 + GAP + k as i64 * line_h;
            let mid = y + LABEL_FONT.character_size.height as i64 / 2;
            match s.data {
                Data::Bars { .. } => {
                    c.fill_rect(x0 + GAP, mid - 4, x0 + GAP + swatch, mid + 5, s.colour)
                }
                Data::Line { .. } => {
                    c.fill_rect(x0 + GAP, mid - 1, x0 + GAP + swatch, mid + 1, s.colour)
                }
            }
            c.text(
                s.name.as_deref().unwrap_or(""),
                &LABEL_FONT,
                x0 + 2 * GAP + swatch,
                y,
                Anchor::Left,
                INK,
            );
        }
    }

    /// Writes the chart as PNG to `out`.
    pub fn write(&self, out: &mut impl Write) -> io::Result<()> {
        self.render().write_png(out)
    }

    /// Writes the chart as PNG to `path`: to `path.tmp` first, synced, then
    /// renamed into place. Errors name the file.
    pub fn write_png(&self, path: &Path) -> Result<()> {
        crate::fsio::atomic::write_atomic(path, |w| self.write(w))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::Error;

    fn decode(bytes: &[u8]) -> (u32, u32, Vec<u8>) {
        let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
            .read_info()
            .unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!(info.color_type, png::ColorType::Rgb);
        buf.truncate(info.buffer_size());
        (info.width, info.height, buf)
    }

    fn dark(c: Rgb) -> bool {
        c.iter().all(|&v| v < 80)
    }

    fn histogram() -> Chart {
        let edges: Vec<f64> = (0..=18).map(|i| i as f64 * 5.0).collect();
        let values: Vec<f64> = (0..18).map(|i| (i * 7 % 11) as f64).collect();
        Chart::new("Angle to z", "angle (°)", "particles (count)")
            .size(500, 300)
            .x_range(0.0, 90.0)
            .x_tick_step(10.0)
            .bars(&edges, &values)
    }

    #[test]
    fn png_decodes_to_the_stated_size_with_the_canvas_pixels() {
        let chart = histogram();
        let mut bytes = Vec::new();
        chart.write(&mut bytes).unwrap();
        let (w, h, data) = decode(&bytes);
        assert_eq!((w, h), (500, 300));
        assert_eq!(data, chart.render().pixels.as_flattened());
    }

    #[test]
    fn axes_and_ticks_are_drawn() {
        let chart = histogram();
        let f = chart.frame();
        let c = chart.render();
        // The y axis: dark over the whole plot height.
        let col = f.y_axis_column();
        let dark_rows = (f.top..f.top + f.height)
            .filter(|&y| dark(c.get(col, y).unwrap()))
            .count();
        assert_eq!(dark_rows as i64, f.height);
        // The x axis: dark over the whole plot width.
        let row = f.x_axis_row();
        let dark_cols = (f.left..f.left + f.width)
            .filter(|&x| dark(c.get(x, row).unwrap()))
            .count();
        assert_eq!(dark_cols as i64, f.width);
        // Ticks at 0, 10, …, 90 below the x axis, each dark just below it.
        assert_eq!(
            f.x.values(),
            (0..=9).map(|i| i as f64 * 10.0).collect::<Vec<_>>()
        );
        for v in f.x.values() {
            let col = f.px(v).round() as i64;
            assert!(dark(c.get(col, row + 2).unwrap()), "tick at {v}");
        }
        // The plot area spans the fixed x range exactly.
        assert_eq!(f.px(0.0) as i64, f.left);
        assert_eq!(f.px(90.0).round() as i64, f.left + f.width - 1);
        // The y axis covers the largest bar (10) and starts at 0.
        assert_eq!(f.y.lo, 0.0);
        assert!(f.y.hi >= 10.0);
    }

    #[test]
    fn bars_fill_their_bins_to_their_height() {
        let chart = Chart::new("", "", "")
            .size(400, 300)
            .y_range(0.0, 10.0)
            .bars(&[0.0, 1.0, 2.0], &[10.0, 5.0]);
        let f = chart.frame();
        let c = chart.render();
        let blue = PALETTE[0];
        let (mid0, mid1) = (f.px(0.5).round() as i64, f.px(1.5).round() as i64);
        // Bar 0 reaches the top, bar 1 half way.
        assert_eq!(c.get(mid0, f.py(9.5).round() as i64), Some(blue));
        assert_eq!(c.get(mid1, f.py(4.5).round() as i64), Some(blue));
        assert_ne!(c.get(mid1, f.py(5.5).round() as i64), Some(blue));
        assert_eq!(c.get(mid1, f.py(0.2).round() as i64), Some(blue));
    }

    #[test]
    fn lines_and_steps_draw_in_their_colours_inside_the_plot() {
        let chart = Chart::new("Profile", "z (voxels)", "solid fraction")
            .line(&[[0.0, 0.0], [10.0, 1.0]])
            .colour([200, 0, 0])
            .steps(&[0.0, 5.0, 10.0], &[0.2, 0.8])
            .name("steps");
        let f = chart.frame();
        let c = chart.render();
        let red = |x: f64, y: f64| c.get(f.px(x).round() as i64, f.py(y).round() as i64);
        assert_eq!(red(3.0, 0.3), Some([200, 0, 0]));
        assert_eq!(red(2.0, 0.2), Some(PALETTE[1]));
        assert_eq!(red(7.5, 0.8), Some(PALETTE[1]));
        // Nothing of the series spills outside the plot area.
        for y in 0..c.height as i64 {
            for x in 0..c.width as i64 {
                let inside = (f.left..f.left + f.width).contains(&x)
                    && (f.top..f.top + f.height).contains(&y);
                if c.get(x, y) == Some([200, 0, 0]) {
                    assert!(inside, "({x}, {y})");
                }
            }
        }
    }

    #[test]
    fn labels_render_pixels_where_they_belong() {
        let mut c = Canvas::new(200, 60, WHITE);
        c.text("", &LABEL_FONT, 10, 10, Anchor::Left, BLACK);
        assert!(c.pixels.iter().all(|&p| p == WHITE));
        c.text("57.3°", &LABEL_FONT, 100, 10, Anchor::Centre, BLACK);
        let w = text_width("57.3°", &LABEL_FONT) as i64;
        assert_eq!(w, 5 * 7);
        let inked: Vec<(i64, i64)> = (0..60)
            .flat_map(|y| (0..200).map(move |x| (x, y)))
            .filter(|&(x, y)| c.get(x, y) == Some(BLACK))
            .collect();
        assert!(inked.len() > 20, "{}", inked.len());
        for (x, y) in inked {
            assert!(
                (100 - w / 2..100 + w / 2 + 1).contains(&x) && (10..23).contains(&y),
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

    #[test]
    fn chart_title_and_axis_titles_are_drawn() {
        let with = histogram().render();
        let mut bare = histogram();
        bare.title.clear();
        let without = bare.render();
        // The title's rows, right of the y axis (its tick labels and the
        // axis itself lie left of it).
        let f = histogram().frame();
        let inked = |c: &Canvas| {
            (PAD..PAD + 15)
                .flat_map(|y| (f.left + 20..c.width as i64 - PAD).map(move |x| (x, y)))
                .filter(|&(x, y)| dark(c.get(x, y).unwrap()))
                .count()
        };
        assert!(inked(&with) > 50);
        assert_eq!(inked(&without), 0);
        // The y title is in the left border, the x title under the ticks.
        let left_ink = (0..f.height)
            .filter(|&y| (PAD..PAD + 13).any(|x| dark(with.get(x, f.top + y).unwrap())))
            .count();
        assert!(left_ink > 40, "{left_ink}");
        let bottom_ink = (f.x_axis_row() + 20..300)
            .filter(|&y| (f.left..f.left + f.width).any(|x| dark(with.get(x, y).unwrap())))
            .count();
        assert!(bottom_ink > 5, "{bottom_ink}");
    }

    #[test]
    fn ticks_are_round_numbers() {
        let t = Ticks::new(0.0, 37.0, 5, None, true);
        assert_eq!((t.lo, t.hi, t.step), (0.0, 40.0, 10.0));
        let t = Ticks::new(0.0, 0.56, 5, None, true);
        assert_eq!(t.step, 0.2);
        assert_eq!(t.values().len(), 4);
        assert_eq!(t.label(0.4), "0.4");
        assert_eq!(t.label(0.0), "0.0");
        let t = Ticks::new(0.0, 1.0, 4, Some(0.25), false);
        assert_eq!(t.label(0.75), "0.75");
        let t = Ticks::new(0.0, 12_000.0, 6, None, true);
        assert_eq!(t.step, 2000.0);
        assert_eq!(t.label(12_000.0), "12000");
        // Degenerate ranges still give an axis.
        let t = Ticks::new(0.0, 0.0, 5, None, true);
        assert!(t.hi > t.lo && !t.values().is_empty());
        let t = Ticks::new(3.0, 3.0, 5, None, true);
        assert!(t.lo < 3.0 && t.hi > 3.0);
    }

    #[test]
    fn write_png_is_atomic_and_names_the_file_on_error() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("chart.png");
        histogram().write_png(&path).unwrap();
        let (w, h, _) = decode(&std::fs::read(&path).unwrap());
        assert_eq!((w, h), (500, 300));
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        let missing = dir.path().join("no/such/folder/chart.png");
        match histogram().write_png(&missing) {
            Err(Error::Io { path, .. }) => assert_eq!(path, missing),
            other => panic!("{other:?}"),
        }
    }
}
