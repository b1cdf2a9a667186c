//! The per-sample renderer: any sample (x, y, time, lens) evaluated on its own, through a
//! uniform grid of cells over the image that lists, in draw order, the triangles whose
//! (swept, for moving scenes) bounding box meets the cell. Same projection, fixed point and
//! fill rule as the grid scan converter, so the two agree sample for sample.
use super::fixed::{snap, Setup, SUBPIXEL};
use super::grid::{setups, time_lens};
use super::scene::{cross, dot, norm, sub, Object, Pose, Scene, ScreenTriangle, View};
use crate::error::Result;
use crate::layout::SampleRenderer;

/// Cell side in pixels.
const CELL: f64 = 8.0;
/// Time steps of the swept-bound computation.
const STEPS: usize = 16;

/// What the cells refer to.
enum Items {
    /// A static scene: set-up screen triangles.
    Fixed(Vec<Setup>),
    /// A moving or thin-lens scene: (object, triangle) pairs, projected per sample.
    Swept(Vec<(u32, u32)>),
}

/// Evaluates single samples of a scene at one image size.
pub struct SampleRaster<'a> {
    scene: &'a Scene,
    size: [usize; 2],
    items: Items,
    cols: usize,
    rows: usize,
    /// CSR: cell c lists items[start[c]..start[c + 1]] (indices into `items`).
    start: Vec<u32>,
    list: Vec<u32>,
}

impl<'a> SampleRaster<'a> {
    /// A sample renderer of `scene` for images of `size` = (W, H).
    pub fn new(scene: &'a Scene, size: [usize; 2]) -> Result<Self> {
        scene.validate()?;
        let (items, boxes): (Items, Vec<[f64; 4]>) = if scene.has_motion() || scene.has_lens() {
            let mut pairs = Vec::new();
            let mut boxes = Vec::new();
            for (oi, o) in scene.objects.iter().enumerate() {
                for ti in 0..o.triangles.len() {
                    pairs.push((oi as u32, ti as u32));
                    boxes.push(swept_box(scene, o, ti, size));
                }
            }
            (Items::Swept(pairs), boxes)
        } else {
            let s = setups(scene, size, 0.5, [0.5, 0.5]);
            let boxes = s
                .iter()
                .map(|s| {
                    [
                        s.x0 / SUBPIXEL,
                        s.y0 / SUBPIXEL,
                        s.x1 / SUBPIXEL,
                        s.y1 / SUBPIXEL,
                    ]
                })
                .collect();
            (Items::Fixed(s), boxes)
        };
        let cols = (size[0] as f64 / CELL).ceil() as usize;
        let rows = (size[1] as f64 / CELL).ceil() as usize;
        let cell_range = |lo: f64, hi: f64, n: usize| -> Option<(usize, usize)> {
            if hi < 0.0 || lo >= n as f64 * CELL || lo > hi {
                return None;
            }
            let a = (lo.max(0.0) / CELL) as usize;
            let b = ((hi / CELL) as usize).min(n - 1);
            Some((a, b))
        };
        let ranges: Vec<Option<(usize, usize, usize, usize)>> = boxes
            .iter()
            .map(
                |b| match (cell_range(b[0], b[2], cols), cell_range(b[1], b[3], rows)) {
                    (Some((x0, x1)), Some((y0, y1))) => Some((x0, x1, y0, y1)),
                    _ => None,
                },
            )
            .collect();
        let mut cells: Vec<Vec<u32>> = vec![Vec::new(); cols * rows];
        for (i, r) in ranges.iter().enumerate() {
            if let Some((x0, x1, y0, y1)) = *r {
                for cy in y0..=y1 {
                    for cx in x0..=x1 {
                        cells[cy * cols + cx].push(i as u32);
                    }
                }
            }
        }
        if let Items::Fixed(tris) = &items {
            let flat = scene.is_flat();
            for (c, list) in cells.iter_mut().enumerate() {
                let (cx, cy) = ((c % cols) as f64, (c / cols) as f64);
                let rect = [
                    cx * CELL * SUBPIXEL,
                    cy * CELL * SUBPIXEL,
                    (cx + 1.0) * CELL * SUBPIXEL,
                    (cy + 1.0) * CELL * SUBPIXEL,
                ];
                list.retain(|&i| overlaps(&tris[i as usize], rect));
                if flat {
                    // painter's order: whatever lies under the topmost triangle that covers
                    // the whole cell is never seen in it
                    if let Some(k) = list.iter().rposition(|&i| covers(&tris[i as usize], rect)) {
                        list.drain(..k);
                    }
                } else {
                    // nearest first, so the search can stop once no candidate can be nearer
                    list.sort_by(|&a, &b| {
                        tris[a as usize]
                            .zmin()
                            .total_cmp(&tris[b as usize].zmin())
                            .then(a.cmp(&b))
                    });
                }
            }
        }
        let mut start = Vec::with_capacity(cols * rows + 1);
        let mut list = Vec::new();
        start.push(0u32);
        for c in &cells {
            list.extend_from_slice(c);
            start.push(list.len() as u32);
        }
        Ok(SampleRaster {
            scene,
            size,
            items,
            cols,
            rows,
            start,
            list,
        })
    }

    fn cell(&self, x: f64, y: f64) -> Option<&[u32]> {
        if !(x >= 0.0 && y >= 0.0 && x < self.size[0] as f64 && y < self.size[1] as f64) {
            return None;
        }
        let c = ((y / CELL) as usize).min(self.rows - 1) * self.cols
            + ((x / CELL) as usize).min(self.cols - 1);
        Some(&self.list[self.start[c] as usize..self.start[c + 1] as usize])
    }
}

impl SampleRenderer for SampleRaster<'_> {
    fn render_sample(&self, s: &[f64]) -> [f32; 4] {
        let (x, y) = (s[0], s[1]);
        let (fx, fy) = (snap(x), snap(y));
        let flat = self.scene.is_flat();
        let Some(cands) = self.cell(x, y) else {
            return self.scene.background;
        };
        match &self.items {
            Items::Fixed(tris) => {
                let hit = |t: &Setup| {
                    fx >= t.x0 && fx <= t.x1 && fy >= t.y0 && fy <= t.y1 && t.inside(fx, fy)
                };
                if flat {
                    for &i in cands.iter().rev() {
                        let t = &tris[i as usize];
                        if hit(t) {
                            return t.color;
                        }
                    }
                    self.scene.background
                } else {
                    // candidates sorted by their nearest vertex depth; ties of depth go to the
                    // earlier triangle in draw order, as in the grid renderer's z-test
                    let mut best = (f64::INFINITY, u32::MAX, self.scene.background);
                    for &i in cands {
                        let t = &tris[i as usize];
                        if t.zmin() - 1e-9 > best.0 {
                            break;
                        }
                        if hit(t) {
                            let z = t.depth(fx, fy);
                            if z < best.0 || (z == best.0 && i < best.1) {
                                best = (z, i, t.color);
                            }
                        }
                    }
                    best.2
                }
            }
            Items::Swept(pairs) => {
                let (time, lens) = time_lens(&s[2..]);
                let proj = self.scene.projector(self.size, lens);
                let mut buf: Vec<ScreenTriangle> = Vec::with_capacity(4);
                let mut pose: Option<(u32, Pose)> = None;
                let mut eval = |i: u32, best: &mut (f64, [f32; 4])| -> bool {
                    let (oi, ti) = pairs[i as usize];
                    let o: &Object = &self.scene.objects[oi as usize];
                    let p = match pose {
                        Some((k, p)) if k == oi => p,
                        _ => {
                            let p = Pose::of(o, time);
                            pose = Some((oi, p));
                            p
                        }
                    };
                    buf.clear();
                    proj.emit(o, ti as usize, &p, &mut buf);
                    let mut hit = false;
                    for t in buf.iter().filter_map(Setup::new) {
                        if t.inside(fx, fy) {
                            let z = if flat { 0.0 } else { t.depth(fx, fy) };
                            if flat || z < best.0 {
                                *best = (z, t.color);
                            }
                            hit = true;
                        }
                    }
                    hit
                };
                let mut best = (f64::INFINITY, self.scene.background);
                if flat {
                    for &i in cands.iter().rev() {
                        if eval(i, &mut best) {
                            break;
                        }
                    }
                } else {
                    for &i in cands {
                        eval(i, &mut best);
                    }
                }
                best.1
            }
        }
    }
}

/// Whether a set-up triangle meets the closed fixed-point rectangle [x0, y0, x1, y1]
/// (separating axes: the box's two and the three edge normals).
fn overlaps(t: &Setup, r: [f64; 4]) -> bool {
    if t.x1 < r[0] || t.x0 > r[2] || t.y1 < r[1] || t.y0 > r[3] {
        return false;
    }
    (0..3).all(|k| {
        let best_x = if t.a[k] > 0.0 { r[2] } else { r[0] };
        let best_y = if t.b[k] > 0.0 { r[3] } else { r[1] };
        t.a[k] * best_x + t.b[k] * best_y + t.c[k] > 0.0
    })
}

/// Whether every point of the closed rectangle is inside the triangle (its corners are:
/// the edge functions are affine).
fn covers(t: &Setup, r: [f64; 4]) -> bool {
    [[r[0], r[1]], [r[2], r[1]], [r[0], r[3]], [r[2], r[3]]]
        .iter()
        .all(|p| t.inside(p[0], p[1]))
}

/// Conservative pixel bounding box [x0, y0, x1, y1] of triangle `t` of `o` over the whole
/// shutter interval and lens.
fn swept_box(scene: &Scene, o: &Object, t: usize, size: [usize; 2]) -> [f64; 4] {
    let m = &o.motion;
    let verts = o.triangles[t].map(|i| o.vertices[i as usize]);
    // world-space bounds: poses at STEPS + 1 times; between two of them a point lies within
    // r·(1 − cos(Δθ/2)) of the chord (the translation part is linear), r its distance from
    // the pivot
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    let steps = if m.is_static() { 0 } else { STEPS };
    for k in 0..=steps {
        let time = if steps == 0 {
            0.0
        } else {
            k as f64 / steps as f64
        };
        let (r, d) = m.at(time);
        for v in verts {
            let p = [
                dot(r[0], v) + d[0],
                dot(r[1], v) + d[1],
                dot(r[2], v) + d[2],
            ];
            for c in 0..3 {
                lo[c] = lo[c].min(p[c]);
                hi[c] = hi[c].max(p[c]);
            }
        }
    }
    if steps > 0 {
        let dtheta = (m.rotate / steps as f64).abs().min(std::f64::consts::PI);
        let rmax = verts
            .iter()
            .map(|&v| norm(sub(v, m.pivot)))
            .fold(0.0, f64::max);
        let pad = rmax * (1.0 - (0.5 * dtheta).cos()) * 1.0001 + 1e-12;
        for c in 0..3 {
            lo[c] -= pad;
            hi[c] += pad;
        }
    }
    let (w, h) = (size[0] as f64, size[1] as f64);
    let everything = [
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::INFINITY,
    ];
    let mut b = [
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    ];
    let mut add = |x: f64, y: f64| {
        b[0] = b[0].min(x);
        b[1] = b[1].min(y);
        b[2] = b[2].max(x);
        b[3] = b[3].max(y);
    };
    match &scene.view {
        View::Flat => {
            let s = 0.5 * w.min(h);
            add(0.5 * w + s * lo[0], 0.5 * h + s * lo[1]);
            add(0.5 * w + s * hi[0], 0.5 * h + s * hi[1]);
        }
        View::Camera(c) => {
            let fwd = super::scene::normalize(sub(c.target, c.eye));
            let right = super::scene::normalize(cross(fwd, c.up));
            let down = cross(fwd, right);
            let f = 0.5 * h / (0.5 * c.fov_y.to_radians()).tan();
            for k in 0..8 {
                let p = [
                    if k & 1 != 0 { hi[0] } else { lo[0] },
                    if k & 2 != 0 { hi[1] } else { lo[1] },
                    if k & 4 != 0 { hi[2] } else { lo[2] },
                ];
                let v = sub(p, c.eye);
                let (x, y, z) = (dot(v, right), dot(v, down), dot(v, fwd));
                if z < c.near {
                    return everything;
                }
                for lx in [-c.aperture, c.aperture] {
                    for ly in [-c.aperture, c.aperture] {
                        let sx = x / z + lx * (1.0 / c.focus - 1.0 / z);
                        let sy = y / z + ly * (1.0 / c.focus - 1.0 / z);
                        add(0.5 * w + f * sx, 0.5 * h + f * sy);
                    }
                }
            }
        }
    }
    // one pixel for f32 rounding and the snap to fixed point
    [b[0] - 1.0, b[1] - 1.0, b[2] + 1.0, b[3] + 1.0]
}
