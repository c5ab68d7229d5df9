//! The colours of the pictures: a bright colour per particle id, the
//! species' colours, the viridis colour map, and the colours of void and
//! fixed voxels.

use crate::output::chart::{PALETTE, Rgb};

/// Colour of void voxels in a slice.
pub const VOID: Rgb = [0, 0, 0];
/// Colour of fixed voxels (container, base) in a slice, and of the columns
/// outside a container in the height map.
pub const FIXED: Rgb = [128, 128, 128];

/// A bright colour for particle `id`, from a hash of it, so that particles
/// with neighbouring ids get unrelated colours.
pub fn colour(id: u32) -> Rgb {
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

/// The colour of species `s` (the chart palette, repeating after 10).
pub fn species_colour(s: u16) -> Rgb {
    PALETTE[s as usize % PALETTE.len()]
}

/// The viridis colour map at `t` in 0..=1 (matplotlib's, linear between
/// its tenths).
pub fn viridis(t: f64) -> Rgb {
    const STOPS: [Rgb; 11] = [
        [68, 1, 84],
        [72, 36, 117],
        [65, 68, 135],
        [53, 95, 141],
        [42, 120, 142],
        [33, 145, 140],
        [34, 168, 132],
        [68, 191, 112],
        [122, 209, 81],
        [189, 223, 38],
        [253, 231, 37],
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let f = t * 10.0;
    let i = (f.floor() as usize).min(9);
    let u = f - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    std::array::from_fn(|k| (a[k] as f64 + u * (b[k] as f64 - a[k] as f64)).round() as u8)
}

#[cfg(test)]
mod tests {
    use super::*;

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
        assert_eq!(viridis(0.0), [68, 1, 84]);
        assert_eq!(viridis(1.0), [253, 231, 37]);
        assert_eq!(viridis(f64::NAN), [68, 1, 84]);
    }
}
