//! The equidistant ray marcher: samples one plane spacing apart, front to back, with early
//! termination.
use super::camera::Camera;
use super::classes::ClassLayout;
use super::fetch::Fetch;
use super::geometry::{Geometry, IndexRays};
use super::lanes::{any, mask, prefetch_offset, under, write_out, Lanes, PacketFn, Step, LANES};
use super::occupancy::{BlockRanges, Occupancy};
use super::options::Compositing;
use super::tf::TransferFunction;
use super::VolumeView;
use crate::error::{invalid, Result};
use crate::layout::{Grid, GridRenderer};
use crate::watch::Watch;
use crate::wide::SimdPath;

/// An equidistant ray marcher: samples Δ apart along each ray (Δ = the slicer's plane
/// spacing for the same P), starting at the ray's entry into the box shifted by the grid's
/// depth offset δ·Δ, composited front to back with early termination.
pub struct RayMarcher<'a> {
    pub(super) geo: Geometry<'a>,
    lut: Vec<[f32; 4]>,
    step: f64,
    stop: f32,
    compositing: Compositing,
    occ: Occupancy,
    path: SimdPath,
}

impl<'a> RayMarcher<'a> {
    /// A ray marcher with `planes` samples over the box's depth along the view axis; rays stop
    /// once their opacity reaches `early_termination` (1 disables it).
    pub fn new(
        vol: VolumeView<'a>,
        tf: &TransferFunction,
        camera: Camera,
        planes: usize,
        early_termination: f32,
        compositing: Compositing,
    ) -> Result<Self> {
        let ranges = BlockRanges::new(&vol);
        Self::with_ranges(
            vol,
            &ranges,
            tf,
            camera,
            planes,
            early_termination,
            compositing,
        )
    }

    /// As [`RayMarcher::new`] with the volume's block ranges computed earlier.
    #[allow(clippy::too_many_arguments)]
    pub fn with_ranges(
        vol: VolumeView<'a>,
        ranges: &BlockRanges,
        tf: &TransferFunction,
        camera: Camera,
        planes: usize,
        early_termination: f32,
        compositing: Compositing,
    ) -> Result<Self> {
        ranges.check(&vol)?;
        if !(early_termination > 0.0 && early_termination <= 1.0) {
            return Err(invalid(format!(
                "early termination must lie in (0, 1], got {early_termination}"
            )));
        }
        let geo = Geometry::new(vol, camera, planes)?;
        let step = geo.delta;
        let lut = tf.lut(step / vol.min_spacing());
        let occ = ranges.occupancy(vol.lut_map(), |i| lut[i][3]);
        let mut geo = geo;
        geo.clip = occ.visible_box(vol.dims());
        Ok(RayMarcher {
            geo,
            lut,
            step,
            stop: early_termination,
            compositing,
            occ,
            path: SimdPath::current(),
        })
    }
    /// Distance between samples along a ray, world units.
    pub fn step(&self) -> f64 {
        self.step
    }

    /// A packet of neighbouring rays (the lanes set in `rays.hit`; `out` holds the first
    /// lanes), front to back, into `out`; `q8`: 8-bit compositing. Each lane takes the
    /// samples, skips and f32 operations of one ray marched alone, in the same order; a lane
    /// stops at its last sample or when its opacity reaches the early-termination threshold,
    /// the packet when every lane has stopped.
    #[inline(always)]
    pub(super) fn march<const L: usize>(
        &self,
        f: &Fetch<'_>,
        rays: &IndexRays<L>,
        offsets: &[f64; L],
        q8: bool,
        out: &mut [[f32; 4]],
    ) {
        debug_assert!(out.len() <= L);
        let r = rays;
        let (mut k0, mut k1) = ([0.0; L], [0.0; L]);
        let (mut z0, mut dz, mut step) = ([0.0; L], [0.0; L], [0f32; L]);
        let mut go = [0u32; L];
        for l in 0..L {
            dz[l] = self.step / r.len[l];
            // samples z0 + (k + δ)·dz from the box entry, kept where they can meet visible blocks
            k0[l] = ((r.c0[l] - r.z0[l]) / dz[l] - offsets[l]).ceil().max(0.0);
            k1[l] = ((r.c1[l].min(r.z1[l]) - r.z0[l]) / dz[l] - offsets[l]).floor();
            go[l] = r.hit[l] & mask(k1[l] >= k0[l]);
            z0[l] = r.z0[l] + offsets[l] * dz[l];
            step[l] = dz[l] as f32;
        }
        let mut p = Lanes::<L>::default();
        p.start(&go, r, &k0, &k1, &z0, &dz, &step);
        let mut acc = [[0.0f32; L]; 4];
        while p.any() {
            let Step { u, c, t, vis, live } = p.step(f);
            // a packet whose lanes all cross empty blocks only skips
            if any(&live) {
                let v = f.interpolate(&c, &t);
                let s = f.lut(&v);
                let mut t = [0f32; L];
                for l in 0..L {
                    t[l] = 1.0 - acc[3][l];
                }
                let [a0, a1, a2, a3] = &mut acc;
                under(&live, &t, &s[0], q8, a0);
                under(&live, &t, &s[1], q8, a1);
                under(&live, &t, &s[2], q8, a2);
                under(&live, &t, &s[3], q8, a3);
            }
            p.advance(&u, &c, &vis, 1.0);
            for l in 0..L {
                p.active[l] &= mask(acc[3][l] < self.stop);
            }
        }
        write_out(&acc, out);
    }

    /// The per-sample reads of this marcher.
    pub(super) fn fetch(&self) -> Fetch<'_> {
        Fetch::new(&self.geo.vol, &self.occ, &self.lut).with_prefetch(prefetch_offset(&self.geo))
    }

    /// Runs `render` with the packet function of this marcher's compositing and SIMD path.
    fn dispatch<T>(&self, render: impl FnOnce(&PacketFn<'_>) -> T) -> T {
        let f = self.fetch();
        let q8 = self.compositing == Compositing::Bits8;
        let path = self.path;
        render(&|pos, o, out| {
            crate::wide_dispatch!(
                path,
                (
                    m: &RayMarcher<'_> = self,
                    f: &Fetch<'_> = &f,
                    pos: &[[f64; 2]] = pos,
                    o: &[f64] = o,
                    q8: bool = q8,
                    out: &mut [[f32; 4]] = out,
                ) -> () {
                    if let Some((rays, o)) = m.geo.packet::<LANES>(pos, o, out) {
                        m.march::<LANES>(f, &rays, &o, q8, out)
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

impl RayMarcher<'_> {
    /// Renders the pixel classes into the H × W × 4 image (see [`Slicer::render_classes`](super::Slicer::render_classes)).
    pub fn render_classes(&self, classes: &ClassLayout) -> Result<Vec<f32>> {
        self.render_classes_watched(classes, Watch::none())
    }

    /// As [`Self::render_classes`], counting image rows on `watch` and stopping once it is
    /// cancelled.
    pub fn render_classes_watched(&self, classes: &ClassLayout, watch: &Watch) -> Result<Vec<f32>> {
        self.dispatch(|f| self.geo.render_classes(classes, watch, f))
    }
}

impl GridRenderer for RayMarcher<'_> {
    fn render_grid(&self, grid: &Grid, out: &mut [f32]) -> Result<()> {
        self.dispatch(|f| self.geo.for_grid(grid, out, f))
    }
}
