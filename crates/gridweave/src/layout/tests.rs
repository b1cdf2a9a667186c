use super::*;
use crate::pattern::{PatternKind, PatternSpec};
use proptest::prelude::*;

fn layout(kind: PatternKind, n: usize, tx: f64, ty: f64, w: usize, h: usize, seed: u64) -> Layout {
    let p = PatternSpec::new(kind, n, 2, seed).generate().unwrap();
    Layout::new(p, Tile::new(tx, ty).unwrap(), [w, h]).unwrap()
}

/// Direct counting: tile copies (a, b) of basis point k, kept when inside the image.
fn direct_counts(l: &Layout) -> Vec<u32> {
    let [w, h] = l.size();
    let t = l.tile().unwrap();
    let mut c = vec![0u32; w * h];
    let p = l.pattern();
    for k in 0..p.len() {
        let q = p.point(k);
        for b in 0..(h as f64 / t.ty).ceil() as usize + 1 {
            for a in 0..(w as f64 / t.tx).ceil() as usize + 1 {
                let x = q[0] * t.tx + a as f64 * t.tx;
                let y = q[1] * t.ty + b as f64 * t.ty;
                if x < w as f64 && y < h as f64 {
                    c[y as usize * w + x as usize] += 1;
                }
            }
        }
    }
    c
}

#[test]
fn non_integer_tiles_count_like_direct_counting() {
    for (tx, ty) in [(1.5, 1.5), (2.5, 1.0), (0.7, 3.3)] {
        let l = layout(PatternKind::BlueNoise, 24, tx, ty, 13, 11, 2);
        assert_eq!(l.counts(), direct_counts(&l), "tile {tx}×{ty}");
        assert_eq!(
            l.counts().iter().map(|&c| c as u64).sum::<u64>(),
            l.sample_count()
        );
    }
    // a 1.5 tile does not give every pixel the same count
    let c = layout(PatternKind::Random, 9, 1.5, 1.5, 12, 12, 0).counts();
    assert!(c.iter().min() != c.iter().max());
}

#[test]
fn unit_tile_puts_the_same_pattern_in_every_pixel() {
    let l = layout(PatternKind::Random, 5, 1.0, 1.0, 7, 4, 9);
    let mut per_pixel: Vec<Vec<(f64, f64)>> = vec![Vec::new(); 28];
    for s in l.samples() {
        per_pixel[s.pixel[1] * 7 + s.pixel[0]].push((
            s.position[0] - s.pixel[0] as f64,
            s.position[1] - s.pixel[1] as f64,
        ));
    }
    for px in &per_pixel {
        assert_eq!(px.len(), 5);
        for (a, b) in px.iter().zip(&per_pixel[0]) {
            assert!((a.0 - b.0).abs() < 1e-9 && (a.1 - b.1).abs() < 1e-9);
        }
    }
}

#[test]
fn methods_have_their_tiles_and_counts() {
    let acc = Layout::for_method(
        Method::Accumulation,
        PatternKind::Jittered,
        4,
        2,
        2.0,
        [8, 8],
        0,
    )
    .unwrap();
    assert_eq!(acc.tile().unwrap(), Tile::square(1.0).unwrap());
    assert!(acc.counts().iter().all(|&c| c == 4));
    let il = Layout::for_method(
        Method::Interleaved,
        PatternKind::BlueNoise,
        4,
        2,
        2.0,
        [8, 8],
        0,
    )
    .unwrap();
    assert_eq!(il.pattern().len(), 16);
    assert_eq!(il.sample_count(), 8 * 8 * 4);
    let ind = Layout::for_method(
        Method::Independent,
        PatternKind::Jittered,
        4,
        2,
        2.0,
        [8, 8],
        0,
    )
    .unwrap();
    assert!(ind.grids().is_empty());
    let s = ind.samples();
    assert_eq!(s.len(), 256);
    assert!(s
        .iter()
        .all(|s| s.position[0].floor() as usize == s.pixel[0]
            && s.position[1].floor() as usize == s.pixel[1]));
    // neighbouring pixels have different patterns
    assert_ne!(s[0].position[0].fract(), s[4].position[0].fract());
    assert!(Layout::for_method(
        Method::Interleaved,
        PatternKind::Random,
        0,
        2,
        2.0,
        [8, 8],
        0
    )
    .is_err());
}

#[test]
fn bad_layouts_are_errors() {
    let p = PatternSpec::new(PatternKind::Random, 4, 2, 0)
        .generate()
        .unwrap();
    assert!(Tile::new(0.0, 1.0).is_err());
    assert!(Tile::new(-1.0, 1.0).is_err());
    assert!(Tile::new(f64::NAN, 1.0).is_err());
    let t = Tile::square(2.0).unwrap();
    assert!(Layout::new(p.clone(), t, [0, 5]).is_err());
    assert!(matches!(
        Layout::new(p, t, [100_000, 100_000]),
        Err(Error::TooLarge(_))
    ));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    #[test]
    fn layout_properties(n in 1usize..40, tx in 0.3f64..5.0, ty in 0.3f64..5.0,
                         w in 1usize..24, h in 1usize..24, seed in 0u64..1000) {
        let l = layout(PatternKind::Random, n, tx, ty, w, h, seed);
        let samples = l.samples();
        // every sample lies inside its pixel and inside the image
        for s in &samples {
            prop_assert!(s.position[0] >= s.pixel[0] as f64 && s.position[0] < s.pixel[0] as f64 + 1.0);
            prop_assert!(s.position[1] >= s.pixel[1] as f64 && s.position[1] < s.pixel[1] as f64 + 1.0);
            prop_assert!(s.pixel[0] < w && s.pixel[1] < h);
        }
        // the union of the grids is exactly the tiled basis pattern (inside the image)
        let mut union: Vec<(i64, i64)> = samples.iter().map(|s| ((s.position[0] * 1e6).round() as i64, (s.position[1] * 1e6).round() as i64)).collect();
        let mut tiled = Vec::new();
        let p = l.pattern();
        for k in 0..p.len() {
            for b in 0..=(h as f64 / ty) as usize + 1 {
                for a in 0..=(w as f64 / tx) as usize + 1 {
                    let x = p.point(k)[0] * tx + a as f64 * tx;
                    let y = p.point(k)[1] * ty + b as f64 * ty;
                    if x < w as f64 && y < h as f64 {
                        tiled.push(((x * 1e6).round() as i64, (y * 1e6).round() as i64));
                    }
                }
            }
        }
        union.sort_unstable();
        tiled.sort_unstable();
        prop_assert_eq!(union, tiled);
        // conservation: counts add up to the total
        prop_assert_eq!(l.counts().iter().map(|&c| c as u64).sum::<u64>(), l.sample_count());
    }
}

#[test]
fn interleaved_bases_do_not_repeat_from_pixel_to_pixel() {
    use crate::measure::pixel_shift_symmetry;
    let t = Tile::square(2.0).unwrap();
    // A lattice with a one-pixel period on a 2 x 2 tile: the same 4 points in every pixel.
    let mut pts = Vec::new();
    for (px, py) in [(0.0, 0.0), (0.5, 0.0), (0.0, 0.5), (0.5, 0.5)] {
        for (x, y) in [(0.1, 0.1), (0.35, 0.2), (0.2, 0.4), (0.4, 0.35)] {
            pts.extend([px + x, py + y]);
        }
    }
    let lattice = BasisPattern::new(pts, 2).unwrap();
    assert!(pixel_shift_symmetry(&lattice, t) < 1e-12);
    for seed in 0..24 {
        for spp in [1, 4, 16] {
            let l = Layout::for_method(
                Method::Interleaved,
                PatternKind::BlueNoise,
                spp,
                2,
                2.0,
                [8, 8],
                seed,
            )
            .unwrap();
            let sym = pixel_shift_symmetry(l.pattern(), t);
            if spp > 1 {
                assert!(
                    sym >= MIN_PIXEL_SHIFT_DISTANCE,
                    "seed {seed} spp {spp}: {sym}"
                );
            }
        }
    }
}
