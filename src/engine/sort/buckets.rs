//! The (layer, band) buckets of a counting sort into sweep order, and the
//! stable counting sort itself: a leaf shared by the serial sort
//! ([`super::SweepSorter`]), the parallel one ([`super::parallel`]) and
//! the slab's visiting order ([`crate::engine::visit`]).

/// The (layer, band) buckets of a counting sort into sweep order, in key
/// order; the serial and the parallel sort share them.
#[derive(Debug, Clone, Copy)]
pub(in crate::engine) struct Buckets {
    z_lo: i32,
    b_lo: i32,
    bands: usize,
    pub count: usize,
}

impl Buckets {
    /// The buckets of layers `z` and bands `b` (inclusive ranges) for `n`
    /// particles; `None` when they would outnumber the particles by far (a
    /// few particles in a tall, wide box), where a comparison sort is
    /// cheaper.
    pub fn worth_counting(z: (i32, i32), b: (i32, i32), n: usize) -> Option<Buckets> {
        let bands = (b.1 as i64 - b.0 as i64 + 1) as usize;
        let count = (z.1 as i64 - z.0 as i64 + 1) as usize * bands;
        (count <= 4 * n + 4096).then_some(Buckets {
            z_lo: z.0,
            b_lo: b.0,
            bands,
            count,
        })
    }

    /// The bucket of layer `z` and band `b`.
    #[inline]
    pub fn of(&self, z: i32, b: i32) -> usize {
        (z - self.z_lo) as usize * self.bands + (b - self.b_lo) as usize
    }
}

/// A stable counting sort: fills `out` (as long as `items`) with `items`
/// ordered by `bucket(item)`, which lies in `0..buckets`, each bucket in
/// the order given. `starts` is a buffer kept between calls.
pub(in crate::engine) fn counting_sort<T: Copy>(
    items: &[T],
    buckets: usize,
    bucket: impl Fn(&T) -> usize,
    starts: &mut Vec<u32>,
    out: &mut [T],
) {
    starts.clear();
    starts.resize(buckets + 1, 0);
    for it in items {
        starts[bucket(it) + 1] += 1;
    }
    for k in 1..=buckets {
        starts[k] += starts[k - 1];
    }
    for it in items {
        let slot = &mut starts[bucket(it)];
        out[*slot as usize] = *it;
        *slot += 1;
    }
}

#[cfg(test)]
pub(in crate::engine) mod tests {
    use crate::particle::Particle;

    /// `n` particles with ids 0..n at scattered positions, `spread` wide in
    /// y and z (from below 0), in no order.
    pub(in crate::engine) fn scattered(n: u32, spread: i32) -> Vec<Particle> {
        // A fixed pseudo-random permutation of ids and positions.
        let mut ps: Vec<Particle> = (0..n)
            .map(|i| {
                let h = (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 20;
                Particle {
                    id: i,
                    species: 0,
                    orient: 0,
                    pos: [
                        (h % 97) as i32,
                        (h / 97 % spread as u64) as i32 - 3,
                        (h / 9973 % spread as u64) as i32 - 2,
                    ],
                }
            })
            .collect();
        ps.reverse();
        if n > 0 {
            ps.swap(0, n as usize / 2);
        }
        ps
    }
}
