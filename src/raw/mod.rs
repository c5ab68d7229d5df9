//! The one module with `unsafe`, each use with its reasoning beside it:
//! - [`mapped`]: mapping the box file into memory, and joining two adjacent
//!   mutable slices back into one;
//! - [`relay`]: handing one borrowed closure to waiting threads for the
//!   length of a call.
//!
//! Everything it exports is safe to call.

mod mapped;
mod relay;

pub use mapped::{MappedWords, join_adjacent};
pub use relay::Relay;
