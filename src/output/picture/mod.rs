//! PNG pictures of a packing, each a figure with a title, axes with ticks
//! in voxels and axis titles ([`crate::output::chart::Figure`]): vertical
//! (x–z) and horizontal (x–y) slices and the height map of the top surface
//! ([`figures`]), drawn from sampled planes ([`mod@slice`]) in the colours of
//! [`colours`]; and the charts of the solid-fraction profile along z and of
//! the coordination numbers ([`charts`]).
//!
//! A small box is scaled up by a whole factor so the picture's long side
//! is about [`TARGET`] px; a box longer than [`MAX_SIDE`] voxels is shown
//! every `stride`-th voxel (nearest sample), so a picture never needs more
//! than about `MAX_SIDE²` samples.

pub mod charts;
pub mod colours;
pub mod figures;
pub mod slice;

pub use charts::{coordination_chart, profile_chart};
pub use colours::{FIXED, VOID, colour, species_colour, viridis};
pub use figures::{
    ColourBy, height_figure, height_figure_over, slice_figure, slice_figure_grouped,
};
pub use slice::{MAX_SIDE, Plane, Sampled, TARGET, fit, sample};
