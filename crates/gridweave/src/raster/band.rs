//! The fused renderer for the box filter: no grid image is made. The output image is cut
//! into bands of pixel rows small enough to stay in the core's cache; a band takes every
//! grid in turn, scan-converts the grid rows that fall into it (the scan converter of
//! [`GridRaster`](super::GridRaster), [`cover_rows`]) and adds each sample's colour straight
//! to its pixel. After the last grid the band is divided by its sample counts while still in
//! cache. Bands run in parallel.
//!
//! Every pixel receives its samples in the order the interleaver adds them (grid by grid, in
//! layout order; within a grid, row by row and column by column) and sums them in f32 the same
//! way, and the counts are exact small integers, so the image is bit for bit the grid-image
//! path's ([`render_grids`](crate::interleave::render_grids) with [`GridRaster`]), for any
//! number of threads and any [`SimdPath`].
//!
//! [`GridRaster`]: super::GridRaster
use super::fixed::{snap, Setup, SUBPIXEL};
use super::grid::{cover_rows, setups, time_lens, Binned, Rows};
use super::scene::Scene;
use super::tile_rows::{band_tile_rows, ClassGrid, Passes, PixelBox, RowScratch, TileRows};
use crate::error::{invalid, Result};
use crate::interleave::{first_row, support_columns, support_rows, Filter};
use crate::layout::{Grid, Layout};
use crate::watch::Watch;
use crate::wide::{add_indexed, Rgba, SimdPath};
use rayon::prelude::*;

/// Bytes of output (RGBA f32) per band: a band and its scratch stay in a core's L2 cache.
const BAND_BYTES: usize = 256 << 10;
/// Grids of a moving or thin-lens scene set up at once (each has its own triangles).
const SETUP_BATCH: usize = 16;
/// Largest size of the passes' sample positions ([`Passes`]) before the per-grid path is
/// taken instead.
const PASS_BYTES: usize = 64 << 20;

/// Where one grid's samples are and which pixels they fall into.
struct GridGeo {
    /// Fixed-point x of each column, y of each row.
    xf: Vec<f64>,
    yf: Vec<f64>,
    /// Pixel column of each grid column, pixel row of each grid row.
    cols: Vec<u32>,
    rows: Vec<u32>,
    /// `Some((first, step))` when column a falls into pixel `first + a·step` (every tile of
    /// integer width): runs of equal colour are then added without a column table.
    affine: Option<(usize, usize)>,
}

impl GridGeo {
    fn new(g: &Grid) -> GridGeo {
        let xs: Vec<f64> = (0..g.size[0]).map(|a| g.position(a, 0)[0]).collect();
        let ys: Vec<f64> = (0..g.size[1]).map(|b| g.position(0, b)[1]).collect();
        // the interleaver's pixel of a sample: floor of its position
        let cols: Vec<u32> = xs.iter().map(|x| x.floor() as u32).collect();
        let affine = match cols.as_slice() {
            [] => None,
            [c] => Some((*c as usize, 1)),
            [c0, c1, ..] if c1 > c0 => {
                let step = c1 - c0;
                (cols
                    .iter()
                    .enumerate()
                    .all(|(a, &c)| c == c0 + a as u32 * step))
                .then_some((*c0 as usize, step as usize))
            }
            _ => None,
        };
        GridGeo {
            xf: xs.iter().map(|&x| snap(x)).collect(),
            yf: ys.iter().map(|&y| snap(y)).collect(),
            cols,
            rows: ys.iter().map(|y| y.floor() as u32).collect(),
            affine,
        }
    }

    /// Grid rows whose samples fall into pixel rows `j0..j1`.
    fn rows_in(&self, j0: usize, j1: usize) -> (usize, usize) {
        (
            self.rows.partition_point(|&j| (j as usize) < j0),
            self.rows.partition_point(|&j| (j as usize) < j1),
        )
    }
}

/// The triangles one grid sees, set up, with their colours and the bands they reach.
struct Triangles {
    setups: Vec<Setup>,
    /// Colour of each triangle, then the background (the index of an uncovered sample).
    palette: Vec<Rgba>,
    /// Triangles whose bounding box reaches each band, in draw order.
    bins: Vec<Vec<u32>>,
}

impl Triangles {
    /// `apron`: how many pixels beyond its rows a band's samples reach (0 for the box).
    fn new(
        setups: Vec<Setup>,
        bg: [f32; 4],
        band_rows: usize,
        bands: usize,
        apron: f64,
    ) -> Triangles {
        let mut bins: Vec<Vec<u32>> = vec![Vec::new(); bands];
        for (t, s) in setups.iter().enumerate() {
            // samples of pixel row j have fixed-point y in [256 j, 256 (j + 1)]
            let j0 = ((s.y0 / SUBPIXEL - apron).ceil() - 1.0).max(0.0) as usize;
            let j1 = (s.y1 / SUBPIXEL + apron).floor();
            if j1 < 0.0 {
                continue;
            }
            let (k0, k1) = (j0 / band_rows, (j1 as usize / band_rows).min(bands - 1));
            if k0 > k1 {
                continue;
            }
            for bin in &mut bins[k0..=k1] {
                bin.push(t as u32);
            }
        }
        let mut palette: Vec<Rgba> = setups.iter().map(|s| Rgba(s.color)).collect();
        palette.push(Rgba(bg));
        Triangles {
            setups,
            palette,
            bins,
        }
    }
}

/// First index of the increasing `v` whose value is not below `x` (`ge`) or above `x`
/// (not `ge`), walking from the estimate `est`.
#[inline]
fn first_index(v: &[f64], x: f64, est: f64, ge: bool) -> usize {
    let before = |i: usize| if ge { v[i] < x } else { v[i] <= x };
    let mut i = if est.is_finite() {
        est.clamp(0.0, v.len() as f64) as usize
    } else {
        0
    };
    while i < v.len() && before(i) {
        i += 1;
    }
    while i > 0 && !before(i - 1) {
        i -= 1;
    }
    i
}

/// A triangle's bounding box on one grid, compact (so the boxes of many grids stay in
/// cache): columns `a0..a1`, rows `b0..b1`.
#[derive(Clone, Copy, Debug, Default)]
struct GridBox {
    a0: u32,
    a1: u32,
    b0: u32,
    b1: u32,
}

/// A triangle's bounding box in grid columns and rows (empty boxes have `a0 == a1`).
fn grid_box(g: &Grid, geo: &GridGeo, s: &Setup) -> GridBox {
    let est = |v: f64, o: f64, s: f64| (v / SUBPIXEL - o) / s;
    let (ox, sx) = (g.offset[0], g.spacing[0]);
    let (oy, sy) = (g.offset[1], g.spacing[1]);
    let a0 = first_index(&geo.xf, s.x0, est(s.x0, ox, sx).ceil(), true);
    let a1 = first_index(&geo.xf, s.x1, est(s.x1, ox, sx).floor() + 1.0, false);
    let b0 = first_index(&geo.yf, s.y0, est(s.y0, oy, sy).ceil(), true);
    let b1 = first_index(&geo.yf, s.y1, est(s.y1, oy, sy).floor() + 1.0, false);
    if a0 >= a1 || b0 >= b1 {
        GridBox::default()
    } else {
        // grids have fewer than 2^32 samples (the layout's limit)
        GridBox {
            a0: a0 as u32,
            a1: a1 as u32,
            b0: b0 as u32,
            b1: b1 as u32,
        }
    }
}

/// Grids with the same column-to-pixel map, for the sample counts: a pixel row's counts
/// are Σ over groups of (rows of the group's grids in it) × (columns in each pixel).
struct CountGroup {
    /// Grid columns falling into each pixel column.
    per_col: Vec<f32>,
    /// Rows of the group's grids falling into each pixel row.
    per_row: Vec<f32>,
}

fn count_groups(geos: &[GridGeo], w: usize, h: usize) -> Vec<CountGroup> {
    let mut groups: Vec<CountGroup> = Vec::new();
    let mut keys: Vec<usize> = Vec::new();
    for (g, geo) in geos.iter().enumerate() {
        let i = match keys.iter().position(|&k| geos[k].cols == geo.cols) {
            Some(i) => i,
            None => {
                let mut per_col = vec![0.0f32; w];
                for &c in &geo.cols {
                    per_col[c as usize] += 1.0;
                }
                keys.push(g);
                groups.push(CountGroup {
                    per_col,
                    per_row: vec![0.0; h],
                });
                groups.len() - 1
            }
        };
        for &r in &geo.rows {
            groups[i].per_row[r as usize] += 1.0;
        }
    }
    groups
}

/// One grid's part of a band: its geometry, triangles and their boxes.
struct GridWork<'a> {
    geo: &'a GridGeo,
    grid: &'a Grid,
    tris: &'a Triangles,
    /// The box of triangle t is `boxes[t · stride]`.
    boxes: &'a [GridBox],
    stride: usize,
}

/// Reused buffers of one band.
#[derive(Default)]
struct Scratch {
    bin: Vec<Binned>,
    idx: Vec<u32>,
    zb: Vec<f64>,
    /// Weighted filters: each grid column's first pixel column and the start of its x
    /// factors in `fx`.
    cols: Vec<(u32, u32)>,
    fx: Vec<f32>,
}

/// Adds the colours of one grid row's samples (`idx`: owners, palette indices) to the pixel
/// row `dst` (W × 4).
#[inline(always)]
fn accumulate(idx: &[u32], palette: &[Rgba], geo: &GridGeo, dst: &mut [f32]) {
    match geo.affine {
        Some((first, step)) => add_indexed(dst, first, step, idx, palette),
        None => {
            for (&i, &c) in idx.iter().zip(&geo.cols) {
                let p = c as usize * 4;
                palette[i as usize].add_to(&mut dst[p..p + 4]);
            }
        }
    }
}

/// Scan-converts grid rows `r0..r1` of one grid into `sc.idx` (owners, palette indices);
/// `k`: the band (its triangles).
#[inline(always)]
fn cover_grid(gw: &GridWork, k: usize, r0: usize, r1: usize, flat: bool, sc: &mut Scratch) {
    let geo = gw.geo;
    sc.bin.clear();
    for &t in &gw.tris.bins[k] {
        let bx = gw.boxes[t as usize * gw.stride];
        let (b0, b1) = ((bx.b0 as usize).max(r0), (bx.b1 as usize).min(r1));
        if bx.a0 < bx.a1 && b0 < b1 {
            sc.bin.push(Binned {
                t,
                a0: bx.a0 as usize,
                a1: bx.a1 as usize,
                b0,
                b1,
            });
        }
    }
    let n = (r1 - r0) * geo.xf.len();
    let none = gw.tris.setups.len() as u32;
    sc.idx.clear();
    sc.idx.resize(n, none);
    if !flat {
        sc.zb.clear();
        sc.zb.resize(n, f64::INFINITY);
    }
    let rows = Rows {
        tris: &gw.tris.setups,
        xf: &geo.xf,
        yf: &geo.yf,
        ox: gw.grid.offset[0],
        inv_sx: 1.0 / gw.grid.spacing[0],
        flat,
    };
    cover_rows(&rows, &sc.bin, r0, &mut sc.idx, &mut sc.zb);
}

/// Renders `work`'s grids, in order, into the band of pixel rows `j0..` held in `out`.
#[inline(always)]
fn band_grids(
    work: &[GridWork],
    k: usize,
    j0: usize,
    out: &mut [f32],
    w: usize,
    flat: bool,
    sc: &mut Scratch,
) {
    let j1 = j0 + out.len() / (4 * w);
    for gw in work {
        let geo = gw.geo;
        let (r0, r1) = geo.rows_in(j0, j1);
        if r0 >= r1 {
            continue;
        }
        cover_grid(gw, k, r0, r1, flat, sc);
        for (b, owners) in (r0..r1).zip(sc.idx.chunks_exact(geo.xf.len())) {
            let j = geo.rows[b] as usize - j0;
            accumulate(
                owners,
                &gw.tris.palette,
                geo,
                &mut out[j * w * 4..(j + 1) * w * 4],
            );
        }
    }
}

/// As [`band_grids`] for a weighted filter, whose samples reach the pixels within its radius:
/// each grid's rows of the band and its apron are scan-converted, then every pixel row of the
/// band takes the weighted colours of the samples in its window, in the interleaver's order
/// (grid, row, column, pixel column) and with its weights ([`Interleaver`]); `wsum`: the
/// band's weights.
///
/// [`Interleaver`]: crate::interleave::Interleaver
#[allow(clippy::too_many_arguments)]
fn band_grids_weighted(
    work: &[GridWork],
    k: usize,
    j0: usize,
    out: &mut [f32],
    wsum: &mut [f32],
    w: usize,
    filter: Filter,
    flat: bool,
    sc: &mut Scratch,
) {
    let r = filter.radius();
    let j1 = j0 + wsum.len() / w;
    // the heights of the samples that reach the band's rows
    let (lo, _) = support_rows(j0, r);
    let (_, hi) = support_rows(j1 - 1, r);
    for gw in work {
        let g = gw.grid;
        let (wg, hg) = (g.size[0], g.size[1]);
        let r0 = first_row(lo, g.offset[1], g.spacing[1]).min(hg);
        let mut r1 = r0;
        while r1 < hg && g.position(0, r1)[1] < hi {
            r1 += 1;
        }
        if r0 >= r1 {
            continue;
        }
        cover_grid(gw, k, r0, r1, flat, sc);
        let palette = &gw.tris.palette;
        // x does not depend on the row: each column's pixels and x factors, once
        sc.cols.clear();
        sc.fx.clear();
        for a in 0..wg {
            let x = g.position(a, 0)[0];
            let cols = support_columns(x, r, w);
            sc.cols.push((cols.start as u32, sc.fx.len() as u32));
            for i in cols {
                sc.fx.push(filter.factor((x - (i as f64 + 0.5)) as f32));
            }
        }
        sc.cols.push((0, sc.fx.len() as u32));
        for (jr, (srow, wrow)) in out
            .chunks_exact_mut(4 * w)
            .zip(wsum.chunks_exact_mut(w))
            .enumerate()
        {
            let j = j0 + jr;
            let cy = j as f64 + 0.5;
            let (lo, hi) = support_rows(j, r);
            for b in first_row(lo, g.offset[1], g.spacing[1])..hg {
                let y = g.position(0, b)[1];
                if y >= hi {
                    break;
                }
                if y < lo {
                    continue;
                }
                let owners = &sc.idx[(b - r0) * wg..(b - r0 + 1) * wg];
                let fy = filter.factor((y - cy) as f32);
                for (a, &o) in owners.iter().enumerate() {
                    let px = palette[o as usize].0;
                    let ((i0, f0), (_, f1)) = (sc.cols[a], sc.cols[a + 1]);
                    let fxs = &sc.fx[f0 as usize..f1 as usize];
                    for (i, &fx) in (i0 as usize..).zip(fxs) {
                        // the interleaver's weight, factor(dx) · factor(dy)
                        let wt = fx * fy;
                        if wt > 0.0 {
                            for c in 0..4 {
                                srow[i * 4 + c] += wt * px[c];
                            }
                            wrow[i] += wt;
                        }
                    }
                }
            }
        }
    }
}

/// Divides the band of pixel rows `j0..` by each pixel's sample count.
fn finish_band(out: &mut [f32], j0: usize, w: usize, groups: &[CountGroup]) {
    let mut count = vec![0.0f32; w];
    for (r, row) in out.chunks_exact_mut(4 * w).enumerate() {
        let j = j0 + r;
        count.fill(0.0);
        for gr in groups {
            // counts are small integers: exact in f32, in any order
            let n = gr.per_row[j];
            if n > 0.0 {
                for (c, &p) in count.iter_mut().zip(&gr.per_col) {
                    *c += n * p;
                }
            }
        }
        for (px, &wt) in row.chunks_exact_mut(4).zip(&count) {
            for v in px {
                *v = if wt > 0.0 { *v / wt } else { 0.0 };
            }
        }
    }
}

/// Renders a tiled layout of `scene` with the box filter by the fused band renderer, with the
/// lane width of `path` (which must be [available](SimdPath::is_available)). Returns the
/// H × W × 4 image, bit for bit that of the grid-image path.
pub fn render_bands(scene: &Scene, layout: &Layout, path: SimdPath) -> Result<Vec<f32>> {
    render_bands_watched(scene, layout, path, Watch::none())
}

/// As [`render_bands`], counting bands on `watch` and stopping between bands once it is
/// cancelled.
pub fn render_bands_watched(
    scene: &Scene,
    layout: &Layout,
    path: SimdPath,
    watch: &Watch,
) -> Result<Vec<f32>> {
    render_bands_filtered(scene, layout, Filter::Box, path, watch)
}

/// As [`render_bands_watched`] with any pixel filter: a weighted filter (tent, Gaussian)
/// reaches into neighbouring pixels, so each band also scan-converts the grid rows of an
/// apron of the filter's radius above and below it, and its pixels take the interleaver's
/// weights in the interleaver's order: the image is bit for bit that of
/// [`render_grids`](crate::interleave::render_grids) with the filter.
pub fn render_bands_filtered(
    scene: &Scene,
    layout: &Layout,
    filter: Filter,
    path: SimdPath,
    watch: &Watch,
) -> Result<Vec<f32>> {
    filter.validate()?;
    let boxf = filter == Filter::Box;
    if layout.is_per_pixel() {
        return Err(invalid(
            "a per-pixel (independent) layout has no grids; render it sample by sample",
        ));
    }
    if !path.is_available() {
        return Err(invalid(format!("this CPU cannot run the {path} SIMD path")));
    }
    scene.validate()?;
    let [w, h] = layout.size();
    let band_rows = (BAND_BYTES / (16 * w)).clamp(1, 64);
    let bands = h.div_ceil(band_rows);
    let flat = scene.is_flat();
    let bg = scene.background;
    let grids = layout.grids();
    let geos: Vec<GridGeo> = grids.par_iter().map(GridGeo::new).collect();
    let groups = count_groups(&geos, w, h);
    let moving = scene.has_motion() || scene.has_lens();
    // grid rows of samples that reach a band lie within the filter's radius of it (one
    // more pixel for the snapping of the sample positions)
    let apron = if boxf { 0.0 } else { filter.radius() + 1.0 };
    if boxf && !moving && flat {
        if let Some(out) = render_tile_rows(scene, &geos, &groups, [w, h], band_rows, path, watch)?
        {
            return Ok(out);
        }
    }
    let fixed = (!moving).then(|| {
        Triangles::new(
            setups(scene, [w, h], 0.5, [0.5, 0.5]),
            bg,
            band_rows,
            bands,
            apron,
        )
    });
    let batch = if moving { SETUP_BATCH } else { 4 * SETUP_BATCH };
    let mut out = vec![0.0f32; w * h * 4];
    // the weighted filters' sums of weights (the box filter's counts are known in advance)
    let mut wsum = vec![0.0f32; if boxf { 0 } else { w * h }];
    let n_batches = grids.len().div_ceil(batch);
    watch.add_work((n_batches * bands) as u64);
    for (bi, start) in (0..grids.len()).step_by(batch).enumerate() {
        let end = (start + batch).min(grids.len());
        let own: Vec<Triangles> = if moving {
            grids[start..end]
                .par_iter()
                .map(|g| {
                    let (time, lens) = time_lens(&g.extra);
                    Triangles::new(
                        setups(scene, [w, h], time, lens),
                        bg,
                        band_rows,
                        bands,
                        apron,
                    )
                })
                .collect()
        } else {
            Vec::new()
        };
        let tris_of = |i: usize| fixed.as_ref().unwrap_or_else(|| &own[i - start]);
        // boxes[t][g] for a static scene: a band reads the boxes of its triangles on every
        // grid from a few cache lines; boxes[g][t] when every grid has its own triangles
        let n = end - start;
        let bx: Vec<GridBox> = match &fixed {
            Some(tris) => {
                let mut bx = vec![GridBox::default(); tris.setups.len() * n];
                bx.par_chunks_mut(n)
                    .zip(tris.setups.par_iter())
                    .for_each(|(row, s)| {
                        for (b, i) in row.iter_mut().zip(start..end) {
                            *b = grid_box(&grids[i], &geos[i], s);
                        }
                    });
                bx
            }
            None => (start..end)
                .into_par_iter()
                .flat_map_iter(|i| {
                    let (g, geo) = (&grids[i], &geos[i]);
                    own[i - start]
                        .setups
                        .iter()
                        .map(move |s| grid_box(g, geo, s))
                })
                .collect(),
        };
        let mut offset = 0;
        let work: Vec<GridWork> = (start..end)
            .map(|i| {
                let tris = tris_of(i);
                let (boxes, stride) = if fixed.is_some() {
                    // no triangle at all (a mesh of degenerate faces): no boxes to read
                    (&bx[(i - start).min(bx.len())..], n)
                } else {
                    offset += tris.setups.len();
                    (&bx[offset - tris.setups.len()..offset], 1)
                };
                GridWork {
                    geo: &geos[i],
                    grid: &grids[i],
                    tris,
                    boxes,
                    stride,
                }
            })
            .collect();
        let last = bi + 1 == n_batches;
        let mut wbands: Vec<&mut [f32]> = if boxf {
            (0..bands).map(|_| <&mut [f32]>::default()).collect()
        } else {
            wsum.chunks_mut(band_rows * w).collect()
        };
        out.par_chunks_mut(band_rows * w * 4)
            .zip(wbands.par_iter_mut())
            .enumerate()
            .try_for_each_init(Scratch::default, |sc, (k, (band, wband))| -> Result<()> {
                watch.check()?;
                if boxf {
                    crate::wide_dispatch!(
                        path,
                        (
                            work: &[GridWork] = &work,
                            k: usize = k,
                            j0: usize = k * band_rows,
                            out: &mut [f32] = band,
                            w: usize = w,
                            flat: bool = flat,
                            sc: &mut Scratch = sc,
                        ) -> () {
                            band_grids(work, k, j0, out, w, flat, sc)
                        }
                    );
                    if last {
                        finish_band(band, k * band_rows, w, &groups);
                    }
                } else {
                    crate::wide_dispatch!(
                        path,
                        (
                            work: &[GridWork] = &work,
                            k: usize = k,
                            j0: usize = k * band_rows,
                            out: &mut [f32] = band,
                            wsum: &mut [f32] = wband,
                            w: usize = w,
                            filter: Filter = filter,
                            flat: bool = flat,
                            sc: &mut Scratch = sc,
                        ) -> () {
                            band_grids_weighted(work, k, j0, out, wsum, w, filter, flat, sc)
                        }
                    );
                    if last {
                        // the interleaver's normalisation
                        for (px, &wt) in band.chunks_exact_mut(4).zip(wband.iter()) {
                            for v in px {
                                *v = if wt > 0.0 { *v / wt } else { 0.0 };
                            }
                        }
                    }
                }
                watch.advance(1)
            })?;
    }
    Ok(out)
}

/// The spacing (mx, my) when every grid with samples has whole-pixel spacing and puts sample
/// (a, b) into pixel (first + a·mx, first + b·my) exactly.
fn whole_pixel_spacing(geos: &[GridGeo]) -> Option<(usize, usize)> {
    let whole = |v: &[u32]| -> Option<(usize, Option<usize>)> {
        match v {
            [] => None,
            [c] => Some((*c as usize, None)),
            [c0, c1, ..] => {
                let step = c1.checked_sub(*c0).filter(|&s| s > 0)?;
                (v.iter()
                    .enumerate()
                    .all(|(a, &c)| c == c0 + a as u32 * step))
                .then_some((*c0 as usize, Some(step as usize)))
            }
        }
    };
    let (mut mx, mut my) = (None, None);
    for geo in geos
        .iter()
        .filter(|g| !g.cols.is_empty() && !g.rows.is_empty())
    {
        for (step, m) in [
            (whole(&geo.cols)?.1, &mut mx),
            (whole(&geo.rows)?.1, &mut my),
        ] {
            match (step, *m) {
                (Some(s), None) => *m = Some(s),
                (Some(s), Some(t)) if s != t => return None,
                _ => {}
            }
        }
    }
    // grids of a single column or row: any spacing wider than the image
    let big = geos.iter().map(|g| g.cols.len().max(g.rows.len())).max()? + 1;
    let (mx, my) = (mx.unwrap_or(big), my.unwrap_or(big));
    // one sample per pixel and pass
    (mx >= 1 && my >= 1).then_some((mx, my))
}

/// The fused renderer for tiles of whole pixels in static 2-D scenes: full-resolution rows
/// ([`super::tile_rows`]). None when the layout is not of that kind (or its passes would
/// need more than [`PASS_BYTES`]).
fn render_tile_rows(
    scene: &Scene,
    geos: &[GridGeo],
    groups: &[CountGroup],
    [w, h]: [usize; 2],
    band_rows: usize,
    path: SimdPath,
    watch: &Watch,
) -> Result<Option<Vec<f32>>> {
    let Some((mx, my)) = whole_pixel_spacing(geos) else {
        return Ok(None);
    };
    let used: Vec<&GridGeo> = geos
        .iter()
        .filter(|g| !g.cols.is_empty() && !g.rows.is_empty())
        .collect();
    let first = |g: &GridGeo| [g.cols[0] as usize, g.rows[0] as usize];
    let n_passes = Passes::count(used.iter().map(|g| first(g)), mx, my);
    if n_passes.saturating_mul(w).saturating_mul(8) > PASS_BYTES {
        return Ok(None);
    }
    let class_grids: Vec<ClassGrid> = used
        .iter()
        .map(|g| ClassGrid {
            first: first(g),
            xf: &g.xf,
            yf: &g.yf,
        })
        .collect();
    let passes = Passes::new(&class_grids, mx, my, w);
    let bands = h.div_ceil(band_rows);
    let tris = Triangles::new(
        setups(scene, [w, h], 0.5, [0.5, 0.5]),
        scene.background,
        band_rows,
        bands,
        0.0,
    );
    let boxes: Vec<PixelBox> = tris.setups.iter().map(|s| PixelBox::new(s, w, h)).collect();
    let mut palette = tris.palette.clone();
    palette.push(Rgba([0.0; 4]));
    let tr = TileRows {
        passes: &passes,
        tris: &tris.setups,
        boxes: &boxes,
        palette: &palette,
    };
    let mut out = vec![0.0f32; w * h * 4];
    watch.add_work(bands as u64);
    out.par_chunks_mut(band_rows * w * 4)
        .enumerate()
        .try_for_each_init(RowScratch::default, |sc, (k, band)| -> Result<()> {
            watch.check()?;
            crate::wide_dispatch!(
                path,
                (
                    tr: &TileRows = &tr,
                    bin: &[u32] = &tris.bins[k],
                    j0: usize = k * band_rows,
                    out: &mut [f32] = band,
                    sc: &mut RowScratch = sc,
                ) -> () {
                    band_tile_rows(tr, bin, j0, out, sc)
                }
            );
            finish_band(band, k * band_rows, w, groups);
            watch.advance(1)
        })?;
    Ok(Some(out))
}
