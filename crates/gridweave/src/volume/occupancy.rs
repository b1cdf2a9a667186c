//! Empty-space skipping: which blocks of the volume can give a sample any opacity under a
//! transfer function. Skipping the others changes nothing: a sample of opacity 0 (and so of
//! premultiplied colour 0) leaves the composite exactly as it was.
use super::tf::LutMap;
use super::{VolumeView, Voxel, VoxelSlice};
use rayon::prelude::*;
use std::sync::{Arc, Mutex};

/// log2 of the block side in voxels.
const SHIFT: usize = 3;
const BLOCK: usize = 1 << SHIFT;

/// Per-block range of a volume's stored values (over the voxels a trilinear cell of the block
/// touches): what empty-space skipping needs. Computing it reads the whole volume once; callers that render
/// one volume many times keep it and pass it to [`render_with`](super::render_with).
#[derive(Clone, Debug, PartialEq)]
pub struct BlockRanges {
    blocks: [usize; 3],
    range: Vec<(f32, f32)>,
    /// The occupancy made last from these ranges, with what it was made of.
    last: LastOccupancy,
}

/// What an occupancy depends on besides the ranges: the LUT map's bits (low, scale) and which
/// LUT entries have opacity (one bit each).
type OccupancyKey = ([u32; 2], Vec<u64>);

/// The last occupancy of some ranges, so that renders of one volume under one transfer
/// function (and plane count) share it; not part of the ranges' value (clones start empty,
/// comparisons ignore it).
#[derive(Default)]
struct LastOccupancy(Mutex<Option<(OccupancyKey, Occupancy)>>);

impl Clone for LastOccupancy {
    fn clone(&self) -> Self {
        LastOccupancy::default()
    }
}
impl PartialEq for LastOccupancy {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}
impl std::fmt::Debug for LastOccupancy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("LastOccupancy")
    }
}

impl BlockRanges {
    /// Min and max of each block of 8³ cells, including the voxels on its far faces, so every
    /// trilinear sample whose cell lies in the block is inside the block's range.
    pub fn new(vol: &VolumeView<'_>) -> Self {
        match vol.voxels() {
            VoxelSlice::U8(d) => Self::of(vol.dims(), d),
            VoxelSlice::U16(d) => Self::of(vol.dims(), d),
            VoxelSlice::I16(d) => Self::of(vol.dims(), d),
            VoxelSlice::F32(d) => Self::of(vol.dims(), d),
        }
    }

    /// [`BlockRanges::new`] of the stored values `data` of a `dims` volume.
    fn of<T: Voxel + Sync>(dims: [usize; 3], data: &[T]) -> Self {
        let [nx, ny, nz] = dims;
        let blocks = Self::block_dims(dims);
        let [bx_n, by_n, bz_n] = blocks;
        // one pass per z block of 8 (in parallel), each reading the voxel rows of its slices
        // and combining their x-block ranges into its blocks; the rows on block faces are read
        // for both blocks (about 1.27× the data) instead of keeping a range per row and x block
        // (one byte per voxel: as much as a uint8 volume)
        let mut range = vec![(f32::INFINITY, f32::NEG_INFINITY); bx_n * by_n * bz_n];
        range
            .par_chunks_mut(bx_n * by_n)
            .enumerate()
            .for_each(|(bz, slab)| {
                for z in bz * BLOCK..=((bz + 1) * BLOCK).min(nz - 1) {
                    for by in 0..by_n {
                        let out = &mut slab[by * bx_n..(by + 1) * bx_n];
                        for y in by * BLOCK..=((by + 1) * BLOCK).min(ny - 1) {
                            let row = &data[(z * ny + y) * nx..(z * ny + y + 1) * nx];
                            for (bx, r) in out.iter_mut().enumerate() {
                                let x0 = bx * BLOCK;
                                let x1 = ((bx + 1) * BLOCK).min(nx - 1);
                                for &v in &row[x0..=x1] {
                                    r.0 = r.0.min(v.to_f32());
                                    r.1 = r.1.max(v.to_f32());
                                }
                            }
                        }
                    }
                }
            });
        BlockRanges {
            blocks,
            range,
            last: LastOccupancy::default(),
        }
    }

    /// Number of blocks along each axis for a volume of `dims` voxels.
    pub fn block_dims(dims: [usize; 3]) -> [usize; 3] {
        dims.map(|n| n.saturating_sub(1).div_ceil(BLOCK).max(1))
    }
    /// The (min, max) stored value of each block, x fastest.
    pub fn ranges(&self) -> &[(f32, f32)] {
        &self.range
    }
    /// Ranges computed earlier for a volume of `dims` voxels (checked for their count).
    pub fn from_ranges(dims: [usize; 3], range: Vec<(f32, f32)>) -> crate::Result<Self> {
        let blocks = Self::block_dims(dims);
        if range.len() != blocks[0] * blocks[1] * blocks[2]
            || range
                .iter()
                .any(|r| r.0.partial_cmp(&r.1).is_none_or(|o| o.is_gt()))
        {
            return Err(crate::error::invalid(format!(
                "block ranges of a {} × {} × {} volume need {} (min ≤ max) pairs, got {}",
                dims[0],
                dims[1],
                dims[2],
                blocks[0] * blocks[1] * blocks[2],
                range.len()
            )));
        }
        Ok(BlockRanges {
            blocks,
            range,
            last: LastOccupancy::default(),
        })
    }
    /// Whether these ranges were made for a volume of `dims` voxels.
    pub(crate) fn fits(&self, dims: [usize; 3]) -> bool {
        Self::block_dims(dims) == self.blocks
    }

    /// An error unless these ranges were made for a volume of `vol`'s size.
    pub(crate) fn check(&self, vol: &VolumeView<'_>) -> crate::Result<()> {
        if self.fits(vol.dims()) {
            Ok(())
        } else {
            Err(crate::error::invalid(
                "the block ranges were computed for a volume of another size",
            ))
        }
    }

    /// Which blocks can be visible given the opacity of each LUT entry (`alpha[i] > 0`), the
    /// ranges mapped to LUT indices by `map` (the volume's, as the samples are). The answer
    /// is kept with the map and the entries with opacity, and given again while both are the
    /// same.
    pub(crate) fn occupancy(&self, map: LutMap, alpha: impl Fn(usize) -> f32) -> Occupancy {
        let n = super::tf::LUT_SIZE;
        let mut bits = vec![0u64; n.div_ceil(64)];
        for i in 0..n {
            bits[i / 64] |= u64::from(alpha(i) > 0.0) << (i % 64);
        }
        let key = ([map.low.to_bits(), map.scale.to_bits()], bits);
        // a poisoned lock (a panic elsewhere while it was held) still holds a whole entry
        let mut last = self.last.0.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((k, occ)) = last.as_ref() {
            if *k == key {
                return occ.clone();
            }
        }
        let occ = self.occupancy_of(map, |i| key.1[i / 64] >> (i % 64) & 1 != 0);
        *last = Some((key, occ.clone()));
        occ
    }

    /// [`occupancy`](Self::occupancy), computed from whether each LUT entry has opacity.
    pub(crate) fn occupancy_of(&self, map: LutMap, opaque: impl Fn(usize) -> bool) -> Occupancy {
        // prefix count of LUT entries with non-zero opacity
        let n = super::tf::LUT_SIZE;
        let mut prefix = vec![0u32; n + 1];
        for i in 0..n {
            prefix[i + 1] = prefix[i] + u32::from(opaque(i));
        }
        let visible = self
            .range
            .iter()
            .map(|&(lo, hi)| {
                let (a, b) = (map.index(lo), map.index(hi));
                if prefix[b + 1] > prefix[a] {
                    u32::MAX
                } else {
                    0
                }
            })
            .collect();
        Occupancy {
            blocks: self.blocks,
            visible,
        }
    }
}

/// Visibility of each block under one transfer function.
#[derive(Clone, Debug)]
pub(crate) struct Occupancy {
    blocks: [usize; 3],
    /// All ones for a block that can be visible, zero otherwise: a lane mask as it is
    /// (shared: the occupancy kept with the ranges is handed out without a copy).
    visible: Arc<[u32]>,
}

impl Occupancy {
    /// Whether a sample at voxel index `u` (inside the box) can have non-zero opacity.
    #[cfg(test)]
    pub(crate) fn visible(&self, u: [f32; 3], vol: &VolumeView<'_>) -> bool {
        self.visible_cell(vol.cell(u).0)
    }
    /// Whether a sample in trilinear cell `c` can have non-zero opacity.
    #[cfg(test)]
    pub(crate) fn visible_cell(&self, c: [usize; 3]) -> bool {
        let b = [c[0] >> SHIFT, c[1] >> SHIFT, c[2] >> SHIFT];
        self.visible[(b[2] * self.blocks[1] + b[1]) * self.blocks[0] + b[0]] != 0
    }
    /// How many further steps `du` from `u` (in cell `c`) surely stay in the same block (with
    /// a margin of 1/1000 voxel against rounding), so an empty block is crossed in one go; in
    /// every lane, as a whole number of steps (at most 10^9).
    #[inline(always)]
    pub(crate) fn steps_in_block<const L: usize>(
        u: &[[f32; L]; 3],
        du: &[[f32; L]; 3],
        c: &[[u32; L]; 3],
    ) -> [f32; L] {
        const MARGIN: f32 = 1e-3;
        let axis = |a: usize| -> [f32; L] {
            let mut t = [0f32; L];
            for l in 0..L {
                let lo = ((c[a][l] >> SHIFT) << SHIFT) as f32;
                let d = du[a][l];
                t[l] = if d > 0.0 {
                    (lo + BLOCK as f32 - MARGIN - u[a][l]) / d
                } else if d < 0.0 {
                    (u[a][l] - lo - MARGIN) / -d
                } else {
                    f32::INFINITY
                };
            }
            t
        };
        let (tx, ty, tz) = (axis(0), axis(1), axis(2));
        let mut n = [0f32; L];
        for l in 0..L {
            let t = f32::INFINITY.min(tx[l]).min(ty[l]).min(tz[l]);
            n[l] = if t >= 1.0 {
                // SAFETY: t.min(1e9) is in [1, 10^9]: its truncation fits an i32.
                unsafe { t.min(1e9).to_int_unchecked::<i32>() as f32 }
            } else {
                0.0
            };
        }
        n
    }

    /// The index-space box around every block that can be visible (`None`: nothing is).
    pub(crate) fn visible_box(&self, dims: [usize; 3]) -> Option<([f64; 3], [f64; 3])> {
        let [bx, by, _] = self.blocks;
        let mut lo = [usize::MAX; 3];
        let mut hi = [0usize; 3];
        // the block coordinates walked row by row (x fastest, as the blocks are stored)
        for (r, row) in self.visible.chunks_exact(bx).enumerate() {
            let (Some(first), Some(last)) = (
                row.iter().position(|v| *v != 0),
                row.iter().rposition(|v| *v != 0),
            ) else {
                continue;
            };
            for (a, (b0, b1)) in [(first, last), (r % by, r % by), (r / by, r / by)]
                .into_iter()
                .enumerate()
            {
                lo[a] = lo[a].min(b0 * BLOCK);
                hi[a] = hi[a].max(((b1 + 1) * BLOCK).min(dims[a] - 1));
            }
        }
        (lo[0] != usize::MAX).then(|| (lo.map(|v| v as f64), hi.map(|v| v as f64)))
    }
    /// The block grid (x, y, z counts) and the visibility of each block, x fastest: what the
    /// renderers' inner loops index directly.
    pub(crate) fn parts(&self) -> ([usize; 3], &[u32]) {
        (self.blocks, &self.visible)
    }
    /// Fraction of blocks that can be visible.
    #[cfg(test)]
    pub(crate) fn fraction(&self) -> f64 {
        self.visible.iter().filter(|v| **v != 0).count() as f64 / self.visible.len() as f64
    }
}
