//! SIMD lanes and the choice of instruction set at run time.
//!
//! The hot loops are written once over the lane types here ([`F64x8`], [`U32x8`], [`Rgba`]),
//! whose operations are `#[inline(always)]` element loops. A kernel is instantiated once per
//! [`SimdPath`] inside a `#[target_feature]` function ([`dispatch!`](crate::wide_dispatch)),
//! so the same source becomes AVX-512 (one 512-bit register per [`F64x8`]), AVX2 (two 256-bit
//! registers) or baseline SSE2 code. Every lane operation is an IEEE operation on its own
//! lane, and Rust never fuses a multiply and an add by itself, so all paths give bit-identical
//! results; the wider ones only do more lanes per instruction.
use std::fmt;
use std::sync::OnceLock;

/// The instruction set a kernel runs with.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SimdPath {
    /// AVX-512 (F, BW, DQ, VL): 8 f64 or 16 f32 lanes per register.
    Avx512,
    /// AVX2 (with FMA available but unused, so results match the other paths).
    Avx2,
    /// The target's baseline (SSE2 on x86-64, NEON on aarch64): runs on every CPU.
    Portable,
}

impl SimdPath {
    /// Every path, widest first.
    pub const ALL: [SimdPath; 3] = [SimdPath::Avx512, SimdPath::Avx2, SimdPath::Portable];

    /// Name used in benchmark reports and by `GRIDWEAVE_SIMD`.
    pub fn name(self) -> &'static str {
        match self {
            SimdPath::Avx512 => "avx512",
            SimdPath::Avx2 => "avx2",
            SimdPath::Portable => "portable",
        }
    }

    /// Whether this CPU can run the path.
    pub fn is_available(self) -> bool {
        match self {
            SimdPath::Portable => true,
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx2 => std::is_x86_feature_detected!("avx2"),
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx512 => {
                std::is_x86_feature_detected!("avx512f")
                    && std::is_x86_feature_detected!("avx512bw")
                    && std::is_x86_feature_detected!("avx512dq")
                    && std::is_x86_feature_detected!("avx512vl")
            }
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The paths this CPU can run, widest first.
    pub fn available() -> Vec<SimdPath> {
        SimdPath::ALL
            .into_iter()
            .filter(|p| p.is_available())
            .collect()
    }

    /// The path renders use: the widest this CPU has, or the one named by the environment
    /// variable `GRIDWEAVE_SIMD` (`avx512`, `avx2`, `portable`) when the CPU has it
    /// (benchmarks compare the paths that way). Decided once per process.
    pub fn current() -> SimdPath {
        static PATH: OnceLock<SimdPath> = OnceLock::new();
        *PATH.get_or_init(|| {
            let best = SimdPath::available()[0];
            match std::env::var("GRIDWEAVE_SIMD") {
                Ok(v) => SimdPath::ALL
                    .into_iter()
                    .find(|p| p.name() == v.trim().to_ascii_lowercase())
                    .filter(|p| p.is_available())
                    .unwrap_or(best),
                Err(_) => best,
            }
        })
    }
}

impl fmt::Display for SimdPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Runs `$body` (a block that calls `#[inline(always)]` kernels) compiled for the given
/// [`SimdPath`]: `wide_dispatch!(path, (name: Type = value, …) -> Ret { body })` defines the
/// body as three functions of the named arguments (AVX-512, AVX2, baseline builds) and calls
/// the one of `path` with the values.
///
/// `$path` must be available on this CPU ([`SimdPath::is_available`]); a path that is not
/// falls back to the portable build.
#[macro_export]
#[doc(hidden)]
macro_rules! wide_dispatch {
    ($path:expr, ($($arg:ident : $ty:ty = $val:expr),* $(,)?) -> $ret:ty $body:block) => {{
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx2,fma,bmi1,bmi2,popcnt")]
        #[allow(clippy::too_many_arguments)]
        unsafe fn avx512($($arg: $ty),*) -> $ret $body
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2,fma,bmi1,bmi2,popcnt")]
        #[allow(clippy::too_many_arguments)]
        unsafe fn avx2($($arg: $ty),*) -> $ret $body
        #[allow(clippy::too_many_arguments)]
        fn portable($($arg: $ty),*) -> $ret $body
        match $path {
            #[cfg(target_arch = "x86_64")]
            $crate::wide::SimdPath::Avx512 if $crate::wide::SimdPath::Avx512.is_available() => {
                // SAFETY: the CPU has AVX-512 F/BW/DQ/VL, AVX2, FMA, BMI and POPCNT (checked
                // by `is_available` just above; AVX-512 implies the others).
                unsafe { avx512($($val),*) }
            }
            #[cfg(target_arch = "x86_64")]
            $crate::wide::SimdPath::Avx2 if $crate::wide::SimdPath::Avx2.is_available() => {
                // SAFETY: the CPU has AVX2 (checked just above); every x86-64 CPU with AVX2
                // also has FMA, BMI1/2 and POPCNT.
                unsafe { avx2($($val),*) }
            }
            _ => portable($($val),*),
        }
    }};
}

/// Eight f64 lanes.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(64))]
pub struct F64x8(pub [f64; 8]);

/// Eight u32 lanes (masks are all-ones or zero).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(C, align(32))]
pub struct U32x8(pub [u32; 8]);

impl F64x8 {
    /// Lane count.
    pub const LANES: usize = 8;

    /// Every lane `v`.
    #[inline(always)]
    pub fn splat(v: f64) -> Self {
        F64x8([v; 8])
    }

    /// The first eight values of `s` (`s.len() ≥ 8`).
    #[inline(always)]
    pub fn load(s: &[f64]) -> Self {
        let mut v = [0.0; 8];
        v.copy_from_slice(&s[..8]);
        F64x8(v)
    }

    /// Lane-wise `self · m + c` as two IEEE operations (never fused).
    #[inline(always)]
    pub fn mul_add(self, m: f64, c: f64) -> Self {
        let mut v = self.0;
        for x in &mut v {
            *x = *x * m + c;
        }
        F64x8(v)
    }

    /// Lane-wise `self · m + c` with a lane vector `c`, as two IEEE operations (never fused).
    #[inline(always)]
    pub fn mul_add_lanes(self, m: f64, c: F64x8) -> Self {
        let mut v = self.0;
        for (x, &y) in v.iter_mut().zip(&c.0) {
            *x = *x * m + y;
        }
        F64x8(v)
    }

    /// Lane-wise `self + c`.
    #[inline(always)]
    pub fn add_splat(self, c: f64) -> Self {
        let mut v = self.0;
        for x in &mut v {
            *x += c;
        }
        F64x8(v)
    }

    /// All-ones in the lanes where `self > 0`.
    #[inline(always)]
    pub fn positive(self) -> U32x8 {
        let mut m = [0u32; 8];
        for (o, &x) in m.iter_mut().zip(&self.0) {
            *o = if x > 0.0 { u32::MAX } else { 0 };
        }
        U32x8(m)
    }
}

impl U32x8 {
    /// The first eight values of `s` (`s.len() ≥ 8`).
    #[inline(always)]
    pub fn load(s: &[u32]) -> Self {
        let mut v = [0; 8];
        v.copy_from_slice(&s[..8]);
        U32x8(v)
    }

    /// Writes the lanes to the first eight values of `s`.
    #[inline(always)]
    pub fn store(self, s: &mut [u32]) {
        s[..8].copy_from_slice(&self.0);
    }

    /// Lane-wise and.
    #[inline(always)]
    pub fn and(self, o: U32x8) -> Self {
        let mut v = self.0;
        for (x, y) in v.iter_mut().zip(&o.0) {
            *x &= *y;
        }
        U32x8(v)
    }

    /// `t` in the lanes where the mask `self` is set, `old`'s lane elsewhere.
    #[inline(always)]
    pub fn select(self, t: u32, old: U32x8) -> Self {
        let mut v = old.0;
        for (x, &m) in v.iter_mut().zip(&self.0) {
            *x = (t & m) | (*x & !m);
        }
        U32x8(v)
    }
}

/// One linear RGBA colour (a 128-bit lane group).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[repr(C, align(16))]
pub struct Rgba(pub [f32; 4]);

impl Rgba {
    /// Adds `self` to the four values of `dst` (`dst.len() == 4`), lane by lane.
    #[inline(always)]
    pub fn add_to(self, dst: &mut [f32]) {
        let d: &mut [f32; 4] = dst.try_into().expect("an RGBA pixel");
        for (x, y) in d.iter_mut().zip(&self.0) {
            *x += *y;
        }
    }
}

/// Adds `palette[idx[k]]` to pixel `first + k·step` of the RGBA row `dst` for every k (one
/// grid row's samples): four pixels (sixteen f32 lanes) per operation for steps 1 and 2, one
/// pixel otherwise; no branch on the colours. Each pixel gets one IEEE addition per sample,
/// in the order of `idx`, as with [`Rgba::add_to`].
#[inline(always)]
pub fn add_indexed(dst: &mut [f32], first: usize, step: usize, idx: &[u32], palette: &[Rgba]) {
    let d = &mut dst[first * 4..];
    let mut done = 0;
    match step {
        1 => {
            for (ch, ix) in d.chunks_exact_mut(16).zip(idx.chunks_exact(4)) {
                let mut add = [0.0f32; 16];
                for q in 0..4 {
                    add[q * 4..q * 4 + 4].copy_from_slice(&palette[ix[q] as usize].0);
                }
                for (v, a) in ch.iter_mut().zip(&add) {
                    *v += *a;
                }
                done += 4;
            }
        }
        2 => {
            // two samples per window of four pixels: pixels 0 and 2 get their colours, 1 and
            // 3 are written back unchanged
            for (ch, ix) in d.chunks_exact_mut(16).zip(idx.chunks_exact(2)) {
                let mut add = [0.0f32; 16];
                add[..4].copy_from_slice(&palette[ix[0] as usize].0);
                add[8..12].copy_from_slice(&palette[ix[1] as usize].0);
                for (l, (v, a)) in ch.iter_mut().zip(&add).enumerate() {
                    *v = if l % 8 < 4 { *v + *a } else { *v };
                }
                done += 2;
            }
        }
        _ => {}
    }
    for (k, &i) in idx.iter().enumerate().skip(done) {
        let p = k * step * 4;
        palette[i as usize].add_to(&mut d[p..p + 4]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_detected_path_is_available_and_portable_always_is() {
        assert!(SimdPath::Portable.is_available());
        assert!(SimdPath::current().is_available());
        assert_eq!(*SimdPath::available().last().unwrap(), SimdPath::Portable);
    }

    #[test]
    fn indexed_adds_match_the_pixel_by_pixel_loop() {
        let pal = [
            Rgba([1.0, 2.0, 3.0, 4.0]),
            Rgba([0.1, 0.2, 0.3, 0.7]),
            Rgba([0.5, 0.25, 1e-3, 1.0]),
        ];
        for step in 1..4 {
            for n in 0..12 {
                for first in 0..3 {
                    let base: Vec<f32> = (0..160).map(|i| i as f32 * 0.37).collect();
                    let idx: Vec<u32> = (0..n).map(|k| (k * 7 % 3) as u32).collect();
                    let mut want = base.clone();
                    for (k, &i) in idx.iter().enumerate() {
                        let p = (first + k * step) * 4;
                        pal[i as usize].add_to(&mut want[p..p + 4]);
                    }
                    for p in SimdPath::available() {
                        let mut got = base.clone();
                        crate::wide_dispatch!(
                            p,
                            (
                                d: &mut [f32] = &mut got,
                                first: usize = first,
                                step: usize = step,
                                idx: &[u32] = &idx,
                                pal: &[Rgba] = &pal,
                            ) -> () {
                                add_indexed(d, first, step, idx, pal)
                            }
                        );
                        assert_eq!(got, want, "{p} step {step} n {n} first {first}");
                    }
                }
            }
        }
    }

    #[test]
    fn every_path_computes_the_same_lanes() {
        let x = F64x8([-3.0, -1.0, 0.0, 0.5, 1.0, 2.0, 1e300, -0.0]);
        for p in SimdPath::available() {
            let r = crate::wide_dispatch!(p, (x: F64x8 = x) -> (U32x8, F64x8) {
                (x.mul_add(2.0, 1.0).positive(), x.mul_add(3.0, -0.5))
            });
            assert_eq!(
                r.0,
                U32x8([0, 0, !0, !0, !0, !0, !0, !0]),
                "{p}: 2x + 1 > 0"
            );
            assert_eq!(
                r.1 .0,
                [-9.5, -3.5, -0.5, 1.0, 2.5, 5.5, 3e300, -0.5],
                "{p}"
            );
        }
    }
}
