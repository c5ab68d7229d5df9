//! PNG pictures: a vertical x–z slice with each particle in its own colour,
//! and the height map of the top surface in grey levels. Small boxes are
//! scaled up by a whole factor so the picture is at least about 400 px wide.

use crate::engine::Engine;
use crate::grid::Dims;
use std::io::{self, Write};

/// Width in pixels a picture is scaled up to, at least.
const MIN_WIDTH: u32 = 400;

/// Marks a void voxel in an owner map.
const VOID: u32 = u32::MAX;

/// The whole-number factor that makes `n` voxels at least [`MIN_WIDTH`] px.
pub fn scale_for(n: u32) -> u32 {
    MIN_WIDTH.div_ceil(n.max(1)).max(1)
}

/// The id of the particle owning each voxel of the slice at `y`, at index
/// `nx·z + x`, or [`VOID`]. Only particles whose rows cross the slice are
/// drawn, row by row.
pub fn slice_owners(engine: &Engine, y: u32) -> Vec<u32> {
    let d = engine.grid().dims();
    let (nx, ny) = (d.nx as i64, d.ny as i64);
    let mut owners = vec![VOID; d.nx as usize * d.nz as usize];
    for p in engine.particles() {
        let sprite = engine.sprite(p);
        let full = &sprite.full;
        let [ox, oy, oz] = p.origin();
        let dy = if d.periodic_y {
            (y as i64 - oy).rem_euclid(ny)
        } else {
            y as i64 - oy
        };
        if dy < full.lo[1] || dy >= full.hi[1] {
            continue;
        }
        for s in full.segs.iter().filter(|s| s.dy as i64 == dy) {
            let z = oz + s.dz as i64;
            if !(0..d.nz as i64).contains(&z) {
                continue;
            }
            let mut bits = s.bits;
            while bits != 0 {
                let mut x = ox + s.x as i64 + bits.trailing_zeros() as i64;
                bits &= bits - 1;
                if d.periodic_x {
                    x = x.rem_euclid(nx);
                }
                if (0..nx).contains(&x) {
                    owners[(z * nx + x) as usize] = p.id;
                }
            }
        }
    }
    owners
}

/// A bright colour for particle `id`, from a hash of it, so that particles
/// with neighbouring ids get unrelated colours.
pub fn colour(id: u32) -> [u8; 3] {
    // splitmix64 finaliser
    let mut h = (id as u64).wrapping_add(0x9e37_79b9_7f4a_7c15);
    h = (h ^ (h >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    h = (h ^ (h >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    h ^= h >> 31;
    let hue = (h & 0xffff) as f64 / 65536.0 * 6.0;
    let sat = 0.5 + 0.5 * ((h >> 16) & 0xff) as f64 / 255.0;
    let val = 0.65 + 0.35 * ((h >> 24) & 0xff) as f64 / 255.0;
    let c = val * sat;
    let x = c * (1.0 - (hue % 2.0 - 1.0).abs());
    let (r, g, b) = match hue as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = val - c;
    [r, g, b].map(|v| ((v + m) * 255.0).round() as u8)
}

/// Writes an 8-bit image of `w × h` cells, each `scale` px square, whose
/// cell (i, j) (j = 0 the top row) has the pixel `cell(i, j)`, row by row.
fn write_scaled<const C: usize>(
    out: &mut impl Write,
    (w, h): (u32, u32),
    scale: u32,
    color: png::ColorType,
    cell: impl Fn(u32, u32) -> [u8; C],
) -> io::Result<()> {
    let mut enc = png::Encoder::new(out, w * scale, h * scale);
    enc.set_color(color);
    enc.set_depth(png::BitDepth::Eight);
    let mut writer = enc.write_header()?;
    let mut stream = writer.stream_writer()?;
    let mut line = Vec::with_capacity((w * scale) as usize * C);
    for j in 0..h {
        line.clear();
        for i in 0..w {
            let px = cell(i, j);
            for _ in 0..scale {
                line.extend_from_slice(&px);
            }
        }
        for _ in 0..scale {
            stream.write_all(&line)?;
        }
    }
    stream.finish()?;
    writer.finish()?;
    Ok(())
}

/// Writes the slice at y = ny/2: x across, z up (the top row is the top of
/// the box), each particle in its colour, void black.
pub fn write_slice_xz(out: &mut impl Write, engine: &Engine) -> io::Result<()> {
    let d = engine.grid().dims();
    let owners = slice_owners(engine, d.ny / 2);
    write_scaled(
        out,
        (d.nx, d.nz),
        scale_for(d.nx),
        png::ColorType::Rgb,
        |x, j| {
            let z = d.nz - 1 - j;
            match owners[(z * d.nx + x) as usize] {
                VOID => [0; 3],
                id => colour(id),
            }
        },
    )
}

/// Writes the height map: x across, y up, grey from black (height 0, the
/// floor) to white (height nz).
pub fn write_height_map(out: &mut impl Write, d: Dims, heights: &[u32]) -> io::Result<()> {
    write_scaled(
        out,
        (d.nx, d.ny),
        scale_for(d.nx),
        png::ColorType::Grayscale,
        |x, j| {
            let y = d.ny - 1 - j;
            let h = heights[(y * d.nx + x) as usize] as u64;
            [(h * 255 / d.nz as u64) as u8]
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Scene;

    #[test]
    fn scale_reaches_the_minimum_width() {
        assert_eq!(scale_for(40), 10);
        assert_eq!(scale_for(30), 14);
        assert_eq!(scale_for(400), 1);
        assert_eq!(scale_for(5000), 1);
        for n in 2..500 {
            assert!(n * scale_for(n) >= MIN_WIDTH);
            assert!((scale_for(n) - 1) * n < MIN_WIDTH);
        }
    }

    #[test]
    fn colours_are_bright_and_differ_between_neighbours() {
        for id in 0..1000 {
            let (a, b) = (colour(id), colour(id + 1));
            assert!(a.iter().any(|&c| c >= 160), "{id}: {a:?}");
            let dist: i32 = a
                .iter()
                .zip(b)
                .map(|(&p, q)| (p as i32 - q as i32).abs())
                .sum();
            assert!(dist > 0, "{id}");
        }
    }

    /// The slice owners agree with the box: a voxel of the slice has an
    /// owner exactly when it is solid, on periodic and walled boxes.
    #[test]
    fn slice_owners_match_the_box() {
        for (x, y) in [("periodic", "periodic"), ("wall", "wall")] {
            let text = format!(
                "seed = 3\n[box]\nnx = 24\nny = 20\nnz = 30\nx = \"{x}\"\ny = \"{y}\"\n[stop]\nmax_steps = 200\n\
                 [[species]]\nshape = \"cuboid\"\nsize = [7, 5, 3]\ncount = 30\n"
            );
            let mut engine =
                crate::engine::Engine::in_memory(Scene::parse(&text).unwrap()).unwrap();
            engine.run(|_| {});
            let g = engine.grid();
            let d = g.dims();
            for ys in [0, d.ny / 2, d.ny - 1] {
                let owners = slice_owners(&engine, ys);
                let mut solid = 0;
                for z in 0..d.nz {
                    for xs in 0..d.nx {
                        let owned = owners[(z * d.nx + xs) as usize] != VOID;
                        assert_eq!(owned, g.get(xs, ys, z), "({xs}, {ys}, {z}) {x}");
                        solid += owned as u32;
                    }
                }
                assert!(solid > 0 || ys != d.ny / 2);
            }
        }
    }
}
