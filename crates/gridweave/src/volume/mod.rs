//! Volume rendering with interleaved depth offsets (the paper's §3.3, after Cabral et al. 1994).
//!
//! A [`Volume`] is a 3-D scalar field in its stored type (u8, u16, i16 or f32, [`Voxels`]) with a
//! voxel spacing and the window of stored values that the transfer function's [0, 1] spans. It is rendered by emission–absorption compositing along the rays of a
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
use tf::LutMap;
pub use tf::{TransferFunction, LUT_SIZE};

/// Largest number of voxels a volume may have (2^31).
pub const MAX_VOXELS: usize = 1 << 31;

/// A volume's voxels in their stored type (x fastest, then y, then z), owned.
#[derive(Clone, Debug, PartialEq)]
pub enum Voxels {
    /// Unsigned 8-bit values.
    U8(Vec<u8>),
    /// Unsigned 16-bit values (CT, most MR).
    U16(Vec<u16>),
    /// Signed 16-bit values (CT in Hounsfield units).
    I16(Vec<i16>),
    /// Finite f32 values.
    F32(Vec<f32>),
}

/// A volume's voxels in their stored type, borrowed.
#[derive(Clone, Copy, Debug)]
pub enum VoxelSlice<'a> {
    /// Unsigned 8-bit values.
    U8(&'a [u8]),
    /// Unsigned 16-bit values.
    U16(&'a [u16]),
    /// Signed 16-bit values.
    I16(&'a [i16]),
    /// Finite f32 values.
    F32(&'a [f32]),
}

impl Voxels {
    /// The borrowed values.
    pub fn as_slice(&self) -> VoxelSlice<'_> {
        match self {
            Voxels::U8(v) => VoxelSlice::U8(v),
            Voxels::U16(v) => VoxelSlice::U16(v),
            Voxels::I16(v) => VoxelSlice::I16(v),
            Voxels::F32(v) => VoxelSlice::F32(v),
        }
    }
}

impl VoxelSlice<'_> {
    /// Number of voxels.
    pub fn len(&self) -> usize {
        match self {
            VoxelSlice::U8(v) => v.len(),
            VoxelSlice::U16(v) => v.len(),
            VoxelSlice::I16(v) => v.len(),
            VoxelSlice::F32(v) => v.len(),
        }
    }
    /// Whether there are no voxels.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// The stored type's name (`uint8`, `uint16`, `int16`, `float32`, NumPy's spelling).
    pub fn type_name(&self) -> &'static str {
        match self {
            VoxelSlice::U8(_) => "uint8",
            VoxelSlice::U16(_) => "uint16",
            VoxelSlice::I16(_) => "int16",
            VoxelSlice::F32(_) => "float32",
        }
    }
    /// Bytes per voxel.
    pub fn item_size(&self) -> usize {
        match self {
            VoxelSlice::U8(_) => 1,
            VoxelSlice::U16(_) | VoxelSlice::I16(_) => 2,
            VoxelSlice::F32(_) => 4,
        }
    }
    /// Value `i` as f32 (exact for every stored type).
    #[inline]
    pub fn get(&self, i: usize) -> f32 {
        match self {
            VoxelSlice::U8(v) => v[i].to_f32(),
            VoxelSlice::U16(v) => v[i].to_f32(),
            VoxelSlice::I16(v) => v[i].to_f32(),
            VoxelSlice::F32(v) => v[i],
        }
    }
    /// The address of the first voxel, as bytes.
    pub(crate) fn as_byte_ptr(&self) -> *const u8 {
        match self {
            VoxelSlice::U8(v) => v.as_ptr(),
            VoxelSlice::U16(v) => v.as_ptr().cast(),
            VoxelSlice::I16(v) => v.as_ptr().cast(),
            VoxelSlice::F32(v) => v.as_ptr().cast(),
        }
    }
}

/// A 3-D scalar field with its voxel spacing, owning its voxels in their stored type, and the
/// window of stored values mapped to 0 and 1 (the normalised value a transfer function reads).
///
/// The window is folded into the transfer function's LUT index (the renderers interpolate the
/// stored values and map the result), so a volume is never converted to normalised floats.
/// Its values cannot change after construction (there is no mutable access): the finiteness
/// scan of float data runs once, here.
#[derive(Clone, Debug, PartialEq)]
pub struct Volume {
    dims: [usize; 3],
    spacing: [f64; 3],
    voxels: Voxels,
    window: [f64; 2],
}

/// A borrowed volume: what the renderers read (so a caller's array need not be copied).
#[derive(Clone, Copy, Debug)]
pub struct VolumeView<'a> {
    dims: [usize; 3],
    spacing: [f64; 3],
    voxels: VoxelSlice<'a>,
    window: [f64; 2],
}

fn check_spacing(spacing: [f64; 3]) -> Result<()> {
    if let Some(s) = spacing.iter().find(|s| !(s.is_finite() && **s > 0.0)) {
        return Err(invalid(format!(
            "voxel spacings must be positive numbers, got {s}"
        )));
    }
    Ok(())
}

/// The check of a volume's window (low, high), on its own so that callers can tell a bad
/// window (an argument) from bad voxels (data).
pub fn check_window([lo, hi]: [f64; 2]) -> Result<()> {
    // the LUT map's scale (LUT_SIZE − 1)/(hi − lo) must be a positive normal f32 (a window
    // narrower than about 2^-116 would give an infinite one, and 0·∞ = NaN positions), and
    // its low end a finite f32 (the map subtracts it from every sample)
    let scale = (LUT_SIZE - 1) as f64 / (hi - lo);
    if !(lo.is_finite()
        && hi.is_finite()
        && hi > lo
        && (scale as f32).is_finite()
        && (lo as f32).is_finite())
        || (scale as f32) < f32::MIN_POSITIVE
        || (lo * scale).abs() > 1e30
    {
        Err(invalid(format!(
            "a volume's window needs finite low < high (of reasonable size), got {lo}, {hi}"
        )))
    } else {
        Ok(())
    }
}

/// The checks of every volume; the finiteness scan only for float data.
fn check(
    dims: [usize; 3],
    spacing: [f64; 3],
    voxels: VoxelSlice<'_>,
    window: [f64; 2],
) -> Result<()> {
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
            if voxels.len() != n {
                return Err(invalid(format!(
                    "a {} × {} × {} volume needs {n} values, got {}",
                    dims[0],
                    dims[1],
                    dims[2],
                    voxels.len()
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
    check_spacing(spacing)?;
    check_window(window)?;
    let VoxelSlice::F32(data) = voxels else {
        return Ok(()); // integers are always finite
    };
    // one vectorizable scan in parallel chunks (finiteness and range); the exact position
    // only when something is wrong
    let none = (false, f32::INFINITY, f32::NEG_INFINITY);
    let (bad, mn, mx) = data
        .par_chunks(1 << 16)
        .map(|c| {
            c.iter().fold(none, |(b, lo, hi), &v| {
                (b | !v.is_finite(), lo.min(v), hi.max(v))
            })
        })
        .reduce(|| none, |x, y| (x.0 | y.0, x.1.min(y.1), x.2.max(y.2)));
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
    // interpolation takes differences of values: they must stay finite in f32
    if (mx as f64 - mn as f64) > f32::MAX as f64 {
        return Err(invalid(format!(
            "float voxels from {mn} to {mx} span more than float32 holds; normalise them first"
        )));
    }
    Ok(())
}

impl Volume {
    /// A volume of `dims` = (nx, ny, nz) normalised f32 values (window [0, 1]), x fastest;
    /// every value finite, every spacing positive, at least 2 voxels per axis.
    pub fn new(dims: [usize; 3], spacing: [f64; 3], data: Vec<f32>) -> Result<Self> {
        Self::from_voxels(dims, spacing, Voxels::F32(data), [0.0, 1.0])
    }
    /// A volume of stored values; `window` = (low, high): the stored values the transfer
    /// function's 0 and 1 stand for (values outside it take the transfer function's end
    /// colours). Same checks as [`Volume::new`]; only float data is scanned (for finiteness).
    pub fn from_voxels(
        dims: [usize; 3],
        spacing: [f64; 3],
        voxels: Voxels,
        window: [f64; 2],
    ) -> Result<Self> {
        check(dims, spacing, voxels.as_slice(), window)?;
        Ok(Volume {
            dims,
            spacing,
            voxels,
            window,
        })
    }
    /// The borrowed view the renderers take.
    pub fn view(&self) -> VolumeView<'_> {
        VolumeView {
            dims: self.dims,
            spacing: self.spacing,
            voxels: self.voxels.as_slice(),
            window: self.window,
        }
    }
    /// The view with another voxel spacing (checked; the values are not scanned again).
    pub fn view_with_spacing(&self, spacing: [f64; 3]) -> Result<VolumeView<'_>> {
        check_spacing(spacing)?;
        Ok(VolumeView {
            spacing,
            ..self.view()
        })
    }
    /// Voxel counts (nx, ny, nz).
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }
    /// Voxel spacing (sx, sy, sz).
    pub fn spacing(&self) -> [f64; 3] {
        self.spacing
    }
    /// The stored values, x fastest.
    pub fn voxels(&self) -> VoxelSlice<'_> {
        self.voxels.as_slice()
    }
    /// The stored values the transfer function's 0 and 1 stand for.
    pub fn window(&self) -> [f64; 2] {
        self.window
    }
    /// The stored values, x fastest, without a copy.
    pub fn into_voxels(self) -> Voxels {
        self.voxels
    }
}

impl<'a> VolumeView<'a> {
    /// Borrows normalised f32 values as a volume (same checks as [`Volume::new`]).
    pub fn new(dims: [usize; 3], spacing: [f64; 3], data: &'a [f32]) -> Result<Self> {
        Self::from_voxels(dims, spacing, VoxelSlice::F32(data), [0.0, 1.0])
    }
    /// Borrows stored values as a volume (same checks as [`Volume::from_voxels`]).
    pub fn from_voxels(
        dims: [usize; 3],
        spacing: [f64; 3],
        voxels: VoxelSlice<'a>,
        window: [f64; 2],
    ) -> Result<Self> {
        check(dims, spacing, voxels, window)?;
        Ok(VolumeView {
            dims,
            spacing,
            voxels,
            window,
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
    /// The stored values, x fastest.
    pub fn voxels(&self) -> VoxelSlice<'a> {
        self.voxels
    }
    /// The stored values the transfer function's 0 and 1 stand for.
    pub fn window(&self) -> [f64; 2] {
        self.window
    }
    /// The map from an (interpolated) stored value to its LUT position.
    pub(crate) fn lut_map(&self) -> LutMap {
        LutMap::of_window(self.window)
    }
    /// The values normalised by the window, (v − low)/(high − low), as f32 (not clamped:
    /// interpolating them and clamping the LUT index is what the CPU renderers do); borrowed
    /// when the volume is f32 with window [0, 1]. For backends that take normalised floats.
    pub fn normalised(&self) -> std::borrow::Cow<'a, [f32]> {
        use std::borrow::Cow;
        let [lo, hi] = self.window;
        if let (VoxelSlice::F32(d), true) = (self.voxels, self.window == [0.0, 1.0]) {
            return Cow::Borrowed(d);
        }
        let s = 1.0 / (hi - lo);
        let v = self.voxels;
        Cow::Owned(
            (0..v.len())
                .into_par_iter()
                .map(|i| ((v.get(i) as f64 - lo) * s) as f32)
                .collect(),
        )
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
    /// Stored value at voxel (i, j, k), as f32.
    #[inline]
    pub fn voxel(&self, i: usize, j: usize, k: usize) -> f32 {
        self.voxels.get((k * self.dims[1] + j) * self.dims[0] + i)
    }
    /// Trilinear interpolation of the stored values at continuous voxel index `u`; `None`
    /// outside the box of the voxel centres ([0, n − 1] on every axis).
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

    /// Trilinear interpolation of the stored values in cell `c` (from [`cell`](Self::cell))
    /// at fractions `t`.
    #[inline(always)]
    pub(crate) fn interpolate(&self, c: [usize; 3], t: [f32; 3]) -> f32 {
        let [nx, ny, _] = self.dims;
        // SAFETY (of the calls): the view's length is nx·ny·nz (checked at construction) and
        // `cell` keeps c[a] ≤ n_a − 2 on every axis.
        unsafe {
            match self.voxels {
                VoxelSlice::U8(d) => trilinear(d, nx, nx * ny, c, t),
                VoxelSlice::U16(d) => trilinear(d, nx, nx * ny, c, t),
                VoxelSlice::I16(d) => trilinear(d, nx, nx * ny, c, t),
                VoxelSlice::F32(d) => trilinear(d, nx, nx * ny, c, t),
            }
        }
    }
}

/// A stored voxel type: its value as f32 is exact.
pub(crate) trait Voxel: Copy {
    fn to_f32(self) -> f32;
}
macro_rules! voxel_as_f32 {
    ($($t:ty),*) => {$(
        impl Voxel for $t {
            #[inline(always)]
            fn to_f32(self) -> f32 {
                self as f32
            }
        }
    )*};
}
voxel_as_f32!(u8, u16, i16, f32);

/// Trilinear interpolation of an x-fastest grid of row length `nx` and slice size `nxy`, in
/// cell `c` at fractions `t`: the one formula the slicer, the ray marcher and the view share.
///
/// # Safety
/// Cell `c` and its far corner must lie in `data`: c[2]·nxy + c[1]·nx + c[0] + nxy + nx + 1 <
/// data.len() (true when c[a] ≤ n_a − 2 on every axis of an nx × ny × nz volume).
#[inline(always)]
pub(crate) unsafe fn trilinear<T: Voxel>(
    data: &[T],
    nx: usize,
    nxy: usize,
    c: [usize; 3],
    t: [f32; 3],
) -> f32 {
    let b = c[2] * nxy + c[1] * nx + c[0];
    let b2 = b + nxy;
    debug_assert!(b2 + nx + 1 < data.len());
    // SAFETY: every index is at most b2 + nx + 1, in bounds by the caller's contract.
    let at = |i: usize| unsafe { data.get_unchecked(i).to_f32() };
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
mod stored_tests;
#[cfg(test)]
mod tests;
