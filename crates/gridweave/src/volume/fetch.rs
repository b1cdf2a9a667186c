//! The per-sample reads of the ray loops (cell, occupancy, trilinear value, LUT entry) on
//! invariants hoisted out of their structs once per render.
//!
//! The voxels are read in their stored type. An integer voxel's x-neighbour lies in the next
//! bytes, so one 32-bit read brings the pair (v[x], v[x + 1]) that a trilinear cell needs on
//! each of its four rows: four gathers per sample instead of eight. The interpolated stored
//! value is mapped to its LUT index by the volume's window ([`LutMap`]).
use super::occupancy::{BlockRanges, Occupancy};
use super::tf::{LutMap, LUT_SIZE};
use super::{VolumeView, VoxelSlice};

/// The loop invariants of the per-sample work, copied out of their structs once per render so
/// the inner loops read plain locals: volume strides and clamps, the block grid of the
/// occupancy and the LUT as a fixed-size array (its index needs no bounds check). The
/// arithmetic is exactly that of [`VolumeView::cell`], [`VolumeView::interpolate`] and
/// [`Occupancy::visible_cell`], so the images are bit for bit the same.
#[derive(Clone, Copy)]
pub(super) struct Fetch<'a> {
    voxels: VoxelSlice<'a>,
    /// Stored value to LUT position.
    map: LutMap,
    nx: usize,
    nxy: usize,
    /// n − 1 per axis (the clamp of a coordinate).
    hi: [f32; 3],
    /// n − 2 per axis (the largest cell).
    last: [usize; 3],
    visible: &'a [u32],
    bx: usize,
    by: usize,
    lut: &'a [[f32; 4]; LUT_SIZE],
    /// Element offset of the voxels prefetched from a lane's cell (0: none).
    ahead: isize,
}

impl<'a> Fetch<'a> {
    pub(super) fn new(vol: &VolumeView<'a>, occ: &'a Occupancy, lut: &'a [[f32; 4]]) -> Self {
        let [nx, ny, nz] = vol.dims();
        let (blocks, visible) = occ.parts();
        // the invariants the unchecked reads below rely on (made once per render): the
        // occupancy is of this volume's block grid, and the view holds nx·ny·nz values
        assert!(
            blocks == BlockRanges::block_dims(vol.dims())
                && visible.len() == blocks[0] * blocks[1] * blocks[2]
                && vol.voxels.len() == nx * ny * nz,
            "occupancy of another volume"
        );
        let lut: &[[f32; 4]; LUT_SIZE] = lut.try_into().expect("a LUT has LUT_SIZE entries");
        Fetch {
            voxels: vol.voxels,
            map: vol.lut_map(),
            nx,
            nxy: nx * ny,
            hi: vol.dims().map(|n| (n - 1) as f32),
            last: vol.dims().map(|n| n - 2),
            visible,
            bx: blocks[0],
            by: blocks[1],
            lut,
            ahead: 0,
        }
    }

    /// [`VolumeView::cell`] in every lane along axis `a`: the cell coordinates of `u`
    /// (clamped into the box) and the fractions inside the cells.
    #[inline(always)]
    pub(super) fn cell_axis<const L: usize>(&self, a: usize, u: &[f32; L]) -> ([u32; L], [f32; L]) {
        let (hi, last) = (self.hi[a], self.last[a] as i32);
        let mut c = [0u32; L];
        let mut t = [0f32; L];
        for l in 0..L {
            let f = if u[l] > 0.0 { u[l] } else { 0.0 };
            let f = if f < hi { f } else { hi };
            // SAFETY: f is finite and in [0, n − 1] with n ≤ 2^31, so its truncation fits
            // an i32.
            let i = unsafe { f.to_int_unchecked::<i32>() }.min(last);
            c[l] = i as u32;
            t[l] = f - i as f32;
        }
        (c, t)
    }

    /// [`VolumeView::cell`] in every lane: the cells of `u` (clamped into the box) and the
    /// fractions inside them.
    #[inline(always)]
    #[allow(clippy::type_complexity)]
    pub(super) fn cells<const L: usize>(
        &self,
        u: &[[f32; L]; 3],
    ) -> ([[u32; L]; 3], [[f32; L]; 3]) {
        // one lane loop per axis (an axis loop around them would be vectorised the wrong way)
        let (c0, t0) = self.cell_axis(0, &u[0]);
        let (c1, t1) = self.cell_axis(1, &u[1]);
        let (c2, t2) = self.cell_axis(2, &u[2]);
        ([c0, c1, c2], [t0, t1, t2])
    }

    /// [`Occupancy::visible_cell`] of cells from [`Fetch::cells`], as lane masks.
    #[inline(always)]
    pub(super) fn visible<const L: usize>(&self, c: &[[u32; L]; 3]) -> [u32; L] {
        let (bx, by) = (self.bx as u32, self.by as u32);
        let mut v = [0u32; L];
        for l in 0..L {
            let i = ((c[2][l] >> 3) * by + (c[1][l] >> 3)) * bx + (c[0][l] >> 3);
            debug_assert!((i as usize) < self.visible.len());
            // SAFETY: c[a] ≤ n_a − 2 (see `cells`), so c[a] >> 3 < ⌈(n_a − 1)/8⌉, the block
            // count of the axis; the occupancy has that block grid (asserted in `new`), so
            // i < len (below 2^31: the u32 arithmetic is exact and the index fits an i32).
            v[l] = unsafe { *self.visible.get_unchecked(i as i32 as usize) };
        }
        v
    }

    /// This fetch prefetching, at every sample, the voxels `offset` elements away from the
    /// cells of a packet's first and last lanes (see [`super::lanes::prefetch_offset`]).
    pub(super) fn with_prefetch(mut self, offset: isize) -> Self {
        self.ahead = offset;
        self
    }

    /// Asks the cache for the four voxel rows of the cells of the first and last lanes of `c`
    /// moved by the prefetch offset: the voxels that the packet a few packets later along the
    /// band reads at the same sample. The offsets' voxel footprint is new to the cache there
    /// (each pixel class reads its own voxel rows), and gathers do not train the hardware
    /// prefetchers. Two lanes: in a packet of one class (a block of two tile rows) they lie on
    /// its two rows, far enough apart to hold every voxel row the packet meets. Only a hint:
    /// results do not change, and an address outside the volume is never read.
    #[inline(always)]
    pub(super) fn prefetch<const L: usize>(&self, c: &[[u32; L]; 3]) {
        #[cfg(target_arch = "x86_64")]
        if self.ahead != 0 {
            let (nx, nxy) = (self.nx as isize, self.nxy as isize);
            // the element offsets of the two lanes' cells, wrapping: far outside the volume,
            // a hint to a wrong address changes nothing
            let at = |l: usize| {
                (c[2][l] as isize)
                    .wrapping_mul(nxy)
                    .wrapping_add((c[1][l] as isize).wrapping_mul(nx))
                    .wrapping_add(c[0][l] as isize)
                    .wrapping_add(self.ahead)
            };
            let (b0, b1) = (at(0), at(L - 1));
            let base = self.voxels.as_byte_ptr().cast::<i8>();
            let size = self.voxels.item_size() as isize;
            for d in [0, nx, nxy, nxy + nx] {
                for b in [b0, b1] {
                    // a pointer that may lie outside the volume, never read through
                    let p = base.wrapping_offset(b.wrapping_add(d).wrapping_mul(size));
                    // SAFETY: a prefetch is a hint that never faults and never reads into
                    // the program, whatever the address; SSE is part of every x86-64 CPU.
                    unsafe {
                        core::arch::x86_64::_mm_prefetch::<{ core::arch::x86_64::_MM_HINT_T0 }>(p)
                    };
                }
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        let _ = c;
    }

    /// [`VolumeView::interpolate`] in every lane, in cells from [`Fetch::cells`]: the same
    /// f32 operations in the same order as [`super::trilinear`], on the stored values.
    #[inline(always)]
    pub(super) fn interpolate<const L: usize>(
        &self,
        c: &[[u32; L]; 3],
        t: &[[f32; L]; 3],
    ) -> [f32; L] {
        let (nx, nxy) = (self.nx as u32, self.nxy as u32);
        let mut b = [0u32; L];
        for l in 0..L {
            // at most nxy·nz − 1 < 2^31 (see below): exact in u32
            b[l] = c[2][l] * nxy + c[1][l] * nx + c[0][l];
        }
        // the x-pairs (v[x], v[x + 1]) of the cell's four rows; `cells` keeps c[a] ≤ n_a − 2
        // on every axis and the view holds nx·ny·nz values (asserted in `new`), so every
        // corner index, at most b + nxy + nx + 1, is in bounds
        let (r0, r1, r2, r3) = (0, nx, nxy, nxy + nx);
        let p = match self.voxels {
            VoxelSlice::F32(d) => [
                (gather(d, &b, r0), gather(d, &b, r0 + 1)),
                (gather(d, &b, r1), gather(d, &b, r1 + 1)),
                (gather(d, &b, r2), gather(d, &b, r2 + 1)),
                (gather(d, &b, r3), gather(d, &b, r3 + 1)),
            ],
            VoxelSlice::U16(_) | VoxelSlice::I16(_) => {
                // one gather site for both 16-bit types (the widening differs)
                let (d, signed) = match self.voxels {
                    VoxelSlice::I16(d) => {
                        // SAFETY: i16 and u16 have the same size and alignment and every bit
                        // pattern is valid for both: the same memory read as u16
                        let u = unsafe {
                            std::slice::from_raw_parts(d.as_ptr().cast::<u16>(), d.len())
                        };
                        (u, true)
                    }
                    VoxelSlice::U16(d) => (d, false),
                    _ => unreachable!("a 16-bit type"),
                };
                let w = [
                    words_16(d, &b, r0),
                    words_16(d, &b, r1),
                    words_16(d, &b, r2),
                    words_16(d, &b, r3),
                ];
                // (written out: through array::map the lane loops were not vectorised)
                if signed {
                    [
                        widen_i16(&w[0]),
                        widen_i16(&w[1]),
                        widen_i16(&w[2]),
                        widen_i16(&w[3]),
                    ]
                } else {
                    [
                        widen_u16(&w[0]),
                        widen_u16(&w[1]),
                        widen_u16(&w[2]),
                        widen_u16(&w[3]),
                    ]
                }
            }
            VoxelSlice::U8(d) => [
                pairs_8(d, &b, r0),
                pairs_8(d, &b, r1),
                pairs_8(d, &b, r2),
                pairs_8(d, &b, r3),
            ],
        };
        let lerp = |p: &[f32; L], q: &[f32; L], t: &[f32; L]| -> [f32; L] {
            let mut v = [0f32; L];
            for l in 0..L {
                v[l] = p[l] + t[l] * (q[l] - p[l]);
            }
            v
        };
        let [tx, ty, tz] = t;
        let c00 = lerp(&p[0].0, &p[0].1, tx);
        let c10 = lerp(&p[1].0, &p[1].1, tx);
        let c01 = lerp(&p[2].0, &p[2].1, tx);
        let c11 = lerp(&p[3].0, &p[3].1, tx);
        let c0 = lerp(&c00, &c10, ty);
        let c1 = lerp(&c01, &c11, ty);
        lerp(&c0, &c1, tz)
    }

    /// The LUT entries of the interpolated stored values `v`, one array per channel.
    #[inline(always)]
    pub(super) fn lut<const L: usize>(&self, v: &[f32; L]) -> [[f32; L]; 4] {
        let map = self.map;
        let mut i = [0i32; L];
        for l in 0..L {
            // an index is at most LUT_SIZE − 1 (a power of two): the mask changes nothing
            // and lets the compiler drop the bounds check; entry i starts at 4i of the flat
            // table
            i[l] = 4 * (map.index(v[l]) & (LUT_SIZE - 1)) as i32;
        }
        // one gather per channel: the same indices from the channel's own start (with the
        // channel in the index, LLVM gathered two channels and read the others lane by lane)
        #[inline(always)]
        fn channel<const L: usize>(from: &[f32], i: &[i32; L]) -> [f32; L] {
            let mut s = [0f32; L];
            for l in 0..L {
                debug_assert!((i[l] as usize) < from.len());
                // SAFETY: i[l] ≤ 4·(LUT_SIZE − 1) and `from` is the flat table from channel
                // ch ≤ 3 on: 4·LUT_SIZE − ch ≥ 4·LUT_SIZE − 3 > i[l] values
                s[l] = unsafe { *from.get_unchecked(i[l] as usize) };
            }
            s
        }
        let flat = self.lut.as_flattened();
        [
            channel(flat, &i),
            channel(&flat[1..], &i),
            channel(&flat[2..], &i),
            channel(&flat[3..], &i),
        ]
    }
}

/// The f32 values at b[l] + r in every lane.
///
/// Every index b[l] + r must be below `d.len()` (and below 2^31).
#[inline(always)]
fn gather<const L: usize>(d: &[f32], b: &[u32; L], r: u32) -> [f32; L] {
    let mut v = [0f32; L];
    for l in 0..L {
        // (through i32: below 2^31, so 32-bit gather indices do)
        let i = (b[l] + r) as i32 as usize;
        debug_assert!(i < d.len());
        // SAFETY: in bounds by the caller's contract (see `Fetch::interpolate`).
        v[l] = unsafe { *d.get_unchecked(i) };
    }
    v
}

/// The 32-bit words at the addresses of the 16-bit values i = b[l] + r in every lane: each
/// holds the pair (v[i], v[i + 1]).
///
/// Every index b[l] + r + 1 must be below `d.len()` (and below 2^31).
#[inline(always)]
fn words_16<const L: usize>(d: &[u16], b: &[u32; L], r: u32) -> [u32; L] {
    let mut w = [0u32; L];
    for l in 0..L {
        let i = (b[l] + r) as i32 as usize;
        debug_assert!(i + 1 < d.len());
        // SAFETY: i + 1 < d.len() (the caller's contract: the cell's far x
        // corner is in the volume), so the 4 bytes from element i are elements i and i + 1,
        // inside `d`; the read is unaligned (a 2-byte element's address).
        w[l] = unsafe { d.as_ptr().add(i).cast::<u32>().read_unaligned() };
    }
    w
}

/// The halves of 32-bit words as the pair (v[i], v[i + 1]): v[i] at the lower address.
#[inline(always)]
fn halves(w: u32) -> (u32, u32) {
    if cfg!(target_endian = "little") {
        (w & 0xffff, w >> 16)
    } else {
        (w >> 16, w & 0xffff)
    }
}

/// Pairs of u16 values from [`words_16`] as f32 (exact).
#[inline(always)]
fn widen_u16<const L: usize>(w: &[u32; L]) -> ([f32; L], [f32; L]) {
    let (mut v0, mut v1) = ([0f32; L], [0f32; L]);
    for l in 0..L {
        let (lo, hi) = halves(w[l]);
        v0[l] = lo as i32 as f32;
        v1[l] = hi as i32 as f32;
    }
    (v0, v1)
}

/// Pairs of i16 values from [`words_16`] as f32 (exact; sign-extended).
#[inline(always)]
fn widen_i16<const L: usize>(w: &[u32; L]) -> ([f32; L], [f32; L]) {
    let (mut v0, mut v1) = ([0f32; L], [0f32; L]);
    for l in 0..L {
        let (lo, hi) = halves(w[l]);
        v0[l] = (lo as u16 as i16) as f32;
        v1[l] = (hi as u16 as i16) as f32;
    }
    (v0, v1)
}

/// The 8-bit pairs (v[i], v[i + 1]) at i = b[l] + r in every lane, each by one 32-bit read:
/// at i, or at the last four bytes where those would pass the end (then shifted into place).
///
/// Every index b[l] + r + 1 must be below `d.len()`, which must be at least 4 (a volume has
/// at least 8 voxels) and below 2^31.
#[inline(always)]
fn pairs_8<const L: usize>(d: &[u8], b: &[u32; L], r: u32) -> ([f32; L], [f32; L]) {
    debug_assert!(d.len() >= 4);
    let last = (d.len() - 4) as u32;
    let (mut v0, mut v1) = ([0f32; L], [0f32; L]);
    for l in 0..L {
        let i = b[l] + r;
        let a = i.min(last);
        debug_assert!(i as usize + 1 < d.len());
        // SAFETY: a ≤ d.len() − 4, so the 4 bytes from a are inside `d`; a read of u8 data
        // as u32 is unaligned.
        let w = unsafe {
            d.as_ptr()
                .add(a as i32 as usize)
                .cast::<u32>()
                .read_unaligned()
        };
        // bytes in address order from the lowest bits, then i's byte to the bottom: i − a ≤ 2
        // (i + 1 < len), so the pair is in the word
        let w = u32::from_le(w) >> ((i - a) * 8);
        v0[l] = (w & 0xff) as i32 as f32;
        v1[l] = ((w >> 8) & 0xff) as i32 as f32;
    }
    (v0, v1)
}
