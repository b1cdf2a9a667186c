//! Texture-based slicing: view-aligned planes composited back to front.
use super::camera::{Camera, Projection};
use super::classes::ClassLayout;
use super::fetch::Fetch;
use super::geometry::{Geometry, IndexRays};
use super::lanes::{
    any, mask, over, prefetch_offset, scale, write_out, Lanes, PacketFn, Step, LANES,
};
use super::occupancy::{BlockRanges, Occupancy};
use super::options::Compositing;
use super::tf::TransferFunction;
use super::VolumeView;
use crate::error::Result;
use crate::layout::{Grid, GridRenderer};
use crate::watch::Watch;
use crate::wide::SimdPath;

/// Texture-based slicing (Cabral et al. 1994): P planes perpendicular to the view axis,
/// spaced evenly over the box's depth, each a regular pixel grid sampled with trilinear
/// interpolation, composited back to front. A grid's depth offset δ (its first extra
/// dimension, in [0, 1)) shifts its planes to depths near + (k + δ)·Δ.
pub struct Slicer<'a> {
    pub(super) geo: Geometry<'a>,
    /// Premultiplied LUT for the orthographic sample distance.
    lut: Vec<[f32; 4]>,
    /// (r, g, b, σ) LUT for perspective rays.
    ext: Vec<[f32; 4]>,
    reference: f64,
    compositing: Compositing,
    occ: Occupancy,
    path: SimdPath,
}

impl<'a> Slicer<'a> {
    /// A slicer of `planes` planes seen by `camera`.
    pub fn new(
        vol: VolumeView<'a>,
        tf: &TransferFunction,
        camera: Camera,
        planes: usize,
        compositing: Compositing,
    ) -> Result<Self> {
        Self::with_ranges(
            vol,
            &BlockRanges::new(&vol),
            tf,
            camera,
            planes,
            compositing,
        )
    }

    /// As [`Slicer::new`] with the volume's block ranges computed earlier.
    pub fn with_ranges(
        vol: VolumeView<'a>,
        ranges: &BlockRanges,
        tf: &TransferFunction,
        camera: Camera,
        planes: usize,
        compositing: Compositing,
    ) -> Result<Self> {
        ranges.check(&vol)?;
        let geo = Geometry::new(vol, camera, planes)?;
        let reference = vol.min_spacing();
        let (lut, ext) = match geo.camera.projection() {
            Projection::Orthographic => (tf.lut(geo.delta / reference), Vec::new()),
            Projection::Perspective { .. } => (Vec::new(), tf.extinction_lut()),
        };
        let occ = if lut.is_empty() {
            ranges.occupancy(vol.lut_map(), |i| ext[i][3])
        } else {
            ranges.occupancy(vol.lut_map(), |i| lut[i][3])
        };
        let mut geo = geo;
        geo.clip = occ.visible_box(vol.dims());
        Ok(Slicer {
            geo,
            lut,
            ext,
            reference,
            compositing,
            occ,
            path: SimdPath::current(),
        })
    }
    /// Depth between planes, world units.
    pub fn plane_spacing(&self) -> f64 {
        self.geo.delta
    }

    /// The per-sample reads of this slicer.
    pub(super) fn fetch(&self) -> Fetch<'_> {
        let lut = if self.lut.is_empty() {
            &self.ext
        } else {
            &self.lut
        };
        Fetch::new(&self.geo.vol, &self.occ, lut).with_prefetch(prefetch_offset(&self.geo))
    }

    /// A packet of neighbouring rays (the lanes set in `rays.hit`; `out` holds the first
    /// lanes), back to front, into `out`; `q8`: 8-bit compositing, `persp`: perspective
    /// (per-ray opacity from the extinction LUT). Each lane takes the planes, skips and f32 operations of one
    /// ray composited alone, in the same order.
    #[inline(always)]
    pub(super) fn composite<const L: usize>(
        &self,
        f: &Fetch<'_>,
        rays: &IndexRays<L>,
        offsets: &[f64; L],
        q8: bool,
        persp: bool,
        out: &mut [[f32; 4]],
    ) {
        let g = &self.geo;
        let d = g.delta;
        debug_assert!(out.len() <= L);
        let r = rays;
        let (mut k_lo, mut k_hi, mut z0) = ([0.0; L], [0.0; L], [0.0; L]);
        let mut go = [0u32; L];
        let mut ratio = [0f32; L];
        for l in 0..L {
            // planes k with near + (k + δ)Δ in [z0, z1]
            k_lo[l] = ((r.c0[l] - g.near) / d - offsets[l]).ceil().max(0.0);
            k_hi[l] = ((r.c1[l] - g.near) / d - offsets[l])
                .floor()
                .min(g.planes as f64 - 1.0);
            go[l] = r.hit[l] & mask(k_hi[l] >= k_lo[l]);
            z0[l] = g.near + offsets[l] * d;
            ratio[l] = (d * r.len[l] / self.reference) as f32;
        }
        // one step back to front, in voxel-index units
        let mut p = Lanes::<L>::default();
        p.start(&go, r, &k_hi, &k_lo, &z0, &[d; L], &[-(d as f32); L]);
        let mut acc = [[0.0f32; L]; 4];
        while p.any() {
            let Step { u, c, t, vis, live } = p.step(f);
            // a packet whose lanes all cross empty blocks only skips
            if any(&live) {
                let v = f.interpolate(&c, &t);
                let mut s = f.lut(&v);
                if persp {
                    let mut al = [0f32; L];
                    for l in 0..L {
                        al[l] = 1.0 - (-s[3][l] * ratio[l]).exp();
                    }
                    let [r, g, b, a] = &mut s;
                    scale(r, &al);
                    scale(g, &al);
                    scale(b, &al);
                    *a = al;
                }
                let mut t = [0f32; L];
                for l in 0..L {
                    t[l] = 1.0 - s[3][l];
                }
                let [a0, a1, a2, a3] = &mut acc;
                over(&live, &t, &s[0], q8, a0);
                over(&live, &t, &s[1], q8, a1);
                over(&live, &t, &s[2], q8, a2);
                over(&live, &t, &s[3], q8, a3);
            }
            p.advance(&u, &c, &vis, -1.0);
        }
        write_out(&acc, out);
    }

    /// Runs `render` with the packet function of this slicer's modes and SIMD path.
    fn dispatch<T>(&self, render: impl FnOnce(&PacketFn<'_>) -> T) -> T {
        let f = self.fetch();
        let q8 = self.compositing == Compositing::Bits8;
        let persp = self.lut.is_empty();
        let path = self.path;
        render(&|pos, o, out| {
            crate::wide_dispatch!(
                path,
                (
                    s: &Slicer<'_> = self,
                    f: &Fetch<'_> = &f,
                    pos: &[[f64; 2]] = pos,
                    o: &[f64] = o,
                    q8: bool = q8,
                    persp: bool = persp,
                    out: &mut [[f32; 4]] = out,
                ) -> () {
                    if let Some((rays, o)) = s.geo.packet::<LANES>(pos, o, out) {
                        s.composite::<LANES>(f, &rays, &o, q8, persp, out)
                    }
                }
            )
        })
    }

    /// The same renderer on another SIMD path (which must be available on this CPU; tests
    /// compare the paths).
    #[cfg(test)]
    pub(crate) fn with_path(mut self, path: SimdPath) -> Self {
        self.path = path;
        self
    }
}

impl Slicer<'_> {
    /// Renders the pixel classes into the H × W × 4 image: every class with its own plane
    /// offset, written straight into its pixels (equal to rendering each class as a grid and
    /// interleaving with the box filter, without the class images).
    pub fn render_classes(&self, classes: &ClassLayout) -> Result<Vec<f32>> {
        self.render_classes_watched(classes, Watch::none())
    }

    /// As [`Self::render_classes`], counting image rows on `watch` and stopping once it is
    /// cancelled.
    pub fn render_classes_watched(&self, classes: &ClassLayout, watch: &Watch) -> Result<Vec<f32>> {
        self.dispatch(|f| self.geo.render_classes(classes, watch, f))
    }
}

impl GridRenderer for Slicer<'_> {
    fn render_grid(&self, grid: &Grid, out: &mut [f32]) -> Result<()> {
        self.dispatch(|f| self.geo.for_grid(grid, out, f))
    }
}
