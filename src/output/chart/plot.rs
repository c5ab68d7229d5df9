//! A chart: bar charts (histograms) and line or step charts (profiles)
//! with a legend of the named series, laid out and framed by
//! [`super::layout`], drawn as PNG or SVG ([`super::surface`]).
//!
//! ```no_run
//! use voxpack::output::chart::Chart;
//! Chart::new("Counts", "angle (°)", "particles")
//!     .x_range(0.0, 90.0)
//!     .x_tick_step(10.0)
//!     .bars(&[0.0, 30.0, 60.0, 90.0], &[4.0, 9.0, 2.0])
//!     .write_png(std::path::Path::new("out/counts.png"))
//!     .unwrap();
//! ```

use super::canvas::{Anchor, Canvas, text_width};
use super::layout::{Area, Margins, Tick, Titles, draw_axes};
use super::style::{GAP, GRID, INK, LABEL_FONT, PAD, PALETTE, Rgb, TICK_FONT, WHITE};
use super::surface::{self, Drawing, Surface};
use super::ticks::Ticks;
use crate::error::Result;
use std::io::{self, Write};
use std::path::Path;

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

    /// The plot area.
    pub fn area(&self) -> Area {
        Area {
            left: self.left,
            top: self.top,
            width: self.width,
            height: self.height,
        }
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
    /// An empty chart of 1280 × 800 px.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Chart {
        Chart {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            width: 1280,
            height: 800,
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

    /// The chart's title and axis titles.
    fn titles(&self) -> Titles<'_> {
        Titles {
            title: &self.title,
            x_label: &self.x_label,
            y_label: &self.y_label,
        }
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
        let y_tick_w = y.widest_label(&TICK_FONT);
        let x_last_w = x
            .values()
            .last()
            .map_or(0, |&v| text_width(&x.label(v), &TICK_FONT)) as i64;
        let Margins { left, top, bottom } = Margins::new(&self.titles(), y_tick_w);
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

    /// Draws the chart on a canvas.
    pub fn render(&self) -> Canvas {
        surface::raster(self)
    }

    /// The chart as an SVG document.
    pub fn svg(&self) -> String {
        super::svg::vector(self)
    }

    /// The grid lines at the y ticks and the data series, inside the plot
    /// area of `f`.
    fn draw_data(&self, c: &mut dyn Surface, f: &Frame) {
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
                    // Unbroken runs of finite points, each one polyline.
                    let px: Vec<Option<[f64; 2]>> = points
                        .iter()
                        .map(|p| {
                            (p[0].is_finite() && p[1].is_finite()).then(|| [f.px(p[0]), f.py(p[1])])
                        })
                        .collect();
                    for run in px.split(Option::is_none) {
                        let run: Vec<[f64; 2]> = run.iter().flatten().copied().collect();
                        if run.len() > 1 || points.len() == 1 {
                            c.polyline(&run, 3, s.colour, clip);
                        }
                    }
                }
            }
        }
    }

    /// The named series' swatches and names, in the top corner of the plot
    /// (right, left, or the middle) that hides the least of the data,
    /// judged on a raster of the data alone.
    fn legend(&self, c: &mut dyn Surface, f: &Frame) {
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
        let mut data = Canvas::new(self.width, self.height, WHITE);
        self.draw_data(&mut data, f);
        let y0 = f.top + GAP;
        let hidden = |x0: i64| {
            (y0..y0 + h)
                .flat_map(|y| (x0..x0 + w).map(move |x| (x, y)))
                .filter(|&(x, y)| data.get(x, y).is_some_and(|p| p != WHITE && p != GRID))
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

impl Drawing for Chart {
    fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    fn draw(&self, c: &mut dyn Surface) {
        let f = self.frame();
        self.draw_data(c, &f);

        // Axes, ticks, tick labels and titles.
        let x_ticks: Vec<Tick> =
            f.x.values()
                .into_iter()
                .map(|v| Tick {
                    at: f.px(v).round() as i64,
                    label: f.x.label(v),
                })
                .collect();
        let y_ticks: Vec<Tick> =
            f.y.values()
                .into_iter()
                .map(|v| Tick {
                    at: f.py(v).round() as i64,
                    label: f.y.label(v),
                })
                .collect();
        draw_axes(c, &f.area(), &x_ticks, &y_ticks, &self.titles());

        self.legend(c, &f);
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
