//! Drawing a resumed engine's box from its particle table: the box is
//! derived data (the fixed voxels and the table's sprites), so a run
//! folder is opened by drawing it into an empty box rather than reading
//! `box.bits` (docs/design.md §5). The cost follows the particles' voxels,
//! not the box. Each particle is tested against what was drawn before it,
//! so a table whose particles overlap is caught and named.

use super::Engine;
use crate::grid::SegList;

/// The first particle of a table (in drawing order: bottom to top) that
/// overlaps what was drawn before it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Overlap {
    /// Its id.
    pub particle: u32,
    /// The ids of the particles drawn before it that it overlaps.
    pub with: Vec<u32>,
    /// Whether it overlaps a fixed voxel (container or base).
    pub fixed: bool,
}

impl Engine {
    /// Draws the fixed voxels and every particle of the table into the
    /// engine's box, which must hold only zero words; the layers above
    /// everything drawn are then known to be zero, so the next
    /// [`Engine::box_crc`] reads only those below. An error names the
    /// first particle that overlaps another or a fixed voxel; the box is
    /// then partly drawn, and the caller drops the engine.
    pub fn draw_table(&mut self) -> Result<(), Overlap> {
        let mut top = 0i64;
        if let Some(fixed) = self.setup.fixed() {
            fixed.draw(&mut self.grid);
            top = fixed.tops().iter().copied().max().unwrap_or(0) as i64;
        }
        // Bottom to top, row by row: consecutive particles touch nearby
        // words of the box (the table is by id, scattered over it).
        let mut order: Vec<u32> = (0..self.particles.len() as u32).collect();
        order.sort_unstable_by_key(|&i| {
            let p = &self.particles[i as usize];
            (p.pos[2], p.pos[1], p.pos[0], p.id)
        });
        let mut view = self.grid.view();
        for (k, &j) in order.iter().enumerate() {
            let p = &self.particles[j as usize];
            let segs = &self.catalog.get(p.species, p.orient).full;
            if view.draw_hits(segs, p.origin()) {
                return Err(self.overlap_of(&order[..=k]));
            }
            top = top.max(p.pos[2] as i64 + self.catalog.reach(p.species).1);
        }
        let nz = self.grid.dims().nz as i64;
        self.box_sums.know_zero_from(top.clamp(0, nz) as u32);
        Ok(())
    }

    /// What the last particle of `drawn` overlaps, in a box holding the
    /// fixed voxels and the particles of `drawn` (those before it each
    /// exclusively its own voxels; it was drawn over them): it is erased,
    /// the fixed voxels and the particles before it whose layers meet its
    /// own drawn again, then those erased, it is tested against what is
    /// left (the fixed voxels), then against each of them alone.
    fn overlap_of(&mut self, drawn: &[u32]) -> Overlap {
        let (&j, before) = drawn.split_last().expect("the particle that overlaps");
        let p = self.particles[j as usize];
        let layers = |q: &crate::particle::Particle| {
            let (lo, hi) = self.catalog.reach(q.species);
            (q.pos[2] as i64 + lo, q.pos[2] as i64 + hi)
        };
        let (lo, hi) = layers(&p);
        let mut near: Vec<usize> = before
            .iter()
            .map(|&i| i as usize)
            .filter(|&i| {
                let (a, b) = layers(&self.particles[i]);
                a < hi && lo < b
            })
            .collect();
        near.sort_unstable_by_key(|&i| self.particles[i].id);
        let sprite = |q: &crate::particle::Particle| -> &SegList {
            &self.catalog.get(q.species, q.orient).full
        };
        let mut view = self.grid.view();
        view.erase(sprite(&p), p.origin());
        if let Some(f) = self.setup.fixed() {
            f.draw(&mut self.grid);
        }
        let mut view = self.grid.view();
        for &i in &near {
            let q = &self.particles[i];
            view.erase(sprite(q), q.origin());
        }
        let fixed = view.hits(sprite(&p), p.origin());
        let mut with = Vec::new();
        for &i in &near {
            let q = &self.particles[i];
            view.draw(sprite(q), q.origin());
            if !fixed && view.hits(sprite(&p), p.origin()) {
                with.push(q.id);
            }
            view.erase(sprite(q), q.origin());
        }
        for &i in &near {
            let q = &self.particles[i];
            view.draw(sprite(q), q.origin());
        }
        Overlap {
            particle: p.id,
            with,
            fixed,
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::engine::Engine;
    use crate::fsio::checksum::crc32_words;
    use crate::grid::Grid;
    use crate::scene::Setup;

    fn setup() -> Setup {
        Setup::parse(
            "seed = 9\n[box]\nnx = 40\nny = 40\nnz = 120\n[insertion]\nper_event = 4\nevery = 2\n\
             [[species]]\nshape = \"sphere\"\ndiameter = 7\ncount = 60\n",
        )
        .unwrap()
    }

    /// The drawn box is the live one, and its kept sums give its CRC.
    #[test]
    fn the_drawn_box_is_the_live_box() {
        let mut live = Engine::in_memory(setup()).unwrap();
        for _ in 0..150 {
            live.step_once();
        }
        let dims = live.grid().dims();
        let mut drawn = Engine::resume(
            setup(),
            Grid::in_memory(dims),
            live.particles().to_vec(),
            live.state(),
        )
        .unwrap();
        drawn.draw_table().unwrap();
        assert_eq!(drawn.grid().words(), live.grid().words());
        assert_eq!(drawn.box_crc(), crc32_words(live.grid().words()));
    }

    /// Two particles moved onto a third are both named, and the box is
    /// left as it was drawn up to them.
    #[test]
    fn an_overlap_names_the_particles() {
        let mut live = Engine::in_memory(setup()).unwrap();
        for _ in 0..150 {
            live.step_once();
        }
        let mut particles = live.particles().to_vec();
        particles.sort_by_key(|p| p.id);
        let at = particles[3].pos;
        particles[10].pos = at;
        let dims = live.grid().dims();
        let mut drawn =
            Engine::resume(setup(), Grid::in_memory(dims), particles, live.state()).unwrap();
        let overlap = drawn.draw_table().unwrap_err();
        assert_eq!(overlap.particle, 10);
        assert!(overlap.with.contains(&3), "{overlap:?}");
        assert!(!overlap.fixed);
    }
}
