//! Cameras viewing the volume from any direction: orthographic and perspective.
use crate::error::{invalid, Result};
use crate::vec3::{cross, dot, norm};
use std::str::FromStr;

/// How the image plane maps to rays.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// Parallel rays along the view axis.
    Orthographic,
    /// Rays from an eye point; `fov_deg` is the full opening angle of the shorter image side.
    Perspective {
        /// Field of view in degrees, in (0, 170].
        fov_deg: f64,
    },
}

impl FromStr for Projection {
    type Err = crate::Error;
    /// `orthographic`, `perspective` (30°) or `perspective:FOV`.
    fn from_str(s: &str) -> Result<Self> {
        let s = s.trim().to_ascii_lowercase();
        let (name, arg) = s
            .split_once(':')
            .map_or((s.as_str(), None), |(a, b)| (a, Some(b)));
        match name {
            "orthographic" | "ortho" if arg.is_none() => Ok(Projection::Orthographic),
            "perspective" | "persp" => {
                let fov_deg = match arg {
                    None => 30.0,
                    Some(v) => v
                        .parse()
                        .map_err(|_| invalid(format!("field of view '{v}' is not a number")))?,
                };
                Ok(Projection::Perspective { fov_deg })
            }
            _ => Err(invalid(format!(
                "unknown projection '{s}'; use orthographic or perspective[:FOV]"
            ))),
        }
    }
}

/// A ray parametrised by depth: point(z) = origin + z·dir, with dir·forward = 1, so z is the
/// depth along the view axis (from the volume centre for orthographic cameras, from the eye
/// for perspective ones) and |dir| is the world length per unit of depth.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// Point at depth 0.
    pub origin: [f64; 3],
    /// Direction per unit of depth.
    pub dir: [f64; 3],
}

/// A camera looking at the volume centre (the world origin) from direction `view`.
#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    projection: Projection,
    size: [usize; 2],
    forward: [f64; 3],
    right: [f64; 3],
    down: [f64; 3],
    /// World units per normalised screen unit (orthographic) or tan(fov/2) (perspective).
    scale: f64,
    /// Distance of the eye from the centre (perspective).
    distance: f64,
    radius: f64,
}

fn scaled(v: [f64; 3], s: f64) -> [f64; 3] {
    v.map(|c| c * s)
}

impl Camera {
    /// A camera whose image of `size` (W, H) pixels frames a bounding sphere of `radius`
    /// around the origin. `view` points from the centre to the eye; `up` (default +z, or −y
    /// when the view is along z) is the direction that appears upwards in the image.
    pub fn new(
        view: [f64; 3],
        up: Option<[f64; 3]>,
        projection: Projection,
        size: [usize; 2],
        radius: f64,
    ) -> Result<Self> {
        let n = norm(view);
        if !(n.is_finite() && n > 0.0) {
            return Err(invalid(format!(
                "the view direction must be a non-zero vector, got {}, {}, {}",
                view[0], view[1], view[2]
            )));
        }
        if size[0] == 0 || size[1] == 0 {
            return Err(invalid("the image size must be at least 1 × 1"));
        }
        if !(radius.is_finite() && radius > 0.0) {
            return Err(invalid(format!(
                "the bounding radius must be positive, got {radius}"
            )));
        }
        let forward = scaled(view, -1.0 / n);
        let up = match up {
            Some(u) => u,
            None if forward[2].abs() > 0.99 => [0.0, -1.0, 0.0],
            None => [0.0, 0.0, 1.0],
        };
        let r = cross(forward, up);
        let rn = norm(r);
        if !(rn.is_finite() && rn > 1e-9) {
            return Err(invalid(
                "the up vector must be non-zero and not parallel to the view direction",
            ));
        }
        let right = scaled(r, 1.0 / rn);
        let down = cross(forward, right);
        let (scale, distance) = match projection {
            Projection::Orthographic => (radius, 0.0),
            Projection::Perspective { fov_deg } => {
                if !(fov_deg.is_finite() && fov_deg > 0.0 && fov_deg <= 170.0) {
                    return Err(invalid(format!(
                        "the field of view must lie in (0, 170] degrees, got {fov_deg}"
                    )));
                }
                let half = (fov_deg * 0.5).to_radians();
                (half.tan(), radius / half.sin())
            }
        };
        Ok(Camera {
            projection,
            size,
            forward,
            right,
            down,
            scale,
            distance,
            radius,
        })
    }

    /// The projection.
    pub fn projection(&self) -> Projection {
        self.projection
    }
    /// Image size (W, H) in pixels.
    pub fn size(&self) -> [usize; 2] {
        self.size
    }
    /// Unit vector of the view axis (from the eye towards the volume).
    pub fn forward(&self) -> [f64; 3] {
        self.forward
    }

    /// The ray through image point (x, y) in pixels.
    #[inline]
    pub fn ray(&self, x: f64, y: f64) -> Ray {
        let s = 0.5 * self.size[0].min(self.size[1]) as f64;
        let sx = (x - 0.5 * self.size[0] as f64) / s * self.scale;
        let sy = (y - 0.5 * self.size[1] as f64) / s * self.scale;
        let offs = [0, 1, 2].map(|a| sx * self.right[a] + sy * self.down[a]);
        match self.projection {
            Projection::Orthographic => Ray {
                origin: offs,
                dir: self.forward,
            },
            Projection::Perspective { .. } => Ray {
                origin: scaled(self.forward, -self.distance),
                dir: [0, 1, 2].map(|a| self.forward[a] + offs[a]),
            },
        }
    }

    /// The rays through the image points (x[l], y[l]) of `L` lanes, each as [`ray`](Self::ray)
    /// gives it (the same operations, so the same bits), lane-innermost so that they compile
    /// to vector operations: origins and directions, one row per axis.
    #[inline(always)]
    #[allow(clippy::type_complexity)]
    pub(crate) fn rays<const L: usize>(
        &self,
        x: &[f64; L],
        y: &[f64; L],
    ) -> ([[f64; L]; 3], [[f64; L]; 3]) {
        let s = 0.5 * self.size[0].min(self.size[1]) as f64;
        let (cx, cy) = (0.5 * self.size[0] as f64, 0.5 * self.size[1] as f64);
        let mut sx = [0.0; L];
        let mut sy = [0.0; L];
        if let Some(r) = super::geometry::exact_recip(s) {
            for l in 0..L {
                sx[l] = (x[l] - cx) * r * self.scale;
                sy[l] = (y[l] - cy) * r * self.scale;
            }
        } else {
            for l in 0..L {
                sx[l] = (x[l] - cx) / s * self.scale;
                sy[l] = (y[l] - cy) / s * self.scale;
            }
        }
        let mut offs = [[0.0; L]; 3];
        for (a, o) in offs.iter_mut().enumerate() {
            for l in 0..L {
                o[l] = sx[l] * self.right[a] + sy[l] * self.down[a];
            }
        }
        match self.projection {
            Projection::Orthographic => (offs, self.forward.map(|f| [f; L])),
            Projection::Perspective { .. } => {
                let mut dir = offs;
                for (a, d) in dir.iter_mut().enumerate() {
                    for v in d.iter_mut() {
                        *v += self.forward[a];
                    }
                }
                (scaled(self.forward, -self.distance).map(|o| [o; L]), dir)
            }
        }
    }

    /// Where the ray through world point `w` leaves the image: its (x, y) in pixels, the
    /// inverse of [`ray`](Self::ray) (up to rounding); `None` for a point that is not in
    /// front of a perspective eye.
    pub fn project(&self, w: [f64; 3]) -> Option<[f64; 2]> {
        let (sx, sy) = match self.projection {
            Projection::Orthographic => (dot(w, self.right), dot(w, self.down)),
            Projection::Perspective { .. } => {
                // from the eye, at −distance along the view axis
                let v = [0, 1, 2].map(|a| w[a] + self.distance * self.forward[a]);
                let depth = dot(v, self.forward);
                if depth.is_nan() || depth <= 0.0 {
                    return None;
                }
                (dot(v, self.right) / depth, dot(v, self.down) / depth)
            }
        };
        let s = 0.5 * self.size[0].min(self.size[1]) as f64;
        Some([
            sx / self.scale * s + 0.5 * self.size[0] as f64,
            sy / self.scale * s + 0.5 * self.size[1] as f64,
        ])
    }

    /// Depth range [near, far] that covers a box of `half_extent` around the origin.
    pub fn depth_range(&self, half_extent: [f64; 3]) -> (f64, f64) {
        let h: f64 = (0..3).map(|a| self.forward[a].abs() * half_extent[a]).sum();
        let h = h.min(self.radius);
        (self.distance - h, self.distance + h)
    }
}
