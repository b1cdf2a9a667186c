//! GPU against the CPU grid rasterizer (gridweave::raster::GridRaster) on the
//! built-in scenes, same layouts.
//!
//! Tolerance and why: both sides snap to 1/256 of a pixel and use a top-left fill rule, but
//! the CPU snaps screen coordinates while the GPU snaps low-resolution coordinates
//! (spacing/256 screen pixels) and interpolates depth in f32. So a sample may differ only
//! where it is ambiguous: within `spacing / 16 + 1/256` pixels of an edge of a screen
//! triangle (the Vulkan minimum of 4 sub-pixel bits, plus the CPU's snapping) or where two
//! covering triangles' depths are within 1e-4. Every differing sample must be ambiguous; and
//! since a differing sample moves its pixel by at most 1/count per channel (colours in
//! [0, 1]), the interleaved images' mean absolute difference is at most
//! spp · (differing samples) / (all samples).
mod common;
use common::ambiguous;
use gridweave::raster::{builtin, GridRaster, BUILTINS};
use gridweave::{Filter, GridRenderer, Layout, Method, PatternKind};
use gridweave_gpu::triangles::grid_time_lens;
use gridweave_gpu::{TriangleRenderer, TriangleScene};

#[test]
fn builtin_scenes_agree_with_the_cpu_rasterizer() {
    let Some(ctx) = common::ctx() else { return };
    let size = [96, 64];
    let spp = 4;
    for (name, _) in BUILTINS {
        let scene = builtin(name).unwrap();
        let layout = Layout::for_method(
            Method::Interleaved,
            PatternKind::BlueNoise,
            spp,
            scene.sample_dims(),
            3.0,
            size,
            5,
        )
        .unwrap();
        let cpu = GridRaster::new(&scene, size).unwrap();
        let gpu = TriangleRenderer::new(&ctx, &scene, size).unwrap();
        let (mut differ, mut total) = (0usize, 0usize);
        for g in layout.grids() {
            let mut a = vec![0.0f32; g.len() * 4];
            let mut b = vec![0.0f32; g.len() * 4];
            cpu.render_grid(g, &mut a).unwrap();
            gpu.render_grid(g, &mut b).unwrap();
            let (time, lens) = grid_time_lens(g);
            let tris = TriangleScene::screen_triangles(&scene, size, time, lens);
            let eps = g.spacing[0].max(g.spacing[1]) / 16.0 + 1.0 / 256.0;
            for s in 0..g.len() {
                total += 1;
                if a[s * 4..s * 4 + 4] != b[s * 4..s * 4 + 4] {
                    differ += 1;
                    let p = g.position(s % g.size[0], s / g.size[0]);
                    assert!(
                        ambiguous(&tris, p, eps),
                        "{name}: grid {} sample at {p:?} differs but is not near an edge",
                        g.index
                    );
                }
            }
        }
        let want = gridweave::interleave::render_grids(&layout, &cpu, Filter::Box).unwrap();
        let got = gpu.render_layout(&layout, Filter::Box).unwrap();
        let mad = want
            .iter()
            .zip(&got)
            .map(|(a, b)| (a - b).abs())
            .sum::<f32>()
            / want.len() as f32;
        let bound = spp as f32 * differ as f32 / total as f32;
        eprintln!("{name}: {differ} of {total} samples differ (all near edges), mean abs difference {mad:.2e} (bound {bound:.2e})");
        assert!(
            mad <= bound + 1e-7,
            "{name}: mean abs difference {mad} above {bound}"
        );
    }
}

#[test]
fn render_scene_matches_the_cpu_render() {
    let Some(ctx) = common::ctx() else { return };
    for (name, _) in BUILTINS {
        let scene = builtin(name).unwrap();
        if scene.area_light.is_some() {
            // lit scenes: tests/lit.rs
            continue;
        }
        let o = gridweave::raster::RenderOptions {
            size: [64, 48],
            spp: 4,
            tile: 2.0,
            ..Default::default()
        };
        let cpu = gridweave::raster::render(&scene, &o).unwrap();
        let gpu = gridweave_gpu::render_scene(&ctx, &scene, &o).unwrap();
        let mad = cpu
            .iter()
            .zip(&gpu)
            .map(|(a, b)| (a - b).abs())
            .sum::<f32>()
            / cpu.len() as f32;
        // the bound of the test above at ~1 % differing samples (measured there: ≤ 0.9 %)
        assert!(mad < 4.0 * 0.01, "{name}: mean abs difference {mad}");
    }
    let o = gridweave::raster::RenderOptions {
        method: gridweave::Method::Independent,
        ..Default::default()
    };
    let e = gridweave_gpu::render_scene(&ctx, &builtin("siemens-star").unwrap(), &o).unwrap_err();
    assert!(e.to_string().contains("independent"), "{e}");
}
