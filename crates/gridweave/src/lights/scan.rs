//! Nearest-surface scan conversion of set-up triangles over a regular lattice of sample
//! positions (a camera grid or a shadow-map face), by the rasterizer's own scan converter
//! ([`cover_rows`]: its fixed point, edge functions, fill rule, row spans and depth test).
//! Returns, per sample, the nearest triangle and its depth.
use crate::raster::Setup;
use crate::raster::{cover_rows, row_span, Binned, Rows};
use crate::wide::SimdPath;

/// No triangle.
pub const NONE: u32 = u32::MAX;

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
    let w = l.xf.len();
    let mut out = vec![f32::INFINITY; w * l.yf.len()];
    let bin = boxes(tris, l);
    if bin.is_empty() {
        return out;
    }
    let r = rows(tris, l);
    crate::wide_dispatch!(
        SimdPath::current(),
        (r: &Rows = &r, bin: &[Binned] = &bin, out: &mut [f32] = &mut out) -> () {
            fill_depth(r, bin, out)
        }
    );
    out
}

#[inline(always)]
fn fill_depth(r: &Rows, bin: &[Binned], out: &mut [f32]) {
    let w = r.xf.len();
    for e in bin {
        let s = &r.tris[e.t as usize];
        // z = Σ_k (E_k − bias_k) · zw_k = A·x + B·y + C
        let a = s.a[0] * s.zw[0] + s.a[1] * s.zw[1] + s.a[2] * s.zw[2];
        let b = s.b[0] * s.zw[0] + s.b[1] * s.zw[1] + s.b[2] * s.zw[2];
        let c = (s.c[0] - s.bias[0]) * s.zw[0]
            + (s.c[1] - s.bias[1]) * s.zw[1]
            + (s.c[2] - s.bias[2]) * s.zw[2];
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
