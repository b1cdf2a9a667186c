//! Packets of neighbouring rays: the per-lane state of the ray loops, which step each lane
//! through the samples (and the skips over empty blocks) of its own ray, so that L rays cost
//! one pass of L-lane operations per sample. Masks are u32 lanes (all ones or zero), so the
//! lane loops compile to plain vector compares, ands and blends.
use super::fetch::Fetch;
use super::geometry::{Geometry, IndexRays};
use super::occupancy::Occupancy;
use super::options::q8 as q8_round;

/// Rays per packet: sixteen f32 lanes fill one AVX-512 register (two AVX2 ones).
pub(super) const LANES: usize = 16;

/// How many image columns ahead of a packet its samples prefetch voxels: the packets of a
/// band run left to right, so those voxels are read a few packets later, soon enough to stay
/// in the cache, late enough for the memory to deliver them. Measured on CThead at 512²
/// (0.8 voxel per column; a cache line of 16-bit voxels is 38 columns): 24, 40 and 64 took
/// the same time.
pub(super) const PREFETCH_COLUMNS: f64 = 40.0;

/// The element offset from a sample's voxels to those that the rays [`PREFETCH_COLUMNS`]
/// image columns to the right read at the same depth, taken at the image centre and the
/// middle of the box (exact for an orthographic camera, whose rays are parallel; a hint for
/// a perspective one); 0 (no prefetching) where the centre ray misses the box.
pub(super) fn prefetch_offset(geo: &Geometry<'_>) -> isize {
    let [w, h] = geo.camera.size();
    let (x, y) = (0.5 * w as f64, 0.5 * h as f64);
    let r = geo.index_rays::<2>(&[[x, y], [x + PREFETCH_COLUMNS, y]]);
    if r.hit[0] == 0 {
        return 0;
    }
    let z = 0.5 * (r.z0[0] + r.z1[0]);
    let d = [0, 1, 2].map(|i| ((r.a[i][1] + z * r.b[i][1]) - (r.a[i][0] + z * r.b[i][0])).round());
    let [nx, ny, _] = geo.vol.dims();
    // (float to integer saturates: a far-off offset only prefetches far off)
    (d[0] + d[1] * nx as f64 + d[2] * (nx * ny) as f64) as isize
}

/// A renderer's packet function: colours of the rays through up to [`LANES`] pixel positions,
/// each with its own depth offset (the rays are set up in the packet's SIMD build).
pub(super) type PacketFn<'a> = dyn Fn(&[[f64; 2]], &[f64], &mut [[f32; 4]]) + Sync + 'a;

/// The state of a packet's lanes: lane l takes its samples k = first, first ± 1, … up to
/// `end`, at depth z0 + k·dz along index(z) = a + z·b, each in f64 then rounded to f32 as a
/// ray alone does.
pub(super) struct Lanes<const L: usize> {
    /// Lanes that still have samples to take (mask).
    pub(super) active: [u32; L],
    k: [f64; L],
    end: [f64; L],
    z0: [f64; L],
    dz: [f64; L],
    a: [[f32; L]; 3],
    b: [[f32; L]; 3],
    /// One step in voxel-index units (the direction the samples are taken in).
    du: [[f32; L]; 3],
}

impl<const L: usize> Default for Lanes<L> {
    fn default() -> Self {
        Lanes {
            active: [0; L],
            k: [0.0; L],
            end: [0.0; L],
            z0: [0.0; L],
            dz: [0.0; L],
            a: [[0.0; L]; 3],
            b: [[0.0; L]; 3],
            du: [[0.0; L]; 3],
        }
    }
}

/// The mask of a condition.
#[inline(always)]
pub(super) fn mask(c: bool) -> u32 {
    if c {
        u32::MAX
    } else {
        0
    }
}

/// Whether any lane of `m` is set.
#[inline(always)]
pub(super) fn any<const L: usize>(m: &[u32; L]) -> bool {
    m.iter().fold(0, |a, &b| a | b) != 0
}

/// Lane-wise `if m { new } else { old }` into `old` (bitwise, so values pass unchanged).
#[inline(always)]
fn select<const L: usize>(m: &[u32; L], new: &[f32; L], old: &mut [f32; L]) {
    for l in 0..L {
        old[l] = f32::from_bits((new[l].to_bits() & m[l]) | (old[l].to_bits() & !m[l]));
    }
}

/// `n` rounded to 8 bits when `q8`, kept in the `live` lanes of `acc`.
#[inline(always)]
fn store<const L: usize>(live: &[u32; L], mut n: [f32; L], q8: bool, acc: &mut [f32; L]) {
    if q8 {
        for v in &mut n {
            *v = q8_round(*v);
        }
    }
    select(live, &n, acc);
}

/// The RGBA of every lane of `acc` (one channel per row) into `out`.
#[inline(always)]
pub(super) fn write_out<const L: usize>(acc: &[[f32; L]; 4], out: &mut [[f32; 4]]) {
    for (l, o) in out.iter_mut().enumerate().take(L) {
        *o = [acc[0][l], acc[1][l], acc[2][l], acc[3][l]];
    }
}

/// One channel of front-to-back compositing in the `live` lanes: acc + t·s with t the
/// transparency left, rounded to 8 bits when `q8`.
#[inline(always)]
pub(super) fn under<const L: usize>(
    live: &[u32; L],
    t: &[f32; L],
    s: &[f32; L],
    q8: bool,
    acc: &mut [f32; L],
) {
    let mut n = [0f32; L];
    for l in 0..L {
        n[l] = acc[l] + t[l] * s[l];
    }
    store(live, n, q8, acc);
}

/// One channel of back-to-front compositing in the `live` lanes: s + t·acc with t the
/// sample's transparency, rounded to 8 bits when `q8`.
#[inline(always)]
pub(super) fn over<const L: usize>(
    live: &[u32; L],
    t: &[f32; L],
    s: &[f32; L],
    q8: bool,
    acc: &mut [f32; L],
) {
    let mut n = [0f32; L];
    for l in 0..L {
        n[l] = s[l] + t[l] * acc[l];
    }
    store(live, n, q8, acc);
}

/// Lane-wise `ch · by`.
#[inline(always)]
pub(super) fn scale<const L: usize>(ch: &mut [f32; L], by: &[f32; L]) {
    for l in 0..L {
        ch[l] *= by[l];
    }
}

/// One sample of a packet: positions, cells, fractions, block visibility, live lanes.
pub(super) struct Step<const L: usize> {
    pub(super) u: [[f32; L]; 3],
    pub(super) c: [[u32; L]; 3],
    pub(super) t: [[f32; L]; 3],
    pub(super) vis: [u32; L],
    pub(super) live: [u32; L],
}

impl<const L: usize> Lanes<L> {
    /// Starts the lanes of `go` on their rays `r`: samples `first` to `end` (whole numbers)
    /// at depths z0 + k·dz, one step being `step` depth units (negative: back to front).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub(super) fn start(
        &mut self,
        go: &[u32; L],
        r: &IndexRays<L>,
        first: &[f64; L],
        end: &[f64; L],
        z0: &[f64; L],
        dz: &[f64; L],
        step: &[f32; L],
    ) {
        // lanes that do not start stay at the origin (their cells are read, never used)
        let pick = |g: u32, v: f64| if g != 0 { v } else { 0.0 };
        for l in 0..L {
            self.active[l] = go[l];
            self.k[l] = pick(go[l], first[l]);
            self.end[l] = pick(go[l], end[l]);
            self.z0[l] = pick(go[l], z0[l]);
            self.dz[l] = pick(go[l], dz[l]);
        }
        for i in 0..3 {
            for l in 0..L {
                self.a[i][l] = pick(go[l], r.a[i][l]) as f32;
                self.b[i][l] = pick(go[l], r.b[i][l]) as f32;
                self.du[i][l] = self.b[i][l] * if go[l] != 0 { step[l] } else { 0.0 };
            }
        }
    }

    /// Whether any lane has samples left.
    #[inline(always)]
    pub(super) fn any(&self) -> bool {
        any(&self.active)
    }

    /// The current sample of every lane as [`sample`](Self::sample), the voxels
    /// [`PREFETCH_COLUMNS`] ahead prefetched ([`Fetch::prefetch`]), with its block visibility
    /// and the lanes that are active and in a visible block.
    #[inline(always)]
    pub(super) fn step(&self, f: &Fetch<'_>) -> Step<L> {
        let (u, c, t) = self.sample(f);
        let vis = f.visible(&c);
        f.prefetch(&c);
        let mut live = [0u32; L];
        for l in 0..L {
            live[l] = self.active[l] & vis[l];
        }
        Step { u, c, t, vis, live }
    }

    /// The current sample of every lane: its voxel-index position, cell and fractions.
    #[inline(always)]
    #[allow(clippy::type_complexity)]
    pub(super) fn sample(&self, f: &Fetch<'_>) -> ([[f32; L]; 3], [[u32; L]; 3], [[f32; L]; 3]) {
        let mut z = [0f32; L];
        for l in 0..L {
            z[l] = (self.z0[l] + self.k[l] * self.dz[l]) as f32;
        }
        // one lane loop per axis (an axis loop around them would be vectorised the wrong way)
        let axis = |i: usize| -> [f32; L] {
            let mut u = [0f32; L];
            for l in 0..L {
                u[l] = self.a[i][l] + z[l] * self.b[i][l];
            }
            u
        };
        let u = [axis(0), axis(1), axis(2)];
        let (c, t) = f.cells(&u);
        (u, c, t)
    }

    /// Moves every lane on by one sample, or past the rest of its block where the block is
    /// not visible (`vis` clear), in direction `dir` (1: k grows, −1: k falls), and stops
    /// the lanes that passed their last sample.
    #[inline(always)]
    pub(super) fn advance(
        &mut self,
        u: &[[f32; L]; 3],
        c: &[[u32; L]; 3],
        vis: &[u32; L],
        dir: f64,
    ) {
        let mut skip = [0u32; L];
        for l in 0..L {
            skip[l] = self.active[l] & !vis[l];
        }
        let steps = if any(&skip) {
            Occupancy::steps_in_block(u, &self.du, c)
        } else {
            [0.0; L]
        };
        for l in 0..L {
            let n = if vis[l] != 0 {
                1.0
            } else {
                1.0 + steps[l] as f64
            };
            self.k[l] += dir * n;
            let left = if dir > 0.0 {
                self.k[l] <= self.end[l]
            } else {
                self.k[l] >= self.end[l]
            };
            self.active[l] &= mask(left);
        }
    }
}
