//! The look shared by every chart and figure: colours, the series palette,
//! fonts and the spacing of the layout.
//!
//! Text uses the bitmap mono fonts of `embedded-graphics` (ISO 8859-1, so
//! `°`, `µ` and `±` render; a character outside it shows as `?`). No system
//! font and no font file is read.

use embedded_graphics::mono_font::{MonoFont, iso_8859_1};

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

// The largest of the crate's fonts, for pictures of 1200 px and more
// that stay readable when a paper shrinks them to a column.
/// The title's font.
pub const TITLE_FONT: MonoFont<'static> = iso_8859_1::FONT_10X20;
/// The axis titles' and the legend's font.
pub const LABEL_FONT: MonoFont<'static> = iso_8859_1::FONT_9X18;
/// The tick labels' font.
pub const TICK_FONT: MonoFont<'static> = iso_8859_1::FONT_8X13;

/// Length of a tick mark outside the axis, in px.
pub const TICK_LEN: i64 = 7;
/// Empty border around everything, in px.
pub const PAD: i64 = 16;
/// Space between neighbouring pieces (tick label and axis title, …), in px.
pub const GAP: i64 = 8;
