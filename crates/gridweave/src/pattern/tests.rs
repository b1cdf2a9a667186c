use super::*;
use crate::measure::{min_distances, nearest_distances};

fn gen(kind: PatternKind, n: usize, d: usize, seed: u64) -> BasisPattern {
    PatternSpec::new(kind, n, d, seed).generate().unwrap()
}

#[test]
fn every_kind_in_unit_cube_and_deterministic() {
    for kind in PatternKind::ALL {
        for (n, d) in [(1, 2), (7, 2), (64, 3), (100, 5)] {
            let a = gen(kind, n, d, 3);
            assert_eq!(a.len(), n);
            assert_eq!(a.dims(), d);
            assert!(
                a.as_slice().iter().all(|x| (0.0..1.0).contains(x)),
                "{kind} n={n}"
            );
            assert_eq!(a, gen(kind, n, d, 3), "{kind} not deterministic");
            if kind != PatternKind::Regular && n > 1 {
                assert_ne!(
                    a,
                    gen(kind, n, d, 4),
                    "{kind}: another seed gave the same points"
                );
            }
        }
    }
}

/// Every elementary interval [a/2^i, (a+1)/2^i) × [b/2^j, (b+1)/2^j) with i + j = m holds
/// exactly one of the 2^m points.
fn is_02_net(p: &BasisPattern, m: u32) -> bool {
    (0..=m).all(|i| {
        let j = m - i;
        let mut seen = vec![0u32; 1 << m];
        for k in 0..p.len() {
            let x = (p.point(k)[0] * (1u64 << i) as f64) as usize;
            let y = (p.point(k)[1] * (1u64 << j) as f64) as usize;
            seen[(x << j) | y] += 1;
        }
        seen.iter().all(|&c| c == 1)
    })
}

#[test]
fn sobol_and_hammersley_are_02_nets() {
    for m in [4u32, 7, 10] {
        for kind in [PatternKind::Sobol, PatternKind::Hammersley] {
            for randomize in [false, true] {
                let p = PatternSpec {
                    kind,
                    n: 1 << m,
                    dims: 2,
                    seed: 11,
                    randomize,
                }
                .generate()
                .unwrap();
                assert!(is_02_net(&p, m), "{kind} randomize={randomize} m={m}");
            }
        }
        // random points are not a net (sanity: the check can fail)
        assert!(!is_02_net(&gen(PatternKind::Random, 1 << m, 2, 1), m));
    }
}

#[test]
fn sobol_each_dimension_is_stratified() {
    // Any valid direction numbers make every 1-D projection of the first 2^m points a
    // (0, m, 1)-net: one point per interval [a/2^m, (a+1)/2^m).
    let p = PatternSpec {
        kind: PatternKind::Sobol,
        n: 256,
        dims: 10,
        seed: 0,
        randomize: true,
    }
    .generate()
    .unwrap();
    for j in 0..10 {
        let mut seen = [false; 256];
        for k in 0..256 {
            seen[(p.point(k)[j] * 256.0) as usize] = true;
        }
        assert!(seen.iter().all(|&s| s), "dimension {j}");
    }
}

#[test]
fn halton_and_lattice_hand_computed() {
    let h = PatternSpec {
        kind: PatternKind::Halton,
        n: 6,
        dims: 3,
        seed: 0,
        randomize: false,
    }
    .generate()
    .unwrap();
    // base 2: 0, 1/2, 1/4, 3/4, 1/8, 5/8; base 3: 0, 1/3, 2/3, 1/9, 4/9, 7/9; base 5: k/5
    let want = [
        [0.0, 0.0, 0.0],
        [0.5, 1.0 / 3.0, 0.2],
        [0.25, 2.0 / 3.0, 0.4],
        [0.75, 1.0 / 9.0, 0.6],
        [0.125, 4.0 / 9.0, 0.8],
        [0.625, 7.0 / 9.0, 1.0 / 25.0],
    ];
    for (k, w) in want.iter().enumerate() {
        for j in 0..3 {
            assert!(
                (h.point(k)[j] - w[j]).abs() < 1e-15,
                "halton point {k} dim {j}"
            );
        }
    }
    // Fibonacci lattice, n = 13 = F_7, generator (1, 8)
    let l = PatternSpec {
        kind: PatternKind::Lattice,
        n: 13,
        dims: 2,
        seed: 0,
        randomize: false,
    }
    .generate()
    .unwrap();
    assert_eq!(l.point(1), &[1.0 / 13.0, 8.0 / 13.0]);
    assert_eq!(l.point(5), &[5.0 / 13.0, (40 % 13) as f64 / 13.0]);
}

#[test]
fn jittered_and_nrooks_stratify() {
    let p = gen(PatternKind::Jittered, 64, 3, 5);
    let mut cells = [0; 64];
    for k in 0..64 {
        let q = p.point(k);
        cells[(q[1] * 8.0) as usize * 8 + (q[0] * 8.0) as usize] += 1;
    }
    assert!(cells.iter().all(|&c| c == 1));
    let r = gen(PatternKind::NRooks, 50, 4, 5);
    for j in 0..4 {
        let mut seen = [0; 50];
        for k in 0..50 {
            seen[(r.point(k)[j] * 50.0) as usize] += 1;
        }
        assert!(seen.iter().all(|&c| c == 1));
    }
}

/// Minimum distance without wrap-around over the 3 × 3 tiled copy (brute force on the
/// centre copy against all nine), which must equal the toroidal one if the tile has no seam.
fn tiled_min_distance(p: &BasisPattern) -> f64 {
    let n = p.len();
    let mut best = f64::MAX;
    for i in 0..n {
        let a = p.point(i);
        for j in 0..n {
            let b = p.point(j);
            for sx in -1..=1 {
                for sy in -1..=1 {
                    if i == j && sx == 0 && sy == 0 {
                        continue;
                    }
                    let dx = b[0] + sx as f64 - a[0];
                    let dy = b[1] + sy as f64 - a[1];
                    best = best.min((dx * dx + dy * dy).sqrt());
                }
            }
        }
    }
    best
}

#[test]
fn blue_noise_spacing_and_no_seam() {
    for n in [256, 1024, 4096] {
        let b = gen(PatternKind::BlueNoise, n, 2, 1);
        let (dmin, davg) = min_distances(&b).unwrap();
        assert!(
            dmin >= 0.78 && davg <= 0.94,
            "blue-noise n={n}: δ={dmin:.3} δ̄={davg:.3}"
        );
        let f = gen(PatternKind::Fpo, n, 2, 1);
        let (fmin, favg) = min_distances(&f).unwrap();
        assert!(
            fmin >= 0.90 && favg <= 0.94,
            "fpo n={n}: δ={fmin:.3} δ̄={favg:.3}"
        );
        if n <= 1024 {
            for p in [&b, &f] {
                let tor = nearest_distances(p.as_slice(), 2, 2)
                    .unwrap()
                    .into_iter()
                    .fold(f64::MAX, f64::min);
                assert!((tiled_min_distance(p) - tor).abs() < 1e-12);
            }
        }
    }
}

#[test]
fn bad_specs_are_errors() {
    assert!(PatternSpec::new(PatternKind::Random, 0, 2, 0)
        .generate()
        .is_err());
    assert!(PatternSpec::new(PatternKind::Random, 4, 1, 0)
        .generate()
        .is_err());
    assert!(PatternSpec::new(PatternKind::Sobol, 4, 11, 0)
        .generate()
        .is_err());
    assert!("nope".parse::<PatternKind>().is_err());
    assert_eq!(
        "Blue_Noise".parse::<PatternKind>().unwrap(),
        PatternKind::BlueNoise
    );
    assert!(BasisPattern::new(vec![0.5, 1.0], 2).is_err());
    assert!(BasisPattern::new(vec![0.5, f64::NAN], 2).is_err());
    assert!(BasisPattern::new(vec![0.5, 0.5, 0.5], 2).is_err());
}
