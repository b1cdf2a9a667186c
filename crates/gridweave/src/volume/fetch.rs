//! The per-sample reads of the ray loops (cell, occupancy, trilinear value, LUT entry) on
//! invariants hoisted out of their structs once per render.
use super::occupancy::{BlockRanges, Occupancy};
use super::tf::{lut_index, LUT_SIZE};
use super::VolumeView;

/// The loop invariants of the per-sample work, copied out of their structs once per render so
/// the inner loops read plain locals: volume strides and clamps, the block grid of the
/// occupancy and the LUT as a fixed-size array (its index needs no bounds check). The
/// arithmetic is exactly that of [`VolumeView::cell`], [`VolumeView::interpolate`] and
/// [`Occupancy::visible_cell`], so the images are bit for bit the same.
#[derive(Clone, Copy)]
pub(super) struct Fetch<'a> {
    data: &'a [f32],
    nx: usize,
    nxy: usize,
    /// n − 1 per axis (the clamp of a coordinate).
    hi: [f32; 3],
    /// n − 2 per axis (the largest cell).
    last: [usize; 3],
    visible: &'a [bool],
    bx: usize,
    by: usize,
    lut: &'a [[f32; 4]; LUT_SIZE],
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
                && vol.data.len() == nx * ny * nz,
            "occupancy of another volume"
        );
        let lut: &[[f32; 4]; LUT_SIZE] = lut.try_into().expect("a LUT has LUT_SIZE entries");
        Fetch {
            data: vol.data,
            nx,
            nxy: nx * ny,
            hi: vol.dims().map(|n| (n - 1) as f32),
            last: vol.dims().map(|n| n - 2),
            visible,
            bx: blocks[0],
            by: blocks[1],
            lut,
        }
    }

    /// [`VolumeView::cell`] in every lane: the trilinear cells of `u` (clamped into the box)
    /// and the fractions inside them.
    #[inline(always)]
    pub(super) fn cells<const L: usize>(&self, u: &[[f32; L]; 3]) -> ([[u32; L]; 3], [[f32; L]; 3]) {
        let mut c = [[0u32; L]; 3];
        let mut t = [[0f32; L]; 3];
        for a in 0..3 {
            let (hi, last) = (self.hi[a], self.last[a] as i32);
            for l in 0..L {
                let f = if u[a][l] > 0.0 { u[a][l] } else { 0.0 };
                let f = if f < hi { f } else { hi };
                // SAFETY: f is finite and in [0, n − 1] with n ≤ 2^31, so its truncation fits
                // an i32.
                let i = unsafe { f.to_int_unchecked::<i32>() }.min(last);
                c[a][l] = i as u32;
                t[a][l] = f - i as f32;
            }
        }
        (c, t)
    }

    /// [`Occupancy::visible_cell`] of cells from [`Fetch::cells`].
    #[inline(always)]
    pub(super) fn visible<const L: usize>(&self, c: &[[u32; L]; 3]) -> [bool; L] {
        let (bx, by) = (self.bx as u32, self.by as u32);
        let mut v = [false; L];
        for l in 0..L {
            let i = (((c[2][l] >> 3) * by + (c[1][l] >> 3)) * bx + (c[0][l] >> 3)) as usize;
            debug_assert!(i < self.visible.len());
            // SAFETY: c[a] ≤ n_a − 2 (see `cells`), so c[a] >> 3 < ⌈(n_a − 1)/8⌉, the block
            // count of the axis; the occupancy has that block grid (asserted in `new`), so
            // i < len (and the block count, below 2^31, fits the u32 arithmetic).
            v[l] = unsafe { *self.visible.get_unchecked(i) };
        }
        v
    }

    /// [`VolumeView::interpolate`] in every lane, in cells from [`Fetch::cells`]: the same
    /// f32 operations in the same order as [`super::trilinear`].
    #[inline(always)]
    pub(super) fn interpolate<const L: usize>(
        &self,
        c: &[[u32; L]; 3],
        t: &[[f32; L]; 3],
    ) -> [f32; L] {
        let (nx, nxy) = (self.nx as u32, self.nxy as u32);
        let mut corner = [[0f32; L]; 8];
        for l in 0..L {
            // at most nxy·nz − 1 < 2^31 (see below): exact in u32
            let b = (c[2][l] * nxy + c[1][l] * nx + c[0][l]) as usize;
            let (nx, nxy) = (nx as usize, nxy as usize);
            debug_assert!(b + nxy + nx + 1 < self.data.len());
            // SAFETY: `cells` keeps c[a] ≤ n_a − 2 on every axis and the view holds nx·ny·nz
            // values (asserted in `new`), so every corner index, at most b + nxy + nx + 1, is
            // in bounds.
            let at = |i: usize| unsafe { *self.data.get_unchecked(i) };
            corner[0][l] = at(b);
            corner[1][l] = at(b + 1);
            corner[2][l] = at(b + nx);
            corner[3][l] = at(b + nx + 1);
            corner[4][l] = at(b + nxy);
            corner[5][l] = at(b + nxy + 1);
            corner[6][l] = at(b + nxy + nx);
            corner[7][l] = at(b + nxy + nx + 1);
        }
        let [tx, ty, tz] = t;
        let mut v = [0f32; L];
        for l in 0..L {
            let k = |i: usize| corner[i][l];
            let c00 = k(0) + tx[l] * (k(1) - k(0));
            let c10 = k(2) + tx[l] * (k(3) - k(2));
            let c01 = k(4) + tx[l] * (k(5) - k(4));
            let c11 = k(6) + tx[l] * (k(7) - k(6));
            let c0 = c00 + ty[l] * (c10 - c00);
            let c1 = c01 + ty[l] * (c11 - c01);
            v[l] = c0 + tz[l] * (c1 - c0);
        }
        v
    }

    /// The LUT entries of the values `v`, one array per channel.
    #[inline(always)]
    pub(super) fn lut<const L: usize>(&self, v: &[f32; L]) -> [[f32; L]; 4] {
        let mut s = [[0f32; L]; 4];
        for l in 0..L {
            // lut_index is at most LUT_SIZE − 1 (a power of two): the mask changes nothing and
            // lets the compiler drop the bounds check
            let e = self.lut[lut_index(v[l]) & (LUT_SIZE - 1)];
            for ch in 0..4 {
                s[ch][l] = e[ch];
            }
        }
        s
    }
}
