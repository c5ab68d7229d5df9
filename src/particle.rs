//! The particle record: everything needed to re-draw a particle from its
//! metadata alone (identities live outside the bit box: docs/design.md, §1).

/// One particle. 24 bytes; the budget is 64.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Particle {
    /// Insertion order, from 0.
    pub id: u32,
    /// Index of the particle's species in the scene.
    pub species: u16,
    /// Orientation index on the species' orientation lattice (see
    /// the `orient` module); 0 is the reference orientation.
    pub orient: u32,
    /// Anchor in voxels: the low corner of the reference orientation's
    /// bounding box; a sprite's voxels are given as offsets from it, which a
    /// turned sprite may have below 0, so near the floor or a wall the anchor
    /// itself can be negative. On a periodic axis it lies in `0..n` and the
    /// particle may wrap.
    pub pos: [i32; 3],
}

impl Particle {
    /// The origin as signed coordinates for arithmetic.
    pub fn origin(&self) -> [i64; 3] {
        self.pos.map(|v| v as i64)
    }

    /// The order of the particle table: bottom to top, then by bands of
    /// [`SWEEP_BAND`] rows in y, then by id. Ids are unique, so the order is
    /// total and depends on the positions alone (a checkpoint keeps the
    /// table by id). Sorted by z, the table cuts into slabs as ranges; each
    /// slab then visits its range by bricks of layers (see the engine's
    /// `visit` module). Ids decide within a band, which lets
    /// [`crate::engine`] sort by counting instead of comparing.
    #[inline]
    pub fn sweep_key(&self) -> (i32, i32, u32) {
        (self.pos[2], self.pos[1].div_euclid(SWEEP_BAND), self.id)
    }

    /// Compares by [`Particle::sweep_key`].
    #[inline]
    pub fn sweep_order(a: &Particle, b: &Particle) -> std::cmp::Ordering {
        a.sweep_key().cmp(&b.sweep_key())
    }
}

/// Rows of y per band of the sweep order.
pub const SWEEP_BAND: i32 = 16;
