//! voxpack: a packer of arbitrarily shaped voxel particles in large,
//! bit-packed boxes, after the digital packing algorithm of Jia & Williams
//! (2001) as sped up by Byholm, Toivakka & Westerholm (2009).
//!
//! A scene ([`Scene`]) names the box and the particles; an [`Engine`] packs
//! them in a [`Grid`] of one bit per voxel; [`stats`] and [`output`] measure
//! and write the result.

pub mod catalog;
pub mod checkpoint;
pub mod engine;
pub mod error;
pub mod export;
pub mod fixed;
pub mod grid;
pub mod motion;
pub mod orient;
pub mod output;
pub mod particle;
pub mod plan;
mod raw;
pub mod rng;
pub mod run;
pub mod scene;
pub mod shape;
pub mod sizes;
pub mod slabs;
pub mod sprite;
pub mod stats;

pub use engine::{Engine, MoveCounts, StopReason, Timing};
pub use error::{Error, Result};
pub use grid::{Backing, Dims, Grid, GridView};
pub use particle::Particle;
pub use scene::Scene;
pub use shape::{ShapeSpec, VoxelMap};
pub use sprite::Sprite;
