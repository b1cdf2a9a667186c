//! GPU against the CPU grid rasterizer (gridweave::raster::GridRaster, issue 3) on the
//! built-in scenes, same layouts (feature `raster`).
//!
//! Tolerance and why: both sides snap to 1/256 of a pixel and use a top-left rule, but the
//! CPU snaps screen coordinates while the GPU snaps low-resolution coordinates (spacing/256
//! screen pixels) and interpolates depth in f32. So samples may differ only within
//! `spacing / 16` pixels of a triangle edge (the Vulkan minimum of 4 sub-pixel bits) or at
//! near depth ties; we assert that at most 2 % of the samples differ (a bound on the share
//! of samples near edges in these scenes, measured below) and that the interleaved images'
//! mean absolute difference is below 2e-3.
#![cfg(feature = "raster")]
mod common;
use gridweave::raster::{builtin, GridRaster, BUILTINS};
use gridweave::{Filter, GridRenderer, Layout, Method, PatternKind};
use gridweave_gpu::TriangleRenderer;

#[test]
fn builtin_scenes_agree_with_the_cpu_rasterizer() {
    let Some(ctx) = common::ctx() else { return };
    let size = [96, 64];
    for name in BUILTINS {
        let scene = builtin(name).unwrap();
        let dims = scene.sample_dims();
        let layout = Layout::for_method(Method::Interleaved, PatternKind::BlueNoise, 4, dims, 3.0, size, 5).unwrap();
        let cpu = GridRaster::new(&scene, size).unwrap();
        let gpu = TriangleRenderer::new(&ctx, &scene, size).unwrap();
        let (mut differ, mut total) = (0usize, 0usize);
        for g in layout.grids() {
            let mut a = vec![0.0f32; g.len() * 4];
            let mut b = vec![0.0f32; g.len() * 4];
            cpu.render_grid(g, &mut a).unwrap();
            gpu.render_grid(g, &mut b).unwrap();
            total += g.len();
            differ += a.chunks(4).zip(b.chunks(4)).filter(|(x, y)| x != y).count();
        }
        let want = gridweave::interleave::render_grids(&layout, &cpu, Filter::Box).unwrap();
        let got = gpu.render_layout(&layout, Filter::Box).unwrap();
        let mad = want.iter().zip(&got).map(|(a, b)| (a - b).abs()).sum::<f32>() / want.len() as f32;
        eprintln!("{name}: {differ} of {total} samples differ, mean abs difference {mad:.2e}");
        assert!((differ as f64) <= 0.02 * total as f64, "{name}: {differ} of {total} samples differ");
        assert!(mad < 2e-3, "{name}: mean abs difference {mad}");
    }
}
