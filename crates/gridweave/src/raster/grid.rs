//! The coherent grid scan converter: one regular grid (offset, spacing Tx × Ty, low-res
//! size) rendered as a low-resolution image.
//!
//! Triangles are binned into bands of low-resolution rows by their bounding boxes; within a
//! band each triangle visits only the rows and columns of its bounding box. For each row the
//! span of covered samples is found from the three edge functions (a division gives the
//! crossing, the exact fixed-point test then moves it by a sample at most a step or two) and
//! filled like a memset (2-D, painter's order) or with a depth test (3-D). Bands run in
//! parallel (rayon); the result is independent of the thread count.
use super::fixed::{snap, Setup};
use super::scene::Scene;
use crate::error::{invalid, Result};
use crate::layout::{Grid, GridRenderer};
use crate::wide::{F64x8, SimdPath, U32x8};
use rayon::prelude::*;

/// Low-resolution rows per bin.
const BAND: usize = 16;
/// Bounding boxes at most this many samples wide are scanned sample by sample (cheaper
/// than finding the spans of a few samples).
const NARROW: usize = 32;
/// No triangle: the background.
const NONE: u32 = u32::MAX;

/// Time and lens sample of a grid or sample from its extra dimensions (time, lens u, lens
/// v: the default roles); mid-shutter and the lens centre when absent.
#[inline]
pub(crate) fn time_lens(extra: &[f64]) -> (f64, [f64; 2]) {
    (
        extra.first().copied().unwrap_or(0.5),
        [
            extra.get(1).copied().unwrap_or(0.5),
            extra.get(2).copied().unwrap_or(0.5),
        ],
    )
}

/// Renders grids of a scene at one image size.
pub struct GridRaster<'a> {
    scene: &'a Scene,
    size: [usize; 2],
    /// Set-up triangles of a static scene (no motion, no lens): shared by every grid.
    fixed: Option<Vec<Setup>>,
}

impl<'a> GridRaster<'a> {
    /// A grid renderer of `scene` for images of `size` = (W, H).
    pub fn new(scene: &'a Scene, size: [usize; 2]) -> Result<Self> {
        scene.validate()?;
        let fixed = if scene.has_motion() || scene.has_lens() {
            None
        } else {
            Some(setups(scene, size, 0.5, [0.5, 0.5]))
        };
        Ok(GridRaster { scene, size, fixed })
    }
}

/// The set-up screen triangles of a scene at one time and lens sample.
pub(crate) fn setups(scene: &Scene, size: [usize; 2], time: f64, lens: [f64; 2]) -> Vec<Setup> {
    scene
        .screen_triangles(size, time, lens)
        .iter()
        .filter_map(Setup::new)
        .collect()
}

/// First index in `lo..hi` of a sorted coordinate list where `test` turns true (`rising`)
/// or false (not rising), starting from the estimate `est`.
#[inline]
fn crossing(test: impl Fn(usize) -> bool, est: f64, lo: usize, hi: usize, rising: bool) -> usize {
    let mut i = if est.is_finite() {
        (est.max(lo as f64).min(hi as f64)) as usize
    } else {
        lo
    };
    if rising {
        while i > lo && test(i - 1) {
            i -= 1;
        }
        while i < hi && !test(i) {
            i += 1;
        }
    } else {
        while i > lo && !test(i - 1) {
            i -= 1;
        }
        while i < hi && test(i) {
            i += 1;
        }
    }
    i
}

/// A triangle's bounding box on a grid: columns `a0..a1`, rows `b0..b1`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Binned {
    pub t: u32,
    pub a0: usize,
    pub a1: usize,
    pub b0: usize,
    pub b1: usize,
}

/// What the scan conversion of one grid's rows reads.
pub(crate) struct Rows<'a> {
    /// Set-up triangles (indices of [`Binned::t`]).
    pub tris: &'a [Setup],
    /// Fixed-point x of each grid column, y of each grid row.
    pub xf: &'a [f64],
    pub yf: &'a [f64],
    /// Grid offset and 1 / spacing in x (pixels), for the crossing estimates.
    pub ox: f64,
    pub inv_sx: f64,
    /// 2-D (painter's order) or 3-D (z-buffer).
    pub flat: bool,
}

/// Writes the owning triangle of every sample of grid rows `row0..` to `idx` (rows of
/// `xf.len()` samples; entries that no triangle covers keep their value), triangles in
/// `bin` order; 3-D scenes keep the depths in `zb` (filled with +∞ by the caller).
///
/// The inside tests are exact (fixed-point edge functions), so any order of evaluation and
/// any lane width gives the same owners; callers instantiate this per [`SimdPath`].
///
/// [`SimdPath`]: crate::wide::SimdPath
#[inline(always)]
pub(crate) fn cover_rows(r: &Rows, bin: &[Binned], row0: usize, idx: &mut [u32], zb: &mut [f64]) {
    let w = r.xf.len();
    let (xf, yf) = (r.xf, r.yf);
    for e in bin {
        let s = &r.tris[e.t as usize];
        if e.a1 - e.a0 <= NARROW {
            // small triangles: test every sample of the bounding box, eight lanes at a time
            for b in e.b0..e.b1 {
                let y = yf[b];
                let ey = [
                    s.b[0] * y + s.c[0],
                    s.b[1] * y + s.c[1],
                    s.b[2] * y + s.c[2],
                ];
                let o = (b - row0) * w;
                let xs = &xf[e.a0..e.a1];
                if r.flat {
                    let row = &mut idx[o + e.a0..o + e.a1];
                    let mut xc = xs.chunks_exact(F64x8::LANES);
                    let mut rc = row.chunks_exact_mut(F64x8::LANES);
                    for (x8, r8) in (&mut xc).zip(&mut rc) {
                        let x = F64x8::load(x8);
                        let m = x
                            .mul_add(s.a[0], ey[0])
                            .positive()
                            .and(x.mul_add(s.a[1], ey[1]).positive())
                            .and(x.mul_add(s.a[2], ey[2]).positive());
                        m.select(e.t, U32x8::load(r8)).store(r8);
                    }
                    for (slot, &x) in rc.into_remainder().iter_mut().zip(xc.remainder()) {
                        let inside = (x * s.a[0] + ey[0] > 0.0)
                            & (x * s.a[1] + ey[1] > 0.0)
                            & (x * s.a[2] + ey[2] > 0.0);
                        *slot = if inside { e.t } else { *slot };
                    }
                } else {
                    for (a, &x) in (e.a0..e.a1).zip(xs) {
                        let inside = (s.a[0] * x + ey[0] > 0.0)
                            & (s.a[1] * x + ey[1] > 0.0)
                            & (s.a[2] * x + ey[2] > 0.0);
                        if inside {
                            let z = s.depth(x, y);
                            if z < zb[o + a] {
                                zb[o + a] = z;
                                idx[o + a] = e.t;
                            }
                        }
                    }
                }
            }
            continue;
        }
        for b in e.b0..e.b1 {
            let y = yf[b];
            let (lo, hi) = row_span(r, s, y, e.a0, e.a1);
            if lo >= hi {
                continue;
            }
            let o = (b - row0) * w;
            if r.flat {
                idx[o + lo..o + hi].fill(e.t);
            } else {
                for a in lo..hi {
                    let z = s.depth(xf[a], y);
                    if z < zb[o + a] {
                        zb[o + a] = z;
                        idx[o + a] = e.t;
                    }
                }
            }
        }
    }
}

/// The columns `lo..hi` of the row at fixed-point `y` that triangle `s` covers, within
/// columns `a0..a1` of `r` (empty when `lo >= hi`): each edge's crossing estimated by a
/// division, then moved to the exact fixed-point test's answer.
#[inline(always)]
pub(crate) fn row_span(r: &Rows, s: &Setup, y: f64, a0: usize, a1: usize) -> (usize, usize) {
    let xf = r.xf;
    let (mut lo, mut hi) = (a0, a1);
    for j in 0..3 {
        let ey = s.b[j] * y + s.c[j];
        let aj = s.a[j];
        if aj == 0.0 {
            if ey <= 0.0 {
                hi = lo;
            }
            continue;
        }
        let test = |i: usize| aj * xf[i] + ey > 0.0;
        // a_k = −dy, so −ey / (a_k · SUBPIXEL) = ey · inv_a_k
        let est = (ey * s.inv_a[j] - r.ox) * r.inv_sx;
        if aj > 0.0 {
            lo = crossing(test, est.ceil(), lo, hi, true);
        } else {
            hi = crossing(test, est.ceil(), lo, hi, false);
        }
        if lo >= hi {
            break;
        }
    }
    (lo, hi)
}

impl GridRenderer for GridRaster<'_> {
    fn render_grid(&self, g: &Grid, out: &mut [f32]) -> Result<()> {
        let [w, h] = g.size;
        if out.len() != w * h * 4 {
            return Err(invalid(format!(
                "grid {}: output has {} values, expected {w} × {h} × 4",
                g.index,
                out.len()
            )));
        }
        if w == 0 || h == 0 {
            return Ok(());
        }
        let owned;
        let tris: &[Setup] = match &self.fixed {
            Some(t) => t,
            None => {
                let (time, lens) = time_lens(&g.extra);
                owned = setups(self.scene, self.size, time, lens);
                &owned
            }
        };
        let xf: Vec<f64> = (0..w).map(|a| snap(g.position(a, 0)[0])).collect();
        let yf: Vec<f64> = (0..h).map(|b| snap(g.position(0, b)[1])).collect();
        let nb = h.div_ceil(BAND);
        let mut bins: Vec<Vec<Binned>> = (0..nb).map(|_| Vec::new()).collect();
        for (t, s) in tris.iter().enumerate() {
            let Some((cols, rows)) = s.sample_box(&xf, &yf) else {
                continue;
            };
            let (a0, a1, b0, b1) = (cols.start, cols.end, rows.start, rows.end);
            for (k, bin) in bins
                .iter_mut()
                .enumerate()
                .take((b1 - 1) / BAND + 1)
                .skip(b0 / BAND)
            {
                let (lo, hi) = (b0.max(k * BAND), b1.min((k + 1) * BAND));
                bin.push(Binned {
                    t: t as u32,
                    a0,
                    a1,
                    b0: lo,
                    b1: hi,
                });
            }
        }
        let flat = self.scene.is_flat();
        let bg = self.scene.background;
        let (ox, sx) = (g.offset[0], g.spacing[0]);
        let path = SimdPath::current();
        out.par_chunks_mut(BAND * w * 4)
            .zip(bins.par_iter())
            .enumerate()
            .for_each(|(k, (chunk, bin))| {
                let rows = chunk.len() / (4 * w);
                let mut idx = vec![NONE; rows * w];
                let mut zb = if flat {
                    Vec::new()
                } else {
                    vec![f64::INFINITY; rows * w]
                };
                let r = Rows {
                    tris,
                    xf: &xf,
                    yf: &yf,
                    ox,
                    inv_sx: 1.0 / sx,
                    flat,
                };
                crate::wide_dispatch!(
                    path,
                    (
                        r: &Rows = &r,
                        bin: &[Binned] = bin,
                        row0: usize = k * BAND,
                        idx: &mut [u32] = &mut idx,
                        zb: &mut [f64] = &mut zb,
                    ) -> () {
                        cover_rows(r, bin, row0, idx, zb)
                    }
                );
                for (px, &i) in chunk.chunks_exact_mut(4).zip(&idx) {
                    px.copy_from_slice(if i == NONE {
                        &bg
                    } else {
                        &tris[i as usize].color
                    });
                }
            });
        Ok(())
    }
}
