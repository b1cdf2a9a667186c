//! What another backend (the GPU's) needs to shade a lit scene as the CPU grid renderer does,
//! taken from the same definitions: the world triangles, the camera's screen triangles (the
//! one projection path) tagged with the world triangle each comes from, the pinhole camera's
//! rays, the light sample points of the basis pattern's `light` dimensions, the shadow maps'
//! near distance, the receivers the camera sees (the input of the CPU's fitted maps). The
//! bias rule's constants are [`BIAS_TEXELS`](super::BIAS_TEXELS) and
//! [`MAX_SLOPE`](super::MAX_SLOPE), a hemicube's frame is [`tangents`](super::tangents). For instant radiosity, [`RadiosityPlan`]: the VPLs,
//! their split over the pixel classes, the clamp, the camera's surface points and the final
//! filter and composition of [`radiosity`](super::radiosity), around a backend's sum of the
//! VPLs' light.
use super::area::AreaLight;
use super::bvh::Bvh;
use super::camera::{Primary, SurfacePoint};
use super::direct::{light_sample, NEAR};
use super::discontinuity::{key, DiscontinuityFilter, NO_SURFACE};
use super::geometry::{bounds, world_triangles, WorldTriangle};
use super::radiosity::{vpl_shadow_res, RadiosityMethod, RadiosityOptions, MAX_TILE};
use super::scan::NONE;
use super::vpl::{check_vpls, generate, Vpl};
use crate::error::{invalid, Error, Result};
use crate::layout::{Grid, MAX_PIXELS};
use crate::raster::{norm, sub, Pose, Scene, ScreenTriangle};
use crate::rng::Stream;
use crate::watch::Watch;
use rayon::prelude::*;
use std::f64::consts::PI;
use std::ops::Range;

/// The pinhole camera's rays: the ray through pixel position (x, y) leaves `eye` along
/// `d0 + x · dx + y · dy` (not normalized; unit forward component).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PinholeRays {
    /// Eye point.
    pub eye: [f64; 3],
    /// Direction of the ray through pixel position (0, 0).
    pub d0: [f64; 3],
    /// Change of the direction per pixel in x.
    pub dx: [f64; 3],
    /// Change of the direction per pixel in y.
    pub dy: [f64; 3],
}

impl PinholeRays {
    /// The direction of the ray through pixel position (x, y).
    pub fn direction(&self, x: f64, y: f64) -> [f64; 3] {
        [0, 1, 2].map(|k| self.d0[k] + x * self.dx[k] + y * self.dy[k])
    }
}

/// A lit scene prepared for one image size.
#[derive(Clone, Debug)]
pub struct LitGeometry {
    /// The area light.
    pub light: AreaLight,
    /// World triangles in draw order (the ids of `source`).
    pub triangles: Vec<WorldTriangle>,
    /// The camera's screen triangles ([`Scene::screen_triangles`]' order and values).
    pub screen: Vec<ScreenTriangle>,
    /// The world triangle of each screen triangle.
    pub source: Vec<u32>,
    /// The camera's rays.
    pub camera: PinholeRays,
    /// Nearest distance a shadow map keeps.
    pub near: f64,
    /// The parts of the shaded triangles in the camera's view (convex polygons): the
    /// receivers a shadow map must cover.
    pub receivers: Vec<Vec<[f64; 3]>>,
}

impl LitGeometry {
    /// Prepares the lit `scene` for images of `size`; fails for a scene without an area
    /// light or with invalid values.
    pub fn new(scene: &Scene, size: [usize; 2]) -> Result<Self> {
        scene.validate()?;
        let light = scene
            .area_light
            .clone()
            .ok_or_else(|| invalid(format!("scene '{}' has no area light", scene.name)))?;
        let triangles = world_triangles(scene);
        let (lo, hi) = bounds(&triangles);
        let diag = norm(sub(hi, lo)).max(1e-12);
        let proj = scene.projector(size, [0.5, 0.5]);
        let ray = |x: f64, y: f64| {
            proj.pinhole_ray(x, y)
                .ok_or_else(|| invalid("a lit scene needs a 3-D camera"))
        };
        let (eye, d0) = ray(0.0, 0.0)?;
        let (_, d1) = ray(1.0, 0.0)?;
        let (_, d2) = ray(0.0, 1.0)?;
        let mut screen = Vec::with_capacity(scene.triangle_count());
        let mut source = Vec::with_capacity(scene.triangle_count());
        let mut id = 0u32;
        for o in &scene.objects {
            let pose = Pose::of(o, 0.5);
            for t in 0..o.triangles.len() {
                proj.emit(o, t, &pose, &mut screen);
                source.resize(screen.len(), id);
                id += 1;
            }
        }
        let receivers = Primary::new(scene, size).receivers(&triangles, size);
        Ok(LitGeometry {
            light,
            receivers,
            triangles,
            screen,
            source,
            camera: PinholeRays {
                eye,
                d0,
                dx: sub(d1, d0),
                dy: sub(d2, d0),
            },
            near: NEAR * diag,
        })
    }

    /// The light point of a grid or sample with extra-dimension values `extra` (pattern
    /// dimensions 2 and 3 mapped onto the parallelogram).
    pub fn light_point(&self, extra: &[f64]) -> [f64; 3] {
        let (s, t) = light_sample(extra);
        self.light.point(s, t)
    }
}

/// The instant-radiosity render of [`radiosity`](super::radiosity) up to the sum of the VPLs'
/// light, for a backend that computes that sum itself: pixel (i, j) with a Lambertian
/// surface point `points[k]` receives irradiance
/// Σ over VPL v of subset [`subset_of`](Self::subset_of)(i, j) of
/// Φ_v / π · V · cos θ_v cos θ_p / max(r², `floor2`) · [`scale`](Self::scale)(subset),
/// V the visibility in v's shadow map (side `shadow_res`, near distance `near`); then
/// [`finish`](Self::finish) filters and composes the image.
#[derive(Clone, Debug)]
pub struct RadiosityPlan {
    /// The VPLs, in the order of the light paths.
    pub vpls: Vec<Vpl>,
    /// The VPL subsets (index ranges into `vpls`).
    pub subsets: Vec<Range<usize>>,
    /// Subset of each pixel class c = (i mod m) + m · (j mod m).
    pub assign: Vec<usize>,
    /// Tile side m.
    pub tile: usize,
    /// Squared distance floor of the clamped geometry term.
    pub floor2: f64,
    /// Nearest distance a shadow map keeps.
    pub near: f64,
    /// Shadow-map side of a VPL.
    pub shadow_res: usize,
    /// World triangles in draw order.
    pub triangles: Vec<WorldTriangle>,
    /// Surface point seen at each pixel centre where it is Lambertian (row-major).
    pub points: Vec<Option<SurfacePoint>>,
    ids: Vec<u32>,
    size: [usize; 2],
    filter: bool,
    background: [f32; 4],
}

impl RadiosityPlan {
    /// Checks the options and makes the plan [`radiosity`](super::radiosity) renders.
    pub fn new(scene: &Scene, o: &RadiosityOptions) -> Result<Self> {
        Self::watched(scene, o, Watch::none())
    }

    /// As [`new`](Self::new), announcing the VPLs to apply on `watch` before the set-up and
    /// checking it between the set-up phases (each short, but worth a check on large images).
    pub fn watched(scene: &Scene, o: &RadiosityOptions, watch: &Watch) -> Result<Self> {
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
        watch.add_work(match o.method {
            RadiosityMethod::Accumulation => o.vpls / classes,
            _ => o.vpls,
        } as u64);
        let triangles = world_triangles(scene);
        let (lo, hi) = bounds(&triangles);
        let diag = norm(sub(hi, lo)).max(1e-12);
        let bvh = Bvh::new(triangles.clone());
        let paths = || -> Result<(Vec<Vpl>, Vec<Range<usize>>)> {
            Ok(match o.method {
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
            })
        };
        // the camera at the pixel centres, scanned while the light paths are traced
        let camera = || {
            let primary = Primary::new(scene, o.size);
            let ids = primary.grid_banded(&Grid::pixel_centres(o.size));
            (primary, ids)
        };
        let (paths, (primary, ids)) = rayon::join(paths, camera);
        let (vpls, subsets) = paths?;
        watch.check()?;
        // pixel class → subset: a seeded permutation, so neighbouring classes get unrelated
        // subsets
        let assign = if subsets.len() == 1 {
            vec![0; classes]
        } else {
            Stream::new(o.seed, 0xc1a55).permutation(classes)
        };
        let points = ids
            .par_iter()
            .enumerate()
            .map(|(k, &id)| {
                (id != NONE && triangles[id as usize].shaded).then(|| {
                    primary.surface(&triangles, id, (k % w) as f64 + 0.5, (k / w) as f64 + 0.5)
                })
            })
            .collect();
        watch.check()?;
        Ok(RadiosityPlan {
            vpls,
            subsets,
            assign,
            tile: m,
            floor2: (o.clamp * diag).powi(2),
            near: NEAR * diag,
            shadow_res: o.shadow_res.unwrap_or_else(|| {
                // the pixels each VPL shades
                vpl_shadow_res(match o.method {
                    RadiosityMethod::Interleaved => (w * h).div_ceil(classes),
                    _ => w * h,
                })
            }),
            triangles,
            points,
            ids,
            size: o.size,
            filter: o.filter,
            background: scene.background,
        })
    }

    /// The subset that shades pixel (i, j).
    pub fn subset_of(&self, i: usize, j: usize) -> usize {
        let m = self.tile;
        self.assign[i % m + m * (j % m)]
    }

    /// The weight of subset `s`'s VPLs: all VPLs over the subset's.
    pub fn scale(&self, s: usize) -> f64 {
        self.vpls.len() as f64 / self.subsets[s].len().max(1) as f64
    }

    /// The image from the summed irradiance `e` (RGB per pixel, row-major): the
    /// discontinuity filter when asked for, then ρ/π · E on Lambertian surfaces, their colour
    /// on the others, the background where nothing is seen. H × W × 4.
    pub fn finish(&self, mut e: Vec<[f32; 3]>) -> Result<Vec<f32>> {
        let [w, h] = self.size;
        if e.len() != w * h {
            return Err(invalid(format!(
                "irradiance of {} pixels for a {w} × {h} image",
                e.len()
            )));
        }
        if self.filter {
            let keys: Vec<[f32; 4]> = self
                .points
                .par_iter()
                .map(|p| p.map_or(NO_SURFACE, |s| key(s.dist, s.n)))
                .collect();
            e = DiscontinuityFilter::new(self.tile).apply_keyed(self.size, &e, &keys);
        }
        let mut out = vec![0.0f32; w * h * 4];
        out.par_chunks_exact_mut(4).enumerate().for_each(|(k, px)| {
            let id = self.ids[k];
            let c = if id == NONE {
                self.background
            } else {
                let t = &self.triangles[id as usize];
                if t.shaded {
                    let f = 1.0 / PI as f32;
                    let a = t.color;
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
        });
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lights::{radiosity, ShadowMap};

    /// The plan's irradiance summed on the CPU, the way a backend sums it.
    fn plan_image(scene: &Scene, o: &RadiosityOptions) -> Vec<f32> {
        let plan = RadiosityPlan::new(scene, o).unwrap();
        let [w, _] = o.size;
        let maps: Vec<ShadowMap> = plan
            .vpls
            .iter()
            .map(|v| {
                ShadowMap::new(
                    &plan.triangles,
                    v.position,
                    v.normal,
                    plan.shadow_res,
                    plan.near,
                )
            })
            .collect();
        let e = plan
            .points
            .iter()
            .enumerate()
            .map(|(k, p)| {
                let mut acc = [0.0f64; 3];
                let Some(sp) = p else { return [0.0; 3] };
                let s = plan.subset_of(k % w, k / w);
                for vi in plan.subsets[s].clone() {
                    let v = &plan.vpls[vi];
                    let d = sub(sp.p, v.position);
                    let r2 = crate::raster::dot(d, d);
                    let r = r2.sqrt();
                    let cv = crate::raster::dot(v.normal, d) / r;
                    let cx = -crate::raster::dot(sp.n, d) / r;
                    if cv > 0.0 && cx > 0.0 && maps[vi].visible(sp.p, sp.n) != Some(false) {
                        let g = cv * cx / r2.max(plan.floor2) / PI * plan.scale(s);
                        for c in 0..3 {
                            acc[c] += v.flux[c] * g;
                        }
                    }
                }
                acc.map(|x| x as f32)
            })
            .collect();
        plan.finish(e).unwrap()
    }

    #[test]
    fn the_radiosity_plan_is_the_radiosity_render() {
        let scene = super::super::cornell_scene();
        for method in RadiosityMethod::ALL {
            for filter in [false, true] {
                let o = RadiosityOptions {
                    vpls: 32,
                    tile: 2,
                    method,
                    filter,
                    size: [24, 20],
                    seed: 3,
                    ..Default::default()
                };
                let want = radiosity(&scene, &o).unwrap();
                let got = plan_image(&scene, &o);
                let worst = want
                    .iter()
                    .zip(&got)
                    .map(|(a, b)| (a - b).abs() / a.abs().max(1e-3))
                    .fold(0.0f32, f32::max);
                assert!(
                    worst < 1e-5,
                    "{method:?} filter {filter}: relative difference {worst}"
                );
            }
        }
        let bad = RadiosityOptions {
            vpls: 3,
            tile: 2,
            ..Default::default()
        };
        assert!(RadiosityPlan::new(&scene, &bad).is_err());
    }

    #[test]
    fn screen_triangles_and_rays_match_the_scene() {
        let scene = super::super::soft_shadows_scene();
        let size = [40, 30];
        let g = LitGeometry::new(&scene, size).unwrap();
        let st = scene.screen_triangles(size, 0.5, [0.5, 0.5]);
        assert_eq!(g.screen.len(), st.len());
        assert!(g.screen.iter().zip(&st).all(|(a, b)| a.p == b.p));
        assert!(g.source.windows(2).all(|w| w[0] <= w[1]));
        assert!((*g.source.last().unwrap() as usize) < g.triangles.len());
        let proj = scene.projector(size, [0.5, 0.5]);
        for (x, y) in [(0.5, 0.5), (17.25, 3.5), (39.5, 29.5)] {
            let (eye, d) = proj.pinhole_ray(x, y).unwrap();
            let e = g.camera.direction(x, y);
            assert_eq!(eye, g.camera.eye);
            assert!((0..3).all(|k| (d[k] - e[k]).abs() < 1e-12), "{d:?} {e:?}");
        }
        let p = g.light_point(&[0.25, 0.75]);
        assert_eq!(p, g.light.point(0.25, 0.75));
        assert!(LitGeometry::new(&crate::raster::builtin("cubes").unwrap(), size).is_err());
    }
}
