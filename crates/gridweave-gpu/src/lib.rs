//! gridweave-gpu: the GPU backend of gridweave through wgpu (WGSL shaders), the way the paper
//! (Keller & Heidrich 2001, §3.1 and §3.3) puts interleaved sampling on graphics hardware:
//! every regular grid is rendered as one low-resolution image into a layer of a texture
//! array, and a compute pass interleaves the layers into the full-resolution image with the
//! CPU [`Interleaver`](gridweave::Interleaver)'s filter.
//!
//! - [`GpuContext`]: adapter, device and queue ([`adapters`] lists what is found;
//!   [`BACKENDS_ENV`] restricts the backends searched).
//! - [`GpuInterleaver`] / [`interleave`]: the compute interleaving pass; with the box filter
//!   it equals the CPU interleaver bit for bit.
//! - [`TriangleRenderer`]: triangle scenes, one grid per texture-array layer, as a
//!   [`GridRenderer`](gridweave::GridRenderer) and as a whole-layout render on the GPU.
//! - [`lit`]: soft shadows of scenes with an area light: one hemicube shadow map per light
//!   sample as layers of a depth texture array, each grid shaded with its own sample's maps.
//! - [`radiosity`]: instant radiosity, one hemicube shadow map per virtual point light and a
//!   compute pass summing each pixel class's VPL subset; the core filters and composes.
//! - [`volume`]: 3-D textures, view-aligned slices blended back to front with per-class
//!   interleaved plane offsets, and a compute-shader ray marcher.
//!
//! Tests run on Mesa's lavapipe (software Vulkan); they skip, saying why, where no adapter
//! exists.
#![warn(missing_docs)]

mod context;
mod interleave;
pub mod lit;
pub mod radiosity;
mod raster_scene;
mod shadow;
pub use raster_scene::render_scene;
mod volume_scene;
pub use volume_scene::render_volume;
pub mod triangles;
pub mod volume;
#[cfg(test)]
mod wgsl_layouts;

pub use context::{
    adapters, parse_backends, requested_backends, AdapterSummary, GpuContext, BACKENDS_ENV,
};
pub use interleave::{interleave, GpuInterleaver, GridLayers};
pub use lit::LitRenderer;
pub use triangles::{ScreenTriangle, TriangleRenderer, TriangleScene};
/// The wgpu version this crate is built against, re-exported for [`GpuContext::with_backends`].
pub use wgpu;
