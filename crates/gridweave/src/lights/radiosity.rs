//! Instant radiosity: the camera's surface points lit by virtual point lights, each VPL
//! with its own [`ShadowMap`], the geometry term clamped. Three methods at equal per-pixel
//! cost: every pixel all N VPLs (`all`, the cost reference), every pixel the same N/m² VPLs
//! (`accumulation`), or the N VPLs split into m² subsets with pixel class c — pixel (i, j)
//! with (i mod m, j mod m) — shaded by subset c (`interleaved`), then optionally the
//! [`DiscontinuityFilter`] over the m × m neighbourhood.
use super::backends::RadiosityPlan;
use super::shadow_map::ShadowMap;
use crate::error::{invalid, Error, Result};
use crate::raster::{dot, sub, Scene};
use crate::watch::Watch;
use rayon::prelude::*;
use std::f64::consts::PI;
use std::fmt;
use std::str::FromStr;

/// VPLs whose shadow maps are held at once.
const CHUNK: usize = 32;
/// Surface points per parallel task (and between two checks of the watch).
const POINTS_PER_TASK: usize = 1024;
/// Largest interleaving tile side.
pub const MAX_TILE: usize = 64;

/// A shaded surface point and its unit normal.
type PointNormal = ([f64; 3], [f64; 3]);

/// Which VPLs shade which pixel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RadiosityMethod {
    /// Every pixel all N VPLs.
    All,
    /// Every pixel the same N/m² VPLs.
    Accumulation,
    /// Pixel class c the c-th of m² subsets of the N VPLs.
    Interleaved,
}

impl RadiosityMethod {
    /// Every method.
    pub const ALL: [RadiosityMethod; 3] = [
        RadiosityMethod::All,
        RadiosityMethod::Accumulation,
        RadiosityMethod::Interleaved,
    ];
    /// Name on the command line and in Python.
    pub fn name(self) -> &'static str {
        match self {
            RadiosityMethod::All => "all",
            RadiosityMethod::Accumulation => "accumulation",
            RadiosityMethod::Interleaved => "interleaved",
        }
    }
}

impl fmt::Display for RadiosityMethod {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for RadiosityMethod {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        RadiosityMethod::ALL
            .iter()
            .copied()
            .find(|m| m.name() == s.trim().to_ascii_lowercase())
            .ok_or_else(|| {
                invalid(format!(
                    "unknown radiosity method '{s}'; known methods: all, accumulation, interleaved"
                ))
            })
    }
}

/// How to render instant radiosity.
#[derive(Clone, Debug, PartialEq)]
pub struct RadiosityOptions {
    /// Number of VPLs N.
    pub vpls: usize,
    /// Tile side m: m² pixel classes.
    pub tile: usize,
    /// Which VPLs shade which pixel.
    pub method: RadiosityMethod,
    /// Apply the discontinuity filter over the m × m neighbourhood.
    pub filter: bool,
    /// Image size (W, H).
    pub size: [usize; 2],
    /// Seed of the light paths (and of the class-to-subset assignment).
    pub seed: u64,
    /// The geometry term's distance floor as a fraction of the scene's diagonal:
    /// cos θ cos θ′ / max(r, clamp · diagonal)²; 0 leaves it unclamped.
    pub clamp: f64,
    /// Hemicube side of the VPLs' shadow maps; `None`: [`vpl_shadow_res`] of the pixels
    /// each VPL shades.
    pub shadow_res: Option<usize>,
}

impl Default for RadiosityOptions {
    fn default() -> Self {
        RadiosityOptions {
            vpls: 256,
            tile: 4,
            method: RadiosityMethod::Interleaved,
            filter: true,
            size: [512, 512],
            seed: 0,
            clamp: DEFAULT_CLAMP,
            shadow_res: None,
        }
    }
}

/// Default geometry-term floor: 5 % of the scene's diagonal.
pub const DEFAULT_CLAMP: f64 = 0.05;

/// The hemicube side of a VPL whose light shades `pixels` pixels, the same rule for every
/// method: a quarter of √pixels, within [16, 512] (VPL light is smooth and its shadows are
/// blurred by the sum, so a map needs far fewer texels than it has pixels). `all` and
/// `accumulation` shade every pixel with each VPL; `interleaved` one pixel class, 1/m² of
/// them.
pub fn vpl_shadow_res(pixels: usize) -> usize {
    ((pixels as f64).sqrt() / 4.0).round().clamp(16.0, 512.0) as usize
}

/// Renders instant radiosity: H × W × 4 linear RGBA. Lambertian surfaces show
/// ρ/π · Σ Φ_k/π · V_k · G_k (clamped), unshaded ones their colour, misses the background.
pub fn radiosity(scene: &Scene, o: &RadiosityOptions) -> Result<Vec<f32>> {
    radiosity_watched(scene, o, Watch::none())
}

/// As [`radiosity`], counting VPLs done on `watch` and stopping within a task of
/// [`POINTS_PER_TASK`] points once it is cancelled ([`Error::Interrupted`]).
pub fn radiosity_watched(scene: &Scene, o: &RadiosityOptions, watch: &Watch) -> Result<Vec<f32>> {
    let plan = RadiosityPlan::watched(scene, o, watch)?;
    let [w, h] = o.size;
    let (tris, res, near, floor2) = (&plan.triangles, plan.shadow_res, plan.near, plan.floor2);
    // each subset's shaded pixels and their surface points, gathered into one contiguous
    // list (the pixel classes it shades, de-interleaved, in image order), so that a VPL's
    // lookups run over neighbouring points; the subsets in parallel
    let m = plan.tile;
    let (pixels, points): (Vec<Vec<u32>>, Vec<Vec<PointNormal>>) = (0..plan.subsets.len())
        .into_par_iter()
        .map(|s| {
            let mut idx = Vec::new();
            let mut pts = Vec::new();
            for (j, row) in plan.points.chunks(w).enumerate() {
                // this row's column classes that subset s shades, then the row m pixels at
                // a time
                let of: Vec<usize> = (0..m).filter(|&c| plan.subset_of(c, j) == s).collect();
                if of.is_empty() {
                    continue;
                }
                for (b, block) in row.chunks(m).enumerate() {
                    for &c in &of {
                        if let Some(Some(sp)) = block.get(c) {
                            idx.push((j * w + b * m + c) as u32);
                            pts.push((sp.p, sp.n));
                        }
                    }
                }
            }
            (idx, pts)
        })
        .unzip();
    watch.check()?;
    let mut e = vec![[0.0f32; 3]; w * h];
    // one subset's sums at a time, in a buffer kept from subset to subset
    let mut sum: Vec<[f64; 3]> = Vec::new();
    for (s, (idx, pts)) in pixels.iter().zip(&points).enumerate() {
        let range = plan.subsets[s].clone();
        let scale = plan.scale(s);
        sum.clear();
        sum.resize(pts.len(), [0.0; 3]);
        for chunk in plan.vpls[range].chunks(CHUNK) {
            let maps: Vec<ShadowMap> = chunk
                .par_iter()
                .map(|v| {
                    watch.check()?;
                    Ok(ShadowMap::new(tris, v.position, v.normal, res, near))
                })
                .collect::<Result<_>>()?;
            sum.par_chunks_mut(POINTS_PER_TASK)
                .zip(pts.par_chunks(POINTS_PER_TASK))
                .try_for_each(|(acc, pts)| {
                    watch.check()?;
                    // VPL by VPL over the points: one shadow map stays in cache
                    for (v, map) in chunk.iter().zip(&maps) {
                        for (a, &(p, n)) in acc.iter_mut().zip(pts) {
                            let d = sub(p, v.position);
                            let r2 = dot(d, d);
                            let r = r2.sqrt();
                            let cv = dot(v.normal, d) / r;
                            let cx = -dot(n, d) / r;
                            // a hemicube answers for every point in front of the VPL
                            if !(cv > 0.0 && cx > 0.0 && map.visible(p, n) != Some(false)) {
                                continue;
                            }
                            let g = cv * cx / r2.max(floor2) / PI * scale;
                            for c in 0..3 {
                                a[c] += v.flux[c] * g;
                            }
                        }
                    }
                    Ok::<(), Error>(())
                })?;
            watch.advance(chunk.len() as u64)?;
        }
        for (&k, v) in idx.iter().zip(&sum) {
            e[k as usize] = v.map(|x| x as f32);
        }
    }
    plan.finish(e)
}
