//! File-system helpers: the folder lock.

pub mod lock;
