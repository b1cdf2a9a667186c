//! Rendering a scene with one of the three methods at equal samples per pixel.
use super::band::render_bands_filtered;
use super::sample::SampleRaster;
use super::scene::Scene;

use crate::error::{invalid, Result};
use crate::interleave::{render_samples_watched, Filter};
use crate::layout::{Layout, Method};
use crate::pattern::PatternKind;
use crate::watch::Watch;
use crate::wide::SimdPath;

/// How to render.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderOptions {
    /// accumulation, interleaved or independent.
    pub method: Method,
    /// Basis pattern generator.
    pub kind: PatternKind,
    /// Samples per pixel (≥ 1).
    pub spp: usize,
    /// Interleaved tile side in pixels (real, > 0).
    pub tile: f64,
    /// Image size (W, H).
    pub size: [usize; 2],
    /// Seed of the pattern.
    pub seed: u64,
    /// Pixel filter (the independent method supports the box only).
    pub filter: Filter,
    /// Pattern dimensions; `None`: the scene's ([`Scene::sample_dims`]).
    pub dims: Option<usize>,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            method: Method::Interleaved,
            kind: PatternKind::BlueNoise,
            spp: 4,
            tile: 2.0,
            size: [512, 512],
            seed: 0,
            filter: Filter::Box,
            dims: None,
        }
    }
}

/// Largest working memory a render may need (the image and its sums of weights), in
/// bytes: 4 GiB.
pub const MAX_RENDER_BYTES: u64 = 4 << 30;

/// Renders `scene`: accumulation and interleaved by the fused band renderer (the grid scan
/// converter and the interleaver's sums, with no grid image), independent sample by sample. Returns H × W × 4 linear RGBA.
pub fn render(scene: &Scene, o: &RenderOptions) -> Result<Vec<f32>> {
    render_watched(scene, o, Watch::none())
}

/// As [`render`], reporting progress on `watch` and stopping early once it is cancelled.
pub fn render_watched(scene: &Scene, o: &RenderOptions, watch: &Watch) -> Result<Vec<f32>> {
    let dims = o
        .dims
        .unwrap_or_else(|| scene.sample_dims())
        .max(scene.sample_dims());
    let layout =
        Layout::for_method_watched(o.method, o.kind, o.spp, dims, o.tile, o.size, o.seed, watch)?;
    let px = (o.size[0] * o.size[1]) as u64;
    // every filter renders grids straight into bands of the image (no grid images): the
    // image and, for the weighted filters, its sums of weights
    let need = px * 20;
    if need > MAX_RENDER_BYTES {
        return Err(crate::Error::TooLarge(format!(
            "this render would need about {:.1} GiB of memory, more than the limit of {} GiB; \
             use a smaller image, fewer samples per pixel or a larger tile",
            need as f64 / (1u64 << 30) as f64,
            MAX_RENDER_BYTES >> 30
        )));
    }
    if scene.area_light.is_some() {
        return crate::lights::render_lit(scene, o, &layout, watch);
    }
    if layout.is_per_pixel() {
        if o.filter != Filter::Box {
            return Err(invalid(
                "the independent method supports only the box filter",
            ));
        }
        let r = SampleRaster::new(scene, o.size)?;
        render_samples_watched(&layout, &r, watch)
    } else {
        render_bands_filtered(scene, &layout, o.filter, SimdPath::current(), watch)
    }
}
