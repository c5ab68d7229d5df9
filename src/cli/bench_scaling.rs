//! `voxpack bench-scaling SCENE --threads 1,2,4`: runs the library's
//! scaling benchmark ([`voxpack::run::bench`]) and prints its table and
//! progress.

use super::BenchScalingArgs;
use super::common::with_flags;
use voxpack::Scene;
use voxpack::run::bench::{self, Event, Request};
use voxpack::run::start;

pub fn bench_scaling(args: BenchScalingArgs) -> anyhow::Result<()> {
    let setup = start::configure_bench(Scene::load(&args.scene)?, args.max_steps)?;
    let req = Request {
        threads: args.threads.clone(),
        repeats: args.repeats,
        slabs: args.slabs,
        ceiling: args.ceiling,
    };
    let rows = bench::measure(&setup, &req, &mut |event| match event {
        Event::Packed {
            round,
            repeats,
            threads,
            wall,
            steps,
        } => eprintln!("round {round}/{repeats}: {threads} thread(s) {wall:.3} s, {steps} steps"),
        Event::Copies {
            round,
            repeats,
            threads,
            wall,
        } => eprintln!(
            "round {round}/{repeats}: {threads} independent one-thread copies at once {wall:.3} s"
        ),
    })
    .map_err(with_flags)?;
    let table = bench::render(&args.scene, args.repeats, &rows);
    say_part!("{table}");
    if let Some(dir) = &args.out {
        let (md, csv) = bench::write_files(dir, &table, &rows)?;
        eprintln!("wrote {} and {}", md.display(), csv.display());
    }
    Ok(())
}
