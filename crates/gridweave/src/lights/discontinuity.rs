//! The discontinuity filter (Keller's later interactive global illumination with Wald,
//! Kollig, Benthin and Slusallek, 2002): each pixel's irradiance becomes the mean over the
//! m × m neighbourhood — one pixel of every class of the interleaved tile — of the
//! neighbours whose surface matches its own (depth within a relative tolerance, normals
//! within an angle), so that the classes' different VPL subsets average out on smooth
//! surfaces without blurring across geometric edges.

use rayon::prelude::*;

/// The compact key of a pixel's surface for the filter's inner loop: distance from the eye
/// and unit normal, in f32.
pub(crate) fn key(dist: f64, n: [f64; 3]) -> [f32; 4] {
    [dist as f32, n[0] as f32, n[1] as f32, n[2] as f32]
}

/// The key of a pixel without a Lambertian surface: NaN fails both of the filter's tests.
pub(crate) const NO_SURFACE: [f32; 4] = [f32::NAN; 4];

/// The geometry-aware m × m average of irradiance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiscontinuityFilter {
    /// Window side m (the interleaved tile).
    pub size: usize,
    /// Largest relative depth difference |d − d₀| / d₀ of a neighbour that is averaged.
    pub depth: f64,
    /// Smallest cosine between a neighbour's normal and the pixel's.
    pub normal: f64,
}

impl DiscontinuityFilter {
    /// The filter over an m × m window with the default tolerances (10 % depth, 25°).
    pub fn new(size: usize) -> Self {
        DiscontinuityFilter {
            size: size.max(1),
            depth: 0.1,
            normal: 25f64.to_radians().cos(),
        }
    }

    /// Filters irradiance `e` (RGB per pixel, row-major W × H) given each pixel's surface:
    /// distance from the eye and unit normal, `None` where no Lambertian surface is seen
    /// (those pixels are neither changed nor averaged in).
    pub fn apply(
        &self,
        size: [usize; 2],
        e: &[[f32; 3]],
        surface: &[Option<(f64, [f64; 3])>],
    ) -> Vec<[f32; 3]> {
        let key: Vec<[f32; 4]> = surface
            .par_iter()
            .map(|p| p.map_or(NO_SURFACE, |(d, n)| key(d, n)))
            .collect();
        self.apply_keyed(size, e, &key)
    }

    /// [`apply`](Self::apply) given each pixel's [`key`] (or [`NO_SURFACE`]).
    pub(crate) fn apply_keyed(
        &self,
        size: [usize; 2],
        e: &[[f32; 3]],
        key: &[[f32; 4]],
    ) -> Vec<[f32; 3]> {
        let [w, h] = size;
        let m = self.size;
        // the window of pixel i: m pixels from i − (m − 1)/2, moved inside the image
        let start = |i: usize, n: usize| -> (usize, usize) {
            if n <= m {
                return (0, n);
            }
            let s = i.saturating_sub((m - 1) / 2).min(n - m);
            (s, s + m)
        };
        let (tol, cmin) = (self.depth as f32, self.normal as f32);
        let mut out = e.to_vec();
        out.par_chunks_mut(w.max(1))
            .enumerate()
            .for_each(|(j, orow)| {
                let (y0, y1) = start(j, h);
                for i in 0..w {
                    let k0 = key[j * w + i];
                    let d0 = k0[0];
                    if d0.is_nan() {
                        continue;
                    }
                    let (x0, x1) = start(i, w);
                    let reach = tol * d0;
                    let mut acc = [0.0f32; 3];
                    let mut cnt = 0u32;
                    for y in y0..y1 {
                        let (o0, o1) = (y * w + x0, y * w + x1);
                        for (q, v) in key[o0..o1].iter().zip(&e[o0..o1]) {
                            let cos = q[1] * k0[1] + q[2] * k0[2] + q[3] * k0[3];
                            // NaN (no surface) fails both tests
                            if ((q[0] - d0).abs() <= reach) & (cos >= cmin) {
                                for c in 0..3 {
                                    acc[c] += v[c];
                                }
                                cnt += 1;
                            }
                        }
                    }
                    if cnt > 0 {
                        orow[i] = acc.map(|a| a / cnt as f32);
                    }
                }
            });
        out
    }
}
