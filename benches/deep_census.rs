//! Where a deep bed's trials go: a census of a packing, step by step, that
//! decides which skipping could pay (runs/deep/README.md). Counts only, no
//! timing: the engine packs the scene serially (`Engine::step_once`) and
//! after each step every particle is looked at in the box as it is:
//!
//! - moved: its place changed in the step (an accepted trial);
//! - caged: every one of the rule's 12 moves (±1 on x and y, −1, 0, +1 on
//!   z) is blocked, so a trial cannot succeed whatever it draws;
//! - caged and quiet: caged after the step before too, and no voxel of the
//!   bricks (of `BRICK` voxels a side, 8 by default) that its bounding box
//!   and one voxel around it overlap changed in the step: what a per-brick
//!   change stamp could prove, so the trials a cage skip could save;
//! - moved with clearance k: no solid voxel but its own within k voxels of
//!   its bounding box, so what a batched free fall could take at once;
//! - and, in the final bed, how many leading-shell segments a rejected
//!   trial tests before the one that collides (weighted by the rule's
//!   probabilities of the moves).
//!
//! Run: `cargo bench --bench deep_census -- [SCENE] [BRICK]` (default
//! runs/deep/cube-100.toml and 8).

use voxpack::grid::SegList;
use voxpack::sprite::direction_index;
use voxpack::{Dims, Engine, GridView, Particle, Setup, Sprite};

/// The rule's 12 moves with their probabilities at rebound 0.1.
fn moves() -> Vec<([i64; 3], f64)> {
    let mut out = Vec::new();
    for dx in [-1, 1] {
        for dy in [-1, 1] {
            for (dz, p) in [(-1, 0.125), (0, 0.1125), (1, 0.0125)] {
                out.push(([dx, dy, dz], p));
            }
        }
    }
    out
}

/// Whether the move `d` keeps the footprint inside the box (walls).
fn inside(dims: &Dims, segs: &SegList, o: [i64; 3], d: [i64; 3]) -> bool {
    let n = [dims.nx as i64, dims.ny as i64, dims.nz as i64];
    (0..3).all(|a| o[a] + d[a] + segs.lo[a] >= 0 && o[a] + d[a] + segs.hi[a] <= n[a])
}

/// The bounding box of `s` at `o`, grown by `k`, clipped to the box.
fn grown(dims: &Dims, s: &Sprite, o: [i64; 3], k: i64) -> ([i64; 3], [i64; 3]) {
    let n = [dims.nx as i64, dims.ny as i64, dims.nz as i64];
    (
        std::array::from_fn(|a| (o[a] + s.full.lo[a] - k).max(0)),
        std::array::from_fn(|a| (o[a] + s.full.hi[a] + k).min(n[a])),
    )
}

fn solid(dims: &Dims, words: &[u64], x: i64, y: i64, z: i64) -> bool {
    let (w, b) = dims.locate(x as u32, y as u32, z as u32);
    words[w] >> b & 1 == 1
}

#[derive(Default)]
struct Census {
    particle_steps: u64,
    moved: u64,
    caged: u64,
    caged_quiet: u64,
    filling_steps: u64,
    filling_moved: u64,
    clear: [u64; 4],
}

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let path = args.first().cloned().unwrap_or_else(|| {
        concat!(env!("CARGO_MANIFEST_DIR"), "/runs/deep/cube-100.toml").to_string()
    });
    let brick: i64 = args.get(1).map_or(8, |s| s.parse().expect("a brick side"));
    let setup = Setup::load(std::path::Path::new(&path)).expect("a valid scene");
    let mut engine = Engine::in_memory(setup).expect("the scene fits in memory");
    let dims = engine.grid().dims();
    let bricks = [dims.nx, dims.ny, dims.nz].map(|n| (n as i64 + brick - 1) / brick);
    let brick_of = |x: i64, y: i64, z: i64| {
        ((z / brick * bricks[1] + y / brick) * bricks[0] + x / brick) as usize
    };
    let total = engine.waiting() as usize;
    let mut was_caged = vec![false; total];
    let mut last: Vec<Option<[i32; 3]>> = vec![None; total];
    let mut before = engine.grid().words().to_vec();
    let mut c = Census::default();
    while engine.stop_reason().is_none() {
        let filling = engine.waiting() > 0;
        engine.step_once();
        let mut words = engine.grid().words().to_vec();
        // The bricks in which a voxel changed in this step.
        let mut changed = vec![false; (bricks[0] * bricks[1] * bricks[2]) as usize];
        for (i, (a, b)) in words.iter().zip(&before).enumerate() {
            let mut bits = a ^ b;
            let row = (i / dims.wpr) as i64;
            while bits != 0 {
                let x = (i % dims.wpr) as i64 * 64 + bits.trailing_zeros() as i64;
                bits &= bits - 1;
                changed[brick_of(x, row % dims.ny as i64, row / dims.ny as i64)] = true;
            }
        }
        before.clone_from(&words);
        let particles: Vec<Particle> = engine.particles().to_vec();
        let mut view = GridView::new(dims, 0, &mut words);
        for p in &particles {
            let (s, o, id) = (engine.sprite(p), p.origin(), p.id as usize);
            c.particle_steps += 1;
            c.filling_steps += filling as u64;
            if last[id].is_some_and(|q| q != p.pos) {
                c.moved += 1;
                c.filling_moved += filling as u64;
                for (i, k) in [1, 2, 4, 8].into_iter().enumerate() {
                    let (lo, hi) = grown(&dims, s, o, k);
                    let mut n = 0;
                    for z in lo[2]..hi[2] {
                        for y in lo[1]..hi[1] {
                            for x in lo[0]..hi[0] {
                                n += solid(&dims, before.as_slice(), x, y, z) as u64;
                            }
                        }
                    }
                    c.clear[i] += (n == s.voxels) as u64;
                }
            }
            last[id] = Some(p.pos);
            let caged = moves().into_iter().all(|(d, _)| {
                !inside(&dims, &s.full, o, d) || view.hits(&s.lead[direction_index(d)], o)
            });
            let (lo, hi) = grown(&dims, s, o, 1);
            let quiet = (lo[2] / brick..=(hi[2] - 1) / brick).all(|bz| {
                (lo[1] / brick..=(hi[1] - 1) / brick).all(|by| {
                    (lo[0] / brick..=(hi[0] - 1) / brick)
                        .all(|bx| !changed[brick_of(bx * brick, by * brick, bz * brick)])
                })
            });
            c.caged += caged as u64;
            c.caged_quiet += (caged && was_caged[id] && quiet) as u64;
            was_caged[id] = caged;
        }
    }
    // Segments a rejected trial tests in the final bed.
    let mut words = engine.grid().words().to_vec();
    let mut view = GridView::new(dims, 0, &mut words);
    let (mut tested, mut weight) = (0.0, 0.0);
    for p in engine.particles() {
        let (s, o) = (engine.sprite(p), p.origin());
        for (d, prob) in moves() {
            if !inside(&dims, &s.full, o, d) {
                continue;
            }
            let lead = &s.lead[direction_index(d)];
            let first = lead.segs.iter().position(|seg| {
                let one = SegList {
                    segs: vec![*seg],
                    lo: lead.lo,
                    hi: lead.hi,
                };
                view.hits(&one, o)
            });
            if let Some(k) = first {
                tested += prob * (k + 1) as f64;
                weight += prob;
            }
        }
    }
    let share = |n: u64, of: u64| 100.0 * n as f64 / of.max(1) as f64;
    println!(
        "{path}: {} steps, {} particle-steps ({} while filling)",
        engine.step(),
        c.particle_steps,
        c.filling_steps
    );
    println!(
        "moved {:.1} % ({:.1} % of the moves while filling)",
        share(c.moved, c.particle_steps),
        share(c.filling_moved, c.moved)
    );
    println!(
        "caged {:.1} %; caged and quiet at brick {brick}: {:.1} %",
        share(c.caged, c.particle_steps),
        share(c.caged_quiet, c.particle_steps)
    );
    println!(
        "moves with clearance 1, 2, 4, 8: {:.1} %, {:.1} %, {:.1} %, {:.1} %",
        share(c.clear[0], c.moved),
        share(c.clear[1], c.moved),
        share(c.clear[2], c.moved),
        share(c.clear[3], c.moved)
    );
    println!(
        "final bed: a rejected trial tests {:.1} segments of its leading shell",
        tested / weight
    );
}
