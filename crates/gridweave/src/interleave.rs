//! The interleaver: grid images back into the full-resolution image with the pixel filter,
//! and the drivers that stream a layout's grids through a renderer.
use crate::error::{invalid, Error, Result};
use crate::layout::{Grid, GridRenderer, Layout, SampleRenderer, MAX_PIXELS};
use crate::watch::Watch;
use rayon::prelude::*;
use std::str::FromStr;

/// The pixel filter (reconstruction weights of a sample at offset (dx, dy) from a pixel
/// centre).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Filter {
    /// Average of the samples inside the pixel (the paper's default).
    Box,
    /// Tent of the given radius in pixels (reaches into neighbours when radius > 0.5).
    Tent {
        /// Radius in pixels.
        radius: f64,
    },
    /// Truncated Gaussian of standard deviation `sigma`, cut at `radius` pixels.
    Gaussian {
        /// Standard deviation in pixels.
        sigma: f64,
        /// Support radius in pixels.
        radius: f64,
    },
}

impl Filter {
    /// Support radius in pixels (0.5 for the box).
    pub fn radius(&self) -> f64 {
        match *self {
            Filter::Box => 0.5,
            Filter::Tent { radius } | Filter::Gaussian { radius, .. } => radius,
        }
    }
    /// Separable weight of an offset from the pixel centre: `factor(dx) · factor(dy)`.
    #[inline]
    fn weight(&self, dx: f32, dy: f32) -> f32 {
        self.factor(dx) * self.factor(dy)
    }
    /// One-dimensional factor of the separable weight at offset `t` pixels: 1 inside the
    /// pixel for the box (t in [−½, ½), the pixel's half-open square), the tent or the
    /// truncated Gaussian otherwise, 0 past the radius. The GPU interleaver takes its weights
    /// from here, so they are the CPU's.
    #[inline]
    pub fn factor(&self, t: f32) -> f32 {
        match *self {
            Filter::Box => {
                if (-0.5..0.5).contains(&t) {
                    1.0
                } else {
                    0.0
                }
            }
            Filter::Tent { radius } => (1.0 - t.abs() / radius as f32).max(0.0),
            Filter::Gaussian { sigma, radius } => {
                let s = sigma as f32;
                if t.abs() >= radius as f32 {
                    0.0
                } else {
                    (-0.5 * t * t / (s * s)).exp()
                }
            }
        }
    }
    /// Checks the parameters.
    pub fn validate(&self) -> Result<()> {
        let r = MAX_FILTER_RADIUS;
        let ok = match *self {
            Filter::Box => true,
            Filter::Tent { radius } => (0.5..=r).contains(&radius),
            Filter::Gaussian { sigma, radius } => {
                sigma > 0.0 && sigma <= r && (0.5..=r).contains(&radius)
            }
        };
        if ok {
            Ok(())
        } else {
            Err(invalid(format!(
                "invalid filter {self:?}: the radius must be between 0.5 and {r} pixels and \
                 sigma between 0 and {r}"
            )))
        }
    }
}

/// The pixel columns that a sample at `x` can reach with a filter of support radius `r`:
/// those whose centres i + ½ lie in [x − r, x + r], clipped to [0, `width`). The one column
/// rule of the CPU and GPU interleavers.
#[inline]
pub fn support_columns(x: f64, r: f64, width: usize) -> std::ops::Range<usize> {
    let i0 = (x - r - 0.5).ceil().max(0.0) as usize;
    let i1 = ((x + r - 0.5).floor().max(-1.0) + 1.0) as usize;
    i0..i1.min(width)
}

/// The heights y of the samples that can reach pixel row `j` with a filter of support radius
/// `r`: the window [j + ½ − r, j + ½ + r). The one row rule of the CPU and GPU interleavers.
#[inline]
pub fn support_rows(j: usize, r: f64) -> (f64, f64) {
    let cy = j as f64 + 0.5;
    (cy - r, cy + r)
}

/// The first row b of a grid (row 0 at `offset`, rows `spacing` apart) to test against a
/// window that starts at `lo`: one row early, so that the rounding of offset + b·spacing never
/// loses a sample.
#[inline]
pub fn first_row(lo: f64, offset: f64, spacing: f64) -> usize {
    (((lo - offset) / spacing).ceil() - 1.0).max(0.0) as usize
}

impl FromStr for Filter {
    type Err = Error;
    /// `box`, `tent`, `tent:R`, `gaussian`, `gaussian:SIGMA` or `gaussian:SIGMA:R`.
    fn from_str(s: &str) -> Result<Self> {
        let parts: Vec<&str> = s.trim().split(':').collect();
        let num = |i: usize, default: f64| -> Result<f64> {
            parts.get(i).map_or(Ok(default), |v| {
                v.parse::<f64>()
                    .map_err(|_| invalid(format!("filter parameter '{v}' is not a number")))
            })
        };
        let most = match parts[0].to_ascii_lowercase().as_str() {
            "tent" | "triangle" => 2,
            "gaussian" | "gauss" => 3,
            _ => 1,
        };
        if parts.len() > most {
            return Err(invalid(format!(
                "filter '{s}' has too many parameters; use box, tent[:radius] or \
                 gaussian[:sigma[:radius]]"
            )));
        }
        let f = match parts[0].to_ascii_lowercase().as_str() {
            "box" if parts.len() == 1 => Filter::Box,
            "tent" | "triangle" => Filter::Tent {
                radius: num(1, 1.0)?,
            },
            "gaussian" | "gauss" => {
                let sigma = num(1, 0.5)?;
                Filter::Gaussian {
                    sigma,
                    radius: num(2, (3.0 * sigma).min(MAX_FILTER_RADIUS))?.max(0.5),
                }
            }
            _ => {
                return Err(invalid(format!(
                    "unknown filter '{s}'; use box, tent[:radius] or gaussian[:sigma[:radius]]"
                )))
            }
        };
        f.validate()?;
        Ok(f)
    }
}

/// Largest filter radius (and Gaussian sigma) in pixels: the interleaver's work per sample
/// grows with the square of the radius.
pub const MAX_FILTER_RADIUS: f64 = 8.0;

/// Accumulates weighted samples into a full-resolution RGBA image.
///
/// Sums are f32 and are added grid by grid in the order the grids are given, so the result
/// is the same on every thread count (and a GPU pass that adds layers in order matches it).
pub struct Interleaver {
    size: [usize; 2],
    filter: Filter,
    sum: Vec<f32>,
    weight: Vec<f32>,
}

impl Interleaver {
    /// An empty accumulation image of `size` = (W, H).
    pub fn new(size: [usize; 2], filter: Filter) -> Result<Self> {
        filter.validate()?;
        let [w, h] = size;
        if w == 0 || h == 0 || w.saturating_mul(h) > MAX_PIXELS {
            return Err(Error::TooLarge(format!(
                "image size {w} × {h} must be between 1 × 1 and {MAX_PIXELS} pixels"
            )));
        }
        Ok(Interleaver {
            size,
            filter,
            sum: vec![0.0; w * h * 4],
            weight: vec![0.0; w * h],
        })
    }

    /// Adds one grid's low-resolution image (`grid.size` RGBA pixels, row-major).
    pub fn add_grid(&mut self, grid: &Grid, image: &[f32]) -> Result<()> {
        self.add_grids(&[(grid, image)])
    }

    /// Adds several grid images in the given order; parallel over output rows.
    pub fn add_grids(&mut self, grids: &[(&Grid, &[f32])]) -> Result<()> {
        for (g, img) in grids {
            if img.len() != g.len() * 4 {
                return Err(invalid(format!(
                    "grid {} image has {} values, expected {} × {} × 4",
                    g.index,
                    img.len(),
                    g.size[0],
                    g.size[1]
                )));
            }
        }
        let w = self.size[0];
        let filter = self.filter;
        let r = filter.radius();
        let boxf = filter == Filter::Box;
        // box filter: each grid column's pixel, once (x does not depend on the row)
        let cols: Vec<Vec<u32>> = if boxf {
            grids
                .iter()
                .map(|(g, _)| {
                    (0..g.size[0])
                        .map(|a| g.position(a, 0)[0].floor() as u32)
                        .collect()
                })
                .collect()
        } else {
            Vec::new()
        };
        self.sum
            .par_chunks_mut(w * 4)
            .zip(self.weight.par_chunks_mut(w))
            .enumerate()
            .for_each(|(j, (srow, wrow))| {
                if boxf {
                    box_row(j, srow, wrow, grids, &cols);
                    return;
                }
                let cy = j as f64 + 0.5;
                // low-res rows whose samples can reach pixel row j
                let (lo, hi) = support_rows(j, r);
                for (g, img) in grids {
                    let b0 = first_row(lo, g.offset[1], g.spacing[1]);
                    for b in b0..g.size[1] {
                        let y = g.position(0, b)[1];
                        if y >= hi {
                            break;
                        }
                        if y < lo {
                            continue;
                        }
                        let row = &img[b * g.size[0] * 4..(b + 1) * g.size[0] * 4];
                        for a in 0..g.size[0] {
                            let x = g.position(a, b)[0];
                            let px = &row[a * 4..a * 4 + 4];
                            for i in support_columns(x, r, w) {
                                let wt =
                                    filter.weight((x - (i as f64 + 0.5)) as f32, (y - cy) as f32);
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
            });
        Ok(())
    }

    /// Accumulated weight of each pixel (for the box filter, its sample count).
    pub fn weights(&self) -> &[f32] {
        &self.weight
    }

    /// The filtered image, H × W × 4; pixels that received no sample are 0.
    pub fn finish(self) -> Vec<f32> {
        let mut out = self.sum;
        for (px, &wt) in out.chunks_mut(4).zip(&self.weight) {
            for v in px {
                *v = if wt > 0.0 { *v / wt } else { 0.0 };
            }
        }
        out
    }
}

/// Box filter, pixel row `j`: each grid row that falls into it adds its samples to the pixels
/// of their columns (`cols[k]`: grid k's column → pixel), in grid order.
fn box_row(
    j: usize,
    srow: &mut [f32],
    wrow: &mut [f32],
    grids: &[(&Grid, &[f32])],
    cols: &[Vec<u32>],
) {
    let (lo, hi) = (j as f64, j as f64 + 1.0);
    for ((g, img), col) in grids.iter().zip(cols) {
        let b0 = first_row(lo, g.offset[1], g.spacing[1]);
        for b in b0..g.size[1] {
            let y = g.position(0, b)[1];
            if y >= hi {
                break;
            }
            if y < lo || (y.floor() as usize) != j {
                continue;
            }
            let row = &img[b * g.size[0] * 4..(b + 1) * g.size[0] * 4];
            for (px, &i) in row.chunks_exact(4).zip(col) {
                let i = i as usize;
                let d = &mut srow[i * 4..i * 4 + 4];
                d[0] += px[0];
                d[1] += px[1];
                d[2] += px[2];
                d[3] += px[3];
                wrow[i] += 1.0;
            }
        }
    }
}

/// How many grids are rendered at once before they are interleaved: bounds the memory held
/// (a render never keeps every grid image).
pub const GRID_BATCH: usize = 64;

/// Renders a tiled layout: grids are rendered in parallel batches and interleaved in grid
/// order. Returns the H × W × 4 image.
pub fn render_grids(
    layout: &Layout,
    renderer: &dyn GridRenderer,
    filter: Filter,
) -> Result<Vec<f32>> {
    render_grids_watched(layout, renderer, filter, Watch::none())
}

/// As [`render_grids`], counting grids on `watch` and stopping between grids once it is
/// cancelled.
pub fn render_grids_watched(
    layout: &Layout,
    renderer: &dyn GridRenderer,
    filter: Filter,
    watch: &Watch,
) -> Result<Vec<f32>> {
    if layout.is_per_pixel() {
        return Err(invalid(
            "a per-pixel (independent) layout has no grids; use render_samples",
        ));
    }
    let mut il = Interleaver::new(layout.size(), filter)?;
    watch.add_work(layout.grids().len() as u64);
    for batch in layout.grids().chunks(GRID_BATCH) {
        let images: Vec<Vec<f32>> = batch
            .par_iter()
            .map(|g| {
                watch.check()?;
                let mut img = vec![0.0f32; g.len() * 4];
                renderer.render_grid(g, &mut img)?;
                watch.advance(1).map(|_| img)
            })
            .collect::<Result<_>>()?;
        let pairs: Vec<(&Grid, &[f32])> = batch
            .iter()
            .zip(&images)
            .map(|(g, i)| (g, i.as_slice()))
            .collect();
        // a few images' worth of samples at a time, in order (the same sums), so a
        // cancellation waits for little interleaving work; counted in samples, not grids,
        // because every part is one pass over the whole image: small grids (an interleaved
        // tile's) go many to a pass instead of a few
        let budget = INTERLEAVE_BETWEEN_CHECKS * layout.size()[0] * layout.size()[1];
        let mut rest = pairs.as_slice();
        while !rest.is_empty() {
            let mut n = 1;
            let mut samples = rest[0].0.len();
            while n < rest.len() && samples + rest[n].0.len() <= budget {
                samples += rest[n].0.len();
                n += 1;
            }
            let (part, tail) = rest.split_at(n);
            watch.check()?;
            il.add_grids(part)?;
            rest = tail;
        }
    }
    Ok(il.finish())
}

/// Images' worth of grid samples (four accumulation-buffer grids) interleaved between two
/// checks of the watch.
const INTERLEAVE_BETWEEN_CHECKS: usize = 4;

/// Renders any layout sample by sample through a [`SampleRenderer`], box-filtered: the
/// independent method's path (and a reference path for tiled layouts).
pub fn render_samples(layout: &Layout, renderer: &dyn SampleRenderer) -> Result<Vec<f32>> {
    render_samples_watched(layout, renderer, Watch::none())
}

/// As [`render_samples`], counting rows (or grids) on `watch` and stopping between them once
/// it is cancelled.
pub fn render_samples_watched(
    layout: &Layout,
    renderer: &dyn SampleRenderer,
    watch: &Watch,
) -> Result<Vec<f32>> {
    let [w, h] = layout.size();
    let d = layout.pattern().dims();
    if layout.is_per_pixel() {
        let spp = layout.pattern().len();
        let mut out = vec![0.0f32; w * h * 4];
        watch.add_work(h as u64);
        out.par_chunks_mut(w * 4)
            .enumerate()
            .try_for_each(|(j, row)| {
                watch.check()?;
                let mut s = vec![0.0; d];
                for i in 0..w {
                    let mut acc = [0.0f32; 4];
                    for k in 0..spp {
                        layout.pixel_sample(i, j, k, &mut s);
                        let c = renderer.render_sample(&s);
                        for ch in 0..4 {
                            acc[ch] += c[ch];
                        }
                    }
                    for ch in 0..4 {
                        row[i * 4 + ch] = acc[ch] / spp as f32;
                    }
                }
                watch.advance(1)
            })?;
        return Ok(out);
    }
    struct Adapter<'a>(&'a dyn SampleRenderer);
    impl GridRenderer for Adapter<'_> {
        fn render_grid(&self, g: &Grid, out: &mut [f32]) -> Result<()> {
            let mut s = vec![0.0; 2 + g.extra.len()];
            s[2..].copy_from_slice(&g.extra);
            for b in 0..g.size[1] {
                for a in 0..g.size[0] {
                    let p = g.position(a, b);
                    s[0] = p[0];
                    s[1] = p[1];
                    let c = self.0.render_sample(&s);
                    out[(b * g.size[0] + a) * 4..(b * g.size[0] + a) * 4 + 4].copy_from_slice(&c);
                }
            }
            Ok(())
        }
    }
    render_grids_watched(layout, &Adapter(renderer), Filter::Box, watch)
}

#[cfg(test)]
mod tests;
