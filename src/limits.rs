//! The hard limits of a run, in one place: what the engine's integer types
//! and tables can hold. Scene checks and file readers refuse values past
//! them with an error naming the limit.

/// The largest extent of one particle along any axis, in voxels. Sprite
/// offsets are stored as `i16`.
pub const MAX_PARTICLE_EXTENT: u32 = 30_000;

/// Most voxels in the bounding box of one particle's map: a voxel map
/// holds a byte per voxel, and a shape file or an analytic shape of
/// nonconvex kind is voxelised by testing every voxel of that box.
pub const MAX_MAP_VOXELS: f64 = 1e9;

/// The largest box side, in voxels. Anchors are stored as `i32` and may lie
/// a particle's size outside the box.
pub const MAX_BOX_SIDE: u32 = 1 << 30;

/// Most particles of a scene, all species together: ids are `u32`, and an
/// export of labels writes id + 1 with `u32::MAX` for a fixed voxel.
pub const MAX_PARTICLES: u64 = 1 << 31;

/// Most size classes a scene may expand into (species indices are `u16`,
/// and each class keeps its own sprites).
pub const MAX_CLASSES: usize = 4096;

/// Most threads a sweep runs on (`--threads`). The sweep's threads wait by
/// spinning, so each one past the cores slows it; tens of thousands ran
/// out of stacks and aborted.
pub const MAX_THREADS: usize = 1024;

/// The longest checkpoint interval by time, in seconds (about 31.7 years):
/// far past any run, and well inside what a `Duration` holds.
pub const MAX_CHECKPOINT_SECONDS: f64 = 1e9;

/// The smallest and the largest `[box] voxel_size`: every length written
/// (a box side of up to [`MAX_BOX_SIDE`] voxels times the size) stays a
/// finite, normal number in every header.
pub const MIN_VOXEL_SIZE: f64 = 1e-30;
pub const MAX_VOXEL_SIZE: f64 = 1e30;

/// The longest `[box] unit`, in characters (ASCII letters, digits, `_`,
/// `.`, `-`): it is written unquoted into headers and file comments.
pub const MAX_UNIT_CHARS: usize = 16;
