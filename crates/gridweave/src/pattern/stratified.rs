//! Regular, random, jittered and n-rooks patterns.
use super::{near_square, unit};
use crate::rng::{uniform, Stream};

pub(super) fn regular(n: usize, d: usize) -> Vec<f64> {
    let (nx, ny) = near_square(n);
    let mut p = vec![0.0; n * d];
    for k in 0..n {
        p[k * d] = ((k % nx) as f64 + 0.5) / nx as f64;
        p[k * d + 1] = ((k / nx) as f64 + 0.5) / ny as f64;
        for j in 2..d {
            p[k * d + j] = (k as f64 + 0.5) / n as f64;
        }
    }
    p
}

pub(super) fn random(n: usize, d: usize, seed: u64) -> Vec<f64> {
    (0..n * d)
        .map(|i| uniform(seed, 1, (i / d) as u64, (i % d) as u64))
        .collect()
}

/// One point per cell of an nx × ny grid; each further dimension is 1-D stratified into n
/// strata, assigned through its own random permutation ("padding").
pub(super) fn jittered(n: usize, d: usize, seed: u64) -> Vec<f64> {
    let (nx, ny) = near_square(n);
    let mut p = vec![0.0; n * d];
    for k in 0..n {
        p[k * d] = unit(((k % nx) as f64 + uniform(seed, 2, k as u64, 0)) / nx as f64);
        p[k * d + 1] = unit(((k / nx) as f64 + uniform(seed, 2, k as u64, 1)) / ny as f64);
    }
    pad(&mut p, n, d, 2, seed, 3);
    p
}

pub(super) fn nrooks(n: usize, d: usize, seed: u64) -> Vec<f64> {
    let mut p = vec![0.0; n * d];
    pad(&mut p, n, d, 0, seed, 4);
    p
}

/// Fills dimensions `from..d` with independently permuted 1-D strata.
pub(super) fn pad(p: &mut [f64], n: usize, d: usize, from: usize, seed: u64, stream: u64) {
    for j in from..d {
        let perm = Stream::new(seed, stream * 1000 + j as u64).permutation(n);
        for k in 0..n {
            let u = uniform(seed, stream, k as u64, j as u64);
            p[k * d + j] = unit((perm[k] as f64 + u) / n as f64);
        }
    }
}
