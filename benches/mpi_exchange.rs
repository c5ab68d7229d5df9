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
//!   `distributed/world.rs` makes it.
//!
//! A fixed number of repeats, not criterion's adaptive sampling: every rank
//! must make the same calls in the same order, which a sampler that
//! decides its iteration counts on each rank alone would not.

use mpi::collective::SystemOperation;
use mpi::datatype::PartitionMut;
use mpi::traits::*;
use std::time::Instant;

/// Repeats per figure; the median is reported.
const REPEATS: usize = 2000;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn allgatherv(world: &mpi::topology::SimpleCommunicator, mine: &[u8]) -> Vec<u8> {
    let ranks = world.size() as usize;
    let mut lens = vec![0 as mpi::Count; ranks];
    world.all_gather_into(&(mine.len() as mpi::Count), &mut lens[..]);
    let displs: Vec<mpi::Count> = lens
        .iter()
        .scan(0, |at, &n| {
            let here = *at;
            *at += n;
            Some(here)
        })
        .collect();
    let mut buf = vec![0u8; lens.iter().map(|&n| n as usize).sum()];
    let mut parts = PartitionMut::new(&mut buf[..], &lens[..], &displs[..]);
    world.all_gather_varcount_into(mine, &mut parts);
    buf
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
            std::hint::black_box(allgatherv(&world, &mine));
        });
    }
    if rank == 0 {
        println!("{size} ranks, median of {REPEATS} calls each (rank 0's clock):");
        for (name, us) in rows {
            println!("{name:>24}  {us:9.2} us");
        }
    }
}
