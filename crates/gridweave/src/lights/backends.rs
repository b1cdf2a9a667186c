//! What another backend (the GPU's) needs to shade a lit scene as the CPU grid renderer does,
//! taken from the same definitions: the world triangles, the camera's screen triangles (the
//! one projection path) tagged with the world triangle each comes from, the pinhole camera's
//! rays, the light sample points of the basis pattern's `light` dimensions, the shadow maps'
//! near distance and side. The bias rule's constants are [`BIAS_TEXELS`](super::BIAS_TEXELS)
//! and [`MAX_SLOPE`](super::MAX_SLOPE).
use super::area::AreaLight;
use super::direct::{light_sample, shadow_res, NEAR};
use super::geometry::{bounds, world_triangles, WorldTriangle};
use crate::error::{invalid, Result};
use crate::raster::{norm, sub, Pose, Scene, ScreenTriangle};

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
    /// Shadow-map side of a light sample for this image size.
    pub shadow_res: usize,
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
        Ok(LitGeometry {
            light,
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
            shadow_res: shadow_res(size),
        })
    }

    /// The light point of a grid or sample with extra-dimension values `extra` (pattern
    /// dimensions 2 and 3 mapped onto the parallelogram).
    pub fn light_point(&self, extra: &[f64]) -> [f64; 3] {
        let (s, t) = light_sample(extra);
        self.light.point(s, t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
