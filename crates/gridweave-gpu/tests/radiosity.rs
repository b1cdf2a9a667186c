//! Instant radiosity on the GPU against the CPU (`gridweave::lights::radiosity`): the same
//! plan (VPLs, subsets, clamp, camera surface points), so the images differ only where a
//! VPL's visibility does.
//!
//! Why they may differ and by how much: the GPU rasterizes each VPL's hemicube shadow map by
//! its own rules and in f32, and sums in f32 where the CPU sums in f64. A VPL's visibility
//! may then differ only at a shadow edge: where the CPU map's visibility changes within two
//! texel footprints of the pixel's surface point. So each pixel's irradiance may differ by at
//! most its *edge mass* (the summed unoccluded contributions of its VPLs at such edges) plus
//! the f32 rounding of the sum, 1e-4 relative (a sum of up to a few hundred terms of a dozen
//! operations each). With the discontinuity filter, a pixel becomes a mean over its window,
//! so its bound is the largest bound within the window. The maps are 128 texels a side (the
//! default at these small sizes is 32): the edge band, and so the bound, shrinks with the texel.
mod common;
use gridweave::lights::{
    cornell_scene, radiosity, RadiosityMethod, RadiosityOptions, RadiosityPlan, ShadowMap, Vpl,
};
use gridweave::vec3::{cross, dot, normalize, sub};
use std::f64::consts::PI;

/// True when `map`'s visibility changes within two texel footprints of `p` (normal `n`)
/// in its tangent plane.
fn shadow_edge(map: &ShadowMap, v: &Vpl, p: [f64; 3], n: [f64; 3]) -> bool {
    let to = sub(v.position, p);
    let r = dot(to, to).sqrt();
    let cos = (dot(n, to) / r).abs().max(0.2);
    let rho = 2.0 * r * 6.0 / map.res() as f64 / cos;
    let a = if n[0].abs() < 0.6 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let e1 = normalize(cross(n, a));
    let e2 = cross(n, e1);
    let v0 = map.visible(p, n) != Some(false);
    [0.5 * rho, rho].iter().any(|&radius| {
        (0..8).any(|k| {
            let (s, c) = (k as f64 * std::f64::consts::FRAC_PI_4).sin_cos();
            let q = [0, 1, 2].map(|i| p[i] + radius * (c * e1[i] + s * e2[i]));
            (map.visible(q, n) != Some(false)) != v0
        })
    })
}

/// The CPU's irradiance sum of the plan and each pixel's bound on the GPU's difference.
fn cpu_sum_and_bound(plan: &RadiosityPlan, w: usize) -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
    let maps: Vec<ShadowMap> = plan
        .vpls
        .iter()
        .map(|v| {
            ShadowMap::new(
                &plan.triangles,
                v.position,
                v.normal,
                plan.shadow_res,
                plan.near,
            )
        })
        .collect();
    let mut sums = Vec::new();
    let mut bounds = Vec::new();
    for (k, p) in plan.points.iter().enumerate() {
        let (mut e, mut edge) = ([0.0f64; 3], [0.0f64; 3]);
        if let Some(sp) = p {
            let s = plan.subset_of(k % w, k / w);
            for vi in plan.subsets[s].clone() {
                let v = &plan.vpls[vi];
                let d = sub(sp.p, v.position);
                let r2 = dot(d, d);
                let r = r2.sqrt();
                let cv = dot(v.normal, d) / r;
                let cx = -dot(sp.n, d) / r;
                if !(cv > 0.0 && cx > 0.0) {
                    continue;
                }
                let g = cv * cx / r2.max(plan.floor2) / PI * plan.scale(s);
                let at_edge = shadow_edge(&maps[vi], v, sp.p, sp.n);
                let lit = maps[vi].visible(sp.p, sp.n) != Some(false);
                for c in 0..3 {
                    if lit {
                        e[c] += v.flux[c] * g;
                    }
                    if at_edge {
                        edge[c] += v.flux[c] * g;
                    }
                }
            }
        }
        bounds.push([0, 1, 2].map(|c| edge[c] + 1e-4 * e[c] + 1e-7));
        sums.push(e);
    }
    (sums, bounds)
}

#[test]
fn radiosity_irradiance_agrees_with_the_cpu() {
    let Some(ctx) = common::ctx() else { return };
    let scene = cornell_scene();
    let size = [48, 40];
    let (mut edge_pixels, mut pixels, mut differ) = (0usize, 0usize, 0usize);
    let (mut bsum, mut esum, mut dsum) = (0.0f64, 0.0f64, 0.0f64);
    for method in RadiosityMethod::ALL {
        let o = RadiosityOptions {
            vpls: 64,
            tile: 4,
            method,
            filter: false,
            size,
            seed: 2,
            shadow_res: Some(128),
            ..Default::default()
        };
        let plan = RadiosityPlan::new(&scene, &o).unwrap();
        let gpu = gridweave_gpu::radiosity::irradiance(&ctx, &plan, size).unwrap();
        let (cpu, bound) = cpu_sum_and_bound(&plan, size[0]);
        for k in 0..gpu.len() {
            pixels += 1;
            let tight = (0..3).all(|c| bound[k][c] <= 1e-4 * cpu[k][c] + 1e-7);
            edge_pixels += usize::from(!tight);
            let mut d = false;
            for c in 0..3 {
                let diff = (gpu[k][c] as f64 - cpu[k][c]).abs();
                d |= diff > 1e-4 * cpu[k][c] + 1e-7;
                assert!(
                    diff <= bound[k][c],
                    "{method:?}: pixel ({}, {}) channel {c}: GPU {} CPU {} differ by more than {}",
                    k % size[0],
                    k / size[0],
                    gpu[k][c],
                    cpu[k][c],
                    bound[k][c]
                );
            }
            differ += usize::from(d);
            bsum += bound[k].iter().sum::<f64>();
            esum += cpu[k].iter().sum::<f64>();
            dsum += (0..3)
                .map(|c| (gpu[k][c] as f64 - cpu[k][c]).abs())
                .sum::<f64>();
        }
        // the whole render: the same plan finished by the core
        let want = radiosity(&scene, &o).unwrap();
        let got = gridweave_gpu::radiosity::radiosity(&ctx, &scene, &o).unwrap();
        let finished = plan.finish(gpu.clone()).unwrap();
        assert!(
            got == finished,
            "{method:?}: radiosity() is not the plan finished over the GPU sum"
        );
        for (k, (a, b)) in want.chunks_exact(4).zip(got.chunks_exact(4)).enumerate() {
            for c in 0..3 {
                // ρ/π ≤ 1/π times the irradiance bound
                assert!(
                    ((a[c] - b[c]).abs() as f64) <= bound[k][c] / PI * 1.0001 + 1e-6,
                    "{method:?}: image pixel {k} channel {c}: {} vs {}",
                    a[c],
                    b[c]
                );
            }
        }
    }
    eprintln!(
        "{differ} of {pixels} pixels differ beyond f32 rounding; {edge_pixels} are at a VPL's shadow edge; \
         mean difference {:.2e}, mean bound {:.2e}, mean irradiance {:.2e}",
        dsum / pixels as f64, bsum / pixels as f64, esum / pixels as f64
    );
    assert!(differ <= edge_pixels);
}

#[test]
fn filtered_radiosity_agrees_with_the_cpu() {
    let Some(ctx) = common::ctx() else { return };
    let scene = cornell_scene();
    let size = [40, 32];
    let o = RadiosityOptions {
        vpls: 64,
        tile: 4,
        size,
        seed: 1,
        shadow_res: Some(128),
        ..Default::default()
    };
    assert!(o.filter && o.method == RadiosityMethod::Interleaved);
    let plan = RadiosityPlan::new(&scene, &o).unwrap();
    let (_, bound) = cpu_sum_and_bound(&plan, size[0]);
    let want = radiosity(&scene, &o).unwrap();
    let got = gridweave_gpu::radiosity::radiosity(&ctx, &scene, &o).unwrap();
    let [w, h] = size;
    let m = o.tile as isize;
    for j in 0..h {
        for i in 0..w {
            let k = j * w + i;
            // a filtered pixel is a mean over its m × m window: bounded by the window's
            // largest bound (a window of 2m + 1 covers it wherever the border moves it)
            let mut b = [0.0f64; 3];
            for dj in -m..=m {
                for di in -m..=m {
                    let (x, y) = (i as isize + di, j as isize + dj);
                    if x >= 0 && y >= 0 && (x as usize) < w && (y as usize) < h {
                        let q = y as usize * w + x as usize;
                        for c in 0..3 {
                            b[c] = b[c].max(bound[q][c]);
                        }
                    }
                }
            }
            for c in 0..3 {
                let d = (want[k * 4 + c] - got[k * 4 + c]).abs() as f64;
                assert!(
                    d <= b[c] / PI * 1.0001 + 1e-6,
                    "pixel ({i}, {j}) channel {c}: {d} above {}",
                    b[c] / PI
                );
            }
        }
    }
}

#[test]
fn radiosity_refuses_what_the_cpu_refuses() {
    let Some(ctx) = common::ctx() else { return };
    let scene = cornell_scene();
    let bad = RadiosityOptions {
        vpls: 8,
        tile: 4,
        size: [16, 16],
        ..Default::default()
    };
    let e = gridweave_gpu::radiosity::radiosity(&ctx, &scene, &bad).unwrap_err();
    assert_eq!(
        e.to_string(),
        radiosity(&scene, &bad).unwrap_err().to_string()
    );
    let unlit = gridweave::raster::builtin("cubes").unwrap();
    assert!(
        gridweave_gpu::radiosity::radiosity(&ctx, &unlit, &RadiosityOptions::default()).is_err()
    );
}
