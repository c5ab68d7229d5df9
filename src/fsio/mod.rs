//! File-system helpers: the atomic write every writer uses, and the folder
//! lock.

pub mod atomic;
pub mod lock;
