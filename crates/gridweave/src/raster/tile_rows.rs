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
struct Pass<'a> {
    /// Per column class: (pixel row of the grid's first row, its rows' fixed-point y).
    grids: Vec<Option<(usize, &'a [f64])>>,
    /// Fixed-point x of the pass's sample in each pixel column, padded to whole 8-lane
    /// chunks (a point inside the pixel where the pass has none: see `holes`).
    xs: Vec<f64>,
    /// `xs[i] = 256 (i − l) + xoff[l]` for the lane l = i mod 8 of every chunk, when that
    /// holds exactly (mx divides the lane count and the snapped offsets repeat).
    xoff: Option<F64x8>,
    /// Pixel columns without a sample in this pass.
    holes: Vec<u32>,
}

/// The passes of a layout whose grids all have whole-pixel spacing (mx, my).
pub(super) struct Passes<'a> {
    mx: usize,
    my: usize,
    w: usize,
    /// The passes of each row class, in order.
    by_class: Vec<Vec<Pass<'a>>>,
}

impl<'a> Passes<'a> {
    /// Passes of `grids` (in layout order; empty grids left out) on an image `w` wide.
    pub fn new(grids: &[ClassGrid<'a>], mx: usize, my: usize, w: usize) -> Passes<'a> {
        // groups[cy][cx]: the grids of one class, in layout order
        let mut groups: Vec<Vec<Vec<&ClassGrid<'a>>>> = vec![vec![Vec::new(); mx]; my];
        for g in grids {
            groups[g.first[1] % my][g.first[0] % mx].push(g);
        }
        let by_class = groups
            .iter()
            .map(|cls| {
                let n = cls.iter().map(Vec::len).max().unwrap_or(0);
                (0..n)
                    .map(|k| {
                        let mut xs: Vec<f64> = (0..padded(w))
                            .map(|i| (i as f64 + 0.5) * SUBPIXEL)
                            .collect();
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
                                    (g.first[1], g.yf)
                                })
                            })
                            .collect();
                        let holes = (0..w as u32).filter(|&i| !have[i as usize]).collect();
                        let xoff = periodic_x(&xs, &have, mx);
                        Pass {
                            grids,
                            xs,
                            xoff,
                            holes,
                        }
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

/// `n` rounded up to whole 8-lane chunks.
fn padded(n: usize) -> usize {
    n.div_ceil(F64x8::LANES) * F64x8::LANES
}

/// The lane offsets `xoff` with `xs[i] = 256 (i − l) + xoff[l]` (l = i mod 8) at every
/// sampled pixel, if there are such (the pixels without a sample may differ).
fn periodic_x(xs: &[f64], have: &[bool], mx: usize) -> Option<F64x8> {
    const L: usize = F64x8::LANES;
    if !L.is_multiple_of(mx) {
        return None;
    }
    let mut off = [f64::NAN; L];
    for (i, (&x, &h)) in xs.iter().zip(have).enumerate() {
        if !h {
            continue;
        }
        let d = x - (i - i % L) as f64 * SUBPIXEL;
        let l = i % L;
        if off[l].is_nan() {
            off[l] = d;
        } else if off[l] != d {
            return None;
        }
    }
    // lanes of a class without samples: any point of their pixel
    for (l, o) in off.iter_mut().enumerate() {
        if o.is_nan() {
            *o = (l as f64 + 0.5) * SUBPIXEL;
        }
    }
    Some(F64x8(off))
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
    pub passes: &'a Passes<'a>,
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

/// The samples of one pixel row of a pass, eight lanes at a time (chunks start at multiples
/// of 8).
trait RowSamples {
    /// What a triangle precomputes for the row.
    type Edges;
    fn edges(&self, s: &Setup) -> Self::Edges;
    /// All-ones in the lanes of chunk `i..i + 8` inside `s` (exact edge tests).
    fn inside(&self, s: &Setup, e: &Self::Edges, i: usize) -> U32x8;
}

/// Samples whose x repeat with the lanes ([`Pass::xoff`]) and whose y repeat with the column
/// classes (mx divides 8): E_k = a_k · 256 i + (a_k · xoff + b_k · y + c_k), one addition per
/// lane and edge (all integers, exact).
struct Periodic {
    xoff: F64x8,
    y: F64x8,
}

impl RowSamples for Periodic {
    type Edges = [F64x8; 3];
    #[inline(always)]
    fn edges(&self, s: &Setup) -> [F64x8; 3] {
        // written out: the closure of an array map is not inlined into the SIMD build
        let (x, y) = (self.xoff, self.y);
        [
            x.mul_add_lanes(s.a[0], y.mul_add(s.b[0], s.c[0])),
            x.mul_add_lanes(s.a[1], y.mul_add(s.b[1], s.c[1])),
            x.mul_add_lanes(s.a[2], y.mul_add(s.b[2], s.c[2])),
        ]
    }
    #[inline(always)]
    fn inside(&self, s: &Setup, e: &[F64x8; 3], i: usize) -> U32x8 {
        let x = (i as f64) * SUBPIXEL;
        e[0].add_splat(s.a[0] * x)
            .positive()
            .and(e[1].add_splat(s.a[1] * x).positive())
            .and(e[2].add_splat(s.a[2] * x).positive())
    }
}

/// Any samples: x listed per pixel, y per column class (`yrep[c]` for c in 0..mx + 8 is the
/// y of class c mod mx).
struct Listed<'a> {
    xs: &'a [f64],
    yrep: &'a [f64],
    mx: usize,
}

impl RowSamples for Listed<'_> {
    type Edges = ();
    #[inline(always)]
    fn edges(&self, _: &Setup) {}
    #[inline(always)]
    fn inside(&self, s: &Setup, _: &(), i: usize) -> U32x8 {
        let x = F64x8::load(&self.xs[i..]);
        let y = F64x8::load(&self.yrep[class_of(i, self.mx)..]);
        x.mul_add_lanes(s.a[0], y.mul_add(s.b[0], s.c[0]))
            .positive()
            .and(
                x.mul_add_lanes(s.a[1], y.mul_add(s.b[1], s.c[1]))
                    .positive(),
            )
            .and(
                x.mul_add_lanes(s.a[2], y.mul_add(s.b[2], s.c[2]))
                    .positive(),
            )
    }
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
/// of the row inside `s`: the tests are exact, so the eight-lane chunks start at multiples of 8
/// and may reach past `lo..hi` (rows are padded to whole chunks).
#[inline(always)]
fn test_lanes<R: RowSamples>(
    r: &R,
    s: &Setup,
    e: &R::Edges,
    t: u32,
    lo: usize,
    hi: usize,
    idx: &mut [u32],
) {
    const L: usize = F64x8::LANES;
    let mut i = lo - lo % L;
    while i < hi {
        let slot = &mut idx[i..i + L];
        r.inside(s, e, i).select(t, U32x8::load(slot)).store(slot);
        i += L;
    }
}

/// Writes the owner of every sample of one pixel row and pass to `idx` (entries no triangle
/// covers keep their value), triangles in `active` order (painter's order); `ymin`, `ymax`:
/// the smallest and largest y of the row's samples.
#[inline(always)]
fn cover_row<R: RowSamples>(
    tr: &TileRows,
    active: &[u32],
    r: &R,
    ymin: f64,
    ymax: f64,
    idx: &mut [u32],
) {
    for &t in active {
        let (s, bx) = (&tr.tris[t as usize], tr.boxes[t as usize]);
        if bx.c1 - bx.c0 <= NARROW {
            test_lanes(r, s, &r.edges(s), t, bx.c0, bx.c1, idx);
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
        let e = r.edges(s);
        if ilo < ihi {
            test_lanes(r, s, &e, t, lo, ilo, idx);
            idx[ilo..ihi].fill(t);
            test_lanes(r, s, &e, t, ihi, hi, idx);
        } else {
            test_lanes(r, s, &e, t, lo, hi, idx);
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
            sc.idx.resize(pass.xs.len(), bg);
            match pass.xoff {
                Some(xoff) => {
                    let y = F64x8::load(&sc.yrep);
                    let r = Periodic { xoff, y };
                    cover_row(tr, &sc.active, &r, ymin, ymax, &mut sc.idx);
                }
                None => {
                    let r = Listed {
                        xs: &pass.xs,
                        yrep: &sc.yrep,
                        mx,
                    };
                    cover_row(tr, &sc.active, &r, ymin, ymax, &mut sc.idx);
                }
            }
            for &i in &pass.holes {
                sc.idx[i as usize] = zero;
            }
            for &cx in &sc.missing {
                for i in (cx..w).step_by(mx) {
                    sc.idx[i] = zero;
                }
            }
            add_indexed(dst, 0, 1, &sc.idx[..w], tr.palette);
        }
    }
}
