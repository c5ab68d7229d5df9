//! The thread count a run takes when none is given: the sweep runs a
//! step's jobs (slabs, or cells of slabs and strips) side by side, so
//! threads beyond the jobs a bed can hold only spin. A bed too shallow for
//! two slabs (each at least twice the largest reach thick,
//! `engine/slabs.rs`) and too narrow for two strips (`engine/cells.rs`)
//! serialises nearly every move, and there one thread is fastest
//! (`runs/examples/stl_mixture` ran about 2x slower on two). The choice
//! never changes a result.

use crate::engine::Engine;
use crate::plan::Plan;

/// A thread count and why it was chosen, in words.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ThreadChoice {
    pub threads: usize,
    pub reason: String,
}

/// The threads for `engine`'s run on a machine of `cores` cores: as many
/// as the jobs its bed can hold, at most `cores`, judged from the depth
/// of the bed every particle would make at a packing fraction of 0.60.
pub fn choose(engine: &Engine, cores: usize) -> ThreadChoice {
    let setup = engine.setup();
    let nz = setup.dims().nz;
    let depth = Plan::new(setup).bed_depth(setup).min(nz as f64);
    let room = engine.slab_room(depth as u32);
    let (slabs, thickness) = (room.slabs, room.thickness);
    let cores = cores.max(1);
    if room.jobs() < 2 {
        return ThreadChoice {
            threads: 1,
            reason: format!(
                "a bed about {depth:.0} layers deep holds one slab of at least {thickness} layers \
                 (twice the largest reach), so nearly every move is serialised and one thread is fastest"
            ),
        };
    }
    let threads = room.jobs().min(cores);
    let strips = if room.strips > 1 {
        format!(" x {} strips of at least {} rows", room.strips, room.width)
    } else {
        String::new()
    };
    ThreadChoice {
        threads,
        reason: format!(
            "a bed about {depth:.0} layers deep holds up to {slabs} slabs of at least {thickness} layers{strips}; \
             {threads} of {cores} core(s)"
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Setup;

    fn engine(nz: u32, diameter: u32, count: u32) -> Engine {
        Engine::in_memory(
            Setup::parse(&format!(
                "[box]\nnx = 40\nny = 40\nnz = {nz}\n[[species]]\nshape = \"sphere\"\n\
                 diameter = {diameter}\ncount = {count}\n"
            ))
            .unwrap(),
        )
        .unwrap()
    }

    #[test]
    fn a_shallow_bed_gets_one_thread_and_a_deep_one_the_cores() {
        // 60 spheres of d = 10 (515 voxels) fill about 32 layers of
        // 40 x 40: one slab of 2 x 12 layers.
        let c = choose(&engine(100, 10, 60), 8);
        assert_eq!(c.threads, 1, "{c:?}");
        assert!(c.reason.contains("serialised"), "{}", c.reason);
        // 3000 spheres of d = 6 (113 voxels) reach the top of the box:
        // many slabs of 16 layers.
        let c = choose(&engine(250, 6, 3000), 4);
        assert_eq!(c.threads, 4, "{c:?}");
        assert!(c.reason.contains("4 of 4 core(s)"), "{}", c.reason);
        assert_eq!(choose(&engine(250, 6, 3000), 1).threads, 1);
    }
}
