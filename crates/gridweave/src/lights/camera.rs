//! What the camera sees: each sample's nearest world triangle and its surface point,
//! rasterized through the scene's one projection path, or ray cast for single samples.
use super::bvh::Bvh;
use super::geometry::WorldTriangle;
use super::scan::{self, NONE};
use crate::layout::Grid;
use crate::raster::{clip_plane, cross, dot, snap, sub, Pose, Projector, Scene, Setup};
use rayon::prelude::*;

/// Rows of one band of [`Primary::grid_banded`].
const BAND_ROWS: usize = 32;

/// The surface a camera sample sees.
#[derive(Clone, Copy, Debug)]
pub struct SurfacePoint {
    /// World triangle index.
    pub tri: u32,
    /// World position.
    pub p: [f64; 3],
    /// Unit normal facing the camera.
    pub n: [f64; 3],
    /// Distance from the eye.
    pub dist: f64,
}

/// Camera visibility of a static, pinhole scene at one image size.
pub struct Primary {
    proj: Projector,
    setups: Vec<Setup>,
    /// World triangle of each set-up screen triangle.
    source: Vec<u32>,
}

impl Primary {
    /// Projects and sets up the scene's triangles once.
    pub fn new(scene: &Scene, size: [usize; 2]) -> Primary {
        let proj = scene.projector(size, [0.5, 0.5]);
        let mut setups = Vec::new();
        let mut source = Vec::new();
        let mut buf = Vec::new();
        let mut id = 0u32;
        for o in &scene.objects {
            let pose = Pose::of(o, 0.5);
            for t in 0..o.triangles.len() {
                buf.clear();
                proj.emit(o, t, &pose, &mut buf);
                for st in &buf {
                    if let Some(s) = Setup::new(st) {
                        setups.push(s);
                        source.push(id);
                    }
                }
                id += 1;
            }
        }
        Primary {
            proj,
            setups,
            source,
        }
    }

    /// The world triangle seen at every sample of grid `g` (row-major, [`NONE`] for the
    /// background).
    pub fn grid(&self, g: &Grid) -> Vec<u32> {
        let (xf, yf) = lattice(g);
        self.rows(g, &xf, &yf)
    }

    /// As [`grid`](Self::grid), the rows scanned in parallel bands (the same ids: every
    /// sample's owner depends only on its position), for a grid that is a render's only one.
    pub fn grid_banded(&self, g: &Grid) -> Vec<u32> {
        let (xf, yf) = lattice(g);
        let w = xf.len();
        if yf.len() <= BAND_ROWS || w == 0 {
            return self.rows(g, &xf, &yf);
        }
        let mut ids = vec![NONE; w * yf.len()];
        ids.par_chunks_mut(w * BAND_ROWS)
            .zip(yf.par_chunks(BAND_ROWS))
            .for_each(|(band, ys)| band.copy_from_slice(&self.rows(g, &xf, ys)));
        ids
    }

    /// The world triangle seen at the samples of grid `g`'s columns `xf` in rows `yf`.
    fn rows(&self, g: &Grid, xf: &[f64], yf: &[f64]) -> Vec<u32> {
        let lattice = scan::Lattice {
            xf,
            yf,
            ox: g.offset[0],
            sx: g.spacing[0],
        };
        let (ids, _) = scan::nearest(&self.setups, &lattice);
        ids.into_iter()
            .map(|i| {
                if i == NONE {
                    NONE
                } else {
                    self.source[i as usize]
                }
            })
            .collect()
    }

    /// The point of world triangle `tri` seen at pixel position (x, y): the camera ray met
    /// with the triangle's plane.
    pub fn surface(&self, tris: &[WorldTriangle], tri: u32, x: f64, y: f64) -> SurfacePoint {
        let t = &tris[tri as usize];
        let (eye, d) = self
            .proj
            .pinhole_ray(x, y)
            .unwrap_or(([0.0; 3], [0.0, 0.0, 1.0]));
        let den = dot(t.n, d);
        let s = if den != 0.0 {
            dot(t.n, crate::raster::sub(t.v[0], eye)) / den
        } else {
            0.0
        };
        let s = if s.is_finite() && s > 0.0 {
            s
        } else {
            // edge-on: the centroid's distance along the ray
            let c = [0, 1, 2].map(|k| (t.v[0][k] + t.v[1][k] + t.v[2][k]) / 3.0);
            dot(crate::raster::sub(c, eye), d) / dot(d, d)
        };
        surface_at(t, tri, eye, d, s)
    }

    /// The parts of the shaded triangles of `tris` inside the camera's view of an image of
    /// `size`: every surface point a camera sample can see lies in one of these convex
    /// polygons (hidden ones are kept: the set only has to contain the visible points).
    pub fn receivers(&self, tris: &[WorldTriangle], size: [usize; 2]) -> Vec<Vec<[f64; 3]>> {
        let (w, h) = (size[0] as f64, size[1] as f64);
        let corners = [(0.0, 0.0), (w, 0.0), (w, h), (0.0, h)];
        let rays: Vec<([f64; 3], [f64; 3])> = corners
            .iter()
            .filter_map(|&(x, y)| self.proj.pinhole_ray(x, y))
            .collect();
        let Some(&(eye, _)) = rays.first() else {
            return Vec::new();
        };
        let centre = self
            .proj
            .pinhole_ray(0.5 * w, 0.5 * h)
            .map_or([0.0, 0.0, 1.0], |r| r.1);
        // the four side planes through the eye, normals pointing into the view
        let planes: Vec<[f64; 3]> = (0..rays.len())
            .map(|k| {
                let n = cross(rays[k].1, rays[(k + 1) % rays.len()].1);
                if dot(n, centre) < 0.0 {
                    n.map(|c| -c)
                } else {
                    n
                }
            })
            .collect();
        tris.iter()
            .filter(|t| t.shaded)
            .filter_map(|t| {
                let mut poly = t.v.to_vec();
                for n in &planes {
                    poly = clip_plane(&poly, |p| dot(*n, sub(*p, eye)));
                    if poly.len() < 3 {
                        return None;
                    }
                }
                Some(poly)
            })
            .collect()
    }

    /// The camera ray through (x, y) cast against `bvh`.
    pub fn cast(&self, bvh: &Bvh, x: f64, y: f64) -> Option<SurfacePoint> {
        let (eye, d) = self.proj.pinhole_ray(x, y)?;
        let hit = bvh.nearest(eye, d, 0.0, f64::INFINITY)?;
        Some(surface_at(
            &bvh.triangles()[hit.tri as usize],
            hit.tri,
            eye,
            d,
            hit.t,
        ))
    }
}

/// Fixed-point x of grid `g`'s columns and y of its rows.
fn lattice(g: &Grid) -> (Vec<f64>, Vec<f64>) {
    let xf = (0..g.size[0]).map(|a| snap(g.position(a, 0)[0])).collect();
    let yf = (0..g.size[1]).map(|b| snap(g.position(0, b)[1])).collect();
    (xf, yf)
}

fn surface_at(t: &WorldTriangle, tri: u32, eye: [f64; 3], d: [f64; 3], s: f64) -> SurfacePoint {
    let p = [eye[0] + s * d[0], eye[1] + s * d[1], eye[2] + s * d[2]];
    let n = if dot(t.n, d) > 0.0 {
        [-t.n[0], -t.n[1], -t.n[2]]
    } else {
        t.n
    };
    SurfacePoint {
        tri,
        p,
        n,
        dist: s * dot(d, d).sqrt(),
    }
}
