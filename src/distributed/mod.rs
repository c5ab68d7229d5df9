//! The distributed mode: one run on several MPI ranks (`--features mpi`,
//! Open MPI through rsmpi; docs/distributed.md), bit for bit the run of
//! one process.
//!
//! Each rank owns a contiguous range of z-layers of the box, balanced
//! between the particles and the layers and re-laid at each checkpoint,
//! and holds it with a halo of the particles' reach (`layout`), in memory
//! (`window`);
//! every rank keeps the whole particle table. The step is the engine's
//! (`engine/ranks.rs`): the same decomposition on every rank, each job's
//! moves swept by a rank that holds their layers, the changed records
//! gathered by all after each round and drawn clipped to each window.
//! Rank 0 holds the run folder and its session; checkpoints and results
//! are written by the ordinary code on a whole-box engine over
//! `box.bits`, into which every rank writes its owned layers (`driver`),
//! with the checksum of the ranks' sums of their layers (`sums`).
//! `world` is MPI itself: start, end, the panic hook that ends every
//! rank, and the engine's exchange over it.

mod driver;
mod layout;
mod sums;
mod window;
mod world;

pub use driver::{check, drive, failed, follow, layout_of};
pub use layout::Layout;
pub use world::{abort, finish, gather_varcount, launched, rank_and_size, running, start};
