//! Full-resolution rows for the fused band renderer, for tiles of whole pixels (mx × my,
//! the accumulation buffer's 1 × 1 included) in static 2-D scenes.
//!
//! With a tile of whole pixels every grid's samples fall into the pixels of one class
//! (column mod mx, row mod my), one sample per pixel. A **pass** takes, for one row class,
//! the k-th grid (in layout order) of every column class: in one pixel row its samples are
//! one per pixel, at fixed-point x `xs[i]` (a non-decreasing list: each lies in its pixel)
//! and at a y that depends only on the column class. The scan converter then runs once per
//! pixel row and pass, over full-resolution rows — as many rows and span set-ups as the
//! accumulation buffer, whatever the tile — instead of once per grid row of every grid.
//!
//! The edge functions are still evaluated exactly at each sample's own fixed-point
//! position (integers below 2^53 in f64, so the order of the operations does not matter),
//! so the owners are those of the grid scan converter. A wide triangle's span in a row is
//! bracketed from its edges' crossings at the smallest and largest y of the row's classes,
//! estimated with a safety margin (no walk to the exact crossing, no branch per sample):
//! samples inside the inner bracket are inside for every class and filled, those between the
//! brackets are tested eight lanes at a time. Each pixel receives its samples in layout order
//! (pass k of its class is its k-th grid), so the sums are the interleaver's, bit for bit.
use super::fixed::{Setup, SUBPIXEL};
use crate::wide::{add_indexed, F64x8, Rgba, U32x8};

/// Bounding boxes at most this many pixels wide are tested sample by sample.
const NARROW: usize = 32;

/// Where one grid's samples are, for [`Passes::new`].
pub(super) struct ClassGrid<'a> {
    /// Pixel (column, row) of sample (0, 0).
    pub first: [usize; 2],
    /// Fixed-point x of each column, y of each row.
    pub xf: &'a [f64],
    pub yf: &'a [f64],
}

/// One pass: for each column class, at most one grid.
struct Pass {
    /// Per column class: (pixel row of the grid's first row, its rows' fixed-point y).
    grids: Vec<Option<(usize, Vec<f64>)>>,
    /// Fixed-point x of the pass's sample in each pixel column (a point inside the pixel
    /// where the pass has none: see `holes`).
    xs: Vec<f64>,
    /// Pixel columns without a sample in this pass.
    holes: Vec<u32>,
}

/// The passes of a layout whose grids all have whole-pixel spacing (mx, my).
pub(super) struct Passes {
    mx: usize,
    my: usize,
    w: usize,
    /// The passes of each row class, in order.
    by_class: Vec<Vec<Pass>>,
}

impl Passes {
    /// Passes of `grids` (in layout order; empty grids left out) on an image `w` wide.
    pub fn new(grids: &[ClassGrid], mx: usize, my: usize, w: usize) -> Passes {
        // groups[cy][cx]: the grids of one class, in layout order
        let mut groups: Vec<Vec<Vec<&ClassGrid>>> = vec![vec![Vec::new(); mx]; my];
        for g in grids {
            groups[g.first[1] % my][g.first[0] % mx].push(g);
        }
        let by_class = groups
            .iter()
            .map(|cls| {
                let n = cls.iter().map(Vec::len).max().unwrap_or(0);
                (0..n)
                    .map(|k| {
                        let mut xs: Vec<f64> =
                            (0..w).map(|i| (i as f64 + 0.5) * SUBPIXEL).collect();
                        let mut have = vec![false; w];
                        let grids = cls
                            .iter()
                            .map(|c| {
                                c.get(k).map(|g| {
                                    for (a, &x) in g.xf.iter().enumerate() {
                                        let i = g.first[0] + a * mx;
                                        xs[i] = x;
                                        have[i] = true;
                                    }
                                    (g.first[1], g.yf.to_vec())
                                })
                            })
                            .collect();
                        let holes = (0..w as u32).filter(|&i| !have[i as usize]).collect();
                        Pass { grids, xs, holes }
                    })
                    .collect()
            })
            .collect();
        Passes {
            mx,
            my,
            w,
            by_class,
        }
    }

    /// How many passes [`Passes::new`] makes of grids with these first pixels.
    pub fn count(firsts: impl Iterator<Item = [usize; 2]>, mx: usize, my: usize) -> usize {
        let mut n = vec![vec![0usize; mx]; my];
        for f in firsts {
            n[f[1] % my][f[0] % mx] += 1;
        }
        n.iter().map(|c| c.iter().max().copied().unwrap_or(0)).sum()
    }
}

/// A triangle's pixel box: columns `c0..c1`, rows `r0..r1` (may hold pixels it misses).
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct PixelBox {
    c0: usize,
    c1: usize,
    r0: usize,
    r1: usize,
}

impl PixelBox {
    /// The pixels whose samples can lie in the triangle's fixed-point bounding box: the
    /// samples of pixel i have fixed-point coordinates in [256 i, 256 (i + 1)].
    pub fn new(s: &Setup, w: usize, h: usize) -> PixelBox {
        let range = |v0: f64, v1: f64, n: usize| {
            let lo = ((v0 / SUBPIXEL).ceil() - 1.0).max(0.0);
            let hi = (v1 / SUBPIXEL).floor() + 1.0;
            if hi <= 0.0 || lo >= n as f64 {
                (0, 0)
            } else {
                (lo as usize, (hi as usize).min(n))
            }
        };
        let (c0, c1) = range(s.x0, s.x1, w);
        let (r0, r1) = range(s.y0, s.y1, h);
        PixelBox { c0, c1, r0, r1 }
    }

    fn is_empty(&self) -> bool {
        self.c0 >= self.c1 || self.r0 >= self.r1
    }
}

/// What a band's rows read.
pub(super) struct TileRows<'a> {
    pub passes: &'a Passes,
    pub tris: &'a [Setup],
    pub boxes: &'a [PixelBox],
    /// Colours of the triangles, then the background, then zero (for pixels a pass misses).
    pub palette: &'a [Rgba],
}

/// Reused buffers of one band.
#[derive(Default)]
pub(super) struct RowScratch {
    active: Vec<u32>,
    idx: Vec<u32>,
    yrep: Vec<f64>,
    missing: Vec<usize>,
}

/// `i mod m` (a mask for the usual powers of two).
#[inline(always)]
fn class_of(i: usize, m: usize) -> usize {
    if m.is_power_of_two() {
        i & (m - 1)
    } else {
        i % m
    }
}

/// Sets `idx[i] = t` for the samples of `lo..hi` inside `s`, and possibly for other samples
/// of the row inside `s`: the tests are exact, so eight-lane chunks may reach past `lo..hi`
/// (anywhere in the row) to avoid scalar remainders. The sample of pixel i is at (`xs[i]`,
/// `yrep[i mod mx]`); `yrep` repeats the mx class values so that eight consecutive lanes read
/// one slice.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn test_lanes(
    s: &Setup,
    t: u32,
    xs: &[f64],
    yrep: &[f64],
    mx: usize,
    lo: usize,
    hi: usize,
    idx: &mut [u32],
) {
    const L: usize = F64x8::LANES;
    if lo >= hi {
        return;
    }
    let w = xs.len();
    if w < L {
        for i in lo..hi {
            let (x, y) = (xs[i], yrep[class_of(i, mx)]);
            if (0..3).all(|k| s.a[k] * x + (s.b[k] * y + s.c[k]) > 0.0) {
                idx[i] = t;
            }
        }
        return;
    }
    let mut i = lo.min(w - L);
    loop {
        let o = class_of(i, mx);
        let x = F64x8::load(&xs[i..]);
        let y = F64x8::load(&yrep[o..]);
        let m = x
            .mul_add_lanes(s.a[0], y.mul_add(s.b[0], s.c[0]))
            .positive()
            .and(
                x.mul_add_lanes(s.a[1], y.mul_add(s.b[1], s.c[1]))
                    .positive(),
            )
            .and(
                x.mul_add_lanes(s.a[2], y.mul_add(s.b[2], s.c[2]))
                    .positive(),
            );
        let slot = &mut idx[i..i + L];
        m.select(t, U32x8::load(slot)).store(slot);
        if i + L >= hi {
            break;
        }
        // the last chunk ends at hi (or the row's end)
        i = (i + L).min(hi.max(L) - L).min(w - L);
    }
}

/// Writes the owner of every sample of one pixel row and pass to `idx` (entries no triangle
/// covers keep their value), triangles in `active` order (painter's order).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn cover_row(
    tr: &TileRows,
    active: &[u32],
    xs: &[f64],
    yrep: &[f64],
    ymin: f64,
    ymax: f64,
    mx: usize,
    idx: &mut [u32],
) {
    for &t in active {
        let (s, bx) = (&tr.tris[t as usize], tr.boxes[t as usize]);
        if bx.c1 - bx.c0 <= NARROW {
            test_lanes(s, t, xs, yrep, mx, bx.c0, bx.c1, idx);
            continue;
        }
        // [lo, hi): holds every sample inside for some class; [ilo, ihi): only samples
        // inside for every class. Both from the crossings' estimates with a margin, so no
        // walk is needed: the samples between them are tested exactly.
        let (c0, c1) = (bx.c0 as f64, bx.c1 as f64);
        let (mut lo, mut hi) = (c0, c1);
        let (mut ilo, mut ihi) = (c0, c1);
        for k in 0..3 {
            let (a, b, c) = (s.a[k], s.b[k], s.c[k]);
            let (e0, e1) = (b * ymin + c, b * ymax + c);
            let (elo, ehi) = if e0 <= e1 { (e0, e1) } else { (e1, e0) };
            if a == 0.0 {
                if ehi <= 0.0 {
                    hi = lo;
                }
                if elo <= 0.0 {
                    ihi = ilo;
                }
                continue;
            }
            // a·X + e > 0 left or right of the pixel x = e · inv_a (a = −dy); the samples of
            // pixel i have X in [256 i, 256 (i + 1)] and the estimate errs by far less than
            // a pixel, so one pixel of margin each side is safe
            let (xo, xi) = ((ehi * s.inv_a[k]).floor(), (elo * s.inv_a[k]).floor());
            if a > 0.0 {
                lo = lo.max(xo - 1.0);
                ilo = ilo.max(xi + 2.0);
            } else {
                hi = hi.min(xo + 2.0);
                ihi = ihi.min(xi - 1.0);
            }
        }
        if lo >= hi {
            continue;
        }
        let (lo, hi) = (lo as usize, hi as usize);
        let (ilo, ihi) = (ilo.clamp(c0, c1) as usize, ihi.clamp(c0, c1) as usize);
        let (ilo, ihi) = (ilo.max(lo), ihi.min(hi));
        if ilo < ihi {
            test_lanes(s, t, xs, yrep, mx, lo, ilo, idx);
            idx[ilo..ihi].fill(t);
            test_lanes(s, t, xs, yrep, mx, ihi, hi, idx);
        } else {
            test_lanes(s, t, xs, yrep, mx, lo, hi, idx);
        }
    }
}

/// Renders every pass into the band of pixel rows `j0..` held in `out` (W × 4 per row);
/// `bin`: the triangles whose boxes reach the band, in draw order.
#[inline(always)]
pub(super) fn band_tile_rows(
    tr: &TileRows,
    bin: &[u32],
    j0: usize,
    out: &mut [f32],
    sc: &mut RowScratch,
) {
    let p = tr.passes;
    let (mx, w) = (p.mx, p.w);
    let ntri = tr.tris.len() as u32;
    let (bg, zero) = (ntri, ntri + 1);
    for (r, dst) in out.chunks_exact_mut(4 * w).enumerate() {
        let j = j0 + r;
        sc.active.clear();
        sc.active.extend(bin.iter().copied().filter(|&t| {
            let b = tr.boxes[t as usize];
            !b.is_empty() && b.r0 <= j && j < b.r1
        }));
        for pass in &p.by_class[j % p.my] {
            // each column class's y in this row (a point of the row where it has none)
            sc.yrep.clear();
            sc.missing.clear();
            let (mut ymin, mut ymax) = (f64::INFINITY, f64::NEG_INFINITY);
            for (cx, g) in pass.grids.iter().enumerate() {
                let y = g.as_ref().and_then(|(first, yf)| {
                    (j >= *first).then(|| yf.get((j - first) / p.my)).flatten()
                });
                let y = match y {
                    Some(&y) => y,
                    None => {
                        sc.missing.push(cx);
                        (j as f64 + 0.5) * SUBPIXEL
                    }
                };
                ymin = ymin.min(y);
                ymax = ymax.max(y);
                sc.yrep.push(y);
            }
            if sc.missing.len() == mx {
                continue;
            }
            for q in mx..mx + F64x8::LANES {
                sc.yrep.push(sc.yrep[q % mx]);
            }
            sc.idx.clear();
            sc.idx.resize(w, bg);
            cover_row(
                tr,
                &sc.active,
                &pass.xs,
                &sc.yrep,
                ymin,
                ymax,
                mx,
                &mut sc.idx,
            );
            for &i in &pass.holes {
                sc.idx[i as usize] = zero;
            }
            for &cx in &sc.missing {
                for i in (cx..w).step_by(mx) {
                    sc.idx[i] = zero;
                }
            }
            add_indexed(dst, 0, 1, &sc.idx, tr.palette);
        }
    }
}
