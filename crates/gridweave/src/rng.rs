//! Counter-based randomness: a value is a hash of (seed, stream, index, dimension), so
//! results never depend on thread scheduling or on the order of evaluation.

/// Finalizer of SplitMix64 / MurmurHash3: a bijective 64-bit mix with full avalanche.
#[inline]
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Hash of a seed and three counters.
#[inline]
pub fn hash4(seed: u64, a: u64, b: u64, c: u64) -> u64 {
    let mut h = mix64(seed ^ 0x9e37_79b9_7f4a_7c15);
    h = mix64(h ^ a.wrapping_mul(0xd6e8_feb8_6659_fd93));
    h = mix64(h ^ b.wrapping_mul(0xa076_1d64_78bd_642f));
    mix64(h ^ c.wrapping_mul(0xe703_7ed1_a0b4_28db))
}

/// A uniform double in [0, 1) from the top 53 bits of a hash.
#[inline]
pub fn to_unit(h: u64) -> f64 {
    (h >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// Uniform value in [0, 1) for (seed, stream, index, dim).
#[inline]
pub fn uniform(seed: u64, stream: u64, index: u64, dim: u64) -> f64 {
    to_unit(hash4(seed, stream, index, dim))
}

/// A small sequential generator seeded from a hash, for loops that draw many values in a
/// fixed order (dart throwing). Deterministic for a given seed.
#[derive(Clone, Debug)]
pub struct Stream {
    state: u64,
}

impl Stream {
    /// A stream for (seed, stream id).
    pub fn new(seed: u64, id: u64) -> Self {
        Stream {
            state: hash4(seed, id, 0x5eed, 0),
        }
    }
    /// Next 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        mix64(self.state)
    }
    /// Next uniform in [0, 1).
    #[inline]
    pub fn next_f64(&mut self) -> f64 {
        to_unit(self.next_u64())
    }
    /// Uniform integer in [0, n).
    #[inline]
    pub fn below(&mut self, n: usize) -> usize {
        ((self.next_u64() as u128 * n as u128) >> 64) as usize
    }
    /// A random permutation of 0..n (Fisher–Yates).
    pub fn permutation(&mut self, n: usize) -> Vec<usize> {
        let mut p: Vec<usize> = (0..n).collect();
        for i in (1..n).rev() {
            let j = self.below(i + 1);
            p.swap(i, j);
        }
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn uniform_in_unit_interval_and_roughly_uniform() {
        let n = 100_000;
        let mean: f64 = (0..n).map(|i| uniform(7, 1, i, 0)).sum::<f64>() / n as f64;
        // Standard error of the mean of U(0,1) is sqrt(1/12/n) = 9.1e-4; allow 5 sigma.
        assert!((mean - 0.5).abs() < 5.0 * (1.0f64 / 12.0 / n as f64).sqrt());
        assert!((0..n).all(|i| (0.0..1.0).contains(&uniform(3, 0, i, 2))));
    }
    #[test]
    fn permutation_is_a_permutation() {
        let mut s = Stream::new(1, 2);
        let mut p = s.permutation(1000);
        p.sort_unstable();
        assert!(p.iter().enumerate().all(|(i, &v)| i == v));
    }
}
