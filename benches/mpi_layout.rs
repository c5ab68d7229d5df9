//! How a step's jobs fall to the ranks of the distributed mode's layout
//! (`distributed/layout.rs`): a count, no timing, and no MPI run (the
//! layout and the cut of each job into runs are functions of the table,
//! `Engine::rank_census`, so any rank count can be counted in one
//! process). The scene is packed in one process (`Engine::step_once`, on
//! the threads `VOXPACK_THREADS` asks for, default 2); at each step of
//! `STEPS` the layout that a checkpoint there would choose is taken for
//! each rank count, and for comparison the layouts in z only (the ranks'
//! layout before they could be cut in y) and in y only, and the next
//! step's phases are
//! counted: the phases and their rounds of runs (each a collective call),
//! in the phase of the most trial moves the jobs each rank sweeps a share
//! of (its runs) and the ranks with none, and the speedup the layout
//! allows: the step's trial moves over those on the critical path (for
//! each round of each phase, those of the rank that sweeps the most in
//! it; waits, the exchange and the work every rank repeats not counted).
//!
//! Run: `cargo bench --features mpi --bench mpi_layout -- SCENE STEPS RANKS`
//! e.g. `-- runs/large/wide/wide.toml 200,400,800 2,16,64`.

use voxpack::distributed::{Layout, layout_of};
use voxpack::engine::PhaseCensus;
use voxpack::{Engine, Setup};

fn list(arg: Option<String>, default: &str) -> Vec<usize> {
    arg.unwrap_or_else(|| default.to_string())
        .split(',')
        .map(|v| v.trim().parse().expect("a list of numbers"))
        .collect()
}

/// One row of the table: the census of `phases` on `layout`.
fn row(step: u64, ranks: usize, what: &str, layout: &Layout, phases: &[PhaseCensus]) {
    let moves = |p: &PhaseCensus| p.moves.iter().sum::<usize>();
    let all: usize = phases.iter().map(moves).sum();
    // The ranks sweep a round at once, the rounds one after the other.
    let path: usize = phases.iter().map(|p| p.path).sum();
    let rounds: usize = phases.iter().map(|p| p.rounds).sum();
    let Some(big) = phases.iter().max_by_key(|p| moves(p)) else {
        return;
    };
    let (least, most) = (
        big.runs.iter().min().unwrap_or(&0),
        big.runs.iter().max().unwrap_or(&0),
    );
    let idle = big.runs.iter().filter(|&&r| r == 0).count();
    println!(
        "| {step} | {ranks} | {what} {} x {} | {} | {rounds} | {} | {least}..{most} | {idle} | {:.0} % | {:.1} |",
        layout.grid.0,
        layout.grid.1,
        phases.len(),
        big.jobs,
        100.0 * moves(big) as f64 / all.max(1) as f64,
        all as f64 / path.max(1) as f64,
    );
}

fn main() {
    let mut args = std::env::args().skip(1).filter(|a| a != "--bench");
    let scene = args
        .next()
        .unwrap_or_else(|| "runs/scaling/shallow.toml".into());
    let steps = list(args.next(), "500,1000");
    let ranks = list(args.next(), "2,16,64");
    let text = std::fs::read_to_string(&scene).expect("the scene");
    let setup = Setup::parse(&text).expect("a valid scene");
    let mut engine = Engine::in_memory(setup).expect("the box in memory");
    let threads = std::env::var("VOXPACK_THREADS").map_or(2, |v| v.parse().expect("threads"));
    engine.set_threads(threads).expect("threads");
    println!(
        "scene {scene}, {} particles in all",
        engine.setup().total_particles()
    );
    println!();
    println!(
        "| step | ranks | layout (y x z) | phases | rounds (collective calls) | jobs of the largest phase | jobs a rank sweeps of it, least..most | ranks with none of it | its share of the step's moves | speedup the layout allows |"
    );
    println!("|---:|---:|---|---:|---:|---:|---|---:|---:|---:|");
    for &at in &steps {
        while engine.step() < at as u64 && engine.stop_reason().is_none() {
            engine.step_once();
        }
        for &r in &ranks {
            let chosen = layout_of(&engine, r, None).expect("a layout");
            let census = engine.rank_census(&[(&chosen.windows, &chosen.owned)]);
            row(engine.step(), r, "chosen", &chosen, &census[0]);
            for (what, shape) in [("z only", (1, r)), ("y only", (r, 1))] {
                match layout_of(&engine, r, Some(shape)) {
                    Ok(l) if l != chosen => {
                        let census = engine.rank_census(&[(&l.windows, &l.owned)]);
                        row(engine.step(), r, what, &l, &census[0]);
                    }
                    Ok(_) => {}
                    Err(e) => println!(
                        "| {} | {r} | {what}: refused ({e}) | | | | | | | |",
                        engine.step()
                    ),
                }
            }
        }
    }
}
