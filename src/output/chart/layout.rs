//! The one layout of charts and figures: the borders that the title, the
//! axis titles, the tick labels and the ticks take around the plot area,
//! and the drawing of the axes along its left and bottom edges with their
//! ticks, tick labels and titles.

use super::canvas::Anchor;
use super::style::{GAP, INK, LABEL_FONT, PAD, TICK_FONT, TICK_LEN, TITLE_FONT};
use super::surface::Surface;
use embedded_graphics::mono_font::MonoFont;

/// The title above a plot area and its axis titles; an empty one is not
/// drawn and takes no room.
#[derive(Debug, Clone, Copy)]
pub struct Titles<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
}

/// The plot area: its left column and top row, and its size, in px.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Area {
    pub left: i64,
    pub top: i64,
    pub width: i64,
    pub height: i64,
}

/// A tick of an axis: its px column (on the x axis) or row (on the y
/// axis), and its label.
#[derive(Debug, Clone, PartialEq)]
pub struct Tick {
    pub at: i64,
    pub label: String,
}

/// The borders left of, above and below the plot area, in px.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Margins {
    pub left: i64,
    pub top: i64,
    pub bottom: i64,
}

fn font_height(f: &MonoFont<'_>) -> i64 {
    f.character_size.height as i64
}

impl Margins {
    /// The borders for `titles`, with y tick labels at most `y_tick_w` px
    /// wide: left of the plot area the y title, the tick labels and the
    /// ticks; above it the title (or half a tick label, for the top tick's
    /// label, without one); below it the ticks, their labels and the x
    /// title.
    pub fn new(titles: &Titles<'_>, y_tick_w: i64) -> Margins {
        let top = PAD
            + if titles.title.is_empty() {
                font_height(&TICK_FONT) / 2
            } else {
                font_height(&TITLE_FONT) + GAP
            };
        let y_title = if titles.y_label.is_empty() {
            0
        } else {
            font_height(&LABEL_FONT) + GAP
        };
        let left = PAD + y_title + y_tick_w + GAP / 2 + TICK_LEN + 1;
        let x_title = if titles.x_label.is_empty() {
            0
        } else {
            GAP + font_height(&LABEL_FONT)
        };
        let bottom = 1 + TICK_LEN + GAP / 2 + font_height(&TICK_FONT) + x_title + PAD;
        Margins { left, top, bottom }
    }
}

/// Draws the y axis just left of the plot area `a` and the x axis just
/// below it, the ticks `x` and `y` outside them with their labels, the
/// title centred at the top of the canvas, the x title centred under the
/// tick labels and the y title, turned, in the left border.
pub fn draw_axes(c: &mut dyn Surface, a: &Area, x: &[Tick], y: &[Tick], titles: &Titles<'_>) {
    let (ax_row, ax_col) = (a.top + a.height, a.left - 1);
    c.fill_rect(ax_col, a.top, ax_col + 1, ax_row + 1, INK);
    c.fill_rect(ax_col, ax_row, a.left + a.width, ax_row + 1, INK);
    let tick_h = font_height(&TICK_FONT);
    for t in x {
        c.fill_rect(t.at, ax_row + 1, t.at + 1, ax_row + 1 + TICK_LEN, INK);
        c.text(
            &t.label,
            &TICK_FONT,
            t.at,
            ax_row + 1 + TICK_LEN + GAP / 2,
            Anchor::Centre,
            INK,
        );
    }
    for t in y {
        c.fill_rect(ax_col - TICK_LEN, t.at, ax_col, t.at + 1, INK);
        c.text(
            &t.label,
            &TICK_FONT,
            ax_col - TICK_LEN - GAP / 2,
            t.at - tick_h / 2,
            Anchor::Right,
            INK,
        );
    }
    if !titles.title.is_empty() {
        let centre = c.width() / 2;
        c.text(titles.title, &TITLE_FONT, centre, PAD, Anchor::Centre, INK);
    }
    if !titles.x_label.is_empty() {
        c.text(
            titles.x_label,
            &LABEL_FONT,
            a.left + a.width / 2,
            ax_row + 1 + TICK_LEN + GAP / 2 + tick_h + GAP,
            Anchor::Centre,
            INK,
        );
    }
    if !titles.y_label.is_empty() {
        c.text_vertical(titles.y_label, &LABEL_FONT, PAD, a.top + a.height / 2, INK);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::chart::canvas::Canvas;
    use crate::output::chart::style::WHITE;

    #[test]
    fn empty_titles_take_no_room() {
        let full = Titles {
            title: "t",
            x_label: "x",
            y_label: "y",
        };
        let bare = Titles {
            title: "",
            x_label: "",
            y_label: "",
        };
        let (f, b) = (Margins::new(&full, 12), Margins::new(&bare, 12));
        assert_eq!(f.left - b.left, font_height(&LABEL_FONT) + GAP);
        assert_eq!(f.bottom - b.bottom, font_height(&LABEL_FONT) + GAP);
        assert!(f.top > b.top && b.top > PAD);
    }

    #[test]
    fn axes_run_along_the_left_and_bottom_of_the_area() {
        let mut c = Canvas::new(120, 100, WHITE);
        let a = Area {
            left: 40,
            top: 20,
            width: 60,
            height: 50,
        };
        let tick = |at| Tick {
            at,
            label: String::new(),
        };
        draw_axes(
            &mut c,
            &a,
            &[tick(50)],
            &[tick(30)],
            &Titles {
                title: "",
                x_label: "",
                y_label: "",
            },
        );
        assert!((20..=70).all(|y| c.get(39, y) == Some(INK)));
        assert!((39..100).all(|x| c.get(x, 70) == Some(INK)));
        assert_eq!(c.get(100, 70), Some(WHITE));
        assert!((71..71 + TICK_LEN).all(|y| c.get(50, y) == Some(INK)));
        assert!((39 - TICK_LEN..39).all(|x| c.get(x, 30) == Some(INK)));
    }
}
