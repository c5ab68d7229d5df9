//! File-system helpers: the atomic write every writer uses, the CRC-32 of
//! files and box words, and the folder lock.

pub mod atomic;
pub mod checksum;
pub mod lock;
