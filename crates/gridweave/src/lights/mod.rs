//! Lights: soft shadows from an [`AreaLight`] with one [`ShadowMap`] per light sample, and
//! instant radiosity with virtual point lights ([`Vpl`]) split over the pixel classes of an
//! interleaved tile, cleaned up by the [`DiscontinuityFilter`].
//!
//! Lit scenes are static 3-D scenes seen through a pinhole camera; their shaded objects are
//! Lambertian with their colour as albedo. A render's basis pattern is 4-D: (x, y) and the
//! light sample (s, t) on the parallelogram. Grids use shadow maps rasterized with the
//! project's scan converter (a frustum fitted to the visible receivers per light sample, a
//! hemicube per VPL), sized by the samples they shade; single samples (the independent
//! method, the references, the light paths) cast rays through a bounding volume hierarchy.
mod area;
mod backends;
mod bvh;
pub(crate) mod camera;
mod direct;
mod discontinuity;
mod geometry;
mod radiosity;
pub(crate) mod scan;
mod scenes;
pub(crate) mod shadow_map;
mod vpl;

pub use area::{polygon_irradiance, AreaLight, MAX_RADIANCE};
pub use backends::{LitGeometry, PinholeRays, RadiosityPlan};
pub use bvh::{Bvh, Hit};
pub use camera::SurfacePoint;
pub use direct::{
    lit_reference, render_lit, shadow_texels, LitGridRaster, LitSampleRaster, TEXELS_PER_SAMPLE,
};
pub use discontinuity::DiscontinuityFilter;
pub use geometry::{world_triangles, WorldTriangle};
pub use radiosity::{
    radiosity, radiosity_watched, vpl_shadow_res, RadiosityMethod, RadiosityOptions, DEFAULT_CLAMP,
    MAX_TILE,
};
pub use scenes::{cornell as cornell_scene, soft_shadows as soft_shadows_scene};
pub use shadow_map::{tangents, MapFace, ShadowMap, BIAS_TEXELS, MAX_SLOPE, MAX_TAN};
pub use vpl::{generate as generate_vpls, Vpl, MAX_VPLS};

#[cfg(test)]
mod tests;
