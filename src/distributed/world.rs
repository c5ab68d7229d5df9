//! The MPI world of a distributed run (Open MPI through rsmpi): starting
//! and ending it, the panic hook that ends the whole job, and
//! [`Net`], the engine's [`Exchange`] over it with a count of its traffic.

use crate::engine::{Block, Exchange};
use mpi::collective::SystemOperation;
use mpi::datatype::PartitionMut;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use std::cell::RefCell;
use std::time::Instant;

thread_local! {
    /// The MPI universe, held by the main thread from [`start`] to
    /// [`finish`]; dropping it finalises MPI.
    static UNIVERSE: RefCell<Option<mpi::environment::Universe>> = const { RefCell::new(None) };
}

/// Whether this process was started by an MPI launcher (`mpirun`,
/// `mpiexec`, Slurm's `srun`), read from the variables they set.
pub fn launched() -> bool {
    ["OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"]
        .iter()
        .any(|v| std::env::var_os(v).is_some())
}

/// Starts MPI and installs the panic hook: a panic on any rank prints its
/// message with the rank and ends every rank (`MPI_Abort`), instead of
/// leaving the others waiting in a collective call. Returns (rank, ranks).
pub fn start() -> Option<(usize, usize)> {
    let universe = mpi::initialize()?;
    let world = universe.world();
    let (rank, size) = (world.rank() as usize, world.size() as usize);
    UNIVERSE.with(|u| *u.borrow_mut() = Some(universe));
    let before = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        before(info);
        let message = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_default();
        eprintln!("error: rank {rank} of {size} panicked: {message}; ending every rank");
        abort(101);
    }));
    Some((rank, size))
}

/// Whether MPI is running in this process.
pub fn running() -> bool {
    UNIVERSE.with(|u| u.borrow().is_some())
}

/// This rank and the number of ranks.
pub fn rank_and_size() -> (usize, usize) {
    let w = SimpleCommunicator::world();
    (w.rank() as usize, w.size() as usize)
}

/// Ends MPI on this rank (a collective call: every rank makes it).
pub fn finish() {
    UNIVERSE.with(|u| drop(u.borrow_mut().take()));
}

/// Ends every rank of the job at once with exit code `code`.
pub fn abort(code: i32) -> ! {
    SimpleCommunicator::world().abort(code)
}

/// What the collective calls of a rank moved and how long they took.
#[derive(Debug, Clone, Copy, Default)]
pub struct Traffic {
    pub calls: u64,
    /// Bytes this rank sent (its share of each call).
    pub sent: u64,
    /// Bytes this rank received.
    pub received: u64,
    /// Seconds inside MPI calls (waits for slower ranks included).
    pub seconds: f64,
}

/// The engine's [`Exchange`] over `MPI_COMM_WORLD`.
pub struct Net {
    world: SimpleCommunicator,
    rank: usize,
    windows: Vec<Block>,
    owned: Vec<Block>,
    pub traffic: Traffic,
}

impl Net {
    /// The world, each rank holding the block `windows[rank]` and owning
    /// `owned[rank]`.
    pub fn new(windows: Vec<Block>, owned: Vec<Block>) -> Net {
        let world = SimpleCommunicator::world();
        let rank = world.rank() as usize;
        Net {
            world,
            rank,
            windows,
            owned,
            traffic: Traffic::default(),
        }
    }

    /// Takes a new layout of the ranks' blocks.
    pub fn set_layers(&mut self, windows: Vec<Block>, owned: Vec<Block>) {
        (self.windows, self.owned) = (windows, owned);
    }

    /// Counts one call of `sent` and `received` bytes since `t`.
    fn count(&mut self, t: Instant, sent: usize, received: usize) {
        self.traffic.calls += 1;
        self.traffic.sent += sent as u64;
        self.traffic.received += received as u64;
        self.traffic.seconds += t.elapsed().as_secs_f64();
    }

    /// Waits until every rank is here.
    pub fn barrier(&mut self) {
        let t = Instant::now();
        self.world.barrier();
        self.count(t, 0, 0);
    }

    /// The bitwise OR of every rank's `flags`.
    pub fn any(&mut self, flags: u8) -> u8 {
        let t = Instant::now();
        let mut all = 0u8;
        self.world
            .all_reduce_into(&flags, &mut all, SystemOperation::bitwise_or());
        self.count(t, 1, 1);
        all
    }
}

impl Exchange for Net {
    fn rank(&self) -> usize {
        self.rank
    }

    fn windows(&self) -> &[Block] {
        &self.windows
    }

    fn owned(&self) -> &[Block] {
        &self.owned
    }

    fn gather_all(&mut self, mine: &[u8]) -> Vec<Vec<u8>> {
        let t = Instant::now();
        let (buf, lens, displs) = gather_varcount(&self.world, mine);
        self.count(t, mine.len(), buf.len());
        let mut out = Vec::with_capacity(lens.len());
        for (&at, &n) in displs.iter().zip(&lens) {
            out.push(buf[at as usize..(at + n) as usize].to_vec());
        }
        out
    }

    fn broadcast(&mut self, root: usize, bytes: &mut Vec<u8>) {
        let t = Instant::now();
        let root_process = self.world.process_at_rank(root as mpi::Rank);
        let mut len = bytes.len() as u64;
        root_process.broadcast_into(&mut len);
        bytes.resize(len as usize, 0);
        if len > 0 {
            root_process.broadcast_into(&mut bytes[..]);
        }
        self.count(t, bytes.len() * (self.rank == root) as usize, bytes.len());
    }
}

/// Every rank's `mine`, gathered by every rank (a length each, then the
/// bytes): the buffer, in rank order, with each rank's length and offset
/// in it. The step's exchange of changed records, and what
/// `benches/mpi_exchange.rs` times.
pub fn gather_varcount(
    world: &SimpleCommunicator,
    mine: &[u8],
) -> (Vec<u8>, Vec<mpi::Count>, Vec<mpi::Count>) {
    let mut lens = vec![0 as mpi::Count; world.size() as usize];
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
    (buf, lens, displs)
}
