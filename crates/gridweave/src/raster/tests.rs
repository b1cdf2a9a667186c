use super::fixed::{snap, Setup};
use super::*;
use crate::interleave::{render_grids, Filter};
use crate::layout::{GridRenderer, Layout, Method, SampleRenderer, Tile};
use crate::pattern::{PatternKind, PatternSpec};
use crate::rng::Stream;
use crate::Error;

fn flat_scene(objects: Vec<Object>, background: [f32; 4]) -> Scene {
    Scene {
        name: "test".into(),
        view: View::Flat,
        background,
        objects,
        light: Light::default(),
        area_light: None,
    }
}

/// Flat-scene coordinates of pixel position (x, y) for an image of size (w, h).
fn to_flat(x: f64, y: f64, w: f64, h: f64) -> [f64; 3] {
    let s = 0.5 * w.min(h);
    [(x - 0.5 * w) / s, (y - 0.5 * h) / s, 0.0]
}

/// Length of the part of segment pq inside the unit pixel square at (i, j).
fn clipped_length(p: [f64; 2], q: [f64; 2], i: f64, j: f64) -> f64 {
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    let d = [q[0] - p[0], q[1] - p[1]];
    for (c, lo) in [(0, i), (1, j)] {
        for (bound, sign) in [(lo, 1.0), (lo + 1.0, -1.0)] {
            // keep sign·(p + t d − bound) ≥ 0
            let a = sign * (p[c] - bound);
            let b = sign * d[c];
            if b == 0.0 {
                if a < 0.0 {
                    return 0.0;
                }
            } else if b > 0.0 {
                t0 = t0.max(-a / b);
            } else {
                t1 = t1.min(-a / b);
            }
        }
    }
    if t1 > t0 {
        (t1 - t0) * (d[0] * d[0] + d[1] * d[1]).sqrt()
    } else {
        0.0
    }
}

#[test]
fn regular_64x64_coverage_matches_analytic_within_the_sampling_error() {
    let (w, h) = (12usize, 10usize);
    let mut s = Stream::new(11, 3);
    let pattern = PatternSpec::new(PatternKind::Regular, 64 * 64, 2, 0)
        .generate()
        .unwrap();
    let layout = Layout::new(pattern, Tile::square(1.0).unwrap(), [w, h]).unwrap();
    for _ in 0..6 {
        let px: Vec<[f64; 2]> = (0..3)
            .map(|_| [1.0 + 10.0 * s.next_f64(), 1.0 + 8.0 * s.next_f64()])
            .collect();
        let tri = [0, 1, 2].map(|k| to_flat(px[k][0], px[k][1], w as f64, h as f64));
        let scene = flat_scene(
            vec![Object::from_triangles(&[tri], [1.0; 4])],
            [0.0, 0.0, 0.0, 1.0],
        );
        let exact = analytic_reference(&scene, [w, h]).unwrap();
        let img = render_grids(
            &layout,
            &GridRaster::new(&scene, [w, h]).unwrap(),
            Filter::Box,
        )
        .unwrap();
        let st = scene.screen_triangles([w, h], 0.0, [0.5; 2]);
        let v: Vec<[f64; 2]> = st[0].p.iter().map(|p| [p[0] as f64, p[1] as f64]).collect();
        for j in 0..h {
            for i in 0..w {
                // Each 1/64-cell crossed by an edge errs by at most its area h²; a segment of
                // length L crosses at most √2·L/h + 2 cells. Snapping vertices to 1/256 px
                // moves each edge by ≤ 1/512 px: area ≤ L/512. The pixel's own border lies on
                // cell borders and adds nothing.
                let len: f64 = (0..3)
                    .map(|k| clipped_length(v[k], v[(k + 1) % 3], i as f64, j as f64))
                    .sum();
                let hh = 1.0 / 64.0;
                let bound = hh * hh * (2f64.sqrt() * len / hh + 6.0) + len / 512.0 + 1e-6;
                let (a, b) = (img[(j * w + i) * 4] as f64, exact[(j * w + i) * 4] as f64);
                assert!(
                    (a - b).abs() <= bound,
                    "pixel ({i}, {j}): sampled {a}, exact {b}, bound {bound}"
                );
            }
        }
    }
}

#[test]
fn shared_edges_and_vertices_have_exactly_one_owner() {
    // a jittered 5 × 5 quad mesh over [4, 14]², vertices on the 1/64 lattice, quads split
    // along alternating diagonals; every 1/64 lattice point (on vertices, on edges,
    // inside) must belong to exactly one triangle
    let mut s = Stream::new(5, 1);
    let n = 5;
    let q = |v: f64| (v * 64.0).round() / 64.0;
    let mut verts = vec![[0.0f64; 2]; (n + 1) * (n + 1)];
    for j in 0..=n {
        for i in 0..=n {
            let interior = i > 0 && i < n && j > 0 && j < n;
            let (dx, dy) = if interior {
                (0.8 * s.next_f64() - 0.4, 0.8 * s.next_f64() - 0.4)
            } else {
                (0.0, 0.0)
            };
            verts[j * (n + 1) + i] = [
                q(4.0 + 2.0 * (i as f64 + dx)),
                q(4.0 + 2.0 * (j as f64 + dy)),
            ];
        }
    }
    let mut tris = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let [a, b, c, d] = [
                j * (n + 1) + i,
                j * (n + 1) + i + 1,
                (j + 1) * (n + 1) + i + 1,
                (j + 1) * (n + 1) + i,
            ];
            let quads = if (i + j) % 2 == 0 {
                [[a, b, c], [a, c, d]]
            } else {
                [[a, b, d], [b, c, d]]
            };
            for t in quads {
                let p = t.map(|k| [verts[k][0] as f32, verts[k][1] as f32, 0.0]);
                tris.push(ScreenTriangle { p, color: [1.0; 4] });
            }
        }
    }
    // the siemens star's fan around the image centre, too
    let star = builtin("siemens-star")
        .unwrap()
        .screen_triangles([32, 32], 0.0, [0.5; 2]);
    let setups: Vec<Setup> = tris.iter().filter_map(Setup::new).collect();
    assert_eq!(setups.len(), tris.len());
    for y in (4 * 64 + 1)..(14 * 64) {
        for x in (4 * 64 + 1)..(14 * 64) {
            let (fx, fy) = (snap(x as f64 / 64.0), snap(y as f64 / 64.0));
            let owners = setups.iter().filter(|t| t.inside(fx, fy)).count();
            assert_eq!(
                owners,
                1,
                "point ({}, {}) has {owners} owners",
                x as f64 / 64.0,
                y as f64 / 64.0
            );
        }
    }
    for y in 0..=64 {
        for x in 0..=64 {
            let (px, py) = (15.5 + x as f64 / 64.0, 15.5 + y as f64 / 64.0);
            assert_eq!(
                coverage_owner(&star, px, py).len(),
                1,
                "star point ({px}, {py})"
            );
        }
    }
}

/// Every grid of a layout rendered by the scan converter equals, sample for sample, the
/// sample renderer at the same positions.
fn assert_grid_matches_samples(scene: &Scene, size: [usize; 2], layout: &Layout) {
    let gr = GridRaster::new(scene, size).unwrap();
    let sr = SampleRaster::new(scene, size).unwrap();
    let mut mismatches = 0;
    for g in layout.grids() {
        let mut img = vec![0.0f32; g.len() * 4];
        gr.render_grid(g, &mut img).unwrap();
        let mut s = vec![0.0; 2 + g.extra.len()];
        s[2..].copy_from_slice(&g.extra);
        for b in 0..g.size[1] {
            for a in 0..g.size[0] {
                let p = g.position(a, b);
                s[0] = p[0];
                s[1] = p[1];
                let c = sr.render_sample(&s);
                if c[..] != img[(b * g.size[0] + a) * 4..(b * g.size[0] + a) * 4 + 4] {
                    mismatches += 1;
                }
            }
        }
    }
    assert_eq!(
        mismatches, 0,
        "scene {}: {mismatches} samples differ",
        scene.name
    );
}

#[test]
fn grid_renders_agree_sample_for_sample_with_the_sample_renderer() {
    let size = [61, 47];
    for name in [
        "siemens-star",
        "rings",
        "checkerboard",
        "star-triangles",
        "wheel",
        "moving-fence",
        "cubes",
        "dof",
        "constant",
    ] {
        let scene = builtin(name).unwrap();
        let dims = scene.sample_dims();
        for (kind, tile) in [(PatternKind::BlueNoise, 2.0), (PatternKind::Sobol, 1.7)] {
            let layout =
                Layout::for_method(Method::Interleaved, kind, 3, dims, tile, size, 9).unwrap();
            assert_grid_matches_samples(&scene, size, &layout);
        }
    }
}

#[test]
fn constant_scene_is_exactly_constant_for_every_method() {
    let scene = builtin("constant").unwrap();
    assert!(scene.has_motion());
    let want = scene.background;
    for method in Method::ALL {
        for spp in [1, 3, 16] {
            let o = RenderOptions {
                method,
                spp,
                size: [37, 29],
                ..RenderOptions::default()
            };
            let img = render(&scene, &o).unwrap();
            assert!(
                img.chunks(4).all(|p| p == want),
                "{method} at {spp} spp is not exactly constant"
            );
        }
    }
}

#[test]
fn analytic_reference_of_rectangles_with_overlap() {
    // white rectangle x ∈ [2.25, 5.5], y ∈ [1, 3.5] then a red one x ∈ [4.75, 7], y ∈ [0.5, 2]
    // over grey: coverage of each pixel follows from the interval overlaps
    let (w, h) = (8usize, 5usize);
    let rect = |x0: f64, y0: f64, x1: f64, y1: f64| {
        let c = [
            to_flat(x0, y0, 8.0, 5.0),
            to_flat(x1, y0, 8.0, 5.0),
            to_flat(x1, y1, 8.0, 5.0),
            to_flat(x0, y1, 8.0, 5.0),
        ];
        [[c[0], c[1], c[2]], [c[0], c[2], c[3]]]
    };
    let white = Object::from_triangles(&rect(2.25, 1.0, 5.5, 3.5), [1.0, 1.0, 1.0, 1.0]);
    let red = Object::from_triangles(&rect(4.75, 0.5, 7.0, 2.0), [1.0, 0.0, 0.0, 1.0]);
    let scene = flat_scene(vec![white, red], [0.5, 0.5, 0.5, 1.0]);
    let img = analytic_reference(&scene, [w, h]).unwrap();
    let ov = |a0: f64, a1: f64, b0: f64, b1: f64| (a1.min(b1) - a0.max(b0)).max(0.0);
    for j in 0..h {
        for i in 0..w {
            let (x, y) = (i as f64, j as f64);
            let r = ov(x, x + 1.0, 4.75, 7.0) * ov(y, y + 1.0, 0.5, 2.0);
            let wv = ov(x, x + 1.0, 2.25, 5.5) * ov(y, y + 1.0, 1.0, 3.5);
            // white visible = white minus its part under red
            let both = ov(x, x + 1.0, 4.75, 5.5) * ov(y, y + 1.0, 1.0, 2.0);
            let wvis = wv - both;
            let g = 1.0 - r - wvis;
            let want = [r + wvis + 0.5 * g, wvis + 0.5 * g, wvis + 0.5 * g];
            for c in 0..3 {
                let got = img[(j * w + i) * 4 + c] as f64;
                assert!(
                    (got - want[c]).abs() < 1e-6,
                    "pixel ({i}, {j}) channel {c}: {got} vs {}",
                    want[c]
                );
            }
        }
    }
}

#[test]
fn siemens_star_reference_has_mean_one_half_on_a_centred_square() {
    // reflection y → −y maps wedge k onto wedge 63 − k: white onto black, so the mean of a
    // square image centred on the star is exactly 1/2
    let img = analytic_reference(&builtin("siemens-star").unwrap(), [40, 40]).unwrap();
    let mean: f64 = img.chunks(4).map(|p| p[0] as f64).sum::<f64>() / 1600.0;
    assert!((mean - 0.5).abs() < 1e-6, "mean {mean}");
    // pixels next to the centre are mixed, corners too (the wedges are thinner than a pixel
    // only near the centre)
    let c = img[(20 * 40 + 20) * 4];
    assert!(c > 0.2 && c < 0.8);
}

#[test]
fn motion_moves_the_fence_by_its_translation() {
    let scene = builtin("moving-fence").unwrap();
    let size = [64, 64];
    let a = scene.screen_triangles(size, 0.0, [0.5; 2]);
    let b = scene.screen_triangles(size, 0.5, [0.5; 2]);
    // half of 4 periods, in pixels (32 px per unit)
    let shift = 0.5 * 4.0 * (2.0 / 48.0) * 32.0;
    // the same bars (clipped by the guard band above and below, which does not change under
    // a horizontal shift), moved right
    let inner = |t: &ScreenTriangle, m: f32| t.p.iter().all(|p| p[0] > m && p[0] < 64.0 - m);
    let (ia, ib): (Vec<_>, Vec<_>) = (
        a.iter().filter(|t| inner(t, 0.0)).collect(),
        b.iter().filter(|t| inner(t, 4.0)).collect(),
    );
    assert!(ib.len() > 20);
    for t in &ib {
        let found = ia.iter().any(|u| {
            (0..3).all(|k| {
                ((t.p[k][0] - u.p[k][0]) as f64 - shift).abs() < 1e-3
                    && (t.p[k][1] - u.p[k][1]).abs() < 1e-3
            })
        });
        assert!(found, "no bar at {:?} − {shift}", t.p);
    }
}

#[test]
fn thin_lens_keeps_the_focal_plane_sharp_and_blurs_elsewhere() {
    let cam = Camera {
        eye: [0.0, 0.0, 0.0],
        target: [0.0, 0.0, -1.0],
        aperture: 0.2,
        focus: 4.0,
        ..Camera::default()
    };
    let tri = |z: f64| [[0.0, 0.0, z], [0.1, 0.0, z], [0.0, 0.1, z]];
    let mut o = Object::from_triangles(&[tri(-4.0), tri(-8.0)], [1.0; 4]);
    o.shaded = false;
    let scene = Scene {
        name: "lens".into(),
        view: View::Camera(cam),
        background: [0.0; 4],
        objects: vec![o],
        light: Light::default(),
        area_light: None,
    };
    let size = [100, 100];
    let c = scene.screen_triangles(size, 0.0, [0.5, 0.5]);
    for lens in [[0.0, 0.3], [0.9, 0.9], [0.1, 0.7]] {
        let l = scene.screen_triangles(size, 0.0, lens);
        for k in 0..3 {
            for a in 0..2 {
                assert!((l[0].p[k][a] - c[0].p[k][a]).abs() < 1e-3, "in focus moved");
            }
        }
        let moved = (l[1].p[0][0] - c[1].p[0][0]).abs() + (l[1].p[0][1] - c[1].p[0][1]).abs();
        assert!(moved > 0.5, "out of focus did not move: {moved}");
        // the nearer triangle is nearer in depth
        assert!(l[0].p[0][2] < l[1].p[0][2]);
    }
}

#[test]
fn obj_loader_reads_faces_and_rejects_bad_files() {
    let o = parse_obj(
        "# quad\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1 -1//1\n",
        [1.0; 4],
    )
    .unwrap();
    assert_eq!(o.triangles, vec![[0, 1, 2], [0, 2, 3]]);
    let cases = [
        ("v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2", "at least 3"),
        ("v 0 0 0\nv 1 0\n", "3 coordinates"),
        ("v 0 0 zero\n", "not a number"),
        ("v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 4\n", "out of range"),
        ("v 0 0 0\nv 1 0 0\nv 1 1 0\nf 0 1 2\n", "out of range"),
        ("v 0 0 0\n", "no faces"),
        ("\u{1}\u{2}garbage\n", "not an OBJ statement"),
        ("v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "not finite"),
    ];
    for (text, want) in cases {
        match parse_obj(text, [1.0; 4]) {
            Err(Error::Format(m)) => assert!(m.contains(want), "{text:?}: {m}"),
            other => panic!("{text:?}: expected a format error, got {other:?}"),
        }
    }
}

#[test]
fn scene_files_load_and_bad_ones_fail_with_a_format_error() {
    let dir = std::env::temp_dir().join(format!("gw-raster-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("tri.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let good = r#"{"background": [0, 0, 0], "objects": [
        {"triangles": [[[0, 0], [0.5, 0], [0, 0.5]]], "color": [1, 0, 0]},
        {"polygon": [[-1, -1], [-0.5, -1], [-0.5, -0.5], [-1, -0.5]], "motion": {"translate": [0.1, 0]}}]}"#;
    std::fs::write(dir.join("good.json"), good).unwrap();
    let s = Scene::from_file(dir.join("good.json")).unwrap();
    assert_eq!(s.triangle_count(), 3);
    assert!(s.is_flat() && s.has_motion());
    let mesh =
        r#"{"camera": {"eye": [0, 0, 3], "target": [0, 0, 0]}, "objects": [{"obj": "tri.obj"}]}"#;
    std::fs::write(dir.join("mesh.json"), mesh).unwrap();
    let m = Scene::from_file(dir.join("mesh.json")).unwrap();
    assert!(!m.is_flat() && m.objects[0].shaded);
    assert!(Scene::from_file(dir.join("tri.obj")).is_ok());
    let bad = [
        (
            "trunc.json",
            r#"{"objects": [{"triangles": [[[0, 0], [1, 0]"#,
        ),
        ("keys.json", r#"{"objects": [], "colour": [1, 1, 1]}"#),
        (
            "tri.json",
            r#"{"objects": [{"triangles": [[[0, 0], [1, 0]]]}]}"#,
        ),
        (
            "color.json",
            r#"{"objects": [{"polygon": [[0, 0], [1, 0], [0, 1]], "color": [1, "x", 0]}]}"#,
        ),
        ("obj.json", r#"{"objects": [{"obj": "missing.obj"}]}"#),
        (
            "cam.json",
            r#"{"camera": {"eye": [0, 0, 0], "target": [0, 0, 0]}, "objects": []}"#,
        ),
    ];
    for (name, text) in bad {
        std::fs::write(dir.join(name), text).unwrap();
        match Scene::from_file(dir.join(name)) {
            Err(Error::Format(m)) => assert!(m.contains(name), "{name}: {m}"),
            other => panic!("{name}: expected a format error, got {other:?}"),
        }
    }
    assert!(matches!(
        Scene::from_file(dir.join("x.txt")),
        Err(Error::InvalidArgument(_))
    ));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn scene_files_read_only_files_in_their_folder_and_never_quote_them() {
    let root = std::env::temp_dir().join(format!("gw-refs-{}", std::process::id()));
    let dir = root.join("scenes");
    std::fs::create_dir_all(&dir).unwrap();
    // a secret beside the folder, not an OBJ: it must be neither read nor quoted
    std::fs::write(root.join("secret.obj"), "root:x:0:0:root:/root\n").unwrap();
    let outside = r#"{"objects": [{"obj": "../secret.obj"}]}"#;
    std::fs::write(dir.join("out.json"), outside).unwrap();
    let absolute = format!(
        r#"{{"objects": [{{"obj": {:?}}}]}}"#,
        root.join("secret.obj").display().to_string()
    );
    std::fs::write(dir.join("abs.json"), absolute).unwrap();
    for name in ["out.json", "abs.json"] {
        match Scene::from_file(dir.join(name)) {
            Err(Error::Format(m)) => {
                assert!(m.contains("outside the scene's folder"), "{m}");
                assert!(!m.contains("root:x"), "{m}");
            }
            other => panic!("{name}: expected a format error, got {other:?}"),
        }
        // allowed: read, and its failure names the line only
        match Scene::from_file_with(dir.join(name), true) {
            Err(Error::Format(m)) => {
                assert!(m.contains("line 1") && !m.contains("root:x"), "{m}")
            }
            other => panic!("{name}: expected a format error, got {other:?}"),
        }
    }
    std::fs::remove_dir_all(&root).ok();
}

#[test]
fn unknown_builtin_lists_the_known_ones() {
    match builtin("nope") {
        Err(Error::InvalidArgument(m)) => {
            assert!(m.contains("siemens-star") && m.contains("wheel"))
        }
        other => panic!("{other:?}"),
    }
    for (name, _) in BUILTINS {
        assert!(builtin(name).unwrap().triangle_count() > 0);
    }
}

#[test]
fn render_rejects_bad_counts_and_sizes() {
    let scene = builtin("siemens-star").unwrap();
    let bad = [
        RenderOptions {
            spp: 0,
            size: [8, 8],
            ..RenderOptions::default()
        },
        RenderOptions {
            tile: 0.0,
            size: [8, 8],
            ..RenderOptions::default()
        },
        RenderOptions {
            tile: -2.0,
            size: [8, 8],
            ..RenderOptions::default()
        },
        RenderOptions {
            size: [0, 8],
            ..RenderOptions::default()
        },
        RenderOptions {
            size: [100_000, 100_000],
            ..RenderOptions::default()
        },
        RenderOptions {
            method: Method::Independent,
            filter: Filter::Tent { radius: 1.0 },
            size: [8, 8],
            ..RenderOptions::default()
        },
    ];
    for o in bad {
        assert!(render(&scene, &o).is_err(), "{o:?} was accepted");
    }
}

#[test]
fn high_sample_reference_converges_to_the_exact_one_on_a_static_scene() {
    // the documented high-sample path, forced on a static scene with an exact reference:
    // 1024 scrambled Sobol' samples per pixel leave an RMSE far below 1/√1024 ≈ 0.03
    let scene = builtin("siemens-star").unwrap();
    let exact = analytic_reference(&scene, [32, 32]).unwrap();
    let o = RenderOptions {
        kind: PatternKind::Sobol,
        spp: 1024,
        size: [32, 32],
        seed: 3,
        ..RenderOptions::default()
    };
    let img = render(&scene, &o).unwrap();
    let mse: f64 = img
        .iter()
        .zip(&exact)
        .map(|(a, b)| (*a as f64 - *b as f64).powi(2))
        .sum::<f64>()
        / img.len() as f64;
    assert!(mse.sqrt() < 0.01, "rmse {}", mse.sqrt());
}

/// The grid-image path (render every grid, then interleave) of a layout.
fn grid_image_render(scene: &Scene, layout: &Layout) -> Vec<f32> {
    let gr = GridRaster::new(scene, layout.size()).unwrap();
    render_grids(layout, &gr, Filter::Box).unwrap()
}

fn assert_bits_equal(a: &[f32], b: &[f32], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: length");
    if let Some(i) = (0..a.len()).find(|&i| a[i].to_bits() != b[i].to_bits()) {
        panic!(
            "{what}: first difference at value {i} (pixel {}, channel {}): {} vs {}",
            i / 4,
            i % 4,
            a[i],
            b[i]
        );
    }
}

#[test]
fn fused_bands_equal_the_grid_image_path_on_every_builtin_scene() {
    // odd sizes (bands, affine and irregular column maps), integer and fractional tiles,
    // the accumulation buffer; moving scenes and the thin lens take their own triangles
    // per grid
    let paths = crate::wide::SimdPath::available();
    for (i, (name, _)) in BUILTINS.iter().enumerate() {
        let scene = builtin(name).unwrap();
        let dims = scene.sample_dims();
        let size = [61 + 7 * (i % 3), 45 + 5 * (i % 2)];
        // tiles of whole pixels (2, 3: not a divisor of the lane count, 4 with the basis made
        // for interleaving, whose pixels all get the same count) run as full-resolution
        // passes in static 2-D scenes; blue noise leaves some pixels of a tile fewer samples
        let cases = [
            (Method::Interleaved, PatternKind::BlueNoise, 4, 2.0, size),
            (Method::Interleaved, PatternKind::BlueNoise, 3, 1.7, size),
            (Method::Accumulation, PatternKind::BlueNoise, 4, 1.0, size),
            (Method::Interleaved, PatternKind::BlueNoise, 2, 3.0, size),
            (
                Method::Interleaved,
                PatternKind::InterleavedBn,
                2,
                4.0,
                size,
            ),
            (Method::Interleaved, PatternKind::BlueNoise, 2, 2.0, [5, 3]),
        ];
        for (method, kind, spp, tile, size) in cases {
            let layout = Layout::for_method(method, kind, spp, dims, tile, size, 7).unwrap();
            let want = grid_image_render(&scene, &layout);
            let path = paths[(i + spp) % paths.len()];
            let got = render_bands(&scene, &layout, path).unwrap();
            let what = format!("{name} {method} {kind} tile {tile} {size:?} {path}");
            assert_bits_equal(&got, &want, &what);
        }
    }
}

#[test]
fn fused_bands_are_bit_identical_for_any_thread_count_and_simd_path() {
    // the benchmark scene (spans and small triangles) and the thin-lens 3-D scene, with
    // several bands per image
    for name in ["star-triangles", "dof"] {
        let scene = builtin(name).unwrap();
        let layout = Layout::for_method(
            Method::Interleaved,
            PatternKind::BlueNoise,
            8,
            scene.sample_dims(),
            2.0,
            [300, 200],
            3,
        )
        .unwrap();
        let want = grid_image_render(&scene, &layout);
        for threads in [1, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            for path in crate::wide::SimdPath::available() {
                let got = pool.install(|| render_bands(&scene, &layout, path).unwrap());
                assert_bits_equal(&got, &want, &format!("{name}, {threads} threads, {path}"));
            }
        }
    }
}

#[test]
fn render_with_the_box_filter_is_the_grid_image_path() {
    let scene = builtin("wheel").unwrap();
    let o = RenderOptions {
        spp: 4,
        size: [64, 40],
        ..RenderOptions::default()
    };
    let layout = Layout::for_method(
        o.method,
        o.kind,
        o.spp,
        scene.sample_dims(),
        o.tile,
        o.size,
        o.seed,
    )
    .unwrap();
    assert_bits_equal(
        &render(&scene, &o).unwrap(),
        &grid_image_render(&scene, &layout),
        "wheel",
    );
}

#[test]
fn weighted_filter_bands_equal_the_grid_image_path() {
    // bands of 14 rows at 1100 wide, so the filters' aprons cross band borders; a static
    // 2-D scene, a moving one and the thin-lens 3-D one; integer and fractional tiles
    let filters = [
        Filter::Tent { radius: 1.5 },
        Filter::Gaussian {
            sigma: 0.6,
            radius: 1.8,
        },
    ];
    let paths = crate::wide::SimdPath::available();
    for (i, name) in ["star-triangles", "wheel", "dof"].iter().enumerate() {
        let scene = builtin(name).unwrap();
        let size = [1100, 37 + 4 * i];
        for (k, (method, tile)) in [(Method::Interleaved, 2.0), (Method::Interleaved, 1.7)]
            .into_iter()
            .chain([(Method::Accumulation, 1.0)])
            .enumerate()
        {
            let filter = filters[(i + k) % 2];
            let layout = Layout::for_method(
                method,
                PatternKind::BlueNoise,
                3,
                scene.sample_dims(),
                tile,
                size,
                5,
            )
            .unwrap();
            let gr = GridRaster::new(&scene, size).unwrap();
            let want = render_grids(&layout, &gr, filter).unwrap();
            let path = paths[(i + k) % paths.len()];
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(1 + 2 * (k % 2))
                .build()
                .unwrap();
            let got = pool
                .install(|| {
                    render_bands_filtered(&scene, &layout, filter, path, crate::Watch::none())
                })
                .unwrap();
            let what = format!("{name} {method} tile {tile} {filter:?} {path}");
            assert_bits_equal(&got, &want, &what);
        }
    }
}
