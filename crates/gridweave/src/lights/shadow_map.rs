//! Shadow maps: the depth of the scene seen from a point light (a light sample or a
//! virtual point light), rasterized with the project's scan converter and read with a
//! slope-scaled bias. Two shapes:
//!
//! - a **hemicube** ([`ShadowMap::new`]): one 90° face along the light's normal and the upper
//!   halves of four side faces, covering the whole hemisphere in front of the light (virtual
//!   point lights, whose light reaches everything in front of them);
//! - a **fitted frustum** ([`ShadowMap::fitted`]): one perspective face along the light's
//!   normal whose window is fitted to the receivers the camera can see, so that every texel
//!   lies where shading samples are. Receivers outside it (seen from the light more
//!   obliquely than [`MAX_TAN`]) get no answer, and the renderer casts a shadow ray.
use super::geometry::WorldTriangle;
use super::scan::{self, Lattice};
use crate::raster::{clip_plane, cross, dot, normalize, snap, ScreenTriangle, Setup};
use std::borrow::Cow;

/// Bias in texels: a receiver counts as lit while it lies at most this many times (one
/// texel's footprint + the change of its own plane's depth over one texel) behind the
/// stored depth.
pub const BIAS_TEXELS: f64 = 1.0;
/// Largest tangent of a receiver's tilt from the light ray that the bias follows (grazing
/// receivers get the bias of this tilt).
pub const MAX_SLOPE: f64 = 8.0;
/// The frustum of each hemicube face reaches this much past 45° (in tangent units), so
/// triangles are clipped outside the texels a lookup can reach.
const MARGIN: f64 = 0.02;
/// Largest face side in texels.
pub const MAX_SHADOW_RES: usize = 4096;
/// Largest tangent of the angle between a fitted frustum's axis and its edges (71.6°).
pub const MAX_TAN: f64 = 3.0;

/// One face: forward, right and down axes; a window of `w` × `h` texels whose texel (i, j)
/// covers the tangents x = r·v / f·v ∈ x0 + [i, i + 1) / sx and y = d·v / f·v ∈
/// y0 + [j, j + 1) / sy.
#[derive(Clone, Debug)]
struct Face {
    f: [f64; 3],
    r: [f64; 3],
    d: [f64; 3],
    x0: f64,
    y0: f64,
    sx: f64,
    sy: f64,
    w: usize,
    h: usize,
    /// −1 / (distance along `f`) of the nearest surface per texel (+∞: nothing): the depth
    /// the scan converter interpolates (linear over the face).
    key: Vec<f32>,
}

impl Face {
    /// Rasterizes `tris` seen from `origin`, clipped to the window widened by `margin`
    /// tangent units and to the distance `near`.
    fn render(&mut self, tris: &[WorldTriangle], origin: [f64; 3], near: f64, margin: f64) {
        let (cx0, cy0) = (self.x0 - margin, self.y0 - margin);
        let (cx1, cy1) = (
            self.x0 + self.w as f64 / self.sx + margin,
            self.y0 + self.h as f64 / self.sy + margin,
        );
        let mut setups = Vec::with_capacity(tris.len());
        let mut proj: Vec<[f32; 3]> = Vec::new();
        for t in tris {
            let cs = t.v.map(|p| {
                let v = [p[0] - origin[0], p[1] - origin[1], p[2] - origin[2]];
                [dot(v, self.r), dot(v, self.d), dot(v, self.f)]
            });
            let poly = clip_planes(
                &cs,
                &[
                    &|v| v[2] - near,
                    &|v| v[0] - cx0 * v[2],
                    &|v| cx1 * v[2] - v[0],
                    &|v| v[1] - cy0 * v[2],
                    &|v| cy1 * v[2] - v[1],
                ],
            );
            if poly.len() < 3 {
                continue;
            }
            proj.clear();
            proj.extend(poly.iter().map(|v| {
                [
                    ((v[0] / v[2] - self.x0) * self.sx) as f32,
                    ((v[1] / v[2] - self.y0) * self.sy) as f32,
                    (-1.0 / v[2]) as f32,
                ]
            }));
            for i in 1..proj.len() - 1 {
                let st = ScreenTriangle {
                    p: [proj[0], proj[i], proj[i + 1]],
                    color: [0.0; 4],
                };
                if let Some(s) = Setup::new(&st) {
                    setups.push(s);
                }
            }
        }
        let xf: Vec<f64> = (0..self.w).map(|i| snap(i as f64 + 0.5)).collect();
        let yf: Vec<f64> = (0..self.h).map(|j| snap(j as f64 + 0.5)).collect();
        let lattice = Lattice {
            xf: &xf,
            yf: &yf,
            ox: 0.5,
            sx: 1.0,
        };
        self.key = scan::depth(&setups, &lattice);
    }
}

/// The frame of one face of a shadow map, for another backend that renders and reads the
/// same map: texel (i, j) covers the directions `forward + x·right + y·down` with
/// x ∈ x0 + [i, i + 1) / sx and y ∈ y0 + [j, j + 1) / sy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapFace {
    /// Axis.
    pub forward: [f64; 3],
    /// Direction of growing columns.
    pub right: [f64; 3],
    /// Direction of growing rows.
    pub down: [f64; 3],
    /// Tangent x of the window's left edge.
    pub x0: f64,
    /// Tangent y of the window's top edge.
    pub y0: f64,
    /// Texels per tangent unit in x.
    pub sx: f64,
    /// Texels per tangent unit in y.
    pub sy: f64,
    /// Columns.
    pub w: usize,
    /// Rows.
    pub h: usize,
}

/// The depth map of a point light.
#[derive(Clone, Debug)]
pub struct ShadowMap {
    origin: [f64; 3],
    normal: [f64; 3],
    /// The faces cover the whole hemisphere (a hemicube), else one window.
    whole: bool,
    faces: Vec<Face>,
}

/// An orthonormal pair perpendicular to unit `n`.
pub fn tangents(n: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let a = if n[0].abs() < 0.6 {
        [1.0, 0.0, 0.0]
    } else if n[1].abs() < 0.6 {
        [0.0, 1.0, 0.0]
    } else {
        [0.0, 0.0, 1.0]
    };
    let t1 = normalize(cross(n, a));
    let t2 = cross(n, t1);
    (t1, t2)
}

/// A plane of [`clip_planes`]: the kept side is where it is ≥ 0.
type Plane<'a> = &'a dyn Fn(&[f64; 3]) -> f64;

/// [`clip_plane`] of convex polygon `poly` by each of `planes` in turn, stopping once fewer
/// than 3 vertices are left (after the first plane). A plane that keeps every vertex leaves
/// the polygon as it is and one that keeps none empties it, as `clip_plane` would, without
/// building a new polygon: most triangles lie wholly inside or outside a frustum's planes.
fn clip_planes<'p>(poly: &'p [[f64; 3]], planes: &[Plane]) -> Cow<'p, [[f64; 3]]> {
    let mut cur = Cow::Borrowed(poly);
    for (k, f) in planes.iter().enumerate() {
        if k > 0 && cur.len() < 3 {
            break;
        }
        let kept = cur.iter().filter(|v| f(v) >= 0.0).count();
        if kept == 0 {
            return Cow::Borrowed(&[]);
        }
        if kept < cur.len() {
            cur = Cow::Owned(clip_plane(&cur, f));
        }
    }
    cur
}

/// The tangent window (x0, x1, y0, y1) of the parts of `receivers` in front of the light at
/// `origin` with axes (r, d, f), farther than `near` and within [`MAX_TAN`] of the axis;
/// `None` when no receiver is there.
fn window(
    receivers: &[Vec<[f64; 3]>],
    origin: [f64; 3],
    (r, d, f): ([f64; 3], [f64; 3], [f64; 3]),
    near: f64,
) -> Option<[f64; 4]> {
    let mut b = [
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    let mut cs = Vec::new();
    for poly in receivers {
        cs.clear();
        cs.extend(poly.iter().map(|p| {
            let v = [p[0] - origin[0], p[1] - origin[1], p[2] - origin[2]];
            [dot(v, r), dot(v, d), dot(v, f)]
        }));
        let poly = clip_planes(
            &cs,
            &[
                &|v| v[2] - near,
                &|v| MAX_TAN * v[2] - v[0],
                &|v| MAX_TAN * v[2] + v[0],
                &|v| MAX_TAN * v[2] - v[1],
                &|v| MAX_TAN * v[2] + v[1],
            ],
        );
        for v in poly.iter() {
            let (x, y) = (v[0] / v[2], v[1] / v[2]);
            b = [b[0].min(x), b[1].max(x), b[2].min(y), b[3].max(y)];
        }
    }
    (b[0] <= b[1] && b[2] <= b[3]).then_some(b)
}

impl ShadowMap {
    /// Renders the hemicube of the light at `origin` facing unit `normal`, `res` × `res`
    /// texels per full face; `near` is the nearest distance kept (clip plane of every face).
    pub fn new(
        tris: &[WorldTriangle],
        origin: [f64; 3],
        normal: [f64; 3],
        res: usize,
        near: f64,
    ) -> ShadowMap {
        let res = res.clamp(1, MAX_SHADOW_RES);
        let n = normalize(normal);
        let (t1, t2) = tangents(n);
        let neg = |v: [f64; 3]| [-v[0], -v[1], -v[2]];
        let s = 0.5 * res as f64;
        let face = |f, r, d, h| Face {
            f,
            r,
            d,
            x0: -1.0,
            y0: -1.0,
            sx: s,
            sy: s,
            w: res,
            h,
            key: Vec::new(),
        };
        let mut faces = vec![face(n, t1, t2, res)];
        for f in [t1, neg(t1), t2, neg(t2)] {
            // down = −n: the rows above the face's centre line look into the hemisphere
            let d = neg(n);
            faces.push(face(f, cross(d, f), d, res.div_ceil(2)));
        }
        for face in &mut faces {
            face.render(tris, origin, near, MARGIN);
        }
        ShadowMap {
            origin,
            normal: n,
            whole: true,
            faces,
        }
    }

    /// Renders one perspective face along unit `normal` from `origin`, its window fitted to
    /// the parts of `receivers` (convex polygons) in front of the light within [`MAX_TAN`]
    /// of the normal, with about `texels` square texels; `near` as for [`ShadowMap::new`].
    pub fn fitted(
        tris: &[WorldTriangle],
        origin: [f64; 3],
        normal: [f64; 3],
        receivers: &[Vec<[f64; 3]>],
        texels: usize,
        near: f64,
    ) -> ShadowMap {
        let n = normalize(normal);
        let (t1, t2) = tangents(n);
        let mut faces = Vec::new();
        if let Some([x0, x1, y0, y1]) = window(receivers, origin, (t1, t2, n), near) {
            let (ww, hh) = ((x1 - x0).max(1e-9), (y1 - y0).max(1e-9));
            let texels = texels.clamp(1, MAX_SHADOW_RES * MAX_SHADOW_RES) as f64;
            let w = ((texels * ww / hh).sqrt().round() as usize).clamp(1, MAX_SHADOW_RES);
            let h = ((texels / w as f64).round() as usize).clamp(1, MAX_SHADOW_RES);
            let mut face = Face {
                f: n,
                r: t1,
                d: t2,
                x0,
                y0,
                sx: w as f64 / ww,
                sy: h as f64 / hh,
                w,
                h,
                key: Vec::new(),
            };
            // one texel of margin: lookups within half a texel outside the window still
            // read the texels at its edge
            let margin = (1.0 / face.sx).max(1.0 / face.sy);
            face.render(tris, origin, near, margin);
            faces.push(face);
        }
        ShadowMap {
            origin,
            normal: n,
            whole: false,
            faces,
        }
    }

    /// The frames of the faces (a fitted map of no triangles gives the frame without
    /// rasterizing anything).
    pub fn faces(&self) -> Vec<MapFace> {
        self.faces
            .iter()
            .map(|f| MapFace {
                forward: f.f,
                right: f.r,
                down: f.d,
                x0: f.x0,
                y0: f.y0,
                sx: f.sx,
                sy: f.sy,
                w: f.w,
                h: f.h,
            })
            .collect()
    }

    /// Texels per side of the largest face (`w.max(h)`), 0 for an empty map.
    pub fn res(&self) -> usize {
        self.faces.iter().map(|f| f.w.max(f.h)).max().unwrap_or(0)
    }

    /// Texels of all faces together.
    pub fn texels(&self) -> usize {
        self.faces.iter().map(|f| f.w * f.h).sum()
    }

    /// The largest texel side in tangent units (its footprint at unit distance along the
    /// axis); ∞ for an empty map.
    pub fn texel_tan(&self) -> f64 {
        self.faces
            .iter()
            .map(|f| (1.0 / f.sx).max(1.0 / f.sy))
            .fold(f64::NEG_INFINITY, f64::max)
            .max(if self.faces.is_empty() {
                f64::INFINITY
            } else {
                0.0
            })
    }

    /// Whether the light reaches point `p` of a surface with unit normal `n_p`: false behind
    /// the light's plane, else the depth test with the slope-scaled bias; `None` where a
    /// fitted map does not reach (the caller casts a shadow ray).
    pub fn visible(&self, p: [f64; 3], n_p: [f64; 3]) -> Option<bool> {
        let v = [
            p[0] - self.origin[0],
            p[1] - self.origin[1],
            p[2] - self.origin[2],
        ];
        if dot(v, self.normal) < 0.0 {
            return Some(false);
        }
        let mut best = (0usize, f64::NEG_INFINITY);
        for (k, f) in self.faces.iter().enumerate() {
            let z = dot(v, f.f);
            if z > best.1 {
                best = (k, z);
            }
        }
        let (k, z) = best;
        if z <= 0.0 {
            return if self.whole { Some(true) } else { None };
        }
        let f = &self.faces[k];
        let (tx, ty) = (dot(v, f.r) / z, dot(v, f.d) / z);
        let (u, w) = ((tx - f.x0) * f.sx, (ty - f.y0) * f.sy);
        let inside = (-0.5..f.w as f64 + 0.5).contains(&u) && (-0.5..f.h as f64 + 0.5).contains(&w);
        if !(self.whole || inside) {
            return None;
        }
        let i = (u.floor().max(0.0) as usize).min(f.w - 1);
        let j = (w.floor().max(0.0) as usize).min(f.h - 1);
        let q = f.key[j * f.w + i] as f64;
        if q >= 0.0 {
            return Some(true);
        }
        let stored = -1.0 / q;
        // the receiver's own plane n_p·x = n_p·v seen through this face has 1/z affine in the
        // tangents with gradient (n_p·r, n_p·d) / (n_p·v): over one texel its axial depth
        // changes by z² Δ |(n_p·r, n_p·d)| / |n_p·v| (capped at a tilt of MAX_SLOPE)
        let texel = (1.0 / f.sx).max(1.0 / f.sy);
        let (nr, nd) = (dot(n_p, f.r), dot(n_p, f.d));
        let len = dot(v, v).sqrt();
        let cos = (dot(n_p, v).abs() / len).max(1.0 / (1.0 + MAX_SLOPE * MAX_SLOPE).sqrt());
        let slope = z * z * texel * (nr * nr + nd * nd).sqrt() / (len * cos);
        let bias = BIAS_TEXELS * (z * texel + slope) + 1e-6 * z;
        Some(z <= stored + bias)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Stream;

    /// The frustum clip, plane by plane with `clip_plane` as it always was done.
    fn reference(poly: &[[f64; 3]], planes: &[Plane]) -> Vec<[f64; 3]> {
        let mut p = clip_plane(poly, planes[0]);
        for f in &planes[1..] {
            if p.len() < 3 {
                break;
            }
            p = clip_plane(&p, f);
        }
        p
    }

    #[test]
    fn clip_planes_is_clip_plane_plane_by_plane() {
        let mut r = Stream::new(7, 0xc11b);
        let (near, t) = (0.05, 0.7);
        let planes: [Plane; 5] = [
            &|v| v[2] - near,
            &|v| v[0] + t * v[2],
            &|v| t * v[2] - v[0],
            &|v| v[1] + t * v[2],
            &|v| t * v[2] - v[1],
        ];
        let (mut whole, mut cut, mut gone) = (0, 0, 0);
        for _ in 0..3000 {
            let n = 3 + r.below(3);
            let c = [0; 3].map(|_| 4.0 * r.next_f64() - 2.0);
            let s = [0.01, 0.3, 3.0][r.below(3)];
            let poly: Vec<[f64; 3]> = (0..n)
                .map(|_| [0, 1, 2].map(|k| c[k] + s * (r.next_f64() - 0.5)))
                .collect();
            let got = clip_planes(&poly, &planes);
            let want = reference(&poly, &planes);
            let bits = |p: &[[f64; 3]]| p.iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&got), bits(&want));
            match got {
                Cow::Borrowed([]) => gone += 1,
                Cow::Borrowed(_) => whole += 1,
                Cow::Owned(_) => cut += 1,
            }
        }
        // all three answers occur
        assert!(
            whole > 100 && cut > 100 && gone > 100,
            "{whole} {cut} {gone}"
        );
    }
}
