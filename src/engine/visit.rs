//! The order in which one slab's sweep visits its particles: by bricks of
//! [`VISIT_BRICK`] layers bottom to top, within a brick by bands of
//! [`SWEEP_BAND`] rows in y, within a band bottom to top, then in table
//! order.
//!
//! The table itself is sorted layer by layer ([`Particle::sweep_key`]), so
//! that a slab is a range of it. Visiting it layer by layer, though, walks
//! every row of the box within a particle's height once per layer: a box
//! wider than the cache is then read from memory about that many times per
//! step. Visiting a band through a whole brick of layers before the next
//! band keeps the rows it touches (band + particle wide, brick + particle
//! high) in the cache while they are used. The order depends on the
//! positions only, so results stay the same on any number of threads.
//!
//! Measured on the 10^6-particle scene of `runs/large/million` (500 steps
//! of filling, one thread, two builds side by side): 555,000 trial moves
//! per second against 439,000 layer by layer (`runs/large/visit_order.sh
//! speed`). The brick height was chosen with a first version that sorted
//! the whole table by bricks: 16 layers gave 575,000 against 453,000 for
//! 4 (see runs/large/README.md).

use super::sort::buckets::counting_sort;
use crate::particle::{Particle, SWEEP_BAND};

/// Layers per brick of the visiting order.
pub const VISIT_BRICK: i32 = 16;

/// The positions in `particles` of those not yet `moved`, in visiting
/// order. A stable counting sort: O(n) plus the buckets, and a stable
/// comparison sort when the buckets would outnumber the particles by far.
///
/// A sweep's particles come in table order, by (layer, band)
/// ([`Particle::sweep_key`]); then within one (brick, band) they already
/// lie by layer, and a counting sort by (brick, band) alone gives the
/// order, with 16 times fewer buckets than one by (brick, band, layer)
/// (the buckets, cleared and summed for each slab of each step, cost more
/// than the particles in a thin slab). Particles in any other order take
/// the sort by (brick, band, layer).
pub fn visit_order(particles: &[Particle], moved: &[bool]) -> Vec<u32> {
    let mut order = Vec::with_capacity(particles.len());
    let (mut z_lo, mut z_hi, mut b_lo, mut b_hi) = (i32::MAX, i32::MIN, i32::MAX, i32::MIN);
    let (mut by_layer, mut last) = (true, (i32::MIN, i32::MIN));
    for (i, p) in particles.iter().enumerate() {
        if moved[i] {
            continue;
        }
        order.push(i as u32);
        let (z, b) = (p.pos[2], p.pos[1].div_euclid(SWEEP_BAND));
        by_layer &= (z, b) >= last;
        last = (z, b);
        (z_lo, z_hi) = (z_lo.min(z), z_hi.max(z));
        (b_lo, b_hi) = (b_lo.min(b), b_hi.max(b));
    }
    let n = order.len();
    if n < 2 {
        return order;
    }
    // Bricks are whole multiples of VISIT_BRICK layers from z = 0.
    let (k_lo, k_hi) = (z_lo.div_euclid(VISIT_BRICK), z_hi.div_euclid(VISIT_BRICK));
    let bands = (b_hi as i64 - b_lo as i64 + 1) as usize;
    let bricks = (k_hi as i64 - k_lo as i64 + 1) as usize;
    let cell = |p: &Particle| {
        let k = (p.pos[2].div_euclid(VISIT_BRICK) - k_lo) as usize;
        k * bands + (p.pos[1].div_euclid(SWEEP_BAND) - b_lo) as usize
    };
    let mut out = vec![0u32; n];
    if by_layer && bricks * bands <= 4 * n + 4096 {
        let bucket = |&i: &u32| cell(&particles[i as usize]);
        counting_sort(&order, bricks * bands, bucket, &mut Vec::new(), &mut out);
        return out;
    }
    let brick = VISIT_BRICK as usize;
    let bucket = |&i: &u32| {
        let p = &particles[i as usize];
        cell(p) * brick + p.pos[2].rem_euclid(VISIT_BRICK) as usize
    };
    let buckets = bricks * bands * brick;
    if buckets > 4 * n + 4096 {
        order.sort_by_key(bucket);
        return order;
    }
    // The positions come in ascending order, so each bucket keeps table
    // order.
    counting_sort(&order, buckets, bucket, &mut Vec::new(), &mut out);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The visiting key of a particle at table position `i`.
    fn key(p: &Particle, i: u32) -> (i32, i32, i32, u32) {
        let z = p.pos[2];
        (
            z.div_euclid(VISIT_BRICK),
            p.pos[1].div_euclid(SWEEP_BAND),
            z,
            i,
        )
    }

    #[test]
    fn counting_and_comparison_give_the_key_order_of_those_not_moved() {
        for (n, spread) in [(0, 10), (1, 10), (3, 10), (5000, 60), (300, 100_000)] {
            let scattered = crate::engine::sort::buckets::tests::scattered(n, spread);
            // In no order, and in the table's order (by layer and band).
            let mut by_layer = scattered.clone();
            by_layer.sort_by(Particle::sweep_order);
            for ps in [scattered, by_layer] {
                let moved: Vec<bool> = (0..n).map(|i| i % 7 == 3).collect();
                let mut expected: Vec<u32> = (0..n).filter(|&i| !moved[i as usize]).collect();
                expected.sort_by_key(|&i| key(&ps[i as usize], i));
                assert_eq!(
                    visit_order(&ps, &moved),
                    expected,
                    "n = {n}, spread = {spread}"
                );
            }
        }
    }
}
