//! The CPU rasterizer's scenes (`gridweave::raster::Scene`, issue 3) as GPU triangle scenes:
//! the same `screen_triangles` contract, background and depth rule (2-D drawings in
//! painter's order, 3-D meshes nearest-first). Enabled by the `raster` feature once the
//! rasterizer is in the core.
use crate::triangles::{ScreenTriangle, TriangleScene};
use gridweave::raster::Scene;

impl TriangleScene for Scene {
    fn screen_triangles(&self, size: [usize; 2], time: f64, lens: [f64; 2]) -> Vec<ScreenTriangle> {
        Scene::screen_triangles(self, size, time, lens)
            .into_iter()
            .map(|t| ScreenTriangle {
                p: t.p,
                color: t.color,
            })
            .collect()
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
