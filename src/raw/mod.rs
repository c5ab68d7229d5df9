//! The one module with `unsafe`, each use with its reasoning beside it:
//! - [`mapped`]: mapping the box file into memory, and joining two adjacent
//!   mutable slices back into one;
//! - [`relay`]: handing one borrowed closure to waiting threads for the
//!   length of a call;
//! - [`atomic`]: lending a run of box words to several threads at once as
//!   atomic words;
//! - [`zeroed`]: a vector of zero words the allocator hands out zeroed,
//!   not written.
//! - [`prefetch`]: a cache hint for a line read soon.
//!
//! Everything it exports is safe to call.

mod atomic;
mod mapped;
mod prefetch;
mod relay;
mod zeroed;

pub use atomic::atomic_words;
pub use mapped::{MappedWords, join_adjacent};
pub use prefetch::prefetch;
pub use relay::Relay;
pub use zeroed::zeroed_words;
