//! Soft shadows: direct light from the area light on Lambertian surfaces,
//! L = ρ/π · L_e · ∫ V cos θ cos θ′ / r² dA, one light sample per grid or sample. Grids
//! (accumulation, interleaved) test visibility in one [`ShadowMap`] per light sample;
//! single samples (independent, the reference) cast a shadow ray.
use super::area::AreaLight;
use super::bvh::Bvh;
use super::camera::{Primary, SurfacePoint};
use super::geometry::{bounds, world_triangles, WorldTriangle};
use super::scan::NONE;
use super::shadow_map::ShadowMap;
use crate::error::{invalid, Result};
use crate::interleave::{render_grids_watched, render_samples_watched, Filter};
use crate::layout::{Grid, GridRenderer, Layout, Method, SampleRenderer};
use crate::pattern::PatternKind;
use crate::raster::{dot, sub, RenderOptions, Scene, REFERENCE_SPP};
use crate::watch::Watch;
use std::f64::consts::PI;

/// Texels of a light sample's shadow map per camera sample it shades, the same rule for
/// every method: a texel half as wide as the spacing of the samples that read it (seen from
/// the light), so an accumulation-buffer grid (every pixel) gets a map of 4 texels per pixel
/// and an interleaved grid (1/m² of the pixels) a map of 1/m² of those texels.
pub const TEXELS_PER_SAMPLE: f64 = 4.0;
/// Fewest texels of a light sample's shadow map: on small images the rule above would give
/// texels wider than thin occluders (the fence's slats), whose shadows would vanish.
const MIN_TEXELS: usize = 128 * 128;
/// Near plane of shadow maps as a fraction of the scene's diagonal.
pub(crate) const NEAR: f64 = 1e-4;
/// Shadow rays skip this fraction of their length at both ends (the surface they leave).
const RAY_EPS: f64 = 1e-6;

/// The texels of the shadow map of a light sample shaded at `samples` camera samples
/// ([`TEXELS_PER_SAMPLE`] each, at least 128 × 128).
pub fn shadow_texels(samples: usize) -> usize {
    ((samples as f64 * TEXELS_PER_SAMPLE).round() as usize).max(MIN_TEXELS)
}

/// The light sample (s, t) of a grid or sample: pattern dimensions 2 and 3 (the centre of
/// the light when absent).
#[inline]
pub(crate) fn light_sample(extra: &[f64]) -> (f64, f64) {
    (
        extra.first().copied().unwrap_or(0.5),
        extra.get(1).copied().unwrap_or(0.5),
    )
}

/// The radiance a Lambertian point `sp` of albedo `albedo` receives from light point `y`
/// when it is visible: ρ/π · L_e · A · cos θ cos θ′ / r² (the one-sample estimate).
#[inline]
fn shade(light: &AreaLight, y: [f64; 3], sp: &SurfacePoint, albedo: [f32; 4]) -> [f32; 4] {
    let d = sub(y, sp.p);
    let r2 = dot(d, d);
    let r = r2.sqrt();
    let cq = dot(sp.n, d) / r;
    let cl = -dot(light.normal(), d) / r;
    if !(cq > 0.0 && cl > 0.0 && r2 > 0.0) {
        return [0.0, 0.0, 0.0, albedo[3]];
    }
    let g = cq * cl / r2 * light.area() / PI;
    [
        (albedo[0] as f64 * light.radiance[0] * g) as f32,
        (albedo[1] as f64 * light.radiance[1] * g) as f32,
        (albedo[2] as f64 * light.radiance[2] * g) as f32,
        albedo[3],
    ]
}

/// Whether a triangle blocks the segment from surface point `p` to light point `y`.
#[inline]
fn occluded(bvh: &Bvh, p: [f64; 3], y: [f64; 3]) -> bool {
    bvh.occluded(p, sub(y, p), RAY_EPS, 1.0 - RAY_EPS)
}

fn black(a: f32) -> [f32; 4] {
    [0.0, 0.0, 0.0, a]
}

/// The lit scene's parts shared by both renderers.
struct Lit<'a> {
    scene: &'a Scene,
    light: &'a AreaLight,
    tris: Vec<WorldTriangle>,
    primary: Primary,
    near: f64,
}

impl<'a> Lit<'a> {
    fn new(scene: &'a Scene, size: [usize; 2]) -> Result<Self> {
        scene.validate()?;
        let light = scene
            .area_light
            .as_ref()
            .ok_or_else(|| invalid(format!("scene '{}' has no area light", scene.name)))?;
        let tris = world_triangles(scene);
        let (lo, hi) = bounds(&tris);
        let diag = crate::raster::norm(sub(hi, lo)).max(1e-12);
        Ok(Lit {
            scene,
            light,
            tris,
            primary: Primary::new(scene, size),
            near: NEAR * diag,
        })
    }
}

/// Renders the grids of a lit scene: one shadow map per grid's light sample, fitted to the
/// receivers the camera sees; the receivers it does not reach cast shadow rays.
pub struct LitGridRaster<'a> {
    lit: Lit<'a>,
    bvh: Bvh,
    receivers: Vec<Vec<[f64; 3]>>,
}

impl<'a> LitGridRaster<'a> {
    /// A grid renderer of the lit `scene` for images of `size`.
    pub fn new(scene: &'a Scene, size: [usize; 2]) -> Result<Self> {
        let lit = Lit::new(scene, size)?;
        let bvh = Bvh::new(lit.tris.clone());
        let receivers = lit.primary.receivers(&lit.tris, size);
        Ok(LitGridRaster {
            lit,
            bvh,
            receivers,
        })
    }
}

impl GridRenderer for LitGridRaster<'_> {
    fn render_grid(&self, g: &Grid, out: &mut [f32]) -> Result<()> {
        let l = &self.lit;
        if out.len() != g.len() * 4 {
            return Err(invalid(format!(
                "grid {}: output has {} values, expected {}",
                g.index,
                out.len(),
                g.len() * 4
            )));
        }
        if g.is_empty() {
            return Ok(());
        }
        let (s, t) = light_sample(&g.extra);
        let y = l.light.point(s, t);
        let ids = l.primary.grid(g);
        let needs_map = ids.iter().any(|&i| i != NONE && l.tris[i as usize].shaded);
        let map = needs_map.then(|| {
            ShadowMap::fitted(
                &l.tris,
                y,
                l.light.normal(),
                &self.receivers,
                shadow_texels(g.len()),
                l.near,
            )
        });
        for (k, (px, &id)) in out.chunks_exact_mut(4).zip(&ids).enumerate() {
            let c = if id == NONE {
                l.scene.background
            } else {
                let tri = &l.tris[id as usize];
                if !tri.shaded {
                    tri.color
                } else {
                    let pos = g.position(k % g.size[0], k / g.size[0]);
                    let sp = l.primary.surface(&l.tris, id, pos[0], pos[1]);
                    let lit = match &map {
                        Some(m) => m
                            .visible(sp.p, sp.n)
                            .unwrap_or_else(|| !occluded(&self.bvh, sp.p, y)),
                        None => false,
                    };
                    if lit {
                        shade(l.light, y, &sp, tri.color)
                    } else {
                        black(tri.color[3])
                    }
                }
            };
            px.copy_from_slice(&c);
        }
        Ok(())
    }
}

/// Evaluates single samples of a lit scene: ray-cast camera and shadow rays.
pub struct LitSampleRaster<'a> {
    lit: Lit<'a>,
    bvh: Bvh,
}

impl<'a> LitSampleRaster<'a> {
    /// A sample renderer of the lit `scene` for images of `size`.
    pub fn new(scene: &'a Scene, size: [usize; 2]) -> Result<Self> {
        let lit = Lit::new(scene, size)?;
        let bvh = Bvh::new(lit.tris.clone());
        Ok(LitSampleRaster { lit, bvh })
    }
}

impl SampleRenderer for LitSampleRaster<'_> {
    fn render_sample(&self, s: &[f64]) -> [f32; 4] {
        let l = &self.lit;
        let Some(sp) = l.primary.cast(&self.bvh, s[0], s[1]) else {
            return l.scene.background;
        };
        let tri = &l.tris[sp.tri as usize];
        if !tri.shaded {
            return tri.color;
        }
        let (u, v) = light_sample(&s[2..]);
        let y = l.light.point(u, v);
        if occluded(&self.bvh, sp.p, y) {
            return black(tri.color[3]);
        }
        shade(l.light, y, &sp, tri.color)
    }
}

/// Renders a lit scene with one of the three methods (called by
/// [`raster::render`](crate::raster::render) for scenes with an area light).
pub fn render_lit(
    scene: &Scene,
    o: &RenderOptions,
    layout: &Layout,
    watch: &Watch,
) -> Result<Vec<f32>> {
    if layout.is_per_pixel() {
        if o.filter != Filter::Box {
            return Err(invalid(
                "the independent method supports only the box filter",
            ));
        }
        render_samples_watched(layout, &LitSampleRaster::new(scene, o.size)?, watch)
    } else {
        render_grids_watched(layout, &LitGridRaster::new(scene, o.size)?, o.filter, watch)
    }
}

/// The reference of a lit scene: ray-cast visibility, `spp` (default 1024) samples per
/// pixel of an Owen-scrambled Sobol' basis in (x, y, s, t) on a 2 × 2 interleaved tile
/// (stratified over the pixel and the light), box filter.
pub fn lit_reference(
    scene: &Scene,
    size: [usize; 2],
    spp: Option<usize>,
    watch: &Watch,
) -> Result<Vec<f32>> {
    let layout = Layout::for_method(
        Method::Interleaved,
        PatternKind::Sobol,
        spp.unwrap_or(REFERENCE_SPP),
        4,
        2.0,
        size,
        0x5EF_0001,
    )?;
    render_samples_watched(&layout, &LitSampleRaster::new(scene, size)?, watch)
}
