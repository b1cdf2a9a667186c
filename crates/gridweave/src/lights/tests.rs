use super::*;
use crate::interleave::Filter;
use crate::layout::Method;
use crate::pattern::PatternKind;
use crate::raster::{
    builtin, dot, norm, sub, Camera, Light, Motion, Object, RenderOptions, Scene, View,
};
use crate::rng::Stream;

fn light() -> AreaLight {
    AreaLight {
        corner: [-0.5, 2.0, -0.25],
        u: [1.0, 0.0, 0.0],
        v: [0.0, 0.0, 0.5],
        radiance: [3.0, 2.0, 1.0],
    }
}

fn quad_object(q: [[f64; 3]; 4], color: [f32; 4]) -> Object {
    Object {
        vertices: q.to_vec(),
        triangles: vec![[0, 1, 2], [0, 2, 3]],
        colors: vec![color; 2],
        shaded: true,
        motion: Motion::default(),
    }
}

/// A large plane y = 0 under the light, seen from above.
fn plane_scene() -> Scene {
    let plane = quad_object(
        [
            [-3.0, 0.0, -3.0],
            [-3.0, 0.0, 3.0],
            [3.0, 0.0, 3.0],
            [3.0, 0.0, -3.0],
        ],
        [1.0, 1.0, 1.0, 1.0],
    );
    Scene {
        name: "plane".into(),
        view: View::Camera(Camera {
            eye: [0.3, 5.0, 0.2],
            target: [0.3, 0.0, 0.0],
            up: [0.0, 0.0, -1.0],
            fov_y: 30.0,
            ..Camera::default()
        }),
        background: [0.0, 0.0, 0.0, 1.0],
        objects: vec![plane],
        light: Light::default(),
        area_light: Some(light()),
    }
}

#[test]
fn lambert_formula_matches_quadrature() {
    let l = light();
    let mut rng = Stream::new(7, 1);
    for _ in 0..6 {
        let p = [
            4.0 * rng.next_f64() - 2.0,
            1.5 * rng.next_f64() - 0.5,
            4.0 * rng.next_f64() - 2.0,
        ];
        let n = crate::raster::normalize([rng.next_f64() - 0.5, 1.0, rng.next_f64() - 0.5]);
        // midpoint rule over a 600 × 600 grid of the light
        let k = 600;
        let mut sum = 0.0;
        for a in 0..k {
            for b in 0..k {
                let y = l.point((a as f64 + 0.5) / k as f64, (b as f64 + 0.5) / k as f64);
                let d = sub(y, p);
                let r2 = dot(d, d);
                let c1 = dot(n, d) / r2.sqrt();
                let c2 = -dot(l.normal(), d) / r2.sqrt();
                if c1 > 0.0 && c2 > 0.0 {
                    sum += c1 * c2 / r2;
                }
            }
        }
        let quad = sum * l.area() / (k * k) as f64;
        let exact = polygon_irradiance(&l, p, n);
        assert!(
            (quad - exact).abs() <= 1e-4 * exact.max(1e-3),
            "{p:?}: quadrature {quad}, Lambert {exact}"
        );
    }
    // behind the emitting side: nothing
    assert_eq!(
        polygon_irradiance(&l, [0.0, 3.0, 0.0], [0.0, -1.0, 0.0]),
        0.0
    );
}

/// Radiance ρ/π · L · E/L of the plane averaged over each pixel's footprint (k × k points;
/// k = 1: at the pixel centre).
fn analytic_plane(scene: &Scene, size: [usize; 2], k: usize) -> Vec<[f64; 3]> {
    let l = scene.area_light.clone().unwrap();
    let proj = scene.projector(size, [0.5, 0.5]);
    let mut out = Vec::new();
    for j in 0..size[1] {
        for i in 0..size[0] {
            let mut e = 0.0;
            for a in 0..k {
                for b in 0..k {
                    let kf = k as f64;
                    let (x, y) = (
                        i as f64 + (a as f64 + 0.5) / kf,
                        j as f64 + (b as f64 + 0.5) / kf,
                    );
                    let (eye, d) = proj.pinhole_ray(x, y).unwrap();
                    let t = -eye[1] / d[1];
                    let p = [eye[0] + t * d[0], 0.0, eye[2] + t * d[2]];
                    e += polygon_irradiance(&l, p, [0.0, 1.0, 0.0]);
                }
            }
            e /= (k * k) as f64;
            out.push(l.radiance.map(|r| r * e / std::f64::consts::PI));
        }
    }
    out
}

fn assert_close(img: &[f32], exact: &[[f64; 3]], tol: f64, what: &str) {
    for (k, ex) in exact.iter().enumerate() {
        for c in 0..3 {
            let v = img[4 * k + c] as f64;
            assert!(
                (v - ex[c]).abs() <= tol * ex[c],
                "{what}: pixel {k} channel {c}: {v} vs exact {}",
                ex[c]
            );
        }
    }
}

#[test]
fn unoccluded_plane_equals_lamberts_formula() {
    let scene = plane_scene();
    let size = [8, 6];
    let exact = analytic_plane(&scene, size, 8);
    for method in [Method::Accumulation, Method::Independent] {
        let o = RenderOptions {
            method,
            kind: PatternKind::Sobol,
            spp: 1024,
            tile: 1.0,
            size,
            seed: 3,
            filter: Filter::Box,
            dims: None,
        };
        let img = crate::raster::render(&scene, &o).unwrap();
        assert_close(&img, &exact, 0.005, method.name());
    }
    let (img, exact_flag) = crate::raster::reference(&scene, size, None).unwrap();
    assert!(!exact_flag);
    assert_close(&img, &exact, 0.005, "reference");
    // instant radiosity with VPLs on the light only (one plane has no indirect light)
    let o = RadiosityOptions {
        vpls: 1024,
        tile: 1,
        method: RadiosityMethod::All,
        filter: false,
        size,
        seed: 1,
        clamp: 0.0,
        shadow_res: None,
    };
    let img = radiosity(&scene, &o).unwrap();
    // radiosity shades the pixel centres
    assert_close(&img, &analytic_plane(&scene, size, 1), 0.01, "radiosity");
}

#[test]
fn shadow_map_agrees_with_ray_casting_outside_the_bias_band() {
    let scene = builtin("soft-shadows").unwrap();
    let l = scene.area_light.clone().unwrap();
    let tris = world_triangles(&scene);
    let y = l.point(0.3, 0.6);
    // the hemicube of a VPL, and the fitted frustum an accumulation-buffer grid of a
    // 512 × 512 image uses
    let hemicube = ShadowMap::new(&tris, y, l.normal(), 2048, 1e-3);
    let size = [512, 512];
    let receivers = camera::Primary::new(&scene, size).receivers(&tris, size);
    let fitted = ShadowMap::fitted(
        &tris,
        y,
        l.normal(),
        &receivers,
        shadow_texels(size[0] * size[1]),
        1e-3,
    );
    for (name, map) in [("hemicube", &hemicube), ("fitted", &fitted)] {
        agrees_with_ray_casting(&tris, y, l.normal(), map, name);
    }
}

/// Shadow-map visibility of `map` from light point `y` equals ray casting on 6000 random
/// surface points where it answers, outside the bias band and away from shadow edges.
fn agrees_with_ray_casting(
    tris: &[WorldTriangle],
    y: [f64; 3],
    nl: [f64; 3],
    map: &ShadowMap,
    name: &str,
) {
    const POINTS: usize = 6000;
    let bvh = Bvh::new(tris.to_vec());
    let mut rng = Stream::new(11, 2);
    let area = |t: &WorldTriangle| {
        0.5 * norm(crate::raster::cross(
            sub(t.v[1], t.v[0]),
            sub(t.v[2], t.v[0]),
        ))
    };
    let total: f64 = tris.iter().map(area).sum();
    let (mut kept, mut shadowed) = (0, 0);
    let mut tested = 0;
    while kept < POINTS && tested < 100 * POINTS {
        tested += 1;
        // an area-weighted random surface point
        let mut pick = rng.next_f64() * total;
        let t = tris
            .iter()
            .find(|t| {
                pick -= area(t);
                pick <= 0.0
            })
            .unwrap_or(&tris[0]);
        let (mut a, mut b) = (rng.next_f64(), rng.next_f64());
        if a + b > 1.0 {
            (a, b) = (1.0 - a, 1.0 - b);
        }
        let p: [f64; 3] = [0, 1, 2]
            .map(|k| t.v[0][k] + a * (t.v[1][k] - t.v[0][k]) + b * (t.v[2][k] - t.v[0][k]));
        let d = sub(y, p);
        let n = if dot(t.n, d) < 0.0 {
            t.n.map(|x| -x)
        } else {
            t.n
        };
        let cos = dot(n, d) / norm(d);
        if dot(nl, d) >= 0.0 || cos <= 0.2 {
            continue; // behind the light, or grazing (the bias band covers it)
        }
        let seen = |q: [f64; 3]| !bvh.occluded(q, sub(y, q), 1e-6, 1.0 - 1e-6);
        let v = seen(p);
        // outside the bias band: the nearest occluder is well away from the surface
        if let Some(h) = bvh.nearest(p, d, 1e-6, 1.0 - 1e-6) {
            if (1.0 - h.t) * norm(d) < 0.05 || h.t * norm(d) < 0.05 {
                continue;
            }
        }
        // where the map answers, away from shadow edges: visibility is the same within 3
        // texel footprints around p on its surface (a texel's footprint grows as 1 + t² with
        // the tangent t from the axis; 3 at a hemicube face's corner)
        let Some(answer) = map.visible(p, n) else {
            continue;
        };
        let z = -dot(nl, d);
        let t2 = (dot(d, d) - z * z).max(0.0) / (z * z);
        let (e1, e2) = crate::lights::shadow_map::tangents(n);
        let r = 3.0 * (1.0 + t2.min(2.0)) * map.texel_tan() * norm(d) / cos;
        let edge = (0..32).any(|k| {
            let ang = (k % 16) as f64 * std::f64::consts::PI / 8.0;
            let r = if k < 16 { r } else { 0.5 * r };
            let q = [0, 1, 2].map(|c| p[c] + r * (ang.cos() * e1[c] + ang.sin() * e2[c]));
            seen(q) != v
        });
        if edge {
            continue;
        }
        kept += 1;
        shadowed += usize::from(!v);
        assert_eq!(
            answer, v,
            "{name}, point {p:?}: ray cast says visible = {v}"
        );
    }
    assert!(kept == POINTS, "{name}: only {kept} usable points");
    assert!(
        shadowed >= 20,
        "{name}: only {shadowed} shadowed points: the test needs both kinds"
    );
}

/// A box whose +z face is lit by a light in front of it and whose +x face the light
/// cannot reach (the light lies behind that face's plane); no other geometry.
fn corner_scene() -> Scene {
    let mut o = Object {
        vertices: Vec::new(),
        triangles: Vec::new(),
        colors: Vec::new(),
        shaded: true,
        motion: Motion::default(),
    };
    let faces: [[[f64; 3]; 4]; 2] = [
        [
            [-0.5, 0.0, 0.5],
            [0.5, 0.0, 0.5],
            [0.5, 1.0, 0.5],
            [-0.5, 1.0, 0.5],
        ],
        [
            [0.5, 0.0, 0.5],
            [0.5, 0.0, -0.5],
            [0.5, 1.0, -0.5],
            [0.5, 1.0, 0.5],
        ],
    ];
    for q in faces {
        let b = o.vertices.len() as u32;
        o.vertices.extend_from_slice(&q);
        o.triangles.extend([[b, b + 1, b + 2], [b, b + 2, b + 3]]);
        o.colors.extend([[0.8, 0.8, 0.8, 1.0]; 2]);
    }
    Scene {
        name: "corner".into(),
        view: View::Camera(Camera {
            eye: [2.2, 1.1, 2.4],
            target: [0.2, 0.5, 0.2],
            fov_y: 40.0,
            ..Camera::default()
        }),
        background: [0.0, 0.0, 0.0, 1.0],
        objects: vec![o],
        light: Light::default(),
        area_light: Some(AreaLight {
            corner: [-0.8, 0.2, 1.5],
            u: [0.0, 0.6, 0.0],
            v: [0.6, 0.0, 0.0],
            radiance: [10.0; 3],
        }),
    }
}

#[test]
fn discontinuity_filter_never_leaks_across_a_corner() {
    let scene = corner_scene();
    let size = [48, 40];
    let tris = world_triangles(&scene);
    let primary = camera::Primary::new(&scene, size);
    let g = crate::layout::Grid::pixel_centres(size);
    let ids = primary.grid(&g);
    let mut o = RadiosityOptions {
        vpls: 64,
        tile: 4,
        method: RadiosityMethod::Interleaved,
        filter: false,
        size,
        seed: 2,
        clamp: DEFAULT_CLAMP,
        shadow_res: None,
    };
    let raw = radiosity(&scene, &o).unwrap();
    o.filter = true;
    let filtered = radiosity(&scene, &o).unwrap();
    let (mut lit_face, mut dark_face) = (0, 0);
    for (k, &id) in ids.iter().enumerate() {
        if id == scan::NONE {
            continue;
        }
        let on_x_face = tris[id as usize].n[0].abs() > 0.5;
        let (r, f) = (&raw[4 * k..4 * k + 3], &filtered[4 * k..4 * k + 3]);
        if on_x_face {
            dark_face += 1;
            assert!(
                r.iter().all(|&v| v == 0.0),
                "unlit face lit before filtering"
            );
            assert!(
                f.iter().all(|&v| v == 0.0),
                "pixel {k}: light leaked across the corner"
            );
        } else {
            lit_face += 1;
            assert!(
                f[0] > 0.0,
                "pixel {k}: the lit face was darkened by its unlit neighbour"
            );
        }
    }
    assert!(
        lit_face > 100 && dark_face > 100,
        "{lit_face} / {dark_face} pixels"
    );
}

#[test]
fn discontinuity_filter_keeps_depth_and_normal_edges() {
    // left half near (depth 1), right half far (depth 2), a bottom band turned by 90°
    let (w, h) = (12usize, 10usize);
    let mut e = Vec::new();
    let mut surf = Vec::new();
    for j in 0..h {
        for i in 0..w {
            let (d, n, v) = if j >= 7 {
                (1.0, [1.0, 0.0, 0.0], 5.0)
            } else if i < 6 {
                (1.0, [0.0, 0.0, 1.0], 1.0)
            } else {
                (2.0, [0.0, 0.0, 1.0], 3.0)
            };
            // a class pattern on top: the filter must average it out within a region
            let wiggle = ((i % 4) * 4 + j % 4) as f32 * 0.01;
            e.push([v + wiggle; 3]);
            surf.push(Some((d, n)));
        }
    }
    let out = DiscontinuityFilter::new(4).apply([w, h], &e, &surf);
    for j in 0..h {
        for i in 0..w {
            let v = out[j * w + i][0];
            let base = if j >= 7 {
                5.0
            } else if i < 6 {
                1.0
            } else {
                3.0
            };
            assert!(
                (v - base).abs() < 0.2,
                "({i}, {j}): {v} mixed across an edge (region {base})"
            );
        }
    }
}

#[test]
fn vpls_carry_the_light_flux() {
    let scene = builtin("cornell").unwrap();
    let l = scene.area_light.clone().unwrap();
    let bvh = Bvh::new(world_triangles(&scene));
    let v = generate_vpls(&l, &bvh, 500, 4).unwrap();
    assert_eq!(v.len(), 500);
    let direct: f64 = v.iter().filter(|v| v.bounce == 0).map(|v| v.flux[0]).sum();
    let paths = v.iter().filter(|v| v.bounce == 0).count();
    let total = std::f64::consts::PI * l.radiance[0] * l.area();
    assert!((direct - total).abs() < 1e-9 * total, "{direct} vs {total}");
    assert!(paths < 500, "every path ended on the light");
    for p in v.iter().filter(|v| v.bounce > 0) {
        assert!(p
            .position
            .iter()
            .all(|x| (-1.0 - 1e-9..=4.0 + 1e-9).contains(x)));
    }
}

#[test]
fn bad_lights_and_counts_are_refused() {
    let mut s = plane_scene();
    for bad in [
        AreaLight {
            u: [0.0; 3],
            ..light()
        },
        AreaLight {
            v: [2.0, 0.0, 0.0],
            ..light()
        },
        AreaLight {
            radiance: [1.0, -1.0, 1.0],
            ..light()
        },
        AreaLight {
            corner: [f64::NAN, 0.0, 0.0],
            ..light()
        },
        AreaLight {
            radiance: [1e9; 3],
            ..light()
        },
    ] {
        s.area_light = Some(bad);
        assert!(s.validate().is_err());
    }
    let s = plane_scene();
    for (vpls, tile) in [
        (0, 4),
        (MAX_VPLS + 1, 4),
        (8, 4),
        (64, 0),
        (64, MAX_TILE + 1),
    ] {
        let o = RadiosityOptions {
            vpls,
            tile,
            size: [8, 8],
            ..RadiosityOptions::default()
        };
        assert!(radiosity(&s, &o).is_err(), "vpls {vpls}, tile {tile}");
    }
    // a lit scene must be static and pinhole
    let mut s = plane_scene();
    s.objects[0].motion.translate = [0.1, 0.0, 0.0];
    assert!(s.validate().is_err());
}

#[test]
fn a_fitted_map_covers_the_visible_receivers_and_exposes_its_frame() {
    let scene = builtin("soft-shadows").unwrap();
    let l = scene.area_light.clone().unwrap();
    let tris = world_triangles(&scene);
    let size = [64, 48];
    let rec = camera::Primary::new(&scene, size).receivers(&tris, size);
    assert!(!rec.is_empty());
    let y = l.point(0.7, 0.2);
    let texels = shadow_texels(size[0] * size[1]);
    let map = ShadowMap::fitted(&tris, y, l.normal(), &rec, texels, 1e-3);
    // the frame alone (no triangles) is the same frame
    let frame = ShadowMap::fitted(&[], y, l.normal(), &rec, texels, 1e-3).faces();
    assert_eq!(map.faces(), frame);
    let f = frame[0];
    assert!(f.w * f.h <= texels * 11 / 10 && f.w * f.h >= texels * 9 / 10);
    // every receiver vertex in front of the light within MAX_TAN lies in the window, and
    // the map answers for it
    let mut inside = 0;
    for p in rec.iter().flatten() {
        let v = sub(*p, y);
        let z = dot(v, f.forward);
        let (tx, ty) = (dot(v, f.right) / z, dot(v, f.down) / z);
        if z <= 1e-3 || tx.abs() > MAX_TAN || ty.abs() > MAX_TAN {
            continue;
        }
        inside += 1;
        let (u, w) = ((tx - f.x0) * f.sx, (ty - f.y0) * f.sy);
        assert!(u > -1e-6 && u < f.w as f64 + 1e-6 && w > -1e-6 && w < f.h as f64 + 1e-6);
        assert!(map.visible(*p, l.normal().map(|c| -c)).is_some());
    }
    assert!(inside > 10, "{inside} receiver vertices in the window");
}

/// The camera scanned in parallel bands sees, at every sample, the triangle the serial scan
/// sees: on the Cornell box at sizes whose last band is short, one band, and a single row.
#[test]
fn banded_camera_scan_equals_the_serial_one() {
    let scene = scenes::cornell();
    for size in [[97, 131], [64, 32], [40, 33], [17, 1]] {
        let primary = camera::Primary::new(&scene, size);
        let g = crate::layout::Grid::pixel_centres(size);
        let serial = primary.grid(&g);
        assert!(serial.iter().any(|&t| t != scan::NONE), "{size:?}");
        assert_eq!(primary.grid_banded(&g), serial, "{size:?}");
    }
}
