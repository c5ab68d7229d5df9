//! A picture of a shape's three projections (along z, y and x), each pixel
//! shaded by the thickness of solid voxels behind it, so holes (a torus's)
//! and thin parts show at a glance. `voxpack shape` writes it.

use super::chart::{Anchor, Canvas, INK, LABEL_FONT, TITLE_FONT, WHITE};
use crate::error::Result;
use crate::shape::VoxelMap;
use std::path::Path;

/// Space around and between the panels, in px.
const MARGIN: i64 = 14;
/// Height of the title band and of each panel's label.
const TITLE: i64 = 24;
const LABEL: i64 = 18;

/// The canvas of `map`'s projections with `title` above them.
pub fn render(map: &VoxelMap, title: &str) -> Canvas {
    let e = map.extent().map(|v| v.max(1) as i64);
    // Voxel size in px: the largest side near 220 px, at least 1.
    let px = (220 / e.iter().copied().max().unwrap_or(1)).clamp(1, 24);
    // (panel label, horizontal axis, vertical axis, axis projected along)
    let panels = [
        ("along z: x right, y up", 0, 1, 2),
        ("along y: x right, z up", 0, 2, 1),
        ("along x: y right, z up", 1, 2, 0),
    ];
    let width = MARGIN
        + panels
            .iter()
            .map(|&(_, h, _, _)| e[h] * px + MARGIN)
            .sum::<i64>();
    let width = width.max(3 * 170);
    let tallest = panels
        .iter()
        .map(|&(_, _, v, _)| e[v] * px)
        .max()
        .unwrap_or(0);
    let height = TITLE + LABEL + tallest + 2 * MARGIN;
    let mut canvas = Canvas::new(width as u32, height as u32, WHITE);
    canvas.text(title, &TITLE_FONT, width / 2, 4, Anchor::Centre, INK);
    let mut left = MARGIN;
    for (label, h, v, along) in panels {
        let (nh, nv, na) = (e[h], e[v], e[along]);
        let panel_w = (nh * px).max(150);
        canvas.text(label, &LABEL_FONT, left, TITLE, Anchor::Left, INK);
        let top = TITLE + LABEL;
        // Frame of the panel.
        let (x0, y0, x1, y1) = (left - 1, top - 1, left + nh * px, top + nv * px);
        canvas.line([x0 as f64, y0 as f64], [x1 as f64, y0 as f64], 1, INK, None);
        canvas.line([x0 as f64, y1 as f64], [x1 as f64, y1 as f64], 1, INK, None);
        canvas.line([x0 as f64, y0 as f64], [x0 as f64, y1 as f64], 1, INK, None);
        canvas.line([x1 as f64, y0 as f64], [x1 as f64, y1 as f64], 1, INK, None);
        for a in 0..nh {
            for b in 0..nv {
                let mut depth = 0i64;
                for c in 0..na {
                    let mut p = [0i64; 3];
                    p[h] = a;
                    p[v] = b;
                    p[along] = c;
                    depth += map.get(p[0], p[1], p[2]) as i64;
                }
                if depth == 0 {
                    continue;
                }
                // Thin: light blue; through the whole depth: dark blue.
                let f = depth as f64 / na as f64;
                let shade = |lo: f64, hi: f64| (lo + (hi - lo) * f).round() as u8;
                let c = [shade(190.0, 20.0), shade(215.0, 60.0), shade(245.0, 140.0)];
                // The vertical axis points up.
                let y = top + (nv - 1 - b) * px;
                canvas.fill_rect(left + a * px, y, left + (a + 1) * px, y + px, c);
            }
        }
        left += panel_w + MARGIN;
    }
    canvas
}

/// Writes the projections of `map` as PNG to `path`.
pub fn write_png(map: &VoxelMap, title: &str, path: &Path) -> Result<()> {
    let canvas = render(map, title);
    crate::fsio::atomic::write_atomic(path, |w| canvas.write_png(w))
}
