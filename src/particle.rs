//! The particle record: everything needed to re-draw a particle from its
//! metadata alone (DESIGN §1: identities live outside the bit box).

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

    /// The sweep order: bottom to top, then y, x and id, so that a sweep
    /// walks the box in memory order. Ids are unique, so the order is total
    /// and every sort gives the same result. Compared field by field, the
    /// first (z) usually decides.
    #[inline]
    pub fn sweep_order(a: &Particle, b: &Particle) -> std::cmp::Ordering {
        (a.pos[2], a.pos[1], a.pos[0], a.id).cmp(&(b.pos[2], b.pos[1], b.pos[0], b.id))
    }
}
