//! gridweave: interleaved sampling (A. Keller and W. Heidrich, "Interleaved Sampling",
//! Eurographics Workshop on Rendering 2001).
//!
//! A [`BasisPattern`] of *n* points on a [`Tile`] of Tx × Ty pixels is repeated over the
//! image; each basis sample, repeated, is one regular [`Grid`] that a [`GridRenderer`]
//! renders coherently as a low-resolution image, and the [`Interleaver`] puts the grid
//! images back together at full resolution with the pixel filter.
#![warn(missing_docs)]
// Index loops over points and dimensions read as the formulas they implement.
#![allow(clippy::needless_range_loop)]

mod error;
pub mod interleave;
pub mod layout;
pub mod lights;
pub mod measure;
pub mod pattern;
pub mod raster;
pub mod rng;
mod torus;
pub mod vec3;
pub mod volume;
pub mod watch;
pub mod wide;

pub use error::{Error, Result};
pub use interleave::{Filter, Interleaver};
pub use layout::{Grid, GridRenderer, Layout, Method, Tile};
pub use pattern::{BasisPattern, PatternKind, PatternSpec};
pub use watch::Watch;
