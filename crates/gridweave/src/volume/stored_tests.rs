//! Voxels in their stored type: the renderers interpolate the stored values and map the result
//! to the LUT index through the window, which equals interpolating the normalised values up to
//! f32 rounding (the map is affine). Checked against an f64 reference per lane on every SIMD
//! path, and image by image against f32 volumes holding the same values.
use super::fetch::Fetch;
use super::lanes::LANES;
use super::*;
use crate::wide::SimdPath;

const DIMS: [usize; 3] = [13, 11, 9];

fn n() -> usize {
    DIMS.iter().product()
}

/// Uniform integers in [lo, hi] from the counter-based generator.
fn ints(seed: u64, lo: i64, hi: i64) -> Vec<i64> {
    (0..n() as u64)
        .map(|i| lo + (crate::rng::uniform(seed, 0, i, 0) * (hi - lo + 1) as f64) as i64)
        .map(|v| v.min(hi))
        .collect()
}

/// Test volumes of every stored type, each with its data range as the window and with a
/// narrower window (values outside it clamp to the LUT's ends).
fn volumes() -> Vec<(&'static str, Volume)> {
    let u8s: Vec<u8> = ints(1, 0, 255).into_iter().map(|v| v as u8).collect();
    let u16s: Vec<u16> = ints(2, 0, 65535).into_iter().map(|v| v as u16).collect();
    let i16s: Vec<i16> = ints(3, -32768, 32767)
        .into_iter()
        .map(|v| v as i16)
        .collect();
    let f32s: Vec<f32> = (0..n() as u64)
        .map(|i| (crate::rng::uniform(4, 0, i, 0) * 10.0 - 3.0) as f32)
        .collect();
    let mk = |v: Voxels, w: [f64; 2]| Volume::from_voxels(DIMS, [1.0, 1.5, 2.0], v, w).unwrap();
    vec![
        ("uint8", mk(Voxels::U8(u8s.clone()), [0.0, 255.0])),
        ("uint8 window", mk(Voxels::U8(u8s), [40.0, 200.0])),
        ("uint16", mk(Voxels::U16(u16s.clone()), [0.0, 65535.0])),
        ("uint16 window", mk(Voxels::U16(u16s), [1000.0, 4095.0])),
        ("int16", mk(Voxels::I16(i16s.clone()), [-32768.0, 32767.0])),
        ("int16 window", mk(Voxels::I16(i16s), [-1024.0, 3071.0])),
        ("float32", mk(Voxels::F32(f32s.clone()), [-3.0, 7.0])),
        ("float32 window", mk(Voxels::F32(f32s), [0.25, 1.5])),
    ]
}

/// The interpolated stored values and LUT indices of one packet of positions `u`, on `path`,
/// read through the renderers' per-sample fetch (with a LUT whose entry i holds i).
fn fetch_packet(
    vol: &VolumeView<'_>,
    path: SimdPath,
    u: &[[f32; LANES]; 3],
) -> ([f32; LANES], [f32; LANES]) {
    let lut: Vec<[f32; 4]> = (0..LUT_SIZE).map(|i| [i as f32, 0.0, 0.0, 1.0]).collect();
    let occ = BlockRanges::new(vol).occupancy(vol.lut_map(), |_| 1.0);
    let f = Fetch::new(vol, &occ, &lut);
    crate::wide_dispatch!(
        path,
        (f: &Fetch<'_> = &f, u: &[[f32; LANES]; 3] = u) -> ([f32; LANES], [f32; LANES]) {
            let (c, t) = f.cells(u);
            let v = f.interpolate(&c, &t);
            (v, f.lut(&v)[0])
        }
    )
}

/// The f64 reference at position `u` (inside the box): trilinear interpolation of the stored
/// values in f64 and its normalised value's LUT position (v − low)/(high − low)·(N − 1) + ½.
fn reference(vol: &VolumeView<'_>, u: [f32; 3]) -> (f64, f64) {
    let d = vol.dims();
    let mut c = [0usize; 3];
    let mut t = [0f64; 3];
    for a in 0..3 {
        let f = u[a] as f64;
        c[a] = (f.floor() as usize).min(d[a] - 2);
        t[a] = f - c[a] as f64;
    }
    let at = |i: usize, j: usize, k: usize| vol.voxel(c[0] + i, c[1] + j, c[2] + k) as f64;
    let lerp = |p: f64, q: f64, t: f64| p + t * (q - p);
    let x = |j, k| lerp(at(0, j, k), at(1, j, k), t[0]);
    let v = lerp(
        lerp(x(0, 0), x(1, 0), t[1]),
        lerp(x(0, 1), x(1, 1), t[1]),
        t[2],
    );
    let [lo, hi] = vol.window();
    (v, (v - lo) / (hi - lo) * (LUT_SIZE - 1) as f64 + 0.5)
}

/// The error bound of an interpolated stored value of a volume whose largest |voxel| is `m`:
/// three levels of lerps, each adding at most 5 roundings of magnitude ≤ 2m (the propagated
/// error of p + t·(q − p) is at most that of its inputs).
fn value_bound(m: f64) -> f64 {
    15.0 * (f32::EPSILON as f64 / 2.0) * m
}

/// Checks one lane's interpolated value `val` and LUT index `idx` at position `u` against the
/// f64 reference: the value within `value_err`, the index the reference's except within
/// rounding of an entry boundary, where it may be the neighbour. Returns whether it was such a
/// near case.
fn check_lane(
    what: &str,
    vol: &VolumeView<'_>,
    u: [f32; 3],
    val: f32,
    idx: f32,
    value_err: f64,
) -> bool {
    let eps = f32::EPSILON as f64 / 2.0;
    let [lo, hi] = vol.window();
    let scale = (LUT_SIZE - 1) as f64 / (hi - lo);
    let offset = 0.5 - lo * scale;
    let (rv, rpos) = reference(vol, u);
    assert!(
        (val as f64 - rv).abs() <= value_err,
        "{what} at {u:?}: {val} against {rv}"
    );
    // the f32 map v·scale + offset: the value's error times the scale, and a few roundings of
    // the position's magnitude (scale and offset rounded to f32, the product, the sum)
    let pos_err =
        value_err * scale + 4.0 * eps * (rv.abs() * scale + offset.abs() + LUT_SIZE as f64);
    let want = rpos.floor().clamp(0.0, (LUT_SIZE - 1) as f64);
    let got = idx as f64;
    // (beyond the table's ends the index clamps: no boundary there)
    let inside = rpos > -pos_err && rpos < (LUT_SIZE - 1) as f64 + pos_err;
    if !inside || (rpos - rpos.round()).abs() > pos_err {
        assert_eq!(got, want, "{what} at {u:?}: position {rpos}");
        false
    } else {
        assert!(
            (got - want).abs() <= 1.0,
            "{what} at {u:?}: position {rpos}"
        );
        true
    }
}

#[test]
fn stored_values_interpolate_as_the_f64_reference_in_every_lane_on_every_path() {
    for (name, vol) in volumes() {
        let v = vol.view();
        let m = (0..n())
            .map(|i| v.voxels().get(i).abs() as f64)
            .fold(0.0, f64::max);
        let value_err = value_bound(m);
        let (mut exact, mut near) = (0usize, 0usize);
        let mut first: Option<Vec<[f32; LANES]>> = None;
        for path in SimdPath::available() {
            let mut got_all = Vec::new();
            for p in 0..64u64 {
                let mut u = [[0f32; LANES]; 3];
                for (a, ua) in u.iter_mut().enumerate() {
                    for (l, x) in ua.iter_mut().enumerate() {
                        let r = crate::rng::uniform(9, p, l as u64, a as u64);
                        *x = (r * (DIMS[a] - 1) as f64) as f32;
                    }
                }
                // some lanes on voxel centres and on the box's far faces
                u[0][3] = (DIMS[0] - 1) as f32;
                u[1][5] = (DIMS[1] - 1) as f32;
                u[2][7] = (DIMS[2] - 1) as f32;
                u[0][9] = 4.0;
                // and one near the far corner: the last cell, whose 8-bit pairs are read from
                // the volume's last four bytes
                for (a, ua) in u.iter_mut().enumerate() {
                    ua[11] = (DIMS[a] - 1) as f32 - 0.25 * (p % 4) as f32;
                }
                let (val, idx) = fetch_packet(&v, path, &u);
                got_all.push(val);
                got_all.push(idx);
                for l in 0..LANES {
                    let ul = [u[0][l], u[1][l], u[2][l]];
                    let what = format!("{name} {path} lane {l}");
                    if check_lane(&what, &v, ul, val[l], idx[l], value_err) {
                        near += 1;
                    } else {
                        exact += 1;
                    }
                }
            }
            // every path gives the same bits as the first (portable is among them)
            match &first {
                None => first = Some(got_all),
                Some(f) => assert!(
                    f.iter()
                        .flatten()
                        .zip(got_all.iter().flatten())
                        .all(|(a, b)| a.to_bits() == b.to_bits()),
                    "{name}: {path} differs"
                ),
            }
        }
        // the boundary cases are rare (a fraction of about 2·pos_err of the positions inside
        // the table, at most 1.2 % here): the test compares indices, it does not excuse them
        assert!(
            near * 20 < exact,
            "{name}: {near} near a boundary, {exact} exact"
        );
    }
}

/// The phantom quantised to a stored type: `q(v)` of each normalised value, with `window`.
fn quantised(n: usize, kind: &str) -> Volume {
    let p = phantom(n).unwrap();
    let VoxelSlice::F32(d) = p.voxels() else {
        unreachable!()
    };
    let (voxels, window) = match kind {
        "uint8" => (
            Voxels::U8(d.iter().map(|v| (v * 255.0).round() as u8).collect()),
            [0.0, 255.0],
        ),
        "uint16" => (
            Voxels::U16(d.iter().map(|v| (v * 3272.0).round() as u16).collect()),
            [0.0, 3272.0],
        ),
        "int16" => (
            Voxels::I16(
                d.iter()
                    .map(|v| (v * 3000.0 - 1000.0).round() as i16)
                    .collect(),
            ),
            [-1000.0, 2000.0],
        ),
        _ => unreachable!(),
    };
    Volume::from_voxels(p.dims(), [1.0, 1.0, 1.5], voxels, window).unwrap()
}

/// The same values and window as f32 (exact: 16-bit integers are f32 values).
fn as_f32(vol: &Volume) -> Volume {
    let v = vol.voxels();
    let d = (0..v.len()).map(|i| v.get(i)).collect();
    Volume::from_voxels(vol.dims(), vol.spacing(), Voxels::F32(d), vol.window()).unwrap()
}

/// Every renderer mode on `path`: slicing and ray marching, orthographic and perspective, float
/// and 8-bit compositing, interleaved over a 2 × 2 tile.
fn images(vol: &VolumeView<'_>, path: SimdPath) -> Vec<(String, Vec<f32>)> {
    let size = [35, 27];
    let tf = TransferFunction::preset("phantom").unwrap();
    let classes = ClassLayout::new(
        2,
        depth_offsets(DepthOffsets::BlueNoise, 2, 3).unwrap(),
        size,
    )
    .unwrap();
    let mut out = Vec::new();
    for (pname, projection) in [
        ("ortho", Projection::Orthographic),
        ("persp", Projection::Perspective { fov_deg: 40.0 }),
    ] {
        let cam = Camera::new([0.4, -1.0, 0.3], None, projection, size, vol.radius()).unwrap();
        for c in [Compositing::Float, Compositing::Bits8] {
            let s = Slicer::new(*vol, &tf, cam.clone(), 47, c)
                .unwrap()
                .with_path(path);
            out.push((
                format!("slices {pname} {c:?}"),
                s.render_classes(&classes).unwrap(),
            ));
            let m = RayMarcher::new(*vol, &tf, cam.clone(), 47, 0.95, c)
                .unwrap()
                .with_path(path);
            out.push((
                format!("raymarch {pname} {c:?}"),
                m.render_classes(&classes).unwrap(),
            ));
        }
    }
    out
}

/// The paired 32-bit reads of integer voxels give, bit for bit, the images of f32 voxels with
/// the same values and window, on every SIMD path (the f32 path is checked against the f64
/// reference above and across paths in the renderer tests).
#[test]
fn integer_volumes_render_as_f32_volumes_of_the_same_values() {
    for kind in ["uint8", "uint16", "int16"] {
        let vol = quantised(36, kind);
        let f = as_f32(&vol);
        for path in SimdPath::available() {
            let (got, want) = (images(&vol.view(), path), images(&f.view(), path));
            for ((name, g), (_, w)) in got.iter().zip(&want) {
                assert!(w.iter().any(|&v| v > 0.0), "{kind} {name}: an empty image");
                let same = g.iter().zip(w).all(|(a, b)| a.to_bits() == b.to_bits());
                assert!(same, "{kind} {path} {name}");
            }
        }
    }
}

/// Empty-space skipping on stored values is exact: the images equal those rendered with ranges
/// that mark every block visible.
#[test]
fn empty_space_skipping_is_exact_on_stored_values() {
    let tf = TransferFunction::preset("phantom").unwrap();
    for kind in ["uint8", "uint16", "int16"] {
        let vol = quantised(40, kind);
        let v = vol.view();
        let blocks = BlockRanges::block_dims(v.dims());
        let all =
            BlockRanges::from_ranges(v.dims(), vec![(-32768.0, 65535.0); blocks.iter().product()])
                .unwrap();
        let lut = tf.lut(1.0);
        let occ = BlockRanges::new(&v).occupancy(v.lut_map(), |i| lut[i][3]);
        assert!(occ.fraction() < 0.9, "{kind}: nothing to skip");
        for method in [RenderMethod::Interleaved, RenderMethod::RayMarch] {
            let o = RenderOptions {
                method,
                planes: 50,
                size: [40, 40],
                view: [0.4, -1.0, 0.3],
                ..RenderOptions::default()
            };
            let fast = render(v, &tf, &o).unwrap();
            let slow = render_with(v, &all, &tf, &o).unwrap();
            assert_eq!(fast, slow, "{kind} {method:?}");
        }
    }
}

#[test]
fn stored_volumes_check_their_window_and_need_no_scan() {
    let d = || Voxels::U16(vec![7; 8]);
    for w in [
        [1.0, 1.0],
        [2.0, 1.0],
        [f64::NAN, 1.0],
        [0.0, f64::INFINITY],
        [1e-300, 2e-300],
        [0.0, 1e-40],
    ] {
        assert!(
            Volume::from_voxels([2, 2, 2], [1.0; 3], d(), w).is_err(),
            "{w:?}"
        );
    }
    let v = Volume::from_voxels([2, 2, 2], [1.0; 3], d(), [0.0, 14.0]).unwrap();
    assert_eq!(v.view().normalised().as_ref(), &[0.5f32; 8]);
    assert!(v.view_with_spacing([1.0, 0.0, 1.0]).is_err());
    assert_eq!(
        v.view_with_spacing([2.0, 1.0, 1.0]).unwrap().spacing(),
        [2.0, 1.0, 1.0]
    );
    let mut f = vec![0.5f32; 8];
    f[3] = f32::NAN;
    assert!(Volume::from_voxels([2, 2, 2], [1.0; 3], Voxels::F32(f), [0.0, 1.0]).is_err());
    let huge = vec![-3e38f32, 3e38, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    assert!(Volume::from_voxels([2, 2, 2], [1.0; 3], Voxels::F32(huge), [0.0, 1.0]).is_err());
}

/// The block ranges are the min and max over each block's cells (far faces included), checked
/// by brute force on a volume whose sides are no multiple of the block.
#[test]
fn block_ranges_are_the_extremes_of_each_blocks_cells() {
    for (name, vol) in volumes() {
        let v = vol.view();
        let r = BlockRanges::new(&v);
        let [bx, by, _] = BlockRanges::block_dims(DIMS);
        for (i, &(lo, hi)) in r.ranges().iter().enumerate() {
            let b = [i % bx, (i / bx) % by, i / (bx * by)];
            let (mut want_lo, mut want_hi) = (f32::INFINITY, f32::NEG_INFINITY);
            for z in b[2] * 8..=((b[2] + 1) * 8).min(DIMS[2] - 1) {
                for y in b[1] * 8..=((b[1] + 1) * 8).min(DIMS[1] - 1) {
                    for x in b[0] * 8..=((b[0] + 1) * 8).min(DIMS[0] - 1) {
                        want_lo = want_lo.min(v.voxel(x, y, z));
                        want_hi = want_hi.max(v.voxel(x, y, z));
                    }
                }
            }
            assert_eq!((lo, hi), (want_lo, want_hi), "{name} block {b:?}");
        }
    }
}

/// The smallest volumes (2 voxels on an axis, 8 voxels in all), odd sides and two-voxel slabs:
/// where the 32-bit pair reads of integer voxels sit nearest the end of the data (an 8-bit
/// volume of 8 voxels has only two places for a 4-byte read). Every cell's corners, its
/// centre and random positions, in every lane and on every path, against the f64 reference.
#[test]
fn small_and_thin_volumes_interpolate_as_the_f64_reference() {
    for dims in [
        [2, 2, 2],
        [3, 2, 2],
        [2, 3, 2],
        [2, 2, 3],
        [5, 2, 2],
        [2, 7, 2],
        [3, 3, 3],
        [1, 4, 4],
        [4, 4, 1],
    ] {
        let n: usize = dims.iter().product();
        let ints = |seed: u64, lo: i64, hi: i64| -> Vec<i64> {
            (0..n as u64)
                .map(|i| lo + (crate::rng::uniform(seed, 1, i, 0) * (hi - lo + 1) as f64) as i64)
                .map(|v| v.min(hi))
                .collect()
        };
        let stored = [
            (
                Voxels::U8(ints(1, 0, 255).iter().map(|&v| v as u8).collect()),
                [0.0, 255.0],
            ),
            (
                Voxels::U16(ints(2, 0, 65535).iter().map(|&v| v as u16).collect()),
                [300.0, 60000.0],
            ),
            // negative values and a window that clips both ends
            (
                Voxels::I16(ints(3, -32768, 32767).iter().map(|&v| v as i16).collect()),
                [-2000.0, 1000.0],
            ),
        ];
        for (voxels, window) in stored {
            let Ok(vol) = Volume::from_voxels(dims, [1.0; 3], voxels, window) else {
                // a side of one voxel has no cell: refused, never read
                assert!(dims.contains(&1), "{dims:?} refused");
                continue;
            };
            assert!(!dims.contains(&1), "{dims:?} accepted");
            let v = vol.view();
            let name = v.voxels().type_name();
            let m = (0..n)
                .map(|i| v.voxels().get(i).abs() as f64)
                .fold(0.0, f64::max);
            let value_err = value_bound(m);
            // every voxel centre (the far faces included), then cell centres and random points
            let mut points: Vec<[f32; 3]> = Vec::new();
            for k in 0..dims[2] {
                for j in 0..dims[1] {
                    for i in 0..dims[0] {
                        points.push([i as f32, j as f32, k as f32]);
                        points.push([i as f32 + 0.5, j as f32 + 0.5, k as f32 + 0.5]);
                    }
                }
            }
            for p in 0..(4 * LANES) as u64 {
                points.push([0, 1, 2].map(|a| {
                    (crate::rng::uniform(7, p, a as u64, 0) * (dims[a] - 1) as f64) as f32
                }));
            }
            // inside the box only (a cell centre past the far face is not a sample)
            points.retain(|u| (0..3).all(|a| u[a] <= (dims[a] - 1) as f32));
            for path in SimdPath::available() {
                for chunk in points.chunks(LANES) {
                    let mut u = [[0f32; LANES]; 3];
                    for l in 0..LANES {
                        let q = chunk[l % chunk.len()];
                        for a in 0..3 {
                            u[a][l] = q[a];
                        }
                    }
                    let (val, idx) = fetch_packet(&v, path, &u);
                    for l in 0..LANES {
                        let ul = [u[0][l], u[1][l], u[2][l]];
                        let what = format!("{dims:?} {name} {path}");
                        check_lane(&what, &v, ul, val[l], idx[l], value_err);
                    }
                }
            }
        }
    }
}

/// The LUT map of windows far from 0 against the f64 map (v − low)·(N − 1)/(high − low) + ½:
/// an index may differ from the reference's only where the reference position lies within the
/// map's f32 rounding of an entry boundary. That rounding is a few ulps of the position itself
/// (scale rounded, the product, the sum; v − low is exact for these integer windows within a
/// factor 2, otherwise one more ulp of v − low), not of the window's magnitude: folding low
/// into an offset ½ − low·scale would round at ulp(low·scale), for (30000, 30010) about 0.7 of
/// an entry, and fail here.
#[test]
fn lut_map_of_a_window_far_from_0_matches_the_f64_map_but_at_entry_boundaries() {
    let eps = f32::EPSILON as f64 / 2.0;
    let top = (LUT_SIZE - 1) as f64;
    for (k, window) in [
        [1000.0, 1100.0],
        [30000.0, 30010.0],
        [30000.0, 31000.0],
        [-1024.0, 3071.0],
        [60000.0, 65535.0],
    ]
    .into_iter()
    .enumerate()
    {
        let [lo, hi] = window;
        let map = super::tf::LutMap::of_window(window);
        let scale = top / (hi - lo);
        let (mut near, mut off, total) = (0usize, 0usize, 200_000u64);
        for i in 0..total {
            // values a trilinear sample can take: within the window and a tenth beyond it
            let r = crate::rng::uniform(21, k as u64, i, 0) * 1.2 - 0.1;
            let v = (lo + r * (hi - lo)) as f32;
            let rpos = (v as f64 - lo) * scale + 0.5;
            let want = rpos.floor().clamp(0.0, top);
            let got = map.index(v) as f64;
            let pos_err = 4.0 * eps * (rpos.abs() + 1.0) + eps * (v as f64 - lo).abs() * scale;
            let boundary =
                rpos > -pos_err && rpos < top + pos_err && (rpos - rpos.round()).abs() <= pos_err;
            near += usize::from(boundary);
            if got != want {
                off += 1;
                assert!(
                    boundary && (got - want).abs() == 1.0,
                    "window {window:?}: value {v} at index {got}, reference position {rpos}"
                );
            }
        }
        // the allowance covers about 2·pos_err of the positions (≈ 0.2 %), not a wide band
        assert!(
            near as f64 <= 0.005 * total as f64,
            "window {window:?}: {near} positions near a boundary"
        );
        eprintln!("window {window:?}: {off} of {total} one entry off, {near} near a boundary");
    }
}
