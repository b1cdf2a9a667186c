//! The rasterizer: scenes of triangles (2-D drawings and 3-D meshes, with motion and a
//! thin-lens camera), a coherent grid scan converter ([`GridRaster`], a
//! [`GridRenderer`](crate::GridRenderer)), a per-sample renderer with an acceleration
//! structure ([`SampleRaster`], a [`SampleRenderer`](crate::layout::SampleRenderer)) and the
//! exact box-filtered coverage reference ([`analytic_reference`]).
//!
//! Every renderer draws the same [`ScreenTriangle`]s ([`Scene::screen_triangles`]) with the
//! same fixed-point edge functions and the same top-left fill rule, so grid and sample
//! renders agree sample for sample.
mod band;
mod builtin;
mod file;
mod fixed;
mod grid;
mod obj;
mod ply;
mod reference;
mod render;
mod sample;
mod scene;
mod tile_rows;

pub use band::{render_bands, render_bands_filtered, render_bands_watched};
pub use builtin::{builtin, BUILTINS};
pub use fixed::{coverage_owner, SUBPIXEL};
pub use grid::GridRaster;
pub use obj::parse_obj;
pub use ply::parse_ply;
pub use reference::{
    analytic_reference, analytic_reference_watched, polygon_area, reference, reference_watched,
    REFERENCE_SPP,
};
pub use render::{render, render_watched, RenderOptions, MAX_RENDER_BYTES};
pub use sample::SampleRaster;
pub use scene::{
    concentric_disk, Camera, Light, Motion, Object, Scene, ScreenTriangle, View, GUARD,
    MAX_TRIANGLES,
};

// the lights build on the scan converter's fixed point and the one projection path
pub(crate) use fixed::{snap, Setup};
pub(crate) use grid::{cover_rows, row_span, Binned, Rows};
pub(crate) use scene::{clip_plane, cross, dot, norm, normalize, sub, Pose, Projector};

#[cfg(test)]
mod tests;
