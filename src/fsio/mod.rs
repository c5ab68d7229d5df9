//! File-system helpers: the atomic write every writer uses, the CRC-32 of
//! files and box words (whole, or kept per chunk of layers), the folder
//! lock, the in-place patch of a box file, and the reservation of a mapped
//! box's blocks (with its fallback where `fallocate` is not supported).

pub mod atomic;
pub mod checksum;
pub mod layer_sums;
pub mod lock;
pub mod patch;
pub mod reserve;
