//! voxpack: a packer of arbitrarily shaped voxel particles in large,
//! bit-packed boxes, after the digital packing algorithm of Jia & Williams
//! (2001) as sped up by Byholm, Toivakka & Westerholm (2009).
//!
//! A scene file ([`Scene`]) names the box and the particles; [`Setup`] checks
//! it and works out what it means, once; an [`Engine`] packs the setup's
//! particles in a [`Grid`] of one bit per voxel; [`stats`] and [`output`]
//! measure and write the result. docs/design.md has the module map.
//!
//! The public modules are what the `voxpack` binary and other programs use.
//! The engine's internals (the sweep kernel, the trial moves) are not public
//! at their own paths; benches and tests reach them through one seam,
//! [`bench`], which is no part of the supported interface.
//!
//! `unsafe` is denied everywhere but in `raw`, the one module that needs it
//! (the memory map, joining adjacent slices, the thread relay), each use
//! with its reasoning beside it.

#![deny(unsafe_code)]

pub mod catalog;
pub mod checkpoint;
#[cfg(feature = "mpi")]
pub mod distributed;
pub mod engine;
pub mod error;
pub mod export;
pub mod fixed;
pub mod fsio;
pub mod grid;
pub mod human;
pub mod limits;
pub mod memory;
pub mod orient;
pub mod output;
pub mod particle;
pub mod plan;
pub mod provenance;
#[allow(unsafe_code)]
mod raw;
pub mod rng;
pub mod run;
pub mod scene;
pub mod shape;
pub mod sizes;
pub mod sprite;
pub mod stats;
pub mod units;

pub use engine::{Engine, MoveCounts, StopReason, Timing};
pub use error::{Error, Result};
pub use grid::{Backing, Dims, Grid, GridView};
pub use particle::Particle;
pub use scene::{Scene, Setup};
pub use shape::{ShapeSpec, VoxelMap};
pub use sprite::Sprite;
pub use units::Units;

/// The engine internals that benches and tests drive directly: the sweep
/// kernel of one slab and the trial moves. Not a supported interface: it
/// changes with the engine.
#[doc(hidden)]
pub mod bench {
    pub use crate::engine::Stamps;
    pub use crate::engine::hints::Hints;
    pub use crate::engine::kernel::{Effects, SweepContext, sweep_slab};
    pub use crate::engine::motion::{
        MoveRule, try_naive_move, try_shell_move, try_shell_move_eager, try_shell_move_hinted,
        try_turn_move, try_turn_move_redrawing,
    };
}
