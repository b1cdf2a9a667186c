//! Volume rendering with interleaved depth offsets (the paper's §3.3, after Cabral et al. 1994).
//!
//! A [`Volume`] is a 3-D scalar field of f32 values (normalised to [0, 1] by the caller) with a
//! voxel spacing. It is rendered by emission–absorption compositing along the rays of a
//! [`Camera`], either by texture-based slicing ([`Slicer`]: P view-aligned planes, back to
//! front, optionally in 8-bit framebuffer precision) or by an equidistant ray marcher
//! ([`RayMarcher`]). Both are [`GridRenderer`](crate::GridRenderer)s: interleaved slicing is a
//! [`Layout`](crate::Layout) whose m × m grids are the pixel classes of the tile, each with its own
//! depth offset (the grid's `depth` extra dimension) from a 1-D basis pattern
//! ([`depth_offsets`]); every class is one low-resolution slice stack with shifted planes.
//! A [`ClassLayout`] (made by [`RenderOptions::class_layout`]) holds the tile side, the
//! offsets and that layout. [`render`] writes each class's samples straight into its pixels
//! ([`Slicer::render_classes`]), which equals rendering the class images and interleaving them
//! with the box filter of the general [`Interleaver`](crate::Interleaver); either way the
//! interleaving does not depend on P.
//!
//! The modules, one concept each: [`offsets`](DepthOffsets) (the 1-D sampler of the depth
//! offsets), `classes` (the class layout), `camera`, `geometry` (rays in voxel-index space,
//! clipped to the box and the visible blocks), `fetch` (the per-sample reads on hoisted
//! invariants), `lanes` (packets of neighbouring rays, sampled together in SIMD lanes),
//! `slicer`, `raymarch`, `options`,
//! `render`, with `occupancy` (empty-space skipping), `tf` and `synth` (test volumes).
//! Empty space is skipped exactly: blocks whose value range the transfer function maps to
//! opacity 0 ([`BlockRanges`]) are crossed without sampling.
//!
//! World coordinates are physical (voxel index times spacing), centred on the volume: voxel
//! centre (i, j, k) lies at ((i − (nx − 1)/2)·sx, …). The volume occupies the box spanned by the
//! voxel centres.
use crate::error::{invalid, Error, Result};
use rayon::prelude::*;

mod camera;
mod classes;
mod fetch;
mod geometry;
mod lanes;
mod occupancy;
mod offsets;
mod options;
mod raymarch;
mod render;
mod slicer;
mod synth;
mod tf;

pub use camera::{Camera, Projection, Ray};
pub use classes::{ClassLayout, MAX_TILE};
pub use geometry::{plane_spacing, MAX_PLANES};
pub use occupancy::BlockRanges;
pub use offsets::{depth_offsets, DepthOffsets};
pub use options::{Compositing, RenderMethod, RenderOptions};
pub use raymarch::RayMarcher;
pub use render::{render, render_with, render_with_watched};
pub use slicer::Slicer;
pub use synth::{marschner_lobb, phantom};
pub use tf::{TransferFunction, LUT_SIZE};

/// Largest number of voxels a volume may have (2^31).
pub const MAX_VOXELS: usize = 1 << 31;

/// A 3-D scalar field with its voxel spacing, owning its f32 values (x fastest, then y, then z).
#[derive(Clone, Debug, PartialEq)]
pub struct Volume {
    dims: [usize; 3],
    spacing: [f64; 3],
    data: Vec<f32>,
}

/// A borrowed volume: what the renderers read (so a caller's array need not be copied).
#[derive(Clone, Copy, Debug)]
pub struct VolumeView<'a> {
    dims: [usize; 3],
    spacing: [f64; 3],
    data: &'a [f32],
}

fn check(dims: [usize; 3], spacing: [f64; 3], data: &[f32]) -> Result<()> {
    if dims.iter().any(|&n| n < 2) {
        return Err(invalid(format!(
            "a volume needs at least 2 voxels along every axis, got {} × {} × {}",
            dims[0], dims[1], dims[2]
        )));
    }
    let n = dims[0]
        .checked_mul(dims[1])
        .and_then(|v| v.checked_mul(dims[2]));
    match n {
        Some(n) if n <= MAX_VOXELS => {
            if data.len() != n {
                return Err(invalid(format!(
                    "a {} × {} × {} volume needs {n} values, got {}",
                    dims[0],
                    dims[1],
                    dims[2],
                    data.len()
                )));
            }
        }
        _ => {
            return Err(Error::TooLarge(format!(
                "{} × {} × {} voxels is more than the limit of {MAX_VOXELS}",
                dims[0], dims[1], dims[2]
            )))
        }
    }
    if let Some(s) = spacing.iter().find(|s| !(s.is_finite() && **s > 0.0)) {
        return Err(invalid(format!(
            "voxel spacings must be positive numbers, got {s}"
        )));
    }
    // a vectorizable scan in parallel chunks; the exact position only when something is wrong
    let bad = data
        .par_chunks(1 << 16)
        .any(|c| c.iter().fold(false, |acc, v| acc | !v.is_finite()));
    if let Some(i) = if bad {
        data.iter().position(|v| !v.is_finite())
    } else {
        None
    } {
        let (x, y, z) = (
            i % dims[0],
            (i / dims[0]) % dims[1],
            i / (dims[0] * dims[1]),
        );
        return Err(invalid(format!(
            "voxel ({x}, {y}, {z}) is {}; volumes must be finite (replace NaN before rendering)",
            data[i]
        )));
    }
    Ok(())
}

impl Volume {
    /// A volume of `dims` = (nx, ny, nz) voxels, x fastest; every value finite, every
    /// spacing positive, at least 2 voxels per axis.
    pub fn new(dims: [usize; 3], spacing: [f64; 3], data: Vec<f32>) -> Result<Self> {
        check(dims, spacing, &data)?;
        Ok(Volume {
            dims,
            spacing,
            data,
        })
    }
    /// The borrowed view the renderers take.
    pub fn view(&self) -> VolumeView<'_> {
        VolumeView {
            dims: self.dims,
            spacing: self.spacing,
            data: &self.data,
        }
    }
    /// Voxel counts (nx, ny, nz).
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }
    /// Voxel spacing (sx, sy, sz).
    pub fn spacing(&self) -> [f64; 3] {
        self.spacing
    }
    /// The values, x fastest.
    pub fn data(&self) -> &[f32] {
        &self.data
    }
    /// The values, x fastest, without a copy.
    pub fn into_data(self) -> Vec<f32> {
        self.data
    }
}

impl<'a> VolumeView<'a> {
    /// Borrows `data` as a volume (same checks as [`Volume::new`]).
    pub fn new(dims: [usize; 3], spacing: [f64; 3], data: &'a [f32]) -> Result<Self> {
        check(dims, spacing, data)?;
        Ok(VolumeView {
            dims,
            spacing,
            data,
        })
    }
    /// Voxel counts (nx, ny, nz).
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }
    /// Voxel spacing.
    pub fn spacing(&self) -> [f64; 3] {
        self.spacing
    }
    /// The values, x fastest.
    pub fn data(&self) -> &'a [f32] {
        self.data
    }
    /// Half the box's side along each axis, in world units.
    pub fn half_extent(&self) -> [f64; 3] {
        [0, 1, 2].map(|a| 0.5 * (self.dims[a] - 1) as f64 * self.spacing[a])
    }
    /// Radius of the box's bounding sphere.
    pub fn radius(&self) -> f64 {
        self.half_extent().iter().map(|h| h * h).sum::<f64>().sqrt()
    }
    /// Smallest voxel spacing: the reference sample distance of transfer-function opacities.
    pub fn min_spacing(&self) -> f64 {
        self.spacing.iter().copied().fold(f64::INFINITY, f64::min)
    }
    /// Continuous voxel index of a world point.
    #[inline]
    pub fn to_index(&self, p: [f64; 3]) -> [f64; 3] {
        [0, 1, 2].map(|a| p[a] / self.spacing[a] + 0.5 * (self.dims[a] - 1) as f64)
    }
    /// Value at voxel (i, j, k).
    #[inline]
    pub fn voxel(&self, i: usize, j: usize, k: usize) -> f32 {
        self.data[(k * self.dims[1] + j) * self.dims[0] + i]
    }
    /// Trilinear interpolation at continuous voxel index `u`; `None` outside the box of the
    /// voxel centres ([0, n − 1] on every axis).
    #[inline]
    pub fn sample_index(&self, u: [f32; 3]) -> Option<f32> {
        for a in 0..3 {
            if !(u[a] >= 0.0 && u[a] <= (self.dims[a] - 1) as f32) {
                return None;
            }
        }
        Some(self.trilinear(u))
    }
    /// Trilinear interpolation at a world point; `None` outside the box.
    pub fn sample_world(&self, p: [f64; 3]) -> Option<f32> {
        let u = self.to_index(p);
        self.sample_index(u.map(|v| v as f32))
    }
    /// Trilinear interpolation; `u` is clamped into the box.
    #[inline(always)]
    pub(crate) fn trilinear(&self, u: [f32; 3]) -> f32 {
        let (c, t) = self.cell(u);
        self.interpolate(c, t)
    }

    /// The trilinear cell of `u` (clamped into the box): its lowest voxel (each coordinate at
    /// most n − 2) and the fractions inside it.
    #[inline(always)]
    pub(crate) fn cell(&self, u: [f32; 3]) -> ([usize; 3], [f32; 3]) {
        let mut c = [0usize; 3];
        let mut t = [0f32; 3];
        for a in 0..3 {
            // plain comparisons (u is finite): no NaN handling in the hot loop
            let hi = (self.dims[a] - 1) as f32;
            let f = if u[a] > 0.0 { u[a] } else { 0.0 };
            let f = if f < hi { f } else { hi };
            // SAFETY: f is finite and in [0, n − 1], so its truncation fits a u32.
            let i = (unsafe { f.to_int_unchecked::<u32>() } as usize).min(self.dims[a] - 2);
            c[a] = i;
            t[a] = f - i as f32;
        }
        (c, t)
    }

    /// Trilinear interpolation in cell `c` (from [`cell`](Self::cell)) at fractions `t`.
    #[inline(always)]
    pub(crate) fn interpolate(&self, c: [usize; 3], t: [f32; 3]) -> f32 {
        let [nx, ny, _] = self.dims;
        // SAFETY (of the call): the view's length is nx·ny·nz (checked at construction) and
        // `cell` keeps c[a] ≤ n_a − 2 on every axis.
        unsafe { trilinear(self.data, nx, nx * ny, c, t) }
    }
}

/// Trilinear interpolation of an x-fastest grid of row length `nx` and slice size `nxy`, in
/// cell `c` at fractions `t`: the one formula the slicer, the ray marcher and the view share.
///
/// # Safety
/// Cell `c` and its far corner must lie in `data`: c[2]·nxy + c[1]·nx + c[0] + nxy + nx + 1 <
/// data.len() (true when c[a] ≤ n_a − 2 on every axis of an nx × ny × nz volume).
#[inline(always)]
pub(crate) unsafe fn trilinear(
    data: &[f32],
    nx: usize,
    nxy: usize,
    c: [usize; 3],
    t: [f32; 3],
) -> f32 {
    let b = c[2] * nxy + c[1] * nx + c[0];
    let b2 = b + nxy;
    debug_assert!(b2 + nx + 1 < data.len());
    // SAFETY: every index is at most b2 + nx + 1, in bounds by the caller's contract.
    let at = |i: usize| unsafe { *data.get_unchecked(i) };
    let (c000, c100, c010, c110) = (at(b), at(b + 1), at(b + nx), at(b + nx + 1));
    let (c001, c101, c011, c111) = (at(b2), at(b2 + 1), at(b2 + nx), at(b2 + nx + 1));
    let [tx, ty, tz] = t;
    let c00 = c000 + tx * (c100 - c000);
    let c10 = c010 + tx * (c110 - c010);
    let c01 = c001 + tx * (c101 - c001);
    let c11 = c011 + tx * (c111 - c011);
    let c0 = c00 + ty * (c10 - c00);
    let c1 = c01 + ty * (c11 - c01);
    c0 + tz * (c1 - c0)
}

#[cfg(test)]
mod tests;
