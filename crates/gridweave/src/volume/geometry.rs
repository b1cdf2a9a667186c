//! Ray geometry shared by the slicer and the ray marcher: the camera's rays in voxel-index
//! coordinates, clipped to the volume's box and to its visible blocks, the depth range of the
//! planes, and the loops over a grid's or the pixel classes' rays.
use super::camera::{Camera, Projection};
use super::classes::ClassLayout;
use super::lanes::{mask, PacketFn, LANES};
use super::VolumeView;
use crate::error::{invalid, Result};
use crate::layout::Grid;
use crate::vec3::norm;
use crate::watch::Watch;
use rayon::prelude::*;

/// Plane spacing, in voxels (of the smallest spacing), above which the pixel classes are
/// rendered in packets of one class: measured on CThead at 512², a 2 × 2 tile, where P = 30
/// (8.5 voxels) took 3 % less CPU time that way (the ray marcher 5 %) and P = 60 (4.3 voxels)
/// and 120 as much or more.
const ONE_CLASS_SPACING: f64 = 6.0;

/// Pixels by which the projected visible box is widened before the rays outside it are taken
/// as misses: the slab test's rounding is some 10⁻¹² pixels.
const FOOTPRINT_MARGIN: f64 = 1.0;

/// Rectangles [x0, x1] × [y0, y1] of image positions: all of them, and none.
const EVERYWHERE: [f64; 4] = [
    f64::NEG_INFINITY,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::INFINITY,
];
const NOWHERE: [f64; 4] = [
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::INFINITY,
    f64::NEG_INFINITY,
];

/// Whether image position `p` lies in rectangle `r` (see [`Geometry::footprint`]).
#[inline(always)]
pub(super) fn within(r: [f64; 4], p: [f64; 2]) -> bool {
    p[0] >= r[0] && p[0] <= r[1] && p[1] >= r[2] && p[1] <= r[3]
}

/// Largest number of planes (or samples per ray).
pub const MAX_PLANES: usize = 1 << 16;

pub(super) fn check_planes(planes: usize) -> Result<()> {
    if (1..=MAX_PLANES).contains(&planes) {
        Ok(())
    } else {
        Err(invalid(format!(
            "the number of planes must be between 1 and {MAX_PLANES}, got {planes}"
        )))
    }
}

/// Depth intervals where the rays a + z·b of `L` lanes are inside the box [lo, hi], and the
/// lanes whose ray meets it (mask); lane-innermost, so the divisions compile to vector ones
/// (IEEE division is exactly rounded: the bits of one ray alone). `inv[ax]`: the
/// [`exact_recip`] of b's component on axis `ax` when every lane has the same one
/// (orthographic rays), multiplied instead of dividing.
#[inline(always)]
#[allow(clippy::type_complexity)]
fn slabs<const L: usize>(
    a: &[[f64; L]; 3],
    b: &[[f64; L]; 3],
    inv: [Option<f64>; 3],
    lo: [f64; 3],
    hi: [f64; 3],
) -> ([f64; L], [f64; L], [u32; L]) {
    let (mut z0, mut z1) = ([f64::NEG_INFINITY; L], [f64::INFINITY; L]);
    let mut out = [0u32; L];
    for ax in 0..3 {
        // a ray parallel to the slab is inside it or misses the box
        let mut flat = [0u32; L];
        for l in 0..L {
            let (a, b) = (a[ax][l], b[ax][l]);
            flat[l] = mask(b.abs() < 1e-300);
            out[l] |= flat[l] & mask(a < lo[ax] || a > hi[ax]);
        }
        // the divisions only where some ray crosses the slab (every lane of an orthographic
        // camera, or none)
        if flat.iter().all(|&f| f != 0) {
            continue;
        }
        let mut t = ([0.0; L], [0.0; L]);
        if let Some(r) = inv[ax] {
            for l in 0..L {
                t.0[l] = (lo[ax] - a[ax][l]) * r;
                t.1[l] = (hi[ax] - a[ax][l]) * r;
            }
        } else {
            for l in 0..L {
                let (a, b) = (a[ax][l], b[ax][l]);
                (t.0[l], t.1[l]) = ((lo[ax] - a) / b, (hi[ax] - a) / b);
            }
        }
        for l in 0..L {
            let (t0, t1) = (t.0[l], t.1[l]);
            let (n0, n1) = (z0[l].max(t0.min(t1)), z1[l].min(t0.max(t1)));
            z0[l] = if flat[l] != 0 { z0[l] } else { n0 };
            z1[l] = if flat[l] != 0 { z1[l] } else { n1 };
        }
    }
    let mut hit = [0u32; L];
    for l in 0..L {
        hit[l] = !out[l] & mask(z0[l] <= z1[l]);
    }
    (z0, z1, hit)
}

/// 1/d where multiplying by it gives the bits of dividing by d: d a power of two (x/d and
/// x·(1/d) are then the same real number, rounded once). Divisions are the slowest part of
/// setting up a ray; unit (or power-of-two) voxel spacings, views along an axis and
/// power-of-two image sizes turn most of them into multiplications.
#[inline]
pub(super) fn exact_recip(d: f64) -> Option<f64> {
    let (bits, exp) = (d.to_bits(), (d.to_bits() >> 52) & 0x7ff);
    // no mantissa bits, and neither zero, subnormal, infinite nor NaN
    (bits & ((1u64 << 52) - 1) == 0 && exp != 0 && exp != 0x7ff).then(|| 1.0 / d)
}

/// Ray geometry shared by both renderers: the camera, the depth range of the planes and the
/// ray in voxel-index coordinates.
pub(super) struct Geometry<'a> {
    pub(super) vol: VolumeView<'a>,
    pub(super) camera: Camera,
    pub(super) near: f64,
    /// Depth between planes.
    pub(super) delta: f64,
    pub(super) planes: usize,
    /// Index-space box of the blocks that can be visible: samples outside are transparent.
    pub(super) clip: Option<([f64; 3], [f64; 3])>,
    /// Whether [`render_classes`](Self::render_classes) leaves out the rays outside the
    /// [`footprint`](Self::footprint) (tests turn it off to compare).
    pub(super) cull: bool,
}

/// The rays of a packet's lanes in voxel-index space: index(z) = a + z·b; a ray enters the
/// box at z0 and leaves at z1, and can only meet visible blocks for z in [c0, c1]. Lanes
/// whose ray misses the box or the visible blocks (and those past the packet's pixels) have
/// `hit` clear.
#[derive(Clone, Copy, Debug)]
pub(super) struct IndexRays<const L: usize> {
    pub(super) hit: [u32; L],
    pub(super) a: [[f64; L]; 3],
    pub(super) b: [[f64; L]; 3],
    pub(super) c0: [f64; L],
    pub(super) c1: [f64; L],
    pub(super) z0: [f64; L],
    pub(super) z1: [f64; L],
    /// World length per unit of depth.
    pub(super) len: [f64; L],
}

impl<'a> Geometry<'a> {
    pub(super) fn new(vol: VolumeView<'a>, camera: Camera, planes: usize) -> Result<Self> {
        check_planes(planes)?;
        let (near, far) = camera.depth_range(vol.half_extent());
        Ok(Geometry {
            vol,
            camera,
            near,
            delta: (far - near) / planes as f64,
            planes,
            clip: Some(([0.0; 3], vol.dims().map(|n| (n - 1) as f64))),
            cull: true,
        })
    }

    /// The rays through the pixel positions `pos` (at most `L`), clipped to the box, set up
    /// lane-innermost so that the divisions and square roots compile to vector ones (IEEE
    /// operations are exactly rounded: the bits of each ray set up alone).
    #[inline(always)]
    pub(super) fn index_rays<const L: usize>(&self, pos: &[[f64; 2]]) -> IndexRays<L> {
        debug_assert!(pos.len() <= L);
        let (mut x, mut y) = ([0.0; L], [0.0; L]);
        let mut used = [0u32; L];
        for (l, p) in pos.iter().enumerate().take(L) {
            (x[l], y[l]) = (p[0], p[1]);
            used[l] = u32::MAX;
        }
        let (origin, dir) = self.camera.rays(&x, &y);
        let s = self.vol.spacing();
        let hi = self.vol.dims().map(|n| (n - 1) as f64);
        let (mut a, mut b) = ([[0.0; L]; 3], [[0.0; L]; 3]);
        let mut len = [0.0; L];
        for i in 0..3 {
            // the volume's `to_index`, lane by lane
            let half = 0.5 * hi[i];
            if let Some(r) = exact_recip(s[i]) {
                for l in 0..L {
                    a[i][l] = origin[i][l] * r + half;
                }
            } else {
                for l in 0..L {
                    a[i][l] = origin[i][l] / s[i] + half;
                }
            }
        }
        let mut inv = [None; 3];
        if self.camera.projection() == Projection::Orthographic {
            // one direction for every ray
            let d = self.camera.forward();
            b = [0, 1, 2].map(|i| [d[i] / s[i]; L]);
            inv = [0, 1, 2].map(|i| exact_recip(b[i][0]));
            len = [norm(d); L];
        } else {
            for i in 0..3 {
                for l in 0..L {
                    b[i][l] = dir[i][l] / s[i];
                }
            }
            for l in 0..L {
                len[l] = norm([dir[0][l], dir[1][l], dir[2][l]]);
            }
        }
        let (z0, z1, inside) = slabs(&a, &b, inv, [0.0; 3], hi);
        let (mut c0, mut c1, mut hit) = ([0.0; L], [0.0; L], [0u32; L]);
        if let Some((clo, chi)) = self.clip {
            let (d0, d1, seen) = slabs(&a, &b, inv, clo, chi);
            for l in 0..L {
                c0[l] = d0[l].max(z0[l]);
                c1[l] = d1[l].min(z1[l]);
                hit[l] = used[l] & inside[l] & seen[l];
            }
        }
        IndexRays {
            hit,
            a,
            b,
            c0,
            c1,
            z0,
            z1,
            len,
        }
    }

    /// The rays through the pixel positions `pos` (at most `L`) set up by
    /// [`index_rays`](Self::index_rays), with their depth offsets `offsets` in lanes, or
    /// `None` with `out` black where none meets the box.
    #[inline(always)]
    pub(super) fn packet<const L: usize>(
        &self,
        pos: &[[f64; 2]],
        offsets: &[f64],
        out: &mut [[f32; 4]],
    ) -> Option<(IndexRays<L>, [f64; L])> {
        debug_assert!(offsets.len() == pos.len() && out.len() == pos.len());
        let rays = self.index_rays::<L>(pos);
        if !super::lanes::any(&rays.hit) {
            out.fill([0.0; 4]);
            return None;
        }
        let mut offs = [0.0; L];
        offs[..offsets.len()].copy_from_slice(offsets);
        Some((rays, offs))
    }

    /// The pixel positions whose rays can meet the visible blocks: [x0, x1] × [y0, y1]. A ray
    /// through a position outside misses the box of the visible blocks (its corners
    /// projected, the rectangle widened by [`FOOTPRINT_MARGIN`] pixels, far more than the
    /// rounding of the slab test), so its pixel is black ([`packet`](Self::packet)'s answer)
    /// without setting the ray up. Empty (x0 > x1) when no block is visible; everything when
    /// a corner is not in front of the eye.
    pub(super) fn footprint(&self) -> [f64; 4] {
        let Some((lo, hi)) = self.clip else {
            return NOWHERE;
        };
        let (s, n) = (self.vol.spacing(), self.vol.dims());
        let mut r = NOWHERE;
        for corner in 0..8 {
            // the corner in world units (the inverse of the volume's `to_index`)
            let w = [0, 1, 2].map(|a| {
                let u = if corner >> a & 1 == 0 { lo[a] } else { hi[a] };
                (u - 0.5 * (n[a] - 1) as f64) * s[a]
            });
            match self.camera.project(w) {
                Some([x, y]) if x.is_finite() && y.is_finite() => {
                    r = [r[0].min(x), r[1].max(x), r[2].min(y), r[3].max(y)];
                }
                _ => return EVERYWHERE,
            }
        }
        let m = FOOTPRINT_MARGIN;
        [r[0] - m, r[1] + m, r[2] - m, r[3] + m]
    }

    /// Renders every pixel class (each with its own depth offset) straight into its pixels of
    /// the full image, bands of m image rows (one tile row; two where the planes lie far
    /// apart, and two rows without classes) in parallel: the same samples as rendering each
    /// class into its own low-resolution image and interleaving, without the class images. A
    /// packet is a compact block of the band's pixels (16 / m columns by the m rows: all
    /// classes of a few tiles, each lane with its class's offset; 8 × 2 pixels without
    /// classes), not 16 pixels of one class spread over 16 tiles of a row, so its rays stay
    /// close together. Where
    /// the planes lie more than [`ONE_CLASS_SPACING`] voxels apart, the classes' depths do not
    /// share rows of voxels, and a packet is instead one class in a block of 8 × 2 tiles, its
    /// lanes all at one depth (the m² classes of the block one after another): the lanes of
    /// a mixed packet would gather from m² rows at every sample. Either way every lane takes
    /// the samples of its ray alone: the images are the same.
    pub(super) fn render_classes(
        &self,
        classes: &ClassLayout,
        watch: &Watch,
        f: &PacketFn<'_>,
    ) -> Result<Vec<f32>> {
        let m = classes.tile();
        let [w, h] = classes.size();
        let grids = classes.layout().grids();
        let offsets = classes.offsets();
        // planes far apart: packets of one class (see above), th tile rows by tw tiles
        let one = m > 1 && self.delta / self.vol.min_spacing() > ONE_CLASS_SPACING;
        // tile rows per band: two for packets of one class, and two rows of an image without
        // classes, whose packets are then 8 × 2 blocks as those of a 2 × 2 tile (16 pixels of
        // one row took up to 10 % more CPU time on CThead at 512², P = 30 to 240)
        let th = if one || m == 1 { 2 } else { 1 };
        let tw = LANES / th;
        // columns of a mixed packet: a block of cw × m·th pixels
        let cw = (LANES / (m * th)).max(1);
        let foot = if self.cull {
            self.footprint()
        } else {
            EVERYWHERE
        };
        // positions whose rays surely miss the visible blocks: black, as `packet` renders them
        let miss = |p: [f64; 2]| !within(foot, p);
        // the image columns and rows that can hold such positions (a pixel's positions lie
        // within half a pixel of its centre): the others are left as they are, black, unvisited
        let span = |lo: f64, hi: f64, n: usize| -> (usize, usize) {
            let a = (lo - 1.0).floor().clamp(0.0, n as f64) as usize;
            let b = (hi + 1.0).ceil().clamp(0.0, n as f64) as usize;
            (a, b.max(a))
        };
        let (ca, cb) = span(foot[0], foot[1], w);
        let (ra, rb) = span(foot[2], foot[3], h);
        // the image is made zero band by band, in parallel and in cache, right before the
        // band is rendered (a zeroed allocation is one serial pass over all of it)
        let n_out = w * h * 4;
        let mut out: Vec<f32> = Vec::with_capacity(n_out);
        watch.add_work(h as u64);
        out.spare_capacity_mut()[..n_out]
            .par_chunks_mut(w * 4 * m * th)
            .enumerate()
            .try_for_each(|(b, band)| {
                band.fill(std::mem::MaybeUninit::new(0.0));
                // SAFETY: every element of `band` was just initialised, and MaybeUninit<f32>
                // has the layout of f32.
                let band =
                    unsafe { &mut *(band as *mut [std::mem::MaybeUninit<f32>] as *mut [f32]) };
                watch.check()?;
                let rows = band.len() / (w * 4);
                let first = b * m * th;
                if first + rows <= ra || first >= rb {
                    return watch.advance(rows as u64);
                }
                let mut pos = [[0.0f64; 2]; LANES];
                let mut offs = [0.0f64; LANES];
                let mut px = [0usize; LANES];
                let mut cols = [[0.0f32; 4]; LANES];
                let mut n = 0;
                // the packet's colours go straight into their pixels
                let mut flush = |n: &mut usize,
                                 pos: &[[f64; 2]; LANES],
                                 offs: &[f64; LANES],
                                 px: &[usize; LANES]| {
                    let k = std::mem::take(n);
                    if k == 0 {
                        return;
                    }
                    f(&pos[..k], &offs[..k], &mut cols[..k]);
                    for (c, &p) in cols[..k].iter().zip(&px[..k]) {
                        band[p * 4..p * 4 + 4].copy_from_slice(c);
                    }
                };
                if one {
                    // the tiles of the band, tw at a time, each class in its own packet
                    for x0 in (ca - ca % m..cb).step_by(tw * m) {
                        for k in 0..m * m {
                            let (i, j) = (k % m, k / m);
                            for tb in 0..th {
                                for a in 0..tw {
                                    let (x, r) = (x0 + a * m + i, tb * m + j);
                                    if x >= w || r >= rows {
                                        continue;
                                    }
                                    let q = grids[k].position(x / m, b * th + tb);
                                    if miss(q) {
                                        continue;
                                    }
                                    pos[n] = q;
                                    offs[n] = offsets[k];
                                    px[n] = r * w + x;
                                    n += 1;
                                }
                            }
                            flush(&mut n, &pos, &offs, &px);
                        }
                    }
                    return watch.advance(rows as u64);
                }
                for x0 in (ca..cb).step_by(cw) {
                    for j in 0..rows {
                        for x in x0..(x0 + cw).min(w) {
                            let k = (j % m) * m + x % m;
                            let q = grids[k].position(x / m, b * th + j / m);
                            if miss(q) {
                                continue;
                            }
                            pos[n] = q;
                            offs[n] = offsets[k];
                            px[n] = j * w + x;
                            n += 1;
                            if n == LANES {
                                flush(&mut n, &pos, &offs, &px);
                            }
                        }
                    }
                    flush(&mut n, &pos, &offs, &px);
                }
                watch.advance(rows as u64)
            })?;
        // SAFETY: every band of the first n_out elements was initialised above (the loop
        // returned without error, so it ran on all of them), within the capacity.
        unsafe { out.set_len(n_out) };
        Ok(out)
    }

    /// Renders row `b` of grid `g` in packets of neighbouring samples with `f`, handing each
    /// sample's column and colour to `put`.
    #[inline]
    fn packets(
        &self,
        g: &Grid,
        b: usize,
        offset: f64,
        f: &PacketFn<'_>,
        mut put: impl FnMut(usize, &[f32; 4]),
    ) {
        let mut pos = [[0.0f64; 2]; LANES];
        let mut cols = [[0.0f32; 4]; LANES];
        let offs = [offset; LANES];
        for a0 in (0..g.size[0]).step_by(LANES) {
            let n = LANES.min(g.size[0] - a0);
            for (l, p) in pos[..n].iter_mut().enumerate() {
                *p = g.position(a0 + l, b);
            }
            f(&pos[..n], &offs[..n], &mut cols[..n]);
            for (l, c) in cols[..n].iter().enumerate() {
                put(a0 + l, c);
            }
        }
    }

    /// Renders each sample of the grid with `f(ray, depth offset) -> rgba`, rows in parallel.
    pub(super) fn for_grid(&self, grid: &Grid, out: &mut [f32], f: &PacketFn<'_>) -> Result<()> {
        if out.len() != grid.len() * 4 {
            return Err(invalid(format!(
                "grid {} needs {} values, got {}",
                grid.index,
                grid.len() * 4,
                out.len()
            )));
        }
        let offset = grid.extra.first().copied().unwrap_or(0.0);
        if !(0.0..1.0).contains(&offset) {
            return Err(invalid(format!(
                "depth offset {offset} of grid {} is outside [0, 1)",
                grid.index
            )));
        }
        let w = grid.size[0];
        if w == 0 {
            return Ok(());
        }
        out.par_chunks_mut(w * 4).enumerate().for_each(|(b, row)| {
            self.packets(grid, b, offset, f, |a, c| {
                row[a * 4..a * 4 + 4].copy_from_slice(c)
            });
        });
        Ok(())
    }
}

/// Depth between the planes when `planes` planes cover a volume of `dims` voxels and `spacing`
/// seen orthographically along `view` (the renderers' Δ; a perspective camera has the same).
pub fn plane_spacing(
    dims: [usize; 3],
    spacing: [f64; 3],
    view: [f64; 3],
    planes: usize,
) -> Result<f64> {
    check_planes(planes)?;
    let half: [f64; 3] = [0, 1, 2].map(|a| 0.5 * dims[a].saturating_sub(1) as f64 * spacing[a]);
    let radius = half.iter().map(|h| h * h).sum::<f64>().sqrt();
    let cam = Camera::new(view, None, Projection::Orthographic, [1, 1], radius)?;
    let (near, far) = cam.depth_range(half);
    Ok((far - near) / planes as f64)
}
