//! Charts and figures, written as PNG and as SVG: bar, line and step
//! charts ([`Chart`]) and figures of an image of cells with a legend or a
//! colour bar ([`Figure`]). Both are laid out by one layout
//! ([`layout`]): the same borders for the title, the axis titles and the
//! ticks, and the same axes; both draw through one [`Surface`], which the
//! raster [`Canvas`] and the [`svg::Svg`] writer both are, so a PNG and
//! its SVG come from the same code and have the same layout.
//!
//! | file | what |
//! |---|---|
//! | [`style`] | colours, the series palette, fonts, spacing |
//! | [`canvas`] | the RGB canvas: pixels, rectangles, lines, text, PNG |
//! | [`surface`] | the drawing operations both formats do, a [`Drawing`], the [`Formats`] to write |
//! | [`svg`] | the SVG writer: the same operations written as text |
//! | [`ticks`] | round tick steps over a range and their labels |
//! | [`layout`] | the borders around the plot area and the axes with their ticks and titles |
//! | [`plot`] | [`Chart`]: bar, line and step charts of data series, with a legend |
//! | [`figure`] | an image of cells in axes with a legend or a colour bar, walls drawn on its edges |
//! | [`units`] | the length unit of the axes (voxels unless given) |

pub mod canvas;
pub mod figure;
pub mod layout;
pub mod plot;
pub mod style;
pub mod surface;
pub mod svg;
pub mod ticks;
pub mod units;

pub use canvas::{Anchor, Canvas, text_width};
pub use figure::{ColourBar, Figure, Walls};
pub use plot::{Chart, Frame};
pub use style::{BLACK, GRID, INK, LABEL_FONT, PALETTE, Rgb, TICK_FONT, TITLE_FONT, WHITE};
pub use surface::{Drawing, Formats, Surface};
pub use ticks::Ticks;
pub use units::LengthUnit;
