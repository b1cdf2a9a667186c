//! Rank-1 lattices x_k = {k·z / n}: Fibonacci generators in 2-D, Korobov z = (1, a, a², …)
//! beyond, with `a` chosen to maximize the minimum toroidal distance.
use super::unit;
use crate::rng::uniform;
use crate::torus::wrap;

/// Minimum toroidal distance² of the lattice with generator z (the lattice is a group, so
/// it is the distance from the origin to the nearest other point).
fn min_dist2(n: usize, z: &[u64]) -> f64 {
    (1..n)
        .map(|k| {
            z.iter()
                .map(|&g| wrap(((k as u64 * g) % n as u64) as f64 / n as f64).powi(2))
                .sum()
        })
        .fold(f64::MAX, f64::min)
}

fn gcd(a: u64, b: u64) -> u64 {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

fn korobov(n: u64, a: u64, d: usize) -> Vec<u64> {
    let mut z = vec![1u64; d];
    for j in 1..d {
        z[j] = (z[j - 1] * a) % n;
    }
    z
}

/// The generator vector for n points in d dimensions.
pub(crate) fn generator(n: usize, d: usize) -> Vec<u64> {
    if n <= 2 {
        return korobov(n as u64, 1, d);
    }
    if d == 2 {
        let (mut f0, mut f1) = (1u64, 1u64);
        while f1 < n as u64 {
            (f0, f1) = (f1, f0 + f1);
        }
        if f1 == n as u64 {
            return vec![1, f0];
        }
    }
    // Search a; for large n, a deterministic subset of candidates keeps this O(n · 2000).
    let cand: Vec<u64> = (2..n as u64 / 2 + 1)
        .filter(|&a| gcd(a, n as u64) == 1)
        .collect();
    let step = (cand.len() / 2000).max(1);
    let best = cand
        .iter()
        .step_by(step)
        .map(|&a| (a, min_dist2(n, &korobov(n as u64, a, d))))
        .fold((1, -1.0), |b, c| if c.1 > b.1 { c } else { b });
    korobov(n as u64, best.0, d)
}

pub(super) fn rank1(n: usize, d: usize, seed: u64, randomize: bool) -> Vec<f64> {
    let z = generator(n, d);
    let shift: Vec<f64> = (0..d)
        .map(|j| {
            if randomize {
                uniform(seed, 7, 0, j as u64)
            } else {
                0.0
            }
        })
        .collect();
    let mut p = vec![0.0; n * d];
    for k in 0..n {
        for j in 0..d {
            let x = ((k as u64 * z[j]) % n as u64) as f64 / n as f64;
            p[k * d + j] = unit(x + shift[j]);
        }
    }
    p
}
