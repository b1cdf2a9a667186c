//! Shadow maps: the depth of the scene seen from a point light (a light sample or a
//! virtual point light) over the hemisphere in front of it, as a hemicube: one 90° face
//! along the normal and the upper halves of four side faces, each rasterized with the
//! project's scan converter. Lookups compare against a slope-scaled bias.
use super::geometry::WorldTriangle;
use super::scan;
use crate::raster::{clip_plane, cross, dot, normalize, ScreenTriangle, Setup};

/// Bias in texel footprints: the depth a receiver may lie behind the stored depth and
/// still count as lit, times (1 + tan θ) for a receiver tilted by θ from the light.
pub const BIAS_TEXELS: f64 = 1.0;
/// Largest slope factor of the bias (grazing receivers).
pub const MAX_SLOPE: f64 = 8.0;
/// The frustum of each face reaches this much past 45° (in tangent units), so triangles are
/// clipped outside the texels a lookup can reach.
const MARGIN: f64 = 0.02;
/// Largest face side in texels.
pub const MAX_SHADOW_RES: usize = 4096;

/// One face: forward, right and down axes; `rows` texel rows of `res` columns.
#[derive(Clone, Debug)]
struct Face {
    f: [f64; 3],
    r: [f64; 3],
    d: [f64; 3],
    rows: usize,
    /// Distance along `f` of the nearest surface per texel (∞: nothing).
    z: Vec<f32>,
}

/// The depth map of a point light's hemisphere.
#[derive(Clone, Debug)]
pub struct ShadowMap {
    origin: [f64; 3],
    normal: [f64; 3],
    res: usize,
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

impl ShadowMap {
    /// Renders the map of the light at `origin` facing unit `normal`, `res` × `res` texels per
    /// full face; `near` is the nearest distance kept (clip plane of every face).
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
        let mut faces = vec![Face {
            f: n,
            r: t1,
            d: t2,
            rows: res,
            z: Vec::new(),
        }];
        for f in [t1, neg(t1), t2, neg(t2)] {
            // down = −n: rows above the face's centre line look into the hemisphere
            let d = neg(n);
            faces.push(Face {
                f,
                r: cross(d, f),
                d,
                rows: res.div_ceil(2),
                z: Vec::new(),
            });
        }
        let half = 0.5 * res as f64;
        let k = 1.0 + MARGIN;
        for face in &mut faces {
            let side = face.rows < res;
            let mut setups = Vec::new();
            for t in tris {
                let cs: Vec<[f64; 3]> =
                    t.v.iter()
                        .map(|p| {
                            let v = [p[0] - origin[0], p[1] - origin[1], p[2] - origin[2]];
                            [dot(v, face.r), dot(v, face.d), dot(v, face.f)]
                        })
                        .collect();
                let mut poly = clip_plane(&cs, |v| v[2] - near);
                let ylim = if side { MARGIN } else { k };
                for plane in 0..4 {
                    if poly.len() < 3 {
                        break;
                    }
                    poly = match plane {
                        0 => clip_plane(&poly, |v| k * v[2] - v[0]),
                        1 => clip_plane(&poly, |v| k * v[2] + v[0]),
                        2 => clip_plane(&poly, |v| ylim * v[2] - v[1]),
                        _ => clip_plane(&poly, |v| k * v[2] + v[1]),
                    };
                }
                if poly.len() < 3 {
                    continue;
                }
                let proj: Vec<[f32; 3]> = poly
                    .iter()
                    .map(|v| {
                        [
                            (half * (v[0] / v[2] + 1.0)) as f32,
                            (half * (v[1] / v[2] + 1.0)) as f32,
                            (-1.0 / v[2]) as f32,
                        ]
                    })
                    .collect();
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
            let xf: Vec<f64> = (0..res)
                .map(|i| crate::raster::snap(i as f64 + 0.5))
                .collect();
            let yf: Vec<f64> = (0..face.rows)
                .map(|j| crate::raster::snap(j as f64 + 0.5))
                .collect();
            let (_, key) = scan::nearest(&setups, &xf, &yf);
            face.z = key
                .iter()
                .map(|&q| if q < 0.0 { -1.0 / q } else { f32::INFINITY })
                .collect();
        }
        ShadowMap {
            origin,
            normal: n,
            res,
            faces,
        }
    }

    /// Texels per full face side.
    pub fn res(&self) -> usize {
        self.res
    }

    /// Whether the light reaches point `p` of a surface with unit normal `n_p`: false behind
    /// the light's hemisphere, else the depth test with the slope-scaled bias.
    pub fn visible(&self, p: [f64; 3], n_p: [f64; 3]) -> bool {
        let v = [
            p[0] - self.origin[0],
            p[1] - self.origin[1],
            p[2] - self.origin[2],
        ];
        if dot(v, self.normal) < 0.0 {
            return false;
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
            return true;
        }
        let f = &self.faces[k];
        let (sx, sy) = (dot(v, f.r) / z, dot(v, f.d) / z);
        let half = 0.5 * self.res as f64;
        let i = ((half * (sx + 1.0)).floor().max(0.0) as usize).min(self.res - 1);
        let j = ((half * (sy + 1.0)).floor().max(0.0) as usize).min(f.rows - 1);
        let stored = f.z[j * self.res + i] as f64;
        if !stored.is_finite() {
            return true;
        }
        let len2 = dot(v, v);
        let c = (dot(n_p, v).abs() / len2.sqrt()).max(1e-6);
        let tan = ((1.0 - c * c).max(0.0).sqrt() / c).min(MAX_SLOPE);
        let texel = z * (2.0 / self.res as f64) * (1.0 + sx * sx + sy * sy);
        let bias = BIAS_TEXELS * texel * (1.0 + tan) + 1e-6 * z;
        z <= stored + bias
    }
}
