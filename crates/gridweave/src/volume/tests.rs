use super::*;
use crate::interleave::{render_grids, Filter};

fn constant_volume(dims: [usize; 3], spacing: [f64; 3], v: f32) -> Volume {
    Volume::new(dims, spacing, vec![v; dims[0] * dims[1] * dims[2]]).unwrap()
}

fn opts(method: RenderMethod, planes: usize, size: usize) -> RenderOptions {
    RenderOptions {
        method,
        planes,
        size: [size, size],
        ..RenderOptions::default()
    }
}

fn rmse(a: &[f32], b: &[f32]) -> f64 {
    (a.iter()
        .zip(b)
        .map(|(x, y)| ((x - y) as f64).powi(2))
        .sum::<f64>()
        / a.len() as f64)
        .sqrt()
}

#[test]
fn trilinear_reproduces_voxels_and_linear_fields() {
    let dims = [5, 4, 3];
    let f = |x: f64, y: f64, z: f64| 0.1 + 0.05 * x - 0.03 * y + 0.07 * z;
    let mut data = Vec::new();
    for k in 0..3 {
        for j in 0..4 {
            for i in 0..5 {
                data.push(f(i as f64, j as f64, k as f64) as f32);
            }
        }
    }
    let v = Volume::new(dims, [1.0, 2.0, 0.5], data).unwrap();
    let view = v.view();
    assert_eq!(
        view.sample_index([2.0, 1.0, 1.0]),
        Some(view.voxel(2, 1, 1))
    );
    for u in [
        [0.3, 0.7, 1.9],
        [3.99, 2.5, 0.01],
        [4.0, 3.0, 2.0],
        [0.0, 0.0, 0.0],
    ] {
        let s = view.sample_index(u).unwrap() as f64;
        assert!(
            (s - f(u[0] as f64, u[1] as f64, u[2] as f64)).abs() < 1e-6,
            "{u:?}"
        );
    }
    assert_eq!(view.sample_index([-0.01, 1.0, 1.0]), None);
    assert_eq!(view.sample_index([1.0, 3.01, 1.0]), None);
    // world coordinates are centred: the centre of the box is voxel (2, 1.5, 1)
    let c = view.sample_world([0.0, 0.0, 0.0]).unwrap() as f64;
    assert!((c - f(2.0, 1.5, 1.0)).abs() < 1e-6);
}

#[test]
fn volumes_reject_bad_input() {
    assert!(Volume::new([2, 2, 2], [1.0; 3], vec![0.0; 7]).is_err());
    assert!(Volume::new([1, 2, 2], [1.0; 3], vec![0.0; 4]).is_err());
    assert!(Volume::new([2, 2, 2], [1.0, 0.0, 1.0], vec![0.0; 8]).is_err());
    let mut d = vec![0.5; 8];
    d[5] = f32::NAN;
    let e = Volume::new([2, 2, 2], [1.0; 3], d).unwrap_err().to_string();
    assert!(e.contains("(1, 0, 1)") && e.contains("NaN"), "{e}");
    let v = constant_volume([4, 4, 4], [1.0; 3], 0.5);
    let tf = TransferFunction::constant([1.0, 1.0, 1.0, 0.1]).unwrap();
    for o in [
        RenderOptions {
            planes: 0,
            ..opts(RenderMethod::Slices, 1, 8)
        },
        RenderOptions {
            view: [0.0; 3],
            ..opts(RenderMethod::Slices, 4, 8)
        },
        RenderOptions {
            tile: 0,
            ..opts(RenderMethod::Interleaved, 4, 8)
        },
        RenderOptions {
            tile: 99,
            ..opts(RenderMethod::Interleaved, 4, 8)
        },
        RenderOptions {
            size: [0, 8],
            ..opts(RenderMethod::Slices, 4, 8)
        },
        RenderOptions {
            projection: Projection::Perspective { fov_deg: 0.0 },
            ..opts(RenderMethod::Slices, 4, 8)
        },
    ] {
        assert!(render(v.view(), &tf, &o).is_err(), "{o:?}");
    }
    assert!(
        TransferFunction::new(vec![[0.5, 0.0, 0.0, 0.0, 0.1], [0.4, 0.0, 0.0, 0.0, 0.1]]).is_err()
    );
    assert!(TransferFunction::new(vec![[0.5, 0.0, 0.0, 0.0, 1.5]]).is_err());
    assert!(TransferFunction::preset("nope").is_err());
}

#[test]
fn transfer_function_interpolates_and_corrects_opacity() {
    let tf =
        TransferFunction::new(vec![[0.2, 0.0, 0.0, 0.0, 0.0], [0.6, 1.0, 0.5, 0.0, 0.4]]).unwrap();
    assert_eq!(tf.eval(0.0), [0.0; 4]);
    assert_eq!(tf.eval(1.0), [1.0, 0.5, 0.0, 0.4]);
    let m = tf.eval(0.4);
    assert!((m[0] - 0.5).abs() < 1e-6 && (m[3] - 0.2).abs() < 1e-6);
    // two samples at distance 1 compose to one sample at distance 2
    let l1 = tf.lut(1.0);
    let l2 = tf.lut(2.0);
    for i in [0, 2000, LUT_SIZE - 1] {
        let a1 = l1[i][3];
        assert!((1.0 - (1.0 - a1) * (1.0 - a1) - l2[i][3]).abs() < 1e-6);
    }
    for name in TransferFunction::PRESETS {
        TransferFunction::preset(name).unwrap();
    }
}

/// A homogeneous volume seen along an axis and obliquely: 1 − A is the transmittance
/// exp(−σ·L), L the ray's length in the box, within the discretization error of one sample.
#[test]
fn homogeneous_slab_gives_analytic_transmittance() {
    let dims = [9, 9, 17];
    let spacing = [1.0, 1.0, 0.5];
    let vol = constant_volume(dims, spacing, 0.7);
    let alpha = 0.05f32; // per reference distance = min spacing 0.5
    let colour = [0.8, 0.4, 0.2];
    let tf = TransferFunction::constant([colour[0], colour[1], colour[2], alpha]).unwrap();
    let sigma = -(1.0 - alpha as f64).ln() / 0.5;
    let size = 33;
    let centre = (size / 2) * size + size / 2;
    // along z: every plane lies in the box, P·Δ = L exactly
    let o = RenderOptions {
        view: [0.0, 0.0, 1.0],
        ..opts(RenderMethod::Slices, 50, size)
    };
    let img = render(vol.view(), &tf, &o).unwrap();
    let l = 16.0 * 0.5;
    let t = (-sigma * l).exp();
    let a = img[centre * 4 + 3] as f64;
    assert!((1.0 - a - t).abs() < 1e-5, "{} vs {t}", 1.0 - a);
    for c in 0..3 {
        assert!((img[centre * 4 + c] as f64 - colour[c] as f64 * a).abs() < 1e-5);
    }
    // oblique: the ray crosses the box through the centre; L = the chord length
    let view = [0.3, -0.5, 1.0];
    let n = (0.09f64 + 0.25 + 1.0).sqrt();
    let dir = [0.3 / n, -0.5 / n, 1.0 / n];
    let half = [4.0, 4.0, 4.0];
    let chord = 2.0
        * (0..3)
            .map(|k| half[k] / dir[k].abs())
            .fold(f64::INFINITY, f64::min);
    let t = (-sigma * chord).exp();
    for method in [RenderMethod::Slices, RenderMethod::RayMarch] {
        for proj in [
            Projection::Orthographic,
            Projection::Perspective { fov_deg: 20.0 },
        ] {
            let planes = 200;
            let o = RenderOptions {
                view,
                projection: proj,
                ..opts(method, planes, size)
            };
            let img = render(vol.view(), &tf, &o).unwrap();
            // the plane spacing Δ along the view axis; the error is at most one sample's
            // worth of extinction: |T − exp(−σL)| ≤ exp(−σL)·(exp(σΔ) − 1)
            let cam = Camera::new(view, None, proj, [size, size], vol.view().radius()).unwrap();
            let (near, far) = cam.depth_range(vol.view().half_extent());
            let delta = (far - near) / planes as f64;
            let bound = t * ((sigma * delta).exp() - 1.0) + 1e-5;
            let got = 1.0 - img[centre * 4 + 3] as f64;
            assert!(
                (got - t).abs() <= bound,
                "{method:?} {proj:?}: {got} vs {t} ± {bound}"
            );
        }
    }
}

#[test]
fn images_converge_as_planes_grow() {
    let vol = marschner_lobb(21).unwrap();
    let tf = TransferFunction::preset("mlobb").unwrap();
    let view = [0.4, -1.0, 0.6];
    let reference = render(
        vol.view(),
        &tf,
        &RenderOptions {
            view,
            ..opts(RenderMethod::Slices, 2048, 40)
        },
    )
    .unwrap();
    let errs: Vec<f64> = [8, 32, 128, 512]
        .iter()
        .map(|&p| {
            rmse(
                &render(
                    vol.view(),
                    &tf,
                    &RenderOptions {
                        view,
                        ..opts(RenderMethod::Slices, p, 40)
                    },
                )
                .unwrap(),
                &reference,
            )
        })
        .collect();
    assert!(errs.windows(2).all(|w| w[1] < w[0]), "{errs:?}");
    assert!(errs[3] < 0.01, "{errs:?}");
    // the ray marcher converges to the same image
    let rm = render(
        vol.view(),
        &tf,
        &RenderOptions {
            view,
            early_termination: 1.0,
            ..opts(RenderMethod::RayMarch, 2048, 40)
        },
    )
    .unwrap();
    assert!(rmse(&rm, &reference) < 0.005, "{}", rmse(&rm, &reference));
}

#[test]
fn zero_offsets_reproduce_plain_slicing_exactly() {
    let vol = marschner_lobb(17).unwrap();
    let tf = TransferFunction::preset("mlobb").unwrap();
    let o = RenderOptions {
        view: [1.0, -0.3, 0.2],
        ..opts(RenderMethod::Slices, 30, 36)
    };
    let plain = render(vol.view(), &tf, &o).unwrap();
    let cam = Camera::new(o.view, None, o.projection, o.size, vol.view().radius()).unwrap();
    let slicer = Slicer::new(vol.view(), &tf, cam, 30, Compositing::Float).unwrap();
    let delta = plane_spacing(vol.dims(), vol.spacing(), o.view, 30).unwrap();
    assert_eq!(delta, slicer.plane_spacing());
    for m in [2, 3] {
        let classes =
            ClassLayout::new(m, depth_offsets(DepthOffsets::Zero, m, 0).unwrap(), o.size).unwrap();
        let il = render_grids(classes.layout(), &slicer, Filter::Box).unwrap();
        assert_eq!(il, plain, "tile {m}");
        // the direct scatter is the box-filtered interleave when each pixel holds one sample
        assert_eq!(slicer.render_classes(&classes).unwrap(), plain, "tile {m}");
    }
    // with offsets too, the scatter equals the general interleaver
    // (m = 11: (i + ½)/m · m is not exactly i + ½ for every i; 2 planes: packets of one class)
    for (m, planes) in [(11, 30), (11, 2), (2, 2)] {
        let off = depth_offsets(DepthOffsets::BlueNoise, m, 4).unwrap();
        let classes = ClassLayout::new(m, off, [37, 29]).unwrap();
        let cam = Camera::new(o.view, None, o.projection, [37, 29], vol.view().radius()).unwrap();
        let slicer = Slicer::new(vol.view(), &tf, cam.clone(), planes, Compositing::Float).unwrap();
        let general = render_grids(classes.layout(), &slicer, Filter::Box).unwrap();
        assert_eq!(
            slicer.render_classes(&classes).unwrap(),
            general,
            "{m} {planes}"
        );
        let rm = RayMarcher::new(vol.view(), &tf, cam, planes, 0.999, Compositing::Float).unwrap();
        assert_eq!(
            rm.render_classes(&classes).unwrap(),
            render_grids(classes.layout(), &rm, Filter::Box).unwrap(),
            "{m} {planes}"
        );
    }
    // and non-zero offsets change the image
    let il = render(
        vol.view(),
        &tf,
        &RenderOptions {
            method: RenderMethod::Interleaved,
            ..o.clone()
        },
    )
    .unwrap();
    assert_ne!(il, plain);
}

#[test]
fn offsets_are_stratified_and_every_pixel_gets_one_class() {
    for kind in [
        DepthOffsets::Regular,
        DepthOffsets::Jittered,
        DepthOffsets::BlueNoise,
    ] {
        for m in [1, 2, 3, 4, 8] {
            let off = depth_offsets(kind, m, 7).unwrap();
            let n = m * m;
            let mut strata: Vec<usize> = off
                .iter()
                .map(|&d| (d * n as f64).floor() as usize)
                .collect();
            assert!(off.iter().all(|d| (0.0..1.0).contains(d)));
            strata.sort_unstable();
            assert_eq!(strata, (0..n).collect::<Vec<_>>(), "{kind:?} m={m}");
            let classes = ClassLayout::new(m, off, [13, 10]).unwrap();
            assert_eq!(classes.tile(), m);
            assert!(classes.layout().counts().iter().all(|&c| c == 1));
            // grid k is class (k mod m, k div m) with offset k, one sample per pixel centre
            for (g, i, j, d) in classes.classes() {
                assert_eq!(g.index, j * m + i);
                assert_eq!(g.extra, [d]);
                assert_eq!(d, classes.offsets()[g.index]);
                let p = g.position(0, 0);
                assert!((p[0] - (i as f64 + 0.5)).abs() < 1e-12);
                assert!((p[1] - (j as f64 + 0.5)).abs() < 1e-12);
            }
        }
    }
    // m = 2, farthest-point order: ranks 0 and 1 on a diagonal (the Bayer matrix up to symmetry)
    let r = depth_offsets(DepthOffsets::Regular, 2, 0).unwrap();
    let rank = |i: usize| (r[i] * 4.0) as usize;
    assert_eq!(rank(0) + rank(3), 1);
    assert_eq!(rank(1) + rank(2), 5);
    assert!(ClassLayout::new(2, vec![0.0; 3], [8, 8]).is_err());
    assert!(ClassLayout::new(2, vec![0.0, 0.5, 1.0, 0.25], [8, 8]).is_err());
    assert!(ClassLayout::new(2, vec![0.0, 0.5, -0.1, 0.25], [8, 8]).is_err());
    assert!(ClassLayout::new(0, vec![], [8, 8]).is_err());
    assert!(ClassLayout::new(MAX_TILE + 1, vec![0.0; (MAX_TILE + 1).pow(2)], [8, 8]).is_err());
    assert!(ClassLayout::new(MAX_TILE, vec![0.0; MAX_TILE.pow(2)], [8, 8]).is_ok());
}

#[test]
fn eight_bit_framebuffer_quantizes() {
    let vol = marschner_lobb(17).unwrap();
    let tf = TransferFunction::preset("mlobb").unwrap();
    let o = RenderOptions {
        compositing: Compositing::Bits8,
        ..opts(RenderMethod::Slices, 120, 24)
    };
    let img = render(vol.view(), &tf, &o).unwrap();
    assert!(img
        .iter()
        .all(|v| ((v * 255.0) - (v * 255.0).round()).abs() < 1e-3));
    let float = render(vol.view(), &tf, &opts(RenderMethod::Slices, 120, 24)).unwrap();
    // many thin samples are lost in 8 bits: the quantized image is darker on average
    let mean = |v: &[f32]| v.iter().skip(3).step_by(4).map(|&x| x as f64).sum::<f64>();
    assert!(mean(&img) < mean(&float));
}

#[test]
fn synthetic_volumes() {
    let ml = marschner_lobb(41).unwrap();
    assert_eq!(ml.dims(), [41, 41, 41]);
    // at the centre r = 0: ρ = (1 + α·2) / (2(1 + α)) = 0.6
    assert!((ml.view().voxel(20, 20, 20) - 0.6).abs() < 1e-6);
    let VoxelSlice::F32(d) = ml.voxels() else {
        panic!("synthetic volumes are float32")
    };
    assert!(d.iter().all(|v| (0.0..=1.0).contains(v)));
    let ph = phantom(65).unwrap();
    let v = ph.view();
    assert_eq!(v.voxel(0, 0, 0), 0.0); // air
    assert!((v.voxel(32, 32, 32) - 0.2).abs() < 1e-6); // brain
                                                       // the skull at the back, y in [−0.92, −0.8924]: voxel j = 3 (y = −0.906 ± 1/128) is bone
    assert_eq!(v.voxel(32, 3, 32), 1.0);
    assert_eq!(v.voxel(32, 1, 32), 0.0);
    assert!(marschner_lobb(1).is_err());
}

/// Empty-space skipping is exact: no sample with non-zero opacity lies in a block marked empty,
/// and some blocks are empty (otherwise the test would not test anything).
#[test]
fn occupancy_never_hides_a_visible_sample() {
    use super::occupancy::BlockRanges;
    let vol = marschner_lobb(29).unwrap();
    let view = vol.view();
    let lut = TransferFunction::preset("mlobb").unwrap().lut(1.0);
    let occ = BlockRanges::new(&view).occupancy(view.lut_map(), |i| lut[i][3]);
    assert!(
        occ.fraction() > 0.05 && occ.fraction() < 0.95,
        "{}",
        occ.fraction()
    );
    let mut hidden_empty = 0;
    for i in 0..200_000u64 {
        let u = [0, 1, 2].map(|a| (crate::rng::uniform(5, 1, i, a) * 28.0) as f32);
        let v = view.sample_index(u).unwrap();
        let visible = lut[super::tf::lut_index(v)][3] > 0.0;
        if visible {
            assert!(
                occ.visible(u, &view),
                "sample at {u:?} (value {v}) is visible but its block is marked empty"
            );
        } else if !occ.visible(u, &view) {
            hidden_empty += 1;
        }
    }
    assert!(hidden_empty > 1000);
}

/// Skipping empty blocks and clipping rays to the visible blocks change no pixel: the images
/// equal those rendered with ranges that mark every block visible (no skipping at all).
#[test]
fn empty_space_skipping_is_exact() {
    let vol = phantom(40).unwrap();
    let v = vol.view();
    let blocks = BlockRanges::block_dims(v.dims());
    let all =
        BlockRanges::from_ranges(v.dims(), vec![(0.0, 1.0); blocks.iter().product()]).unwrap();
    let tf = TransferFunction::preset("phantom").unwrap();
    for method in [
        RenderMethod::Slices,
        RenderMethod::Interleaved,
        RenderMethod::RayMarch,
    ] {
        for proj in [
            Projection::Orthographic,
            Projection::Perspective { fov_deg: 35.0 },
        ] {
            for compositing in [Compositing::Float, Compositing::Bits8] {
                let o = RenderOptions {
                    view: [0.4, -1.0, 0.3],
                    projection: proj,
                    compositing,
                    ..opts(method, 50, 40)
                };
                let fast = render(v, &tf, &o).unwrap();
                let slow = render_with(v, &all, &tf, &o).unwrap();
                assert_eq!(fast, slow, "{method:?} {proj:?} {compositing:?}");
            }
        }
    }
    // the phantom's air is skipped: the visible blocks are a strict subset
    let lut = tf.lut(1.0);
    assert!(
        BlockRanges::new(&v)
            .occupancy(v.lut_map(), |i| lut[i][3])
            .fraction()
            < 0.9
    );
    assert!(BlockRanges::from_ranges(v.dims(), vec![(0.0, 1.0); 3]).is_err());
}

/// Renders of every mode of both renderers (interleaved 3 × 3 tile, image rows that are no
/// multiple of the packet width, a volume with empty blocks to skip and one without), with
/// the renderers built by `slicer` and `marcher`.
/// Every image of `got` bit-identical to the one of the same mode in `want`.
fn assert_same_images(got: &[(String, Vec<f32>)], want: &[(String, Vec<f32>)], what: &str) {
    assert_eq!(got.len(), want.len(), "{what}: number of images");
    for ((name, got), (_, want)) in got.iter().zip(want) {
        let same = got.len() == want.len()
            && got
                .iter()
                .zip(want)
                .all(|(a, b)| a.to_bits() == b.to_bits());
        assert!(same, "{what}: {name}");
    }
}

fn mode_images(
    path: crate::wide::SimdPath,
    slicer: impl Fn(&Slicer<'_>, &ClassLayout, bool, bool) -> Vec<f32>,
    marcher: impl Fn(&RayMarcher<'_>, &ClassLayout, bool) -> Vec<f32>,
) -> Vec<(String, Vec<f32>)> {
    let size = [37, 29];
    let offsets = depth_offsets(DepthOffsets::BlueNoise, 3, 1).unwrap();
    let classes = ClassLayout::new(3, offsets, size).unwrap();
    let mut out = Vec::new();
    let volumes = [
        (
            marschner_lobb(29).unwrap(),
            TransferFunction::preset("mlobb").unwrap(),
        ),
        (
            phantom(40).unwrap(),
            TransferFunction::preset("phantom").unwrap(),
        ),
    ];
    for ((pname, projection), (vol, tf)) in [
        ("ortho", Projection::Orthographic),
        ("persp", Projection::Perspective { fov_deg: 40.0 }),
    ]
    .into_iter()
    .flat_map(|p| volumes.iter().map(move |v| (p, v)))
    {
        let cam = Camera::new(
            [0.4, -1.0, 0.3],
            None,
            projection,
            size,
            vol.view().radius(),
        )
        .unwrap();
        // 41 planes: packets of all classes; 4: planes far apart, packets of one class
        for planes in [41, 4] {
            for (cname, c) in [("float", Compositing::Float), ("bits8", Compositing::Bits8)] {
                let q8 = c == Compositing::Bits8;
                let s = Slicer::new(vol.view(), tf, cam.clone(), planes, c)
                    .unwrap()
                    .with_path(path);
                let persp = projection != Projection::Orthographic;
                out.push((
                    format!("slices {pname} {cname} {planes}"),
                    slicer(&s, &classes, q8, persp),
                ));
                let m = RayMarcher::new(vol.view(), tf, cam.clone(), planes, 0.9, c)
                    .unwrap()
                    .with_path(path);
                out.push((
                    format!("raymarch {pname} {cname} {planes}"),
                    marcher(&m, &classes, q8),
                ));
            }
        }
    }
    out
}

#[test]
fn every_simd_path_renders_what_the_portable_path_renders() {
    let render = |path: crate::wide::SimdPath| {
        mode_images(
            path,
            |s, c, _, _| s.render_classes(c).unwrap(),
            |m, c, _| m.render_classes(c).unwrap(),
        )
    };
    let want = render(crate::wide::SimdPath::Portable);
    assert!(want.iter().all(|(_, img)| img.iter().any(|&v| v > 0.0)));
    for path in crate::wide::SimdPath::available() {
        assert_same_images(&render(path), &want, &path.to_string());
    }
}

#[test]
fn a_packet_lane_equals_its_ray_rendered_alone() {
    use crate::watch::Watch;
    // reference: every ray set up and rendered in a one-lane packet of its own
    let path = crate::wide::SimdPath::current();
    let alone = mode_images(
        path,
        |s, c, q8, persp| {
            let f = s.fetch();
            s.geo
                .render_classes(c, Watch::none(), &|pos, o, out| {
                    for ((p, o), px) in pos.iter().zip(o).zip(out.iter_mut()) {
                        let (p, o) = (std::slice::from_ref(p), std::slice::from_ref(o));
                        let px = std::slice::from_mut(px);
                        // the ray set up and rendered alone
                        if let Some((r, o)) = s.geo.packet::<1>(p, o, px) {
                            s.composite::<1>(&f, &r, &o, q8, persp, px);
                        }
                    }
                })
                .unwrap()
        },
        |m, c, q8| {
            let f = m.fetch();
            m.geo
                .render_classes(c, Watch::none(), &|pos, o, out| {
                    for ((p, o), px) in pos.iter().zip(o).zip(out.iter_mut()) {
                        let (p, o) = (std::slice::from_ref(p), std::slice::from_ref(o));
                        let px = std::slice::from_mut(px);
                        // the ray set up and rendered alone
                        if let Some((r, o)) = m.geo.packet::<1>(p, o, px) {
                            m.march::<1>(&f, &r, &o, q8, px);
                        }
                    }
                })
                .unwrap()
        },
    );
    let packets = mode_images(
        path,
        |s, c, _, _| s.render_classes(c).unwrap(),
        |m, c, _| m.render_classes(c).unwrap(),
    );
    assert_same_images(&packets, &alone, "packets against rays alone");
}

#[test]
fn prefetching_never_changes_an_image() {
    use super::lanes::LANES;
    use crate::watch::Watch;
    // the packets rendered with prefetch offsets from none to far outside the volume
    let path = crate::wide::SimdPath::current();
    let render = |off: Option<isize>| {
        mode_images(
            path,
            |s, c, q8, persp| {
                let f = match off {
                    Some(o) => s.fetch().with_prefetch(o),
                    None => s.fetch(),
                };
                s.geo
                    .render_classes(c, Watch::none(), &|pos, o, out| {
                        if let Some((r, o)) = s.geo.packet::<LANES>(pos, o, out) {
                            s.composite::<LANES>(&f, &r, &o, q8, persp, out);
                        }
                    })
                    .unwrap()
            },
            |m, c, q8| {
                let f = match off {
                    Some(o) => m.fetch().with_prefetch(o),
                    None => m.fetch(),
                };
                m.geo
                    .render_classes(c, Watch::none(), &|pos, o, out| {
                        if let Some((r, o)) = m.geo.packet::<LANES>(pos, o, out) {
                            m.march::<LANES>(&f, &r, &o, q8, out);
                        }
                    })
                    .unwrap()
            },
        )
    };
    let want = render(None);
    assert!(want.iter().all(|(_, img)| img.iter().any(|&v| v > 0.0)));
    for off in [0, 1, -7_777, 1 << 40, isize::MAX, isize::MIN] {
        assert_same_images(&render(Some(off)), &want, &format!("prefetch offset {off}"));
    }
}

#[test]
fn the_prefetch_offset_is_the_neighbouring_rays_voxels() {
    use super::geometry::Geometry;
    use super::lanes::{prefetch_offset, PREFETCH_COLUMNS};
    // seen along -y, image columns run along x: the rays PREFETCH_COLUMNS to the right read
    // the voxels that many pixels (in voxels of the x spacing) away along x
    let dims = [40, 30, 20];
    let spacing = [0.5, 1.0, 2.0];
    let vol = constant_volume(dims, spacing, 0.5);
    for (view, up) in [
        ([0.0, -1.0, 0.0], [0.0, 0.0, -1.0]),
        ([0.0, 1.0, 0.0], [0.0, 0.0, 1.0]),
    ] {
        let cam = Camera::new(
            view,
            Some(up),
            Projection::Orthographic,
            [64, 48],
            vol.view().radius(),
        )
        .unwrap();
        let geo = Geometry::new(vol.view(), cam.clone(), 10).unwrap();
        // the world distance between the rays of neighbouring columns
        let r = geo.index_rays::<2>(&[[10.5, 20.5], [11.5, 20.5]]);
        let per_column = (r.a[0][1] - r.a[0][0]) * spacing[0];
        assert!(per_column.abs() > 0.0 && r.a[1][1] == r.a[1][0] && r.a[2][1] == r.a[2][0]);
        let want = (PREFETCH_COLUMNS * per_column / spacing[0]).round() as isize;
        assert_eq!(prefetch_offset(&geo), want, "{view:?}");
    }
}

/// Leaving out the rays outside the footprint of the visible blocks changes no pixel: every
/// renderer, projection and tile gives the image it gives with every ray set up, on a
/// volume whose visible blocks are a small part of the box and on one with none visible;
/// and the footprint does leave rays out.
#[test]
fn rays_outside_the_footprint_are_black_as_set_up() {
    let vol = phantom(40).unwrap();
    let v = vol.view();
    let size = [45, 38];
    let tfs = [
        TransferFunction::preset("phantom").unwrap(),
        // only the brightest features: a few blocks near the centre
        TransferFunction::new(vec![
            [0.0, 1.0, 1.0, 1.0, 0.0],
            [0.45, 1.0, 0.8, 0.3, 0.0],
            [0.6, 1.0, 0.8, 0.3, 0.3],
        ])
        .unwrap(),
        TransferFunction::constant([1.0, 1.0, 1.0, 0.0]).unwrap(),
        // every block visible: the rays near the box's edges give colour
        TransferFunction::constant([1.0, 1.0, 1.0, 0.05]).unwrap(),
    ];
    let mut culled = 0usize;
    for (ti, tf) in tfs.iter().enumerate() {
        for (view, up) in [
            ([0.0, -1.0, 0.0], Some([0.0, 0.0, -1.0])),
            ([0.4, -1.0, 0.3], None),
            ([-0.7, 0.2, 0.9], None),
        ] {
            for projection in [
                Projection::Orthographic,
                Projection::Perspective { fov_deg: 35.0 },
                Projection::Perspective { fov_deg: 120.0 },
            ] {
                let cam = Camera::new(view, up, projection, size, v.radius()).unwrap();
                for (m, planes) in [(1, 30), (2, 41), (3, 4)] {
                    let offsets = depth_offsets(DepthOffsets::BlueNoise, m, 3).unwrap();
                    let classes = ClassLayout::new(m, offsets, size).unwrap();
                    let what = format!("tf {ti} {view:?} {projection:?} tile {m}");
                    let mut s =
                        Slicer::new(v, tf, cam.clone(), planes, Compositing::Float).unwrap();
                    let fast = s.render_classes(&classes).unwrap();
                    s.geo.cull = false;
                    assert_eq!(fast, s.render_classes(&classes).unwrap(), "slices {what}");
                    let mut r =
                        RayMarcher::new(v, tf, cam.clone(), planes, 0.95, Compositing::Bits8)
                            .unwrap();
                    let fast = r.render_classes(&classes).unwrap();
                    r.geo.cull = false;
                    assert_eq!(fast, r.render_classes(&classes).unwrap(), "raymarch {what}");
                    // the positions the footprint leaves out
                    r.geo.cull = true;
                    let foot = r.geo.footprint();
                    culled += classes
                        .classes()
                        .flat_map(|(g, ..)| {
                            (0..g.size[1])
                                .flat_map(move |b| (0..g.size[0]).map(move |a| g.position(a, b)))
                        })
                        .filter(|&p| !geometry::within(foot, p))
                        .count();
                    if ti == 2 {
                        assert!(foot[0] > foot[1], "nothing is visible: {what}");
                    }
                }
            }
        }
    }
    assert!(culled > 0);
}

/// Every ray that meets the visible blocks passes through the footprint, over a grid of
/// image positions finer than the pixels and reaching past the image.
#[test]
fn the_footprint_holds_every_ray_that_meets_the_visible_blocks() {
    let vol = phantom(40).unwrap();
    let v = vol.view();
    let tf = TransferFunction::new(vec![
        [0.0, 1.0, 1.0, 1.0, 0.0],
        [0.45, 1.0, 0.8, 0.3, 0.0],
        [0.6, 1.0, 0.8, 0.3, 0.3],
    ])
    .unwrap();
    for (view, projection) in [
        ([0.0, -1.0, 0.0], Projection::Orthographic),
        ([0.4, -1.0, 0.3], Projection::Orthographic),
        ([0.4, -1.0, 0.3], Projection::Perspective { fov_deg: 60.0 }),
    ] {
        let cam = Camera::new(view, None, projection, [30, 20], v.radius()).unwrap();
        let s = Slicer::new(v, &tf, cam, 20, Compositing::Float).unwrap();
        let foot = s.geo.footprint();
        let (mut hits, mut inside) = (0, 0);
        for i in -40..=160 {
            for j in -40..=120 {
                let p = [i as f64 * 0.25, j as f64 * 0.25];
                let r = s.geo.index_rays::<1>(&[p]);
                let within = geometry::within(foot, p);
                assert!(
                    r.hit[0] == 0 || within,
                    "{view:?} {projection:?}: {p:?} hits outside"
                );
                hits += usize::from(r.hit[0] != 0);
                inside += usize::from(within);
            }
        }
        // a footprint of a few pixels' margin around the hits, not the whole image
        assert!(
            hits > 0 && inside < 201 * 161 / 2,
            "{view:?}: {hits} hits, {inside} inside"
        );
    }
}

/// The lookup tables kept across renders are those of their control points and ratio, bit
/// for bit: asked in an order that reuses, misses and evicts entries (points that differ in
/// one value or only in the sign of a zero, ratios that differ in the last bit), every
/// table equals the one computed afresh.
#[test]
fn kept_lookup_tables_are_those_of_their_inputs() {
    let a = TransferFunction::preset("ct-skin-bone").unwrap();
    let b =
        TransferFunction::new(vec![[0.0, 0.0, 0.0, 0.0, 0.0], [1.0, 1.0, 0.5, 0.25, 0.5]]).unwrap();
    let b_signed =
        TransferFunction::new(vec![[0.0, -0.0, 0.0, 0.0, 0.0], [1.0, 1.0, 0.5, 0.25, 0.5]])
            .unwrap();
    let mut c_points = a.points().to_vec();
    c_points[3][4] = 0.005;
    let c = TransferFunction::new(c_points).unwrap();
    let r = 4.25f64;
    let ratios = [r, f64::from_bits(r.to_bits() + 1), 1.0, 0.5, 3.0];
    let tfs = [&a, &b, &b_signed, &c];
    assert_ne!(
        b_signed.lut_of(1.0)[0][0].to_bits(),
        b.lut_of(1.0)[0][0].to_bits()
    );
    let bits = |l: &[[f32; 4]]| l.iter().flatten().map(|v| v.to_bits()).collect::<Vec<_>>();
    for round in 0..3 {
        for (i, tf) in tfs.iter().enumerate() {
            for (j, &ratio) in ratios.iter().enumerate() {
                // more keys than are kept: later rounds find some and miss others
                if (i + j + round) % 2 == 0 {
                    assert_eq!(
                        bits(&tf.lut(ratio)),
                        bits(&tf.lut_of(ratio)),
                        "tf {i} ratio {j}"
                    );
                }
            }
            assert_eq!(
                bits(&tf.extinction_lut()),
                bits(&tf.extinction_lut_of()),
                "tf {i}"
            );
        }
    }
}

/// The occupancy kept with a volume's block ranges is that of the map and the opacities it
/// is asked for: alternating windows and transfer functions, every answer equals the one
/// computed afresh; renders that share ranges over windows and transfer functions equal
/// renders with ranges of their own.
#[test]
fn kept_occupancies_are_those_of_their_window_and_opacities() {
    let p = phantom(57).unwrap();
    let VoxelSlice::F32(d) = p.voxels() else {
        unreachable!()
    };
    let voxels: Vec<u16> = d.iter().map(|v| (v * 3000.0).round() as u16).collect();
    let windows = [[0.0, 3000.0], [0.0, 1500.0], [200.0, 3000.0]];
    let vols: Vec<Volume> = windows
        .iter()
        .map(|&w| Volume::from_voxels(p.dims(), [1.0; 3], Voxels::U16(voxels.clone()), w).unwrap())
        .collect();
    let shared = BlockRanges::new(&vols[0].view());
    let tfs = [
        TransferFunction::preset("phantom").unwrap(),
        // the brightest values only: few blocks, and fewer or more under the other windows
        TransferFunction::new(vec![
            [0.0, 1.0, 1.0, 1.0, 0.0],
            [0.55, 1.0, 0.8, 0.3, 0.0],
            [0.7, 1.0, 0.8, 0.3, 0.3],
        ])
        .unwrap(),
    ];
    let mut seen = Vec::new();
    for round in 0..2 {
        for (wi, vol) in vols.iter().enumerate() {
            for (ti, tf) in tfs.iter().enumerate() {
                let v = vol.view();
                let lut = tf.lut_of(0.5 + round as f64);
                let got = shared.occupancy(v.lut_map(), |i| lut[i][3]);
                let want = shared.occupancy_of(v.lut_map(), |i| lut[i][3] > 0.0);
                assert_eq!(got.parts(), want.parts(), "window {wi} tf {ti}");
                seen.push(want.parts().1.to_vec());
                for method in [RenderMethod::Slices, RenderMethod::RayMarch] {
                    let o = RenderOptions {
                        view: [0.4, -1.0, 0.3],
                        ..opts(method, 20, 20)
                    };
                    let own = BlockRanges::new(&v);
                    assert_eq!(
                        render_with(v, &shared, tf, &o).unwrap(),
                        render_with(v, &own, tf, &o).unwrap(),
                        "window {wi} tf {ti} {method:?}"
                    );
                }
            }
        }
    }
    // the windows and transfer functions do give different occupancies
    seen.sort();
    seen.dedup();
    assert!(seen.len() >= 3, "{} occupancies", seen.len());
}

/// Multiplying by [`exact_recip`](super::geometry::exact_recip) of a power of two gives the
/// bits of dividing by it, for every exponent and for quotients of every size (subnormal,
/// overflowing, signed zero); no other divisor has one.
#[test]
fn exact_reciprocals_divide_bit_for_bit() {
    use super::geometry::exact_recip;
    let xs = [
        0.0,
        -0.0,
        1.0,
        -3.75,
        0.1,
        255.5,
        -1e-310,
        f64::MIN_POSITIVE * 1.5,
        5e-324,
        1.7976931348623157e308,
        -123_456.789,
        f64::INFINITY,
    ];
    for k in -1022..=1023 {
        for d in [2f64.powi(k), -(2f64.powi(k))] {
            let r = exact_recip(d).unwrap_or_else(|| panic!("2^{k} has an exact reciprocal"));
            for x in xs {
                assert_eq!((x * r).to_bits(), (x / d).to_bits(), "{x} / {d}");
            }
        }
    }
    for d in [
        3.0,
        0.7,
        1.0 + f64::EPSILON,
        2.0 - f64::EPSILON,
        0.0,
        -0.0,
        5e-324,
        f64::MIN_POSITIVE / 2.0,
        f64::INFINITY,
        f64::NAN,
    ] {
        assert_eq!(exact_recip(d), None, "{d}");
    }
}
