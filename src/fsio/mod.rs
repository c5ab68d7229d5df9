//! File-system helpers: the atomic write every writer uses, the CRC-32 of
//! files and box words (whole, or kept per chunk of layers), the folder
//! lock, and the in-place patch of a box file.

pub mod atomic;
pub mod checksum;
pub mod layer_sums;
pub mod lock;
pub mod patch;
