//! Shared test helpers: the GPU context, or a skip with the reason.
#![allow(dead_code)]
use gridweave_gpu::{GpuContext, ScreenTriangle};

/// The GPU, or `None` after printing why the test is skipped (no Vulkan adapter: install
/// Mesa's lavapipe, Debian package mesa-vulkan-drivers). With GRIDWEAVE_REQUIRE_GPU=1 a
/// missing adapter fails instead, so CI cannot skip silently.
pub fn ctx() -> Option<GpuContext> {
    match GpuContext::new() {
        Ok(c) => Some(c),
        Err(e) => {
            if std::env::var("GRIDWEAVE_REQUIRE_GPU").is_ok_and(|v| v == "1") {
                panic!("GRIDWEAVE_REQUIRE_GPU=1 but {e}");
            }
            eprintln!("SKIPPED: {e}");
            None
        }
    }
}

/// Counter-based pseudo-random f32 in [-1, 1) times a power of two in [2^-6, 2^6]: images
/// with varied exponents, so the sums and the divisions round in many different ways.
pub fn value(seed: u64, k: u64) -> f32 {
    let h = gridweave::rng::hash4(seed, 0x6e7, k, 0);
    let u = gridweave::rng::to_unit(h) as f32 * 2.0 - 1.0;
    let e = (h >> 58) as i32 % 13 - 6;
    u * 2f32.powi(e)
}

/// Distance from `p` to the segment a–b.
pub fn edge_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let l2 = dx * dx + dy * dy;
    let t = if l2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ((p[0] - a[0] - t * dx).powi(2) + (p[1] - a[1] - t * dy).powi(2)).sqrt()
}

/// True when a sample at `p` lies within `eps` pixels of an edge of a screen triangle, or where
/// two covering triangles' depths are within 1e-4: where two rasterizers' rules may differ.
pub fn ambiguous(tris: &[ScreenTriangle], p: [f64; 2], eps: f64) -> bool {
    let mut depths = Vec::new();
    for t in tris {
        let v = t.p.map(|q| [q[0] as f64, q[1] as f64, q[2] as f64]);
        if (0..3).any(|e| {
            edge_distance(
                p,
                [v[e][0], v[e][1]],
                [v[(e + 1) % 3][0], v[(e + 1) % 3][1]],
            ) < eps
        }) {
            return true;
        }
        let cross = |a: [f64; 3], b: [f64; 3]| {
            (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])
        };
        let e = [cross(v[1], v[2]), cross(v[2], v[0]), cross(v[0], v[1])];
        let area = e[0] + e[1] + e[2];
        if area != 0.0 && e.iter().all(|x| x * area.signum() > 0.0) {
            depths.push((e[0] * v[0][2] + e[1] * v[1][2] + e[2] * v[2][2]) / area);
        }
    }
    depths.sort_by(f64::total_cmp);
    depths.windows(2).any(|w| w[1] - w[0] < 1e-4)
}
