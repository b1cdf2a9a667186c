//! Instant radiosity: the camera's surface points lit by virtual point lights, each VPL
//! with its own [`ShadowMap`], the geometry term clamped. Three methods at equal per-pixel
//! cost: every pixel all N VPLs (`all`, the cost reference), every pixel the same N/m² VPLs
//! (`accumulation`), or the N VPLs split into m² subsets with pixel class c — pixel (i, j)
//! with (i mod m, j mod m) — shaded by subset c (`interleaved`), then optionally the
//! [`DiscontinuityFilter`] over the m × m neighbourhood.
use super::bvh::Bvh;
use super::camera::{Primary, SurfacePoint};
use super::direct::NEAR;
use super::discontinuity::DiscontinuityFilter;
use super::geometry::{bounds, world_triangles};
use super::scan::NONE;
use super::shadow_map::ShadowMap;
use super::vpl::{check_vpls, generate, Vpl};
use crate::error::{invalid, Error, Result};
use crate::layout::{Grid, MAX_PIXELS};
use crate::raster::{dot, norm, sub, Scene};
use crate::rng::Stream;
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

/// What the camera sees at the pixel centres.
struct GBuffer {
    ids: Vec<u32>,
    points: Vec<Option<SurfacePoint>>,
}

fn gbuffer(scene: &Scene, tris: &[super::geometry::WorldTriangle], size: [usize; 2]) -> GBuffer {
    let primary = Primary::new(scene, size);
    let g = Grid {
        index: 0,
        offset: [0.5, 0.5],
        spacing: [1.0, 1.0],
        size,
        extra: Vec::new(),
    };
    let ids = primary.grid(&g);
    let w = size[0];
    let points = ids
        .par_iter()
        .enumerate()
        .map(|(k, &id)| {
            (id != NONE && tris[id as usize].shaded)
                .then(|| primary.surface(tris, id, (k % w) as f64 + 0.5, (k / w) as f64 + 0.5))
        })
        .collect();
    GBuffer { ids, points }
}

/// Renders instant radiosity: H × W × 4 linear RGBA. Lambertian surfaces show
/// ρ/π · Σ Φ_k/π · V_k · G_k (clamped), unshaded ones their colour, misses the background.
pub fn radiosity(scene: &Scene, o: &RadiosityOptions) -> Result<Vec<f32>> {
    radiosity_watched(scene, o, Watch::none())
}

/// As [`radiosity`], counting VPLs done on `watch` and stopping within a task of
/// [`POINTS_PER_TASK`] points once it is cancelled ([`Error::Interrupted`]).
pub fn radiosity_watched(scene: &Scene, o: &RadiosityOptions, watch: &Watch) -> Result<Vec<f32>> {
    scene.validate()?;
    let light = scene
        .area_light
        .as_ref()
        .ok_or_else(|| invalid(format!("scene '{}' has no area light", scene.name)))?;
    check_vpls(o.vpls)?;
    if o.tile == 0 || o.tile > MAX_TILE {
        return Err(invalid(format!(
            "the tile must be between 1 and {MAX_TILE} pixels, got {}",
            o.tile
        )));
    }
    if !(o.clamp.is_finite() && (0.0..1.0).contains(&o.clamp)) {
        return Err(invalid(format!(
            "the clamp must be in [0, 1) (a fraction of the scene's diagonal), got {}",
            o.clamp
        )));
    }
    let [w, h] = o.size;
    if w == 0 || h == 0 || w.saturating_mul(h) > MAX_PIXELS {
        return Err(Error::TooLarge(format!(
            "image size {w} × {h} must be between 1 × 1 and {MAX_PIXELS} pixels"
        )));
    }
    let m = o.tile;
    let classes = m * m;
    if o.method != RadiosityMethod::All && o.vpls < classes {
        return Err(invalid(format!(
            "{} VPLs cannot be split over {classes} pixel classes (tile {m}): give at least {classes}",
            o.vpls
        )));
    }
    // the work, announced before the set-up: the VPLs to apply
    watch.add_work(match o.method {
        RadiosityMethod::Accumulation => o.vpls / classes,
        _ => o.vpls,
    } as u64);
    let tris = world_triangles(scene);
    let (lo, hi) = bounds(&tris);
    let diag = norm(sub(hi, lo)).max(1e-12);
    let floor2 = (o.clamp * diag).powi(2);
    let bvh = Bvh::new(tris.clone());
    let gb = gbuffer(scene, &tris, o.size);
    // the set-up phases are short, but large images make them worth a check each
    watch.check()?;
    let shaded = match o.method {
        RadiosityMethod::Interleaved => (w * h).div_ceil(classes),
        _ => w * h,
    };
    let res = o.shadow_res.unwrap_or_else(|| vpl_shadow_res(shaded));
    let near = NEAR * diag;

    // the VPL sets and which one each pixel class uses
    let (vpls, subsets): (Vec<Vpl>, Vec<std::ops::Range<usize>>) = match o.method {
        RadiosityMethod::All => (
            generate(light, &bvh, o.vpls, o.seed)?,
            std::iter::once(0..o.vpls).collect(),
        ),
        RadiosityMethod::Accumulation => {
            let n = o.vpls / classes;
            (
                generate(light, &bvh, n, o.seed)?,
                std::iter::once(0..n).collect(),
            )
        }
        RadiosityMethod::Interleaved => {
            let v = generate(light, &bvh, o.vpls, o.seed)?;
            let n = v.len();
            // contiguous blocks of the quasi-random sequence: each well spread by itself
            let s = (0..classes)
                .map(|c| c * n / classes..(c + 1) * n / classes)
                .collect();
            (v, s)
        }
    };
    let total = vpls.len() as f64;
    // pixel class → subset: a seeded permutation, so neighbouring classes get unrelated subsets
    let assign: Vec<usize> = if subsets.len() == 1 {
        vec![0; classes]
    } else {
        Stream::new(o.seed, 0xc1a55).permutation(classes)
    };
    // each subset's shaded pixels, gathered into one contiguous list (the pixel classes it
    // shades, de-interleaved), so that a VPL's lookups run over neighbouring points
    let mut pixels: Vec<Vec<u32>> = vec![Vec::new(); subsets.len()];
    for (k, p) in gb.points.iter().enumerate() {
        if p.is_some() {
            pixels[assign[(k / w % m) * m + k % w % m]].push(k as u32);
        }
    }
    watch.check()?;
    let mut e = vec![[0.0f32; 3]; w * h];
    for (range, idx) in subsets.iter().zip(&pixels) {
        let scale = total / range.len() as f64;
        let pts: Vec<([f64; 3], [f64; 3])> = idx
            .par_iter()
            .map(|&k| gb.points[k as usize].map_or(([0.0; 3], [0.0; 3]), |sp| (sp.p, sp.n)))
            .collect();
        let mut sum = vec![[0.0f64; 3]; pts.len()];
        for chunk in vpls[range.clone()].chunks(CHUNK) {
            let maps: Vec<ShadowMap> = chunk
                .par_iter()
                .map(|v| {
                    watch.check()?;
                    Ok(ShadowMap::new(&tris, v.position, v.normal, res, near))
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
    if o.filter {
        let surf: Vec<Option<(f64, [f64; 3])>> = gb
            .points
            .par_iter()
            .map(|p| p.map(|s| (s.dist, s.n)))
            .collect();
        e = DiscontinuityFilter::new(m).apply(o.size, &e, &surf);
    }
    let mut out = vec![0.0f32; w * h * 4];
    for (k, px) in out.chunks_exact_mut(4).enumerate() {
        let id = gb.ids[k];
        let c = if id == NONE {
            scene.background
        } else {
            let t = &tris[id as usize];
            if t.shaded {
                let a = t.color;
                let f = 1.0 / PI as f32;
                [
                    a[0] * f * e[k][0],
                    a[1] * f * e[k][1],
                    a[2] * f * e[k][2],
                    a[3],
                ]
            } else {
                t.color
            }
        };
        px.copy_from_slice(&c);
    }
    Ok(out)
}
