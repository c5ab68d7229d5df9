//! The message costs of the distributed mode (docs/distributed.md), for
//! the cost model of `runs/distributed/README.md`: the median time of the
//! collective calls a step makes, on every rank at once.
//!
//! ```sh
//! cargo build --release --features mpi --bench mpi_exchange
//! mpirun -np 2 target/release/deps/mpi_exchange-* --bench
//! ```
//!
//! - `allreduce u8`: the step's stop and checkpoint flags;
//! - `allgatherv N B`: one round's changed records (a count, then the
//!   records of every rank: each rank sends N bytes, receives R × N), as
//!   `distributed/world.rs` makes it (its `gather_varcount`, called here).
//!
//! A fixed number of repeats, not criterion's adaptive sampling: every rank
//! must make the same calls in the same order, which a sampler that
//! decides its iteration counts on each rank alone would not.

use mpi::collective::SystemOperation;
use mpi::traits::*;
use std::time::Instant;

/// Repeats per figure; the median is reported.
const REPEATS: usize = 2000;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let universe = mpi::initialize().expect("MPI starts");
    let world = universe.world();
    let (rank, size) = (world.rank(), world.size());
    let mut rows = Vec::new();
    let mut time = |name: String, f: &mut dyn FnMut()| {
        world.barrier();
        let mut t = Vec::with_capacity(REPEATS);
        for _ in 0..REPEATS {
            let start = Instant::now();
            f();
            t.push(start.elapsed().as_secs_f64() * 1e6);
        }
        rows.push((name, median(t)));
    };
    time("allreduce u8".into(), &mut || {
        let mut all = 0u8;
        world.all_reduce_into(&1u8, &mut all, SystemOperation::bitwise_or());
    });
    for bytes in [
        16,
        16 + 26 * 10,
        16 + 26 * 100,
        16 + 26 * 1000,
        16 + 26 * 10_000,
    ] {
        let mine = vec![rank as u8; bytes];
        time(format!("allgatherv {bytes} B"), &mut || {
            std::hint::black_box(voxpack::distributed::gather_varcount(&world, &mine));
        });
    }
    if rank == 0 {
        println!("{size} ranks, median of {REPEATS} calls each (rank 0's clock):");
        for (name, us) in rows {
            println!("{name:>24}  {us:9.2} us");
        }
    }
}
