//! Interleaving layouts: a basis pattern on a tile, repeated over the image, seen as a list
//! of regular grids (one per basis sample) and as the samples each pixel receives.
use crate::error::{invalid, Error, Result};
use crate::pattern::{BasisPattern, PatternKind, PatternSpec};
use crate::rng::{hash4, to_unit};
use crate::watch::Watch;
use std::fmt;
use std::str::FromStr;

/// Largest image a layout accepts, in pixels (2^26 = 8192 × 8192).
pub const MAX_PIXELS: usize = 1 << 26;
/// Largest total number of samples of a layout (2^32).
pub const MAX_SAMPLES: u64 = 1 << 32;

/// The support of a basis pattern in pixels, (Tx, Ty); real, not necessarily integers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tile {
    /// Width in pixels.
    pub tx: f64,
    /// Height in pixels.
    pub ty: f64,
}

impl Tile {
    /// A tile; both sides must be finite and positive.
    pub fn new(tx: f64, ty: f64) -> Result<Self> {
        for (name, v) in [("width", tx), ("height", ty)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(invalid(format!(
                    "the tile {name} must be a positive number, got {v}"
                )));
            }
        }
        Ok(Tile { tx, ty })
    }
    /// A square tile of m × m pixels.
    pub fn square(m: f64) -> Result<Self> {
        Tile::new(m, m)
    }
    /// Area in pixels.
    pub fn area(&self) -> f64 {
        self.tx * self.ty
    }
}

/// How the samples of an image are chosen, at equal samples per pixel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// One pattern of spp samples repeated in every pixel (tile 1 × 1).
    Accumulation,
    /// A basis of spp · Tx · Ty samples on a Tx × Ty tile.
    Interleaved,
    /// Every pixel its own pattern: no regular grids, rendered sample by sample.
    Independent,
}

impl Method {
    /// Every method.
    pub const ALL: [Method; 3] = [
        Method::Accumulation,
        Method::Interleaved,
        Method::Independent,
    ];
    /// Name used on the command line and in Python.
    pub fn name(self) -> &'static str {
        match self {
            Method::Accumulation => "accumulation",
            Method::Interleaved => "interleaved",
            Method::Independent => "independent",
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Method {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s.trim().to_ascii_lowercase().as_str() {
            "accumulation" | "accum" | "abuffer" => Ok(Method::Accumulation),
            "interleaved" => Ok(Method::Interleaved),
            "independent" | "uncorrelated" => Ok(Method::Independent),
            _ => Err(invalid(format!(
                "unknown method '{s}'; known methods: accumulation, interleaved, independent"
            ))),
        }
    }
}

/// One regular grid: basis sample `index` repeated with the tile's spacing.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    /// Index of the basis sample.
    pub index: usize,
    /// Position of grid sample (0, 0) in pixels.
    pub offset: [f64; 2],
    /// Spacing (Tx, Ty) in pixels.
    pub spacing: [f64; 2],
    /// Low-resolution size (columns, rows): the grid samples that fall inside the image.
    pub size: [usize; 2],
    /// Values of the basis sample in dimensions 2.. (time, lens, light, depth, …).
    pub extra: Vec<f64>,
}

impl Grid {
    /// The one grid of an image of `size` pixels sampled at their centres.
    pub fn pixel_centres(size: [usize; 2]) -> Self {
        Grid {
            index: 0,
            offset: [0.5, 0.5],
            spacing: [1.0, 1.0],
            size,
            extra: Vec::new(),
        }
    }

    /// Position in pixels of grid sample (a, b).
    #[inline]
    pub fn position(&self, a: usize, b: usize) -> [f64; 2] {
        [
            self.offset[0] + a as f64 * self.spacing[0],
            self.offset[1] + b as f64 * self.spacing[1],
        ]
    }
    /// Number of grid samples.
    pub fn len(&self) -> usize {
        self.size[0] * self.size[1]
    }
    /// True when no sample of the grid falls inside the image.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Renders one regular grid, coherently, into a low-resolution RGBA image.
pub trait GridRenderer: Sync {
    /// Writes `grid.size[0] × grid.size[1]` RGBA pixels (row-major, linear float) to `out`.
    fn render_grid(&self, grid: &Grid, out: &mut [f32]) -> Result<()>;
}

/// Evaluates single samples anywhere: the irregular path, with no coherence.
pub trait SampleRenderer: Sync {
    /// Colour of one sample; `s` holds x, y in pixels and then the extra dimensions.
    fn render_sample(&self, s: &[f64]) -> [f32; 4];
}

/// One sample of a layout.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// Position in pixels.
    pub position: [f64; 2],
    /// Pixel (i, j) it falls into.
    pub pixel: [usize; 2],
    /// Grid (basis sample) it belongs to; for per-pixel layouts, the sample's index in its pixel.
    pub grid: usize,
    /// Extra dimensions.
    pub extra: Vec<f64>,
}

#[derive(Clone, Debug)]
enum Arrangement {
    Tiled {
        tile: Tile,
        grids: Vec<Grid>,
    },
    /// Independent sampling: pixel p uses pool[h(p) mod len] shifted by a per-pixel random
    /// toroidal (Cranley–Patterson) offset, so every pixel has its own pattern of the kind.
    PerPixel {
        pool: Vec<BasisPattern>,
        seed: u64,
    },
}

/// A basis pattern on a tile over an image: its grids and each pixel's samples.
#[derive(Clone, Debug)]
pub struct Layout {
    pattern: BasisPattern,
    size: [usize; 2],
    arrangement: Arrangement,
}

fn check_size(size: [usize; 2]) -> Result<()> {
    let [w, h] = size;
    if w == 0 || h == 0 {
        return Err(invalid(format!(
            "the image size must be at least 1 × 1, got {w} × {h}"
        )));
    }
    if w.saturating_mul(h) > MAX_PIXELS {
        return Err(Error::TooLarge(format!(
            "{w} × {h} is more than the limit of {MAX_PIXELS} pixels (8192 × 8192)"
        )));
    }
    Ok(())
}

/// Number of grid positions o + a·s, a ≥ 0, below `extent`.
fn count_below(o: f64, s: f64, extent: usize) -> usize {
    let e = extent as f64;
    if o >= e {
        return 0;
    }
    let mut k = ((e - o) / s).ceil() as usize;
    // guard against rounding at the boundary
    while k > 0 && o + (k - 1) as f64 * s >= e {
        k -= 1;
    }
    while o + k as f64 * s < e {
        k += 1;
    }
    k
}

/// Below this [`pixel_shift_symmetry`](crate::measure::pixel_shift_symmetry) a basis repeats
/// itself from pixel to pixel (relaxations of few points can settle into such a lattice).
pub const MIN_PIXEL_SHIFT_DISTANCE: f64 = 0.25;

/// The basis of an interleaved tile: the pattern of `seed`, unless it nearly repeats itself
/// one pixel over, which would give every pixel of the tile the same sub-pattern (the
/// accumulation buffer the method is meant to avoid); then up to 7 further seeds derived from
/// it are tried and the least self-similar pattern is kept.
fn interleaved_basis(
    kind: PatternKind,
    n: usize,
    dims: usize,
    tile: Tile,
    seed: u64,
    watch: &Watch,
) -> Result<BasisPattern> {
    let mut best: Option<(f64, BasisPattern)> = None;
    for attempt in 0..8u64 {
        let s = if attempt == 0 {
            seed
        } else {
            hash4(seed, 0x5e1f, attempt, 0)
        };
        let p = PatternSpec::new(kind, n, dims, s).generate_in(tile_cells(tile), watch)?;
        if kind == PatternKind::Regular {
            return Ok(p);
        }
        let sym = crate::measure::pixel_shift_symmetry(&p, tile);
        if sym >= MIN_PIXEL_SHIFT_DISTANCE {
            return Ok(p);
        }
        if best.as_ref().is_none_or(|(b, _)| sym > *b) {
            best = Some((sym, p));
        }
    }
    Ok(best.map(|(_, p)| p).expect("at least one attempt"))
}

/// The whole pixels of a tile, [cx, cy]; [1, 1] when a side is not a whole number of pixels.
fn tile_cells(tile: Tile) -> [usize; 2] {
    let whole = |t: f64| (t.fract() == 0.0 && t <= MAX_PIXELS as f64).then_some(t as usize);
    match (whole(tile.tx), whole(tile.ty)) {
        (Some(x), Some(y)) => [x, y],
        _ => [1, 1],
    }
}

impl Layout {
    /// Repeats `pattern` over a `tile` on an image of `size` = (W, H) pixels.
    pub fn new(pattern: BasisPattern, tile: Tile, size: [usize; 2]) -> Result<Self> {
        check_size(size)?;
        let tile = Tile::new(tile.tx, tile.ty)?;
        let expected = pattern.len() as f64
            * (size[0] as f64 / tile.tx + 1.0)
            * (size[1] as f64 / tile.ty + 1.0);
        if expected > MAX_SAMPLES as f64 {
            return Err(Error::TooLarge(format!(
                "this layout would have about {expected:.3e} samples, more than the limit of {MAX_SAMPLES}"
            )));
        }
        let grids = (0..pattern.len())
            .map(|k| {
                let p = pattern.point(k);
                let offset = [p[0] * tile.tx, p[1] * tile.ty];
                Grid {
                    index: k,
                    offset,
                    spacing: [tile.tx, tile.ty],
                    size: [
                        count_below(offset[0], tile.tx, size[0]),
                        count_below(offset[1], tile.ty, size[1]),
                    ],
                    extra: p[2..].to_vec(),
                }
            })
            .collect();
        Ok(Layout {
            pattern,
            size,
            arrangement: Arrangement::Tiled { tile, grids },
        })
    }

    /// The layout of a method at `spp` samples per pixel (on average, for interleaved tiles
    /// whose pixels do not all receive the same count).
    ///
    /// `tile` is the interleaved tile side in pixels (ignored by the other methods).
    pub fn for_method(
        method: Method,
        kind: PatternKind,
        spp: usize,
        dims: usize,
        tile: f64,
        size: [usize; 2],
        seed: u64,
    ) -> Result<Self> {
        Self::for_method_watched(method, kind, spp, dims, tile, size, seed, Watch::none())
    }

    /// As [`Layout::for_method`]; the basis pattern's relaxation stops once `watch` is
    /// cancelled.
    #[allow(clippy::too_many_arguments)]
    pub fn for_method_watched(
        method: Method,
        kind: PatternKind,
        spp: usize,
        dims: usize,
        tile: f64,
        size: [usize; 2],
        seed: u64,
        watch: &Watch,
    ) -> Result<Self> {
        if spp == 0 {
            return Err(invalid("samples per pixel must be at least 1"));
        }
        check_size(size)?;
        match method {
            Method::Accumulation => {
                let p = PatternSpec::new(kind, spp, dims, seed).generate_watched(watch)?;
                Layout::new(p, Tile::square(1.0)?, size)
            }
            Method::Interleaved => {
                let t = Tile::square(tile)?;
                let n = (spp as f64 * t.area()).round().max(1.0) as usize;
                let p = interleaved_basis(kind, n, dims, t, seed, watch)?;
                Layout::new(p, t, size)
            }
            Method::Independent => {
                const POOL: u64 = 16;
                let pool = (0..POOL)
                    .map(|i| {
                        PatternSpec::new(kind, spp, dims, hash4(seed, 0x1d, i, 0))
                            .generate_watched(watch)
                    })
                    .collect::<Result<Vec<_>>>()?;
                let pattern = pool[0].clone();
                Ok(Layout {
                    pattern,
                    size,
                    arrangement: Arrangement::PerPixel { pool, seed },
                })
            }
        }
    }

    /// Image size (W, H).
    pub fn size(&self) -> [usize; 2] {
        self.size
    }
    /// The basis pattern (for per-pixel layouts, the first pattern of the pool).
    pub fn pattern(&self) -> &BasisPattern {
        &self.pattern
    }
    /// The tile; `None` for per-pixel (independent) layouts.
    pub fn tile(&self) -> Option<Tile> {
        match &self.arrangement {
            Arrangement::Tiled { tile, .. } => Some(*tile),
            Arrangement::PerPixel { .. } => None,
        }
    }
    /// The regular grids; empty for per-pixel layouts, which have none.
    pub fn grids(&self) -> &[Grid] {
        match &self.arrangement {
            Arrangement::Tiled { grids, .. } => grids,
            Arrangement::PerPixel { .. } => &[],
        }
    }
    /// True for per-pixel (independent) layouts.
    pub fn is_per_pixel(&self) -> bool {
        matches!(self.arrangement, Arrangement::PerPixel { .. })
    }

    /// Total number of samples.
    pub fn sample_count(&self) -> u64 {
        match &self.arrangement {
            Arrangement::Tiled { grids, .. } => grids.iter().map(|g| g.len() as u64).sum(),
            Arrangement::PerPixel { .. } => {
                (self.size[0] * self.size[1] * self.pattern.len()) as u64
            }
        }
    }

    /// Sample `k` of pixel (i, j) of a per-pixel layout: x, y in pixels, then the extra
    /// dimensions, written to `out` (length = pattern dimension).
    pub fn pixel_sample(&self, i: usize, j: usize, k: usize, out: &mut [f64]) {
        if let Arrangement::PerPixel { pool, seed } = &self.arrangement {
            let pix = (j * self.size[0] + i) as u64;
            let h = hash4(*seed, 0x9e1, pix, 0);
            let p = pool[(h % pool.len() as u64) as usize].point(k);
            for (dim, o) in out.iter_mut().enumerate() {
                let shifted =
                    crate::pattern::unit(p[dim] + to_unit(hash4(*seed, 0x5f1, pix, dim as u64)));
                *o = match dim {
                    0 => i as f64 + shifted,
                    1 => j as f64 + shifted,
                    _ => shifted,
                };
            }
        }
    }

    /// Every sample with its pixel, grid by grid (row-major within a grid).
    pub fn samples(&self) -> Vec<Sample> {
        let [w, h] = self.size;
        let mut out = Vec::with_capacity(self.sample_count() as usize);
        match &self.arrangement {
            Arrangement::Tiled { grids, .. } => {
                for g in grids {
                    for b in 0..g.size[1] {
                        for a in 0..g.size[0] {
                            let position = g.position(a, b);
                            let pixel = [
                                (position[0] as usize).min(w - 1),
                                (position[1] as usize).min(h - 1),
                            ];
                            out.push(Sample {
                                position,
                                pixel,
                                grid: g.index,
                                extra: g.extra.clone(),
                            });
                        }
                    }
                }
            }
            Arrangement::PerPixel { .. } => {
                let d = self.pattern.dims();
                let mut s = vec![0.0; d];
                for j in 0..h {
                    for i in 0..w {
                        for k in 0..self.pattern.len() {
                            self.pixel_sample(i, j, k, &mut s);
                            out.push(Sample {
                                position: [s[0], s[1]],
                                pixel: [i, j],
                                grid: k,
                                extra: s[2..].to_vec(),
                            });
                        }
                    }
                }
            }
        }
        out
    }

    /// Each pixel's sample count, row-major H × W.
    pub fn counts(&self) -> Vec<u32> {
        let [w, h] = self.size;
        match &self.arrangement {
            Arrangement::PerPixel { .. } => vec![self.pattern.len() as u32; w * h],
            Arrangement::Tiled { grids, .. } => {
                let mut c = vec![0u32; w * h];
                for g in grids {
                    for b in 0..g.size[1] {
                        let y = (g.position(0, b)[1] as usize).min(h - 1);
                        for a in 0..g.size[0] {
                            let x = (g.position(a, b)[0] as usize).min(w - 1);
                            c[y * w + x] += 1;
                        }
                    }
                }
                c
            }
        }
    }
}

#[cfg(test)]
mod tests;
