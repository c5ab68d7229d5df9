//! File-system helpers.

pub mod atomic;
