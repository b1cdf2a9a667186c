//! Soft shadows on the GPU against the CPU grid renderer (`gridweave::lights::LitGridRaster`):
//! the same layouts, grid by grid and sample by sample, then the interleaved images.
//!
//! What differs and why: the GPU rasterizes the camera grids and the shadow maps with its own
//! rules (Vulkan's sub-pixel snapping and fill rule, f32 projection and depth) where the CPU
//! uses the project's fixed-point scan converter in f64, and it shades in f32. So a sample may
//! differ only
//! - at a camera edge: within `spacing / 16 + 1/256` pixels of a screen triangle's edge (the
//!   raster agreement test's rule), or
//! - at a shadow edge of either side's map: the GPU renders a hemicube (side
//!   `hemicube_res`), the CPU a frustum fitted to the receivers (with shadow rays where it does
//!   not reach). A silhouette texel covered by one rasterizer and not the other, a lookup
//!   falling into the neighbouring texel, or the two maps' different texels move a shadow
//!   boundary by less than a texel of the coarser map; so a sample may differ where the
//!   visibility of the CPU's fitted map or of the CPU's hemicube of the GPU's side and frame
//!   (the same projection as the GPU's, rasterized by the CPU's rules) is not constant within
//!   two of its texel footprints around the sample's surface point.
//!
//! Every other sample (the interior) must agree to f32 shading accuracy, 1e-4 relative (about
//! a thousand f32 roundings of headroom over the dozen operations of the shading). At the
//! image level, the pixels that hold no edge sample must agree to the same accuracy, so the
//! pixels that differ are at most the pixels holding an edge sample, and the mean absolute
//! difference is at most the samples' summed differences divided by the samples per pixel.
mod common;
use common::ambiguous;
use gridweave::lights::{
    shadow_texels, soft_shadows_scene, Bvh, LitGeometry, LitGridRaster, ShadowMap,
};
use gridweave::raster::Scene;
use gridweave::vec3::{cross, dot, normalize, sub};
use gridweave::{Filter, GridRenderer, Layout, Method, PatternKind};
use gridweave_gpu::LitRenderer;

const REL: f32 = 1e-4;

fn close(a: &[f32], b: &[f32], scale: f32) -> bool {
    a.iter()
        .zip(b)
        .all(|(x, y)| (x - y).abs() <= REL * x.abs().max(y.abs()) + 1e-6 * scale)
}

/// True when a map's visibility (a shadow ray where it gives no answer) changes within two of
/// its texel footprints of the surface point the camera ray through `pos` meets (on a shaded
/// triangle).
fn shadow_edge(
    geo: &LitGeometry,
    bvh: &Bvh,
    maps: &[ShadowMap],
    y: [f64; 3],
    pos: [f64; 2],
) -> bool {
    let c = &geo.camera;
    let d = c.direction(pos[0], pos[1]);
    let Some(hit) = bvh.nearest(c.eye, d, 0.0, f64::INFINITY) else {
        return false;
    };
    let t = &geo.triangles[hit.tri as usize];
    if !t.shaded {
        return false;
    }
    let p = [0, 1, 2].map(|k| c.eye[k] + hit.t * d[k]);
    let n = if dot(t.n, d) > 0.0 {
        t.n.map(|x| -x)
    } else {
        t.n
    };
    let to_light = sub(y, p);
    let r = dot(to_light, to_light).sqrt();
    let cos = (dot(n, to_light) / r).abs().max(0.2);
    let a = if n[0].abs() < 0.6 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let e1 = normalize(cross(n, a));
    let e2 = cross(n, e1);
    let ray = |q: [f64; 3]| !bvh.occluded(q, sub(y, q), 1e-6, 1.0 - 1e-6);
    maps.iter().any(|map| {
        let vis = |q: [f64; 3]| map.visible(q, n).unwrap_or_else(|| ray(q));
        // a texel spans at most r · texel_tan · 3 across the line of sight (a hemicube face's
        // corner; less for a fitted frustum, whose tangents stay within MAX_TAN)
        let rho = 2.0 * r * 3.0 * map.texel_tan() / cos;
        let v0 = vis(p);
        [0.5 * rho, rho].iter().any(|&radius| {
            (0..8).any(|k| {
                let (s, co) = (k as f64 * std::f64::consts::FRAC_PI_4).sin_cos();
                let q = [0, 1, 2].map(|i| p[i] + radius * (co * e1[i] + s * e2[i]));
                vis(q) != v0
            })
        })
    })
}

struct Stats {
    samples: usize,
    edge_samples: usize,
    differing_samples: usize,
}

fn agree(ctx: &gridweave_gpu::GpuContext, scene: &Scene, layout: &Layout, spp: usize) -> Stats {
    let size = layout.size();
    let cpu = LitGridRaster::new(scene, size).unwrap();
    let gpu = LitRenderer::new(ctx, scene, size).unwrap();
    let geo = LitGeometry::new(scene, size).unwrap();
    let bvh = Bvh::new(geo.triangles.clone());
    let [w, h] = size;
    let mut edge_pixel = vec![false; w * h];
    let mut sample_diff = 0.0f64;
    let mut st = Stats {
        samples: 0,
        edge_samples: 0,
        differing_samples: 0,
    };
    let mut scale = 0.0f32;
    let mut grids = Vec::new();
    for g in layout.grids() {
        let mut a = vec![0.0f32; g.len() * 4];
        let mut b = vec![0.0f32; g.len() * 4];
        cpu.render_grid(g, &mut a).unwrap();
        gpu.render_grid(g, &mut b).unwrap();
        scale = a.iter().fold(scale, |m, v| m.max(v.abs()));
        grids.push((g, a, b));
    }
    for (g, a, b) in &grids {
        let y = geo.light_point(&g.extra);
        let maps = [
            ShadowMap::new(
                &geo.triangles,
                y,
                geo.light.normal(),
                gpu.shadow_res(),
                geo.near,
            ),
            ShadowMap::fitted(
                &geo.triangles,
                y,
                geo.light.normal(),
                &geo.receivers,
                shadow_texels(g.len()),
                geo.near,
            ),
        ];
        let eps = g.spacing[0].max(g.spacing[1]) / 16.0 + 1.0 / 256.0;
        for s in 0..g.len() {
            let pos = g.position(s % g.size[0], s / g.size[0]);
            let (sa, sb) = (&a[s * 4..s * 4 + 4], &b[s * 4..s * 4 + 4]);
            let edge = ambiguous(&geo.screen, pos, eps) || shadow_edge(&geo, &bvh, &maps, y, pos);
            st.samples += 1;
            sample_diff += sa[..3]
                .iter()
                .zip(&sb[..3])
                .map(|(x, y)| (x - y).abs() as f64)
                .sum::<f64>();
            if edge {
                st.edge_samples += 1;
                edge_pixel[pos[1] as usize * w + pos[0] as usize] = true;
            }
            if !close(sa, sb, scale) {
                st.differing_samples += 1;
                assert!(
                    edge,
                    "grid {} sample at {pos:?}: CPU {sa:?}, GPU {sb:?} differ away from every edge",
                    g.index
                );
            }
        }
    }
    let want = gridweave::interleave::render_grids(layout, &cpu, Filter::Box).unwrap();
    let got = gpu.render_layout(layout, Filter::Box).unwrap();
    let (mut differ, mut edges, mut mad) = (0usize, 0usize, 0.0f64);
    for p in 0..w * h {
        let (pa, pb) = (&want[p * 4..p * 4 + 4], &got[p * 4..p * 4 + 4]);
        mad += pa[..3]
            .iter()
            .zip(&pb[..3])
            .map(|(x, y)| (x - y).abs() as f64)
            .sum::<f64>();
        edges += edge_pixel[p] as usize;
        if !close(pa, pb, scale) {
            differ += 1;
            assert!(
                edge_pixel[p],
                "pixel ({}, {}): CPU {pa:?}, GPU {pb:?} differ but holds no edge sample",
                p % w,
                p / w
            );
        }
    }
    let n = (3 * w * h) as f64;
    let bound = sample_diff / spp as f64 / n;
    eprintln!(
        "{} grids: {} of {} samples differ ({} near an edge); {differ} of {} pixels differ ({edges} hold an edge sample); \
         mean abs difference {:.2e} (bound {bound:.2e}, image max {scale:.2})",
        layout.grids().len(),
        st.differing_samples,
        st.samples,
        st.edge_samples,
        w * h,
        mad / n
    );
    assert!(differ <= edges);
    assert!(
        mad / n <= bound * (1.0 + 1e-4) + 1e-6 * scale as f64,
        "mean abs difference {} above {bound}",
        mad / n
    );
    st
}

fn layout(method: Method, spp: usize, tile: f64, size: [usize; 2], seed: u64) -> Layout {
    Layout::for_method(method, PatternKind::Sobol, spp, 4, tile, size, seed).unwrap()
}

#[test]
fn soft_shadows_agree_with_the_cpu_accumulation_buffer() {
    let Some(ctx) = common::ctx() else { return };
    let scene = soft_shadows_scene();
    let st = agree(
        &ctx,
        &scene,
        &layout(Method::Accumulation, 8, 1.0, [64, 48], 3),
        8,
    );
    // the edge rule explains the differences and leaves most samples to the tight check (a
    // test whose edge band covered everything would check nothing)
    assert!(st.edge_samples * 2 < st.samples);
}

#[test]
fn soft_shadows_agree_with_the_cpu_interleaved() {
    let Some(ctx) = common::ctx() else { return };
    let scene = soft_shadows_scene();
    let st = agree(
        &ctx,
        &scene,
        &layout(Method::Interleaved, 4, 2.0, [64, 48], 5),
        4,
    );
    assert!(st.edge_samples * 2 < st.samples);
}

#[test]
fn render_scene_renders_lit_scenes_and_refuses_independent() {
    let Some(ctx) = common::ctx() else { return };
    let scene = soft_shadows_scene();
    let o = gridweave::raster::RenderOptions {
        method: Method::Interleaved,
        kind: PatternKind::Sobol,
        size: [48, 32],
        spp: 4,
        tile: 2.0,
        seed: 1,
        ..Default::default()
    };
    // the scene's layout (4-D: the light sample in dimensions 2 and 3) through the renderer
    // the agreement tests above check
    let lay = layout(o.method, o.spp, o.tile, o.size, o.seed);
    let direct = LitRenderer::new(&ctx, &scene, o.size)
        .unwrap()
        .render_layout(&lay, Filter::Box)
        .unwrap();
    let gpu = gridweave_gpu::render_scene(&ctx, &scene, &o).unwrap();
    assert!(
        gpu == direct,
        "render_scene differs from LitRenderer on the same layout"
    );
    assert!(gpu.chunks_exact(4).any(|p| p[0] > 0.0) && gpu.chunks_exact(4).any(|p| p[0] == 0.0));
    let o = gridweave::raster::RenderOptions {
        method: Method::Independent,
        ..o
    };
    let e = gridweave_gpu::render_scene(&ctx, &scene, &o).unwrap_err();
    assert!(e.to_string().contains("independent"), "{e}");
}
