//! GPU triangle grids against an exact CPU point-sampling reference on the same layout.
//!
//! Tolerance and why: the GPU rasterizer snaps vertices to its sub-pixel grid (Vulkan
//! guarantees at least 4 sub-pixel bits, lavapipe has 8) in low-resolution pixel units and
//! applies its own fill rule, and it interpolates depth in f32; the reference tests each
//! sample exactly in f64. So the two may disagree only at *ambiguous* samples: within
//! `spacing / 16` pixels of a triangle edge (the snapping bound at 4 sub-pixel bits, in
//! screen pixels) or where the two nearest covering triangles' depths are within 1e-4.
//! Everywhere else they must agree exactly, and the interleaved image must be bit-identical at
//! every pixel none of whose samples is ambiguous.
mod common;
use gridweave::{Filter, Grid, Interleaver, Layout, Method, PatternKind};
use gridweave_gpu::triangles::grid_time_lens;
use gridweave_gpu::{ScreenTriangle, TriangleRenderer, TriangleScene};

/// A small test scene: overlapping triangles, a sliver, a triangle partly off screen; they
/// move with time and the lens so each grid's extra dimensions matter.
struct TestScene {
    depth: bool,
}

impl TriangleScene for TestScene {
    fn screen_triangles(&self, size: [usize; 2], time: f64, lens: [f64; 2]) -> Vec<ScreenTriangle> {
        let (w, h) = (size[0] as f32, size[1] as f32);
        let dx = (6.0 * time + 2.0 * (lens[0] - 0.5)) as f32;
        let dy = (2.0 * (lens[1] - 0.5)) as f32;
        let t = |p: [[f32; 3]; 3], color: [f32; 4]| ScreenTriangle {
            p: p.map(|v| [v[0] * w + dx, v[1] * h + dy, v[2]]),
            color,
        };
        vec![
            t(
                [[0.1, 0.1, 0.6], [0.8, 0.2, 0.2], [0.3, 0.9, 0.4]],
                [0.9, 0.2, 0.1, 1.0],
            ),
            t(
                [[0.5, 0.05, 0.3], [0.95, 0.7, 0.5], [0.2, 0.6, 0.35]],
                [0.1, 0.7, 0.3, 1.0],
            ),
            t(
                [[0.05, 0.5, 0.1], [0.98, 0.52, 0.1], [0.5, 0.53, 0.1]],
                [0.2, 0.3, 0.9, 1.0],
            ),
            t(
                [[-0.2, 0.7, 0.05], [0.4, 1.3, 0.05], [0.2, 0.8, 0.05]],
                [1.0, 1.0, 0.2, 0.5],
            ),
        ]
    }
    fn background(&self) -> [f32; 4] {
        [0.05, 0.05, 0.08, 1.0]
    }
    fn depth_test(&self) -> bool {
        self.depth
    }
}

fn edge_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let l2 = dx * dx + dy * dy;
    let t = if l2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ((p[0] - a[0] - t * dx).powi(2) + (p[1] - a[1] - t * dy).powi(2)).sqrt()
}

/// Exact point sample: (colour, ambiguous).
fn sample(
    tris: &[ScreenTriangle],
    depth: bool,
    bg: [f32; 4],
    p: [f64; 2],
    eps: f64,
) -> ([f32; 4], bool) {
    let mut ambiguous = false;
    let mut hits: Vec<(usize, f64)> = Vec::new();
    for (k, t) in tris.iter().enumerate() {
        let v: Vec<[f64; 3]> =
            t.p.iter()
                .map(|q| [q[0] as f64, q[1] as f64, q[2] as f64])
                .collect();
        for e in 0..3 {
            let (a, b) = (v[e], v[(e + 1) % 3]);
            if edge_distance(p, [a[0], a[1]], [b[0], b[1]]) < eps {
                ambiguous = true;
            }
        }
        let cross = |a: [f64; 3], b: [f64; 3]| {
            (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])
        };
        let (e0, e1, e2) = (cross(v[1], v[2]), cross(v[2], v[0]), cross(v[0], v[1]));
        let area = e0 + e1 + e2;
        if area != 0.0 && [e0, e1, e2].iter().all(|e| e * area.signum() > 0.0) {
            let z = (e0 * v[0][2] + e1 * v[1][2] + e2 * v[2][2]) / area;
            hits.push((k, z));
        }
    }
    let win = if depth {
        let mut best: Option<(usize, f64)> = None;
        for &(k, z) in &hits {
            if best.is_none_or(|(_, bz)| z < bz) {
                best = Some((k, z));
            }
        }
        if let Some((bk, bz)) = best {
            if hits.iter().any(|&(k, z)| k != bk && (z - bz).abs() < 1e-4) {
                ambiguous = true;
            }
        }
        best.map(|b| b.0)
    } else {
        hits.last().map(|h| h.0)
    };
    (win.map_or(bg, |k| tris[k].color), ambiguous)
}

fn reference(scene: &TestScene, size: [usize; 2], g: &Grid) -> (Vec<f32>, Vec<bool>) {
    let (time, lens) = grid_time_lens(g);
    let tris = scene.screen_triangles(size, time, lens);
    let eps = g.spacing[0].max(g.spacing[1]) / 16.0;
    let mut img = Vec::with_capacity(g.len() * 4);
    let mut amb = Vec::with_capacity(g.len());
    for b in 0..g.size[1] {
        for a in 0..g.size[0] {
            let (c, am) = sample(
                &tris,
                scene.depth,
                scene.background(),
                g.position(a, b),
                eps,
            );
            img.extend_from_slice(&c);
            amb.push(am);
        }
    }
    (img, amb)
}

fn check(depth: bool, method: Method, spp: usize, dims: usize, size: [usize; 2]) {
    let Some(ctx) = common::ctx() else { return };
    let scene = TestScene { depth };
    let layout =
        Layout::for_method(method, PatternKind::BlueNoise, spp, dims, 3.0, size, 11).unwrap();
    let r = TriangleRenderer::new(&ctx, &scene, size).unwrap();
    let (mut total, mut amb_n, mut differ) = (0usize, 0usize, 0usize);
    let mut refs = Vec::new();
    let mut amb_pixel = vec![false; size[0] * size[1]];
    for g in layout.grids() {
        let (img, amb) = reference(&scene, size, g);
        let mut out = vec![0.0f32; g.len() * 4];
        gridweave::GridRenderer::render_grid(&r, g, &mut out).unwrap();
        for s in 0..g.len() {
            total += 1;
            amb_n += usize::from(amb[s]);
            if out[s * 4..s * 4 + 4] != img[s * 4..s * 4 + 4] {
                differ += 1;
                let p = g.position(s % g.size[0], s / g.size[0]);
                assert!(
                    amb[s],
                    "grid {} sample {s} at {p:?}: GPU {:?} CPU {:?}",
                    g.index,
                    &out[s * 4..s * 4 + 4],
                    &img[s * 4..s * 4 + 4]
                );
            }
            if amb[s] {
                let p = g.position(s % g.size[0], s / g.size[0]);
                amb_pixel[p[1] as usize * size[0] + p[0] as usize] = true;
            }
        }
        refs.push(img);
    }
    // the property must not hold vacuously: few samples are ambiguous
    assert!(
        (amb_n as f64) < 0.1 * total as f64,
        "{amb_n} of {total} samples ambiguous"
    );
    eprintln!("{method} depth={depth}: {differ} of {total} samples differ, {amb_n} ambiguous");
    // the whole layout on the GPU (layers + compute interleave) against the CPU interleaver
    let gpu = r.render_layout(&layout, Filter::Box).unwrap();
    let mut il = Interleaver::new(size, Filter::Box).unwrap();
    let pairs: Vec<(&Grid, &[f32])> = layout
        .grids()
        .iter()
        .zip(&refs)
        .map(|(g, i)| (g, i.as_slice()))
        .collect();
    il.add_grids(&pairs).unwrap();
    let cpu = il.finish();
    for (p, amb) in amb_pixel.iter().enumerate() {
        if !amb {
            for c in 0..4 {
                assert_eq!(
                    gpu[p * 4 + c].to_bits(),
                    cpu[p * 4 + c].to_bits(),
                    "pixel {p} channel {c}"
                );
            }
        }
    }
}

#[test]
fn depth_tested_scene_matches_the_reference_interleaved() {
    check(true, Method::Interleaved, 4, 5, [64, 48]);
}

#[test]
fn painters_order_scene_matches_the_reference_accumulation() {
    check(false, Method::Accumulation, 4, 3, [40, 30]);
}

#[test]
fn independent_layouts_are_refused() {
    let Some(ctx) = common::ctx() else { return };
    let scene = TestScene { depth: true };
    let layout = Layout::for_method(
        Method::Independent,
        PatternKind::Random,
        2,
        2,
        1.0,
        [8, 8],
        1,
    )
    .unwrap();
    let r = TriangleRenderer::new(&ctx, &scene, [8, 8]).unwrap();
    let e = r.render_layout(&layout, Filter::Box).unwrap_err();
    assert!(e.to_string().contains("independent"), "{e}");
}
