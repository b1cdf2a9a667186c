//! The CPU rasterizer's scenes (`gridweave::raster::Scene`) as GPU triangle scenes: the same
//! `screen_triangles` contract, background and depth rule (2-D drawings in painter's order,
//! 3-D meshes nearest-first).
use crate::triangles::{ScreenTriangle, TriangleScene};
use gridweave::raster::Scene;

impl TriangleScene for Scene {
    fn screen_triangles(&self, size: [usize; 2], time: f64, lens: [f64; 2]) -> Vec<ScreenTriangle> {
        Scene::screen_triangles(self, size, time, lens)
    }
    fn background(&self) -> [f32; 4] {
        self.background
    }
    fn depth_test(&self) -> bool {
        !self.is_flat()
    }
    fn is_static(&self) -> bool {
        !self.has_motion() && !self.has_lens()
    }
}

/// The GPU counterpart of `gridweave::raster::render` for the tiled methods: the same layout
/// (`Layout::for_method` with the scene's sample dimensions), every grid rasterized into a
/// texture-array layer and interleaved by the compute pass; scenes with an area light through
/// [`LitRenderer`](crate::LitRenderer) (soft shadows). The independent method has no regular
/// grids and is refused (render it on the CPU).
pub fn render_scene(
    ctx: &crate::GpuContext,
    scene: &Scene,
    o: &gridweave::raster::RenderOptions,
) -> gridweave::Result<Vec<f32>> {
    scene.validate()?;
    let dims = o
        .dims
        .unwrap_or_else(|| scene.sample_dims())
        .max(scene.sample_dims());
    let layout =
        gridweave::Layout::for_method(o.method, o.kind, o.spp, dims, o.tile, o.size, o.seed)?;
    if layout.is_per_pixel() {
        return Err(gridweave::Error::InvalidArgument(
            "the independent method has no regular grids to rasterize on the GPU; use backend='cpu'".into(),
        ));
    }
    if scene.area_light.is_some() {
        return crate::LitRenderer::new(ctx, scene, o.size)?.render_layout(&layout, o.filter);
    }
    crate::TriangleRenderer::new(ctx, scene, o.size)?.render_layout(&layout, o.filter)
}
