//! Nearest-surface scan conversion of set-up triangles over a regular lattice of sample
//! positions (a camera grid or a shadow-map face), by the rasterizer's own scan converter
//! ([`cover_rows`]: its fixed point, edge functions, fill rule, row spans and depth test).
//! Returns, per sample, the nearest triangle and its depth.
use crate::raster::Setup;
use crate::raster::{cover_rows, row_span, Binned, Rows};
use crate::wide::SimdPath;

/// No triangle.
pub const NONE: u32 = u32::MAX;
/// Bounding boxes at most this many columns wide are depth-filled sample by sample (the
/// three exact edge tests of every sample of a box row, in SIMD lanes) instead of by row
/// spans: the same samples (a row's inside samples are the span's), without the crossing
/// walks, which cost more than the tests on a few columns.
const NARROW: usize = 64;
/// Columns a narrow box is filled by at a time (eight f64 lanes).
const LANES: usize = 8;

/// A regular lattice of sample positions: fixed-point x of each column and y of each row
/// (ascending), and the pixel position of column `a` as `ox + a · sx` (the scan converter's
/// estimate of where an edge crosses a row).
pub struct Lattice<'a> {
    /// Fixed-point x per column.
    pub xf: &'a [f64],
    /// Fixed-point y per row.
    pub yf: &'a [f64],
    /// x of column 0 and the column spacing, in pixels.
    pub ox: f64,
    /// Column spacing in pixels.
    pub sx: f64,
}

/// The samples of `l` inside each triangle's bounding box, in `tris` order.
fn boxes(tris: &[Setup], l: &Lattice) -> Vec<Binned> {
    tris.iter()
        .enumerate()
        .filter_map(|(t, s)| {
            let (cols, rows) = s.sample_box(l.xf, l.yf)?;
            Some(Binned {
                t: t as u32,
                a0: cols.start,
                a1: cols.end,
                b0: rows.start,
                b1: rows.end,
            })
        })
        .collect()
}

fn rows<'a>(tris: &'a [Setup], l: &Lattice<'a>) -> Rows<'a> {
    Rows {
        tris,
        xf: l.xf,
        yf: l.yf,
        ox: l.ox,
        inv_sx: 1.0 / l.sx,
        flat: false,
    }
}

/// Ids and depths of the nearest triangle at every sample of lattice `l`, row-major.
/// `ids[k]` is the index into `tris` of the triangle seen at sample k, or [`NONE`] (depth
/// +∞); ties go to the earlier triangle.
pub fn nearest(tris: &[Setup], l: &Lattice) -> (Vec<u32>, Vec<f64>) {
    let (w, h) = (l.xf.len(), l.yf.len());
    let mut ids = vec![NONE; w * h];
    let mut depth = vec![f64::INFINITY; w * h];
    let bin = boxes(tris, l);
    if bin.is_empty() {
        return (ids, depth);
    }
    let r = rows(tris, l);
    crate::wide_dispatch!(
        SimdPath::current(),
        (
            r: &Rows = &r,
            bin: &[Binned] = &bin,
            idx: &mut [u32] = &mut ids,
            zb: &mut [f64] = &mut depth,
        ) -> () {
            cover_rows(r, bin, 0, idx, zb)
        }
    );
    (ids, depth)
}

/// The nearest depth at every sample of lattice `l` (row-major, +∞ where no triangle is),
/// depth only: the same samples as [`nearest`] (the scan converter's row spans), the depth
/// evaluated as one plane per triangle, a row span at a time in SIMD lanes, stored as f32.
pub fn depth(tris: &[Setup], l: &Lattice) -> Vec<f32> {
    depth_narrow(tris, l, NARROW)
}

/// [`depth`] with boxes at most `narrow` columns wide filled sample by sample.
fn depth_narrow(tris: &[Setup], l: &Lattice, narrow: usize) -> Vec<f32> {
    let w = l.xf.len();
    let mut out = vec![f32::INFINITY; w * l.yf.len()];
    let bin = boxes(tris, l);
    if bin.is_empty() {
        return out;
    }
    let r = rows(tris, l);
    crate::wide_dispatch!(
        SimdPath::current(),
        (r: &Rows = &r, bin: &[Binned] = &bin, narrow: usize = narrow, out: &mut [f32] = &mut out) -> () {
            fill_depth(r, bin, narrow, out)
        }
    );
    out
}

#[inline(always)]
fn fill_depth(r: &Rows, bin: &[Binned], narrow: usize, out: &mut [f32]) {
    let w = r.xf.len();
    for e in bin {
        let s = &r.tris[e.t as usize];
        // z = Σ_k (E_k − bias_k) · zw_k = A·x + B·y + C
        let a = s.a[0] * s.zw[0] + s.a[1] * s.zw[1] + s.a[2] * s.zw[2];
        let b = s.b[0] * s.zw[0] + s.b[1] * s.zw[1] + s.b[2] * s.zw[2];
        let c = (s.c[0] - s.bias[0]) * s.zw[0]
            + (s.c[1] - s.bias[1]) * s.zw[1]
            + (s.c[2] - s.bias[2]) * s.zw[2];
        if e.a1 - e.a0 <= narrow {
            fill_box(r, s, e, (a, b, c), out);
            continue;
        }
        for row in e.b0..e.b1 {
            let y = r.yf[row];
            let (lo, hi) = row_span(r, s, y, e.a0, e.a1);
            if lo >= hi {
                continue;
            }
            let zr = b * y + c;
            let o = row * w;
            for (d, &x) in out[o + lo..o + hi].iter_mut().zip(&r.xf[lo..hi]) {
                let z = (a * x + zr) as f32;
                *d = if z < *d { z } else { *d };
            }
        }
    }
}

/// The depth fill of triangle `s`'s box `e` sample by sample: plane (a, b, c) where all three
/// edge functions are positive (the test [`row_span`] moves its span ends to, exact in fixed
/// point, so the same samples). The columns are widened to whole chunks of [`LANES`] within
/// the lattice: a sample outside the box is outside the triangle (the exact test says so), so
/// the extra columns write nothing and no row ends in a scalar remainder loop.
#[inline(always)]
fn fill_box(r: &Rows, s: &Setup, e: &Binned, (a, b, c): (f64, f64, f64), out: &mut [f32]) {
    let w = r.xf.len();
    let len = (e.a1 - e.a0).div_ceil(LANES) * LANES;
    let (c0, c1) = if len <= w {
        let c1 = (e.a0 + len).min(w);
        (c1 - len, c1)
    } else {
        (e.a0, e.a1)
    };
    let xs = &r.xf[c0..c1];
    for row in e.b0..e.b1 {
        let y = r.yf[row];
        let ey = [
            s.b[0] * y + s.c[0],
            s.b[1] * y + s.c[1],
            s.b[2] * y + s.c[2],
        ];
        let zr = b * y + c;
        let o = row * w;
        let sample = |d: &mut f32, x: f64| {
            let inside = (s.a[0] * x + ey[0] > 0.0)
                & (s.a[1] * x + ey[1] > 0.0)
                & (s.a[2] * x + ey[2] > 0.0);
            let z = (a * x + zr) as f32;
            *d = if inside & (z < *d) { z } else { *d };
        };
        let (dc, dr) = out[o + c0..o + c1].as_chunks_mut::<LANES>();
        let (xc, xr) = xs.as_chunks::<LANES>();
        for (d, x) in dc.iter_mut().zip(xc) {
            for k in 0..LANES {
                sample(&mut d[k], x[k]);
            }
        }
        for (d, &x) in dr.iter_mut().zip(xr) {
            sample(d, x);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::raster::{snap, ScreenTriangle};
    use crate::rng::Stream;

    /// Random triangles over a `w` × `h` window, from slivers a texel wide to ones wider
    /// than the window, with random depths.
    fn triangles(seed: u64, w: f64, h: f64, n: usize) -> Vec<Setup> {
        let mut r = Stream::new(seed, 0x5ca7);
        (0..n)
            .filter_map(|_| {
                let (cx, cy) = (r.next_f64() * w, r.next_f64() * h);
                let size = [1.0, 4.0, 30.0, 2.0 * w][r.below(4)];
                let p = [0; 3].map(|_| {
                    [
                        (cx + (r.next_f64() - 0.5) * size) as f32,
                        (cy + (r.next_f64() - 0.5) * 2.0 * h) as f32,
                        (-1.0 / (0.5 + 4.0 * r.next_f64())) as f32,
                    ]
                });
                Setup::new(&ScreenTriangle { p, color: [0.0; 4] })
            })
            .collect()
    }

    #[test]
    fn narrow_boxes_fill_the_samples_of_the_row_spans() {
        for (seed, (w, h, ox, sx)) in [
            (32, 16, 0.5, 1.0),
            (5, 3, 0.5, 1.0),
            (256, 256, 0.5, 1.0),
            (37, 23, 1.3, 4.0),
            (128, 9, 0.25, 2.0),
        ]
        .into_iter()
        .enumerate()
        {
            let xf: Vec<f64> = (0..w).map(|i| snap(ox + i as f64 * sx)).collect();
            let yf: Vec<f64> = (0..h).map(|j| snap(0.7 + j as f64 * sx)).collect();
            let l = Lattice {
                xf: &xf,
                yf: &yf,
                ox,
                sx,
            };
            let tris = triangles(seed as u64, w as f64 * sx, h as f64 * sx, 300);
            let spans = depth_narrow(&tris, &l, 0);
            let bits = |v: &[f32]| v.iter().map(|z| z.to_bits()).collect::<Vec<_>>();
            assert!(spans.iter().filter(|z| z.is_finite()).count() > w * h / 2);
            for narrow in [1, 8, NARROW, usize::MAX] {
                assert_eq!(bits(&depth_narrow(&tris, &l, narrow)), bits(&spans));
            }
            // and every narrow box really took the sample path somewhere
            assert!(boxes(&tris, &l).iter().any(|e| e.a1 - e.a0 <= NARROW));
        }
    }
}
