//! A run folder as a library concept.
//!
//! - [`layout`]: every file name of a run folder (a leaf).

pub mod layout;
