//! A basis made for interleaving (`interleaved-bn`).
//!
//! Every pixel of a tile of cx × cy pixels gets its own spp points: the first spp points of a
//! Sobol' sequence, Owen-scrambled with a key of its own (a (0, 2)-net when spp is a power of
//! two, so each pixel alone anti-aliases an edge as well as a pattern made for one pixel).
//! The keys are then chosen so that the errors of neighbouring pixels cancel under the eye's
//! low-pass, as Heitz, Belcour, Ostromoukhov, Coeurjolly and Iehl (2019) do for their
//! screen-space tiles: a deterministic local search (replace one pixel's key by a fresh one,
//! swap the sets of two pixels, or move one point of a pixel within its strata; keep the move
//! when the energy drops) over a fixed set of test integrands. In the plane the search runs
//! twice and keeps the run with the lower energy on test integrands neither run saw.
//!
//! The energy is the measure the images are judged by. Each integrand is a straight edge laid
//! across the tile through a random point, followed over the (2R + 1)² pixels around it (the
//! window wraps around the tile, as the tiled basis does in the image): the pixels it crosses
//! have an error e_p (their sample estimate of the covered area minus the exact area), and the
//! squared error of that error image after a σ = 1 px Gaussian G, summed over the plane, is
//! Σ_p Σ_q e_p e_q A(p − q) with A = G ⋆ G — so a move only needs the crossings of its pixels.
//! A weight on Σ e_p² keeps every pixel's own error low. In more than two dimensions
//! the edge also moves with the sample's time, lens or light coordinates (dimensions 2, 3, 4):
//! it is shifted by Σ_j a_j (x_j − ½) pixels along its normal, a moving, defocused or
//! penumbral edge, whose exact pixel value is its area averaged over those coordinates. A
//! quarter of those edges move far, so that the search keeps the samples of neighbouring pixels
//! stratified together in those dimensions, where wide penumbrae and long motions need it.
//!
//! Beside the edges, a repulsion of the samples of neighbouring pixels (a Gaussian of their
//! distance across pixel borders, and a 1-D one of the y of a pixel row and the x of a pixel
//! column) keeps the union of the sets uniform and gives neighbouring pixels complementary
//! strata, as one net over the tile would: a few test edges per pixel cannot see that, but the
//! error of every edge near an axis and of sub-pixel stripes depends on it.
use super::lowdisc::{directions, owen_scramble, sobol_bits, SOBOL_MAX_DIMS};
use crate::error::{invalid, Result};
use crate::rng::{hash4, Stream};
use crate::watch::Watch;
use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

/// Radius of the truncated Gaussian window, in pixels (3σ).
const RADIUS: i64 = 3;
/// Radius of the window an edge is followed in, in pixels around its centre pixel.
const REACH: i64 = 5;
/// Weight of the squared pixel errors beside the squared low-passed errors, relative to
/// A(0), in the plane and with more dimensions: about as much again lowers both the pixel and
/// the visible error of the test scenes at 4 spp (against 0.05 or 0.5; 2 favours the star and
/// costs the checkerboard). With two searches in the plane, 0.7 there is lower than 1 on both
/// scenes at seeds the choice was not made on; with more dimensions 1 was measured on the
/// moving, defocused and lit scenes.
const PIXEL_WEIGHT: [f64; 2] = [0.7, 1.0];
/// Edges per pixel of the tile.
const EDGES_PER_PIXEL: usize = 64;
/// At least this many edges in all, so that few-pixel tiles are not fitted to a few edges,
/// and at most this many (memory: an edge has about 15 crossings of 40 bytes).
const EDGES: (usize, usize) = (2048, 1 << 16);
/// Dimensions past the first two that move the edges (time, lens u and v, light).
const MOVING_DIMS: usize = 3;
/// Largest shift of an edge along its normal over one moving dimension, in pixels.
const MAX_SHIFT: f64 = 2.0;
/// Share of the moving edges that move far, and their largest shift per dimension, in pixels:
/// wide penumbrae, long motions and strong defocus, where neighbouring pixels see nearly the
/// same integrand and their errors cancel only when their samples in those dimensions are
/// stratified together (tiles of more than one pixel).
const WIDE: (f64, f64) = (0.25, 16.0);
/// Points of the quadrature of a moving edge's exact pixel value.
const SHIFT_POINTS: u64 = 256;
/// Moves per pixel of the tile, at most.
const MOVES_PER_PIXEL: usize = 2048;
/// Budget of sample-against-edge tests of one search, per sample and at most (a second or
/// a few on one core): it sets the number of moves. Small sets (the pool of per-pixel patterns of
/// independent sampling, accumulation) get a short search.
const WORK_BUDGET: (f64, f64) = (4e6, 2.4e8);
/// Moves between two checks of the watch at 4 samples a pixel (proportionally fewer at more).
const MOVES_PER_CHECK: usize = 1024;
/// Share of the moves that move one point of a pixel within its cell of the spp × spp grid of
/// strata (the others: half fresh keys, half swaps). Fresh keys alone only pick among
/// Owen-scrambled sets; moving single points refines a set past what any key gives.
const JITTER_SHARE: f64 = 0.5;
/// Half of the point moves are steps of at most this much of the cell (the others redraw
/// the point anywhere in its cell).
const JITTER_STEP: f64 = 0.25;
/// Weight of the repulsion of the samples of neighbouring pixels, relative to the edge
/// energy at the start: it keeps the union of the pixels' sets uniform across pixel borders,
/// which lowers the visible error of edges that the few test edges of one pixel do not
/// cover. Much more (10) makes the tile nearly regular and aliases periodic textures.
const REPULSION: f64 = 1.0;
/// Width of the Gaussian repulsion, in units of the hexagonal packing distance of spp
/// samples per pixel.
const REPULSION_SIGMA: f32 = 0.3;
/// Weight of the 1-D repulsion of the projections beside the 2-D one: the y of the samples of
/// a row of pixels (the x of a column) keep apart, so that neighbouring pixels take
/// complementary strata, as one net over the tile would give them. Edges and stripes near an
/// axis (drawings, perspective planes) cross a row of pixels at nearly the same height,
/// and there the errors of complementary strata cancel. Much more (0.3) loses what the free
/// per-pixel sets gain on edges at other angles.
const PROJECTION: f64 = 0.03;
/// Width of the 1-D repulsion, in units of the spacing 1 / (3 spp) of the projections of
/// three pixels.
const PROJECTION_SIGMA: f32 = 0.8;
/// The repulsion acts on sets of at most this many samples a pixel: a move of a whole set
/// costs spp² kernel evaluations for each of the 9 pixels around it, which beyond would
/// outweigh the edges (and delay the watch); there the pixel's own fine strata keep its
/// samples apart.
const REPULSION_MAX_SPP: usize = 16;
/// Searches of a pattern in the plane, each with edges and keys of its own; the one with the
/// lowest energy on a further set of edges (seen by none of them) is kept. One search in the
/// plane starts from fresh keys and ends where its few moves a pixel lead it: its outcome
/// varies from seed to seed, most on small tiles, and the held-out edges pick the search that
/// generalises. With more dimensions the search starts from one net and varies little.
const PLANE_SEARCHES: u64 = 2;
/// Streams of the further searches' seeds and of the held-out edges.
const RESTART_STREAM: u64 = 0x5e57;
const HELD_OUT_STREAM: u64 = 0x4e1d;
/// Patterns kept in the process-wide cache.
const CACHE_SIZE: usize = 32;

/// One pixel an edge crosses.
#[derive(Clone, Copy)]
struct Crossing {
    class: u32,
    /// The pixel in the edge's window, relative to its centre pixel.
    at: [i8; 2],
    /// The edge in pixel coordinates: a sample (u, x) is covered when
    /// n·u − Σ_j shift_j (x_j − ½) < c.
    n: [f32; 2],
    c: f32,
    shift: [f32; MOVING_DIMS],
    /// Exact covered area of the pixel (averaged over the moving dimensions).
    area: f32,
}

/// The moves of the key search.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Move {
    /// A fresh scrambling key for one pixel.
    Key,
    /// The sets of two pixels exchanged.
    Swap,
    /// One point of one pixel moved within its strata.
    Jitter,
}

/// The coordinates of one sample the search tests: position in the pixel, then dimensions
/// 2.. (½ where the pattern has fewer).
type Sample = [f32; 2 + MOVING_DIMS];

/// The (seed, stream) of the key search.
const KEY_STREAM: u64 = 0x1b7e;

type CacheKey = (usize, [usize; 2], usize, u64);

fn cache() -> &'static Mutex<HashMap<CacheKey, Arc<Vec<f64>>>> {
    static CACHE: OnceLock<Mutex<HashMap<CacheKey, Arc<Vec<f64>>>>> = OnceLock::new();
    CACHE.get_or_init(|| Mutex::new(HashMap::new()))
}

/// The `interleaved-bn` points of n = spp · cx · cy samples on a tile of `cells` = [cx, cy]
/// pixels, row-major n × d; cached per (n, cells, d, seed).
pub(super) fn interleaved_bn(
    n: usize,
    d: usize,
    seed: u64,
    cells: [usize; 2],
    watch: &Watch,
) -> Result<Vec<f64>> {
    if d > SOBOL_MAX_DIMS {
        return Err(invalid(format!(
            "interleaved-bn supports up to {SOBOL_MAX_DIMS} dimensions, got {d}"
        )));
    }
    let classes = cells[0].saturating_mul(cells[1]);
    let cells = if classes == 0 || !n.is_multiple_of(classes) {
        [1, 1] // the tile does not split into whole pixels: one Owen-scrambled set
    } else {
        cells
    };
    let key = (n, cells, d, seed);
    if let Some(p) = cache().lock().ok().and_then(|c| c.get(&key).cloned()) {
        return Ok(p.as_ref().clone());
    }
    let p = if d == 2 {
        let held = Search::new(n, d, hash4(seed, HELD_OUT_STREAM, 0, 0), cells);
        let mut best: Option<(f64, Vec<f64>)> = None;
        for r in 0..PLANE_SEARCHES {
            let s = if r == 0 {
                seed
            } else {
                hash4(seed, RESTART_STREAM, r, 0)
            };
            let p = Search::new(n, d, s, cells).run(watch)?;
            let e = held.energy_of_pattern(&p);
            if best.as_ref().is_none_or(|b| e < b.0) {
                best = Some((e, p));
            }
        }
        best.map(|b| b.1).unwrap_or_default()
    } else {
        Search::new(n, d, seed, cells).run(watch)?
    };
    if let Ok(mut c) = cache().lock() {
        if c.len() >= CACHE_SIZE {
            c.clear();
        }
        c.insert(key, Arc::new(p.clone()));
    }
    Ok(p)
}

/// The Gaussian weights of the window, normalised to sum 1 (σ = 1 px).
fn window_weights() -> Vec<f64> {
    let g = gaussian();
    let side = g.len();
    (0..side * side)
        .map(|k| g[k / side] * g[k % side])
        .collect()
}

/// The 1-D Gaussian of the visible error (σ = 1 px, truncated at 3σ), normalised to sum 1.
fn gaussian() -> Vec<f64> {
    let g: Vec<f64> = (-RADIUS..=RADIUS)
        .map(|t| (-0.5 * (t * t) as f64).exp())
        .collect();
    let s: f64 = g.iter().sum();
    g.iter().map(|v| v / s).collect()
}

/// The autocorrelation a(d) = Σ_t g(t) g(t + d) of the 1-D Gaussian, d = −2R..=2R: the
/// low-passed squared error of an error image e is Σ_p Σ_q e_p e_q a(Δx) a(Δy).
fn autocorrelation() -> Vec<f64> {
    let g = gaussian();
    let r = RADIUS as usize;
    (0..=4 * r)
        .map(|k| {
            let d = k as i64 - 2 * RADIUS;
            (0..g.len() as i64)
                .filter(|&t| (0..g.len() as i64).contains(&(t + d)))
                .map(|t| g[t as usize] * g[(t + d) as usize])
                .sum()
        })
        .collect()
}

/// Covered area of the unit pixel {u ∈ [0, 1]²: n·u < c}, in closed form: after reflecting
/// the pixel so that n ≥ 0, the area is a difference of the four corners' quadratic ramps.
pub(super) fn covered_area(n: [f64; 2], c: f64) -> f64 {
    let (mut a, mut b, mut c) = (n[0], n[1], c);
    if a < 0.0 {
        c -= a;
        a = -a;
    }
    if b < 0.0 {
        c -= b;
        b = -b;
    }
    if a < b {
        std::mem::swap(&mut a, &mut b);
    }
    if a <= 0.0 {
        return f64::from(u8::from(c > 0.0));
    }
    if b < 1e-7 * a {
        return (c / a).clamp(0.0, 1.0); // parallel to a side
    }
    let ramp = |x: f64| if x > 0.0 { x * x } else { 0.0 };
    let s = (ramp(c) - ramp(c - a) - ramp(c - b) + ramp(c - a - b)) / (2.0 * a * b);
    s.clamp(0.0, 1.0)
}

struct Search {
    spp: usize,
    dims: usize,
    cells: [usize; 2],
    seed: u64,
    moves: usize,
    dirs: Vec<[u32; 32]>,
    /// The crossings, edge by edge: edge e's are `crossings[by_edge[e]..by_edge[e + 1]]`.
    crossings: Vec<Crossing>,
    by_edge: Vec<usize>,
    /// The edge of every crossing.
    edge_of: Vec<u32>,
    /// The crossings of pixel class c: `of_class[by_class[c]..by_class[c + 1]]`.
    of_class: Vec<u32>,
    by_class: Vec<usize>,
    /// The autocorrelation of the Gaussian, indexed by Δ + 2R.
    acf: Vec<f64>,
    /// Width of the 2-D repulsion, in pixels.
    sigma: f32,
    /// Width of the 1-D repulsion of the projections, in pixels.
    sigma1: f32,
}

impl Search {
    fn new(n: usize, dims: usize, seed: u64, cells: [usize; 2]) -> Self {
        Self::with_wide(n, dims, seed, cells, WIDE)
    }

    fn with_wide(n: usize, dims: usize, seed: u64, cells: [usize; 2], wide: (f64, f64)) -> Self {
        let classes = cells[0] * cells[1];
        let spp = n / classes;
        let edges = (EDGES_PER_PIXEL * classes).clamp(EDGES.0, EDGES.1);
        let mut s = Search {
            spp,
            dims,
            cells,
            seed,
            moves: 0,
            dirs: (0..dims.min(2 + MOVING_DIMS)).map(directions).collect(),
            crossings: Vec::new(),
            by_edge: vec![0],
            edge_of: Vec::new(),
            of_class: Vec::new(),
            by_class: Vec::new(),
            acf: autocorrelation(),
            sigma: REPULSION_SIGMA * (2.0 / (3f32.sqrt() * spp as f32)).sqrt(),
            sigma1: PROJECTION_SIGMA / (3.0 * spp as f32),
        };
        s.lay_edges(edges, wide, Stream::new(seed, 0xed6e));
        let mut idx: Vec<u32> = (0..s.crossings.len() as u32).collect();
        idx.sort_by_key(|&i| s.crossings[i as usize].class);
        s.by_class = (0..=classes)
            .map(|c| idx.partition_point(|&i| (s.crossings[i as usize].class as usize) < c))
            .collect();
        s.of_class = idx;
        // a move tests spp samples and sums over the edge's crossings, for every crossing
        // of one or two classes (1.5 on average)
        let per_class = s.crossings.len() as f64 / classes as f64;
        let tests_per_move = per_class * (spp as f64 + 16.0) * 1.5;
        let budget = (WORK_BUDGET.0 * n as f64).min(WORK_BUDGET.1);
        s.moves = ((budget / tests_per_move) as usize).clamp(1, MOVES_PER_PIXEL * classes);
        s
    }

    /// Random straight edges, each through a random point of one pixel class in turn (so every
    /// class is the centre of as many edges), at a random angle; in more than two dimensions
    /// each moving dimension shifts the edge with probability ½ (by up to [`MAX_SHIFT`] pixels,
    /// or [`WIDE`]'s share of the edges by up to its far shift).
    fn lay_edges(&mut self, edges: usize, wide: (f64, f64), mut rng: Stream) {
        let [cx, cy] = self.cells;
        let moving = self.dims.saturating_sub(2).min(MOVING_DIMS);
        // quadrature points of the moving dimensions: the first Sobol' points, centred
        let quad: Vec<[f64; MOVING_DIMS]> = (0..SHIFT_POINTS)
            .map(|k| {
                let mut q = [0.5; MOVING_DIMS];
                for (j, v) in q.iter_mut().enumerate() {
                    let bits = sobol_bits(&directions(j), k);
                    *v = bits as f64 / 4_294_967_296.0 + 0.5 / SHIFT_POINTS as f64;
                }
                q
            })
            .collect();
        for e in 0..edges {
            let class = e % (cx * cy);
            let (ci, cj) = ((class % cx) as i64, (class / cx) as i64);
            // a third of the edges axis-aligned: drawings and meshes are full of them
            let turn = if e % 3 == 2 {
                (rng.below(4) as f64) * 0.25
            } else {
                rng.next_f64()
            };
            let theta = std::f64::consts::TAU * turn;
            let n = [theta.cos(), theta.sin()];
            let centre = [rng.next_f64(), rng.next_f64()];
            let mut shift = [0.0f64; MOVING_DIMS];
            // (a one-pixel tile has no neighbours to stratify with: no wide edges, whose
            // many crossings would make its search several times slower for nothing)
            let reach = if cx * cy > 1 && moving > 0 && rng.next_f64() < wide.0 {
                wide.1
            } else {
                MAX_SHIFT
            };
            for a in shift.iter_mut().take(moving) {
                if rng.next_f64() < 0.5 {
                    *a = reach * (2.0 * rng.next_f64() - 1.0);
                }
            }
            let sweep: f64 = shift.iter().map(|a| a.abs()).sum::<f64>() * 0.5;
            let still = sweep == 0.0;
            for dy in -REACH..=REACH {
                for dx in -REACH..=REACH {
                    // the edge n·(x − centre) < 0, x in window pixel (dx, dy) at u + (dx, dy)
                    let c = n[0] * (centre[0] - dx as f64) + n[1] * (centre[1] - dy as f64);
                    let mid = n[0] * 0.5 + n[1] * 0.5;
                    if (c - mid).abs() >= std::f64::consts::FRAC_1_SQRT_2 + sweep {
                        continue; // the pixel lies on one side: no error whatever its samples
                    }
                    let area = if still {
                        covered_area(n, c)
                    } else {
                        quad.iter()
                            .map(|q| {
                                let g: f64 =
                                    (0..MOVING_DIMS).map(|j| shift[j] * (q[j] - 0.5)).sum();
                                covered_area(n, c + g)
                            })
                            .sum::<f64>()
                            / quad.len() as f64
                    };
                    if still && (area == 0.0 || area == 1.0) {
                        continue;
                    }
                    let qx = (ci + dx).rem_euclid(cx as i64) as usize;
                    let qy = (cj + dy).rem_euclid(cy as i64) as usize;
                    self.crossings.push(Crossing {
                        class: (qy * cx + qx) as u32,
                        at: [dx as i8, dy as i8],
                        n: [n[0] as f32, n[1] as f32],
                        c: c as f32,
                        shift: shift.map(|a| a as f32),
                        area: area as f32,
                    });
                    self.edge_of.push(e as u32);
                }
            }
            self.by_edge.push(self.crossings.len());
        }
    }

    /// The coordinates the search tests of the spp samples of scrambling `key`.
    fn positions(&self, key: u64, out: &mut Vec<Sample>) {
        out.clear();
        for k in 0..self.spp as u64 {
            let mut p = [0.5f32; 2 + MOVING_DIMS];
            for (j, v) in self.dirs.iter().enumerate() {
                p[j] = owen_scramble(sobol_bits(v, k), key, j as u64) as f32;
            }
            out.push(p);
        }
    }

    /// Error of the samples `pts` on crossing `x`.
    #[inline]
    fn error(x: &Crossing, pts: &[Sample]) -> f32 {
        let hits = pts
            .iter()
            .filter(|p| {
                let g = x.shift[0] * (p[2] - 0.5)
                    + x.shift[1] * (p[3] - 0.5)
                    + x.shift[2] * (p[4] - 0.5);
                x.n[0] * p[0] + x.n[1] * p[1] - g < x.c
            })
            .count();
        hits as f32 / pts.len() as f32 - x.area
    }

    /// A(p − q) of two crossings of one edge.
    #[inline]
    fn weight(&self, a: &Crossing, b: &Crossing) -> f64 {
        let r = 2 * RADIUS;
        let (dx, dy) = ((a.at[0] - b.at[0]) as i64, (a.at[1] - b.at[1]) as i64);
        if dx.abs() > r || dy.abs() > r {
            return 0.0;
        }
        self.acf[(dx + r) as usize] * self.acf[(dy + r) as usize]
    }

    /// The key of draw `t` for pixel class `c`.
    fn key(&self, c: usize, t: u64) -> u64 {
        hash4(self.seed, KEY_STREAM, c as u64, t)
    }

    fn run(&self, watch: &Watch) -> Result<Vec<f64>> {
        Ok(self.search(watch)?.0)
    }

    #[cfg(test)]
    fn run_energy(&self) -> (f64, f64) {
        let (_, e0, e1) = self.search(Watch::none()).unwrap();
        (e0, e1)
    }

    /// The energy of a tile's pattern (row-major, `self.dims` wide) on these edges: its
    /// points binned into the pixels of the tile.
    fn energy_of_pattern(&self, p: &[f64]) -> f64 {
        self.energy(&self.sets_of_pattern(p))
    }

    /// The per-class sample sets of a tile's pattern (row-major, `self.dims` wide).
    fn sets_of_pattern(&self, p: &[f64]) -> Vec<Vec<Sample>> {
        let [cx, cy] = self.cells;
        let mut pts: Vec<Vec<Sample>> = vec![Vec::new(); cx * cy];
        for q in p.chunks(self.dims) {
            let (x, y) = (q[0] * cx as f64, q[1] * cy as f64);
            let mut s = [0.5f32; 2 + MOVING_DIMS];
            s[0] = x.fract() as f32;
            s[1] = y.fract() as f32;
            for j in 2..self.dims.min(2 + MOVING_DIMS) {
                s[j] = q[j] as f32;
            }
            pts[y as usize * cx + x as usize].push(s);
        }
        pts
    }

    /// The errors of every crossing of these edges under a tile's pattern.
    #[cfg(test)]
    fn errors_of_pattern(&self, p: &[f64]) -> Vec<f32> {
        let pts = self.sets_of_pattern(p);
        self.crossings
            .iter()
            .map(|x| Self::error(x, &pts[x.class as usize]))
            .collect()
    }

    /// The weight of the squared pixel errors, relative to A(0).
    fn pixel_weight(&self) -> f64 {
        PIXEL_WEIGHT[usize::from(self.dims > 2)]
    }

    /// The energy of per-class sample sets `pts` on these edges.
    fn energy(&self, pts: &[Vec<Sample>]) -> f64 {
        let err: Vec<f32> = self
            .crossings
            .iter()
            .map(|x| Self::error(x, &pts[x.class as usize]))
            .collect();
        self.energy_of(&err)
    }

    fn energy_of(&self, err: &[f32]) -> f64 {
        let lambda = self.pixel_weight() * self.acf[2 * RADIUS as usize].powi(2);
        let mut sum = 0.0;
        for e in 0..self.by_edge.len() - 1 {
            let r = self.by_edge[e]..self.by_edge[e + 1];
            for i in r.clone() {
                let ei = err[i] as f64;
                sum += lambda * ei * ei;
                for j in r.clone() {
                    sum += ei * err[j] as f64 * self.weight(&self.crossings[i], &self.crossings[j]);
                }
            }
        }
        sum
    }

    /// The points, and the energy before and after the search.
    fn search(&self, watch: &Watch) -> Result<(Vec<f64>, f64, f64)> {
        let classes = self.by_class.len() - 1;
        let lambda = self.pixel_weight() * self.acf[2 * RADIUS as usize].powi(2);
        let mut full: Vec<Vec<f64>> = match self.net_start() {
            Some(f) => f,
            None => (0..classes)
                .map(|c| self.local_points(self.key(c, 0)))
                .collect(),
        };
        let mut pts: Vec<Vec<Sample>> = full.iter().map(|f| self.samples_of(f)).collect();
        let mut err: Vec<f32> = self
            .crossings
            .iter()
            .map(|x| Self::error(x, &pts[x.class as usize]))
            .collect();
        let e0 = self.energy_of(&err);
        // moved points and the repulsion in the plane only: with more dimensions they would
        // undo the net start's joint stratification of position and time, lens or light
        let plane = self.dims == 2;
        let jitter_share = if plane { JITTER_SHARE } else { 0.0 };
        let rep0 = if plane && self.spp <= REPULSION_MAX_SPP {
            self.total_repulsion(&pts)
        } else {
            0.0
        };
        let w_rep = if rep0 > 0.0 && self.spp <= REPULSION_MAX_SPP {
            REPULSION * e0 / rep0
        } else {
            0.0
        };
        let mut rng = Stream::new(self.seed, KEY_STREAM);
        let mut delta = vec![0f32; self.crossings.len()];
        let mut changed: Vec<u32> = Vec::new();
        let mut touched: Vec<u32> = Vec::new();
        let mut marked = vec![false; self.by_edge.len()];
        let mut cand_a: Vec<Sample> = Vec::new();
        let mut cand_full: Vec<f64> = Vec::new();
        let mut cand_b: Vec<Sample> = Vec::new();
        let mut draws = vec![1u64; classes];
        // a move's cost grows with the samples of a pixel: fewer moves between checks then
        let per_check = (MOVES_PER_CHECK * 4 / self.spp.max(1)).clamp(1, MOVES_PER_CHECK);
        watch.add_work(self.moves.div_ceil(per_check) as u64);
        for step in 0..self.moves {
            if step % per_check == per_check - 1 {
                watch.advance(1)?;
            }
            let a = rng.below(classes);
            let u = rng.next_f64();
            // a fresh key for pixel a, a swap of two pixels' sets, or one point of a moved
            let kind = if u < jitter_share {
                Move::Jitter
            } else if classes > 1 && u < jitter_share + 0.5 * (1.0 - jitter_share) {
                Move::Swap
            } else {
                Move::Key
            };
            let mut b = a;
            let mut new_key_a = 0;
            match kind {
                Move::Key => {
                    new_key_a = self.key(a, draws[a]);
                    draws[a] += 1;
                    self.positions(new_key_a, &mut cand_a);
                }
                Move::Swap => {
                    b = rng.below(classes);
                    if a == b {
                        continue;
                    }
                    cand_a.clone_from(&pts[b]);
                    cand_b.clone_from(&pts[a]);
                }
                Move::Jitter => {
                    cand_full.clone_from(&full[a]);
                    self.jitter(&mut cand_full, &mut rng);
                    self.samples_into(&cand_full, &mut cand_a);
                }
            }
            let two = kind == Move::Swap;
            let mut visit = |class: usize, cand: &[Sample]| {
                for &i in &self.of_class[self.by_class[class]..self.by_class[class + 1]] {
                    let x = &self.crossings[i as usize];
                    let d = Self::error(x, cand) - err[i as usize];
                    if d != 0.0 {
                        delta[i as usize] = d;
                        changed.push(i);
                        let f = self.edge_of[i as usize];
                        if !marked[f as usize] {
                            marked[f as usize] = true;
                            touched.push(f);
                        }
                    }
                }
            };
            visit(a, &cand_a);
            if two {
                visit(b, &cand_b);
            }
            // Σ_i d_i Σ_j (2 e_j + d_j) A_ij over the changed crossings i of each edge
            let mut d_energy = 0f64;
            for &i in &changed {
                let (xi, di) = (&self.crossings[i as usize], delta[i as usize] as f64);
                let ei = err[i as usize] as f64;
                d_energy += lambda * di * (2.0 * ei + di);
                let f = self.edge_of[i as usize] as usize;
                for j in self.by_edge[f]..self.by_edge[f + 1] {
                    let w = self.weight(xi, &self.crossings[j]);
                    if w != 0.0 {
                        d_energy += di * (2.0 * err[j] as f64 + delta[j] as f64) * w;
                    }
                }
            }
            if w_rep > 0.0 {
                let d_rep = if two {
                    self.two_repulsion(&mut pts, [a, b], &mut cand_a, &mut cand_b)
                } else {
                    self.replace_repulsion(&pts, a, &cand_a)
                };
                d_energy += w_rep * d_rep;
            }
            let accept = d_energy < 0.0;
            for &i in &changed {
                if accept {
                    err[i as usize] += delta[i as usize];
                }
                delta[i as usize] = 0.0;
            }
            for &f in &touched {
                marked[f as usize] = false;
            }
            changed.clear();
            touched.clear();
            if accept {
                match kind {
                    Move::Key => {
                        full[a] = self.local_points(new_key_a);
                        std::mem::swap(&mut pts[a], &mut cand_a);
                    }
                    Move::Swap => {
                        full.swap(a, b);
                        pts.swap(a, b);
                    }
                    Move::Jitter => {
                        std::mem::swap(&mut full[a], &mut cand_full);
                        std::mem::swap(&mut pts[a], &mut cand_a);
                    }
                }
            }
        }
        let e1 = self.energy_of(&err);
        Ok((self.points(&full), e0, e1))
    }

    /// Gaussian repulsion of two samples (dx, dy) pixels apart, cut off at 1 px.
    #[inline]
    fn kernel(&self, dx: f32, dy: f32) -> f64 {
        let d2 = dx * dx + dy * dy;
        if d2 > 1.0 {
            return 0.0;
        }
        f64::from((-d2 / (2.0 * self.sigma * self.sigma)).exp())
    }

    /// Gaussian repulsion of two projections d pixels apart.
    #[inline]
    fn kernel1(&self, d: f32) -> f64 {
        f64::from((-d * d / (2.0 * self.sigma1 * self.sigma1)).exp())
    }

    /// The repulsion between `set`, placed in pixel class `c`, and the samples of the 3 × 3
    /// pixels around it (wrapped around the tile, as the tiled basis is), leaving out the
    /// classes `skip`, plus the pairs within `set`.
    fn repulsion_of(&self, pts: &[Vec<Sample>], c: usize, set: &[Sample], skip: &[usize]) -> f64 {
        let [cx, cy] = self.cells;
        let (ci, cj) = ((c % cx) as i64, (c / cx) as i64);
        let mut sum = 0.0;
        for dy in -1i64..=1 {
            for dx in -1i64..=1 {
                let q = (cj + dy).rem_euclid(cy as i64) as usize * cx
                    + (ci + dx).rem_euclid(cx as i64) as usize;
                if q != c && skip.contains(&q) {
                    continue;
                }
                let own = q == c;
                let other: &[Sample] = if own { set } else { &pts[q] };
                // a copy of the own pixel one tile away is met from both sides: half each
                let w = if own && (dx, dy) != (0, 0) { 0.5 } else { 1.0 };
                for (i, p) in set.iter().enumerate() {
                    for (j, o) in other.iter().enumerate() {
                        if own && (dx, dy) == (0, 0) && j <= i {
                            continue;
                        }
                        let (ox, oy) = (o[0] + dx as f32 - p[0], o[1] + dy as f32 - p[1]);
                        sum += w * self.kernel(ox, oy);
                        // samples of one row of pixels repel in y, of one column in x
                        if dy == 0 {
                            sum += w * PROJECTION * self.kernel1(oy);
                        }
                        if dx == 0 {
                            sum += w * PROJECTION * self.kernel1(ox);
                        }
                    }
                }
            }
        }
        sum
    }

    /// The repulsion of the whole tile, up to a factor (pairs of two classes count twice):
    /// only its ratio to the edge energy is used.
    fn total_repulsion(&self, pts: &[Vec<Sample>]) -> f64 {
        (0..pts.len())
            .map(|c| self.repulsion_of(pts, c, &pts[c], &[]))
            .sum()
    }

    /// The change of the repulsion when pixel a gets the set `cand`.
    fn replace_repulsion(&self, pts: &[Vec<Sample>], a: usize, cand: &[Sample]) -> f64 {
        self.repulsion_of(pts, a, cand, &[]) - self.repulsion_of(pts, a, &pts[a], &[])
    }

    /// The change of the repulsion when pixels a and b get the sets `ca` and `cb`.
    fn two_repulsion(
        &self,
        pts: &mut [Vec<Sample>],
        [a, b]: [usize; 2],
        ca: &mut Vec<Sample>,
        cb: &mut Vec<Sample>,
    ) -> f64 {
        let pair = |pts: &[Vec<Sample>]| {
            self.repulsion_of(pts, a, &pts[a], &[]) + self.repulsion_of(pts, b, &pts[b], &[a])
        };
        let before = pair(pts);
        std::mem::swap(&mut pts[a], ca);
        std::mem::swap(&mut pts[b], cb);
        let after = pair(pts);
        std::mem::swap(&mut pts[a], ca);
        std::mem::swap(&mut pts[b], cb);
        after - before
    }

    /// Moves one point of a pixel's local points within its cell of the spp × spp grid of
    /// strata of the position (so every stratum count of the set is kept).
    fn jitter(&self, local: &mut [f64], rng: &mut Stream) {
        let k = rng.below(self.spp);
        let s = self.spp as f64;
        let local_move = rng.next_f64() < 0.5;
        for j in 0..2 {
            let x = &mut local[k * self.dims + j];
            let cell = (*x * s).floor().min(s - 1.0);
            let mut t = *x * s - cell;
            if local_move {
                t += JITTER_STEP * (rng.next_f64() - 0.5);
                t = t.abs();
                if t >= 1.0 {
                    t = 2.0 - t;
                }
                t = t.clamp(0.0, 1.0 - 1e-9);
            } else {
                t = rng.next_f64();
            }
            *x = (cell + t) / s;
        }
    }

    /// The spp points of scrambling `key` in every dimension, in the pixel's own coordinates.
    fn local_points(&self, key: u64) -> Vec<f64> {
        let dirs: Vec<[u32; 32]> = (0..self.dims).map(directions).collect();
        let mut out = Vec::with_capacity(self.spp * self.dims);
        for k in 0..self.spp as u64 {
            for (j, v) in dirs.iter().enumerate() {
                out.push(owen_scramble(sobol_bits(v, k), key, j as u64));
            }
        }
        out
    }

    /// The coordinates the search tests of local points.
    fn samples_of(&self, local: &[f64]) -> Vec<Sample> {
        let mut out = Vec::new();
        self.samples_into(local, &mut out);
        out
    }

    fn samples_into(&self, local: &[f64], out: &mut Vec<Sample>) {
        out.clear();
        out.extend(local.chunks(self.dims).map(|q| {
            let mut s = [0.5f32; 2 + MOVING_DIMS];
            for (j, v) in s.iter_mut().enumerate().take(self.dims) {
                *v = q[j] as f32;
            }
            s
        }));
    }

    /// The start of the search in more than two dimensions where spp and the tile's sides are
    /// powers of two: the first n
    /// points of one Owen-scrambled Sobol' sequence over the whole tile, pixel by pixel. The
    /// first two dimensions form a (0, 2)-net, so every pixel holds spp points that are a
    /// (0, 2)-net of their own, and the points of neighbouring pixels are stratified together.
    fn net_start(&self) -> Option<Vec<Vec<f64>>> {
        let [cx, cy] = self.cells;
        // In the plane, fresh keys are the better start (lower energy on unseen edges and on
        // the test scenes); with moving dimensions the net's joint stratification of position
        // and time or lens over neighbouring pixels is (see docs/BENCHMARKS.md).
        let pow2 = self.spp.is_power_of_two() && cx.is_power_of_two() && cy.is_power_of_two();
        if self.dims == 2 || !pow2 {
            return None;
        }
        let dirs: Vec<[u32; 32]> = (0..self.dims).map(directions).collect();
        let key = hash4(self.seed, KEY_STREAM, u64::MAX, 0);
        let mut full = vec![Vec::with_capacity(self.spp * self.dims); cx * cy];
        for k in 0..(self.spp * cx * cy) as u64 {
            let q: Vec<f64> = dirs
                .iter()
                .enumerate()
                .map(|(j, v)| owen_scramble(sobol_bits(v, k), key, j as u64))
                .collect();
            let (x, y) = (q[0] * cx as f64, q[1] * cy as f64);
            let (i, j) = ((x as usize).min(cx - 1), (y as usize).min(cy - 1));
            let f = &mut full[j * cx + i];
            f.push(super::unit(x - i as f64));
            f.push(super::unit(y - j as f64));
            f.extend_from_slice(&q[2..]);
        }
        full.iter()
            .all(|f| f.len() == self.spp * self.dims)
            .then_some(full)
    }

    /// The pattern: pixel class by class, its spp Owen-scrambled Sobol' points in every
    /// dimension, positions mapped into the class's pixel of the tile.
    fn points(&self, full: &[Vec<f64>]) -> Vec<f64> {
        let d = self.dims;
        let [cx, cy] = self.cells;
        let mut out = Vec::with_capacity(full.len() * self.spp * d);
        for (c, local) in full.iter().enumerate() {
            let (ci, cj) = ((c % cx) as f64, (c / cx) as f64);
            for q in local.chunks(d) {
                for (j, &u) in q.iter().enumerate() {
                    out.push(match j {
                        0 => super::unit((ci + u) / cx as f64),
                        1 => super::unit((cj + u) / cy as f64),
                        _ => u,
                    });
                }
            }
        }
        out
    }
}

/// The same search in one dimension: the depth offsets of the m × m pixel classes of volume
/// slicing. The m² offsets stay one per stratum of [0, 1) (`start`, in units of the plane
/// spacing, row-major over the tile); the search swaps them between classes, keeping a swap
/// when it lowers the squared low-passed error of random surfaces: a surface at depth
/// z0 + g·(dx, dy) planes in window pixel (dx, dy) (|g| ≤ ½ plane per pixel, a random
/// direction), which a pixel at offset o sees as behind it when o ≥ frac(z) while the true
/// share of the slab behind it is 1 − frac(z).
pub(crate) fn interleaved_depth_offsets(m: usize, seed: u64, start: &[f64]) -> Vec<f64> {
    type Cache = Mutex<HashMap<(usize, u64), (Vec<f64>, Vec<f64>)>>;
    static CACHE: OnceLock<Cache> = OnceLock::new();
    let cache = CACHE.get_or_init(|| Mutex::new(HashMap::new()));
    if let Some((s, off)) = cache.lock().ok().and_then(|c| c.get(&(m, seed)).cloned()) {
        if s == start {
            return off;
        }
    }
    let off = depth_search(m, seed, start);
    if let Ok(mut c) = cache.lock() {
        if c.len() >= CACHE_SIZE {
            c.clear();
        }
        c.insert((m, seed), (start.to_vec(), off.clone()));
    }
    off
}

/// Surfaces per pixel class of the depth search, at least and at most.
const SURFACES: (usize, usize) = (512, 1 << 14);
/// Budget of offset-against-surface tests of the depth search (tens of milliseconds).
const DEPTH_BUDGET: f64 = 2.5e6;

fn depth_search(m: usize, seed: u64, start: &[f64]) -> Vec<f64> {
    let classes = m * m;
    let mut off = start.to_vec();
    if classes < 2 {
        return off;
    }
    let w = window_weights();
    let side = (2 * RADIUS + 1) as usize;
    let surfaces = (EDGES_PER_PIXEL * classes).clamp(SURFACES.0, SURFACES.1);
    // every window pixel of every surface: (class, surface, weight, frac(z))
    let mut entries: Vec<(u32, u32, f32, f32)> = Vec::with_capacity(surfaces * side * side);
    let mut rng = Stream::new(seed, 0xde7);
    for f in 0..surfaces {
        let class = f % classes;
        let (ci, cj) = ((class % m) as i64, (class / m) as i64);
        let z0 = rng.next_f64();
        let (t, r) = (std::f64::consts::TAU * rng.next_f64(), 0.5 * rng.next_f64());
        let g = [r * t.cos(), r * t.sin()];
        for dy in -RADIUS..=RADIUS {
            for dx in -RADIUS..=RADIUS {
                let z = z0 + g[0] * dx as f64 + g[1] * dy as f64;
                let q = (cj + dy).rem_euclid(m as i64) as usize * m
                    + (ci + dx).rem_euclid(m as i64) as usize;
                let k = ((dy + RADIUS) as usize) * side + (dx + RADIUS) as usize;
                entries.push((q as u32, f as u32, w[k] as f32, (z - z.floor()) as f32));
            }
        }
    }
    entries.sort_by_key(|e| (e.0, e.1));
    let by_class: Vec<usize> = (0..=classes)
        .map(|c| entries.partition_point(|e| (e.0 as usize) < c))
        .collect();
    let error = |o: f64, phi: f32| (o as f32 >= phi) as u8 as f32 - (1.0 - phi);
    let mut low = vec![0f64; surfaces];
    for e in &entries {
        low[e.1 as usize] += (e.2 * error(off[e.0 as usize], e.3)) as f64;
    }
    let mut delta = vec![0f64; surfaces];
    let mut marked = vec![false; surfaces];
    let mut touched: Vec<u32> = Vec::new();
    let budget = DEPTH_BUDGET;
    let per_move = 2.0 * (side * side * surfaces) as f64 / classes as f64;
    let moves = ((budget / per_move) as usize).clamp(1, MOVES_PER_PIXEL * classes);
    for _ in 0..moves {
        let (a, b) = (rng.below(classes), rng.below(classes));
        if a == b {
            continue;
        }
        for (c, o_new) in [(a, off[b]), (b, off[a])] {
            for e in &entries[by_class[c]..by_class[c + 1]] {
                let d = error(o_new, e.3) - error(off[c], e.3);
                if d != 0.0 {
                    let f = e.1 as usize;
                    if !marked[f] {
                        marked[f] = true;
                        touched.push(e.1);
                    }
                    delta[f] += (d * e.2) as f64;
                }
            }
        }
        let d_energy: f64 = touched
            .iter()
            .map(|&f| {
                let (l, dl) = (low[f as usize], delta[f as usize]);
                (l + dl) * (l + dl) - l * l
            })
            .sum();
        let accept = d_energy < 0.0;
        for &f in &touched {
            if accept {
                low[f as usize] += delta[f as usize];
            }
            delta[f as usize] = 0.0;
            marked[f as usize] = false;
        }
        touched.clear();
        if accept {
            off.swap(a, b);
        }
    }
    off
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_search_lowers_the_energy_of_the_edges() {
        for (spp, m) in [(4usize, 2usize), (4, 4), (16, 2)] {
            let s = Search::new(spp * m * m, 2, 5, [m, m]);
            let (before, after) = s.run_energy();
            // fresh keys are a random start; the search keeps only moves that lower it
            assert!(
                after < 0.85 * before,
                "spp {spp} tile {m}: {before} -> {after}"
            );
        }
    }

    /// The energy of the depth search, on surfaces of another seed than the search's own.
    fn depth_energy(m: usize, off: &[f64]) -> f64 {
        let w = window_weights();
        let mut rng = Stream::new(99, 1);
        let mut sum = 0.0;
        for f in 0..4000 {
            let (ci, cj) = ((f % (m * m) % m) as i64, (f % (m * m) / m) as i64);
            let z0 = rng.next_f64();
            let (t, r) = (std::f64::consts::TAU * rng.next_f64(), 0.5 * rng.next_f64());
            let mut low = 0.0;
            for (k, wk) in w.iter().enumerate() {
                let (dx, dy) = ((k % 7) as i64 - 3, (k / 7) as i64 - 3);
                let z = z0 + r * t.cos() * dx as f64 + r * t.sin() * dy as f64;
                let phi = z - z.floor();
                let q = (cj + dy).rem_euclid(m as i64) as usize * m
                    + (ci + dx).rem_euclid(m as i64) as usize;
                low += wk * (f64::from(off[q] >= phi) - (1.0 - phi));
            }
            sum += low * low;
        }
        sum / 4000.0
    }

    #[test]
    fn depth_search_keeps_the_strata_and_beats_blue_noise_offsets_on_unseen_surfaces() {
        use crate::volume::{depth_offsets, DepthOffsets};
        for m in [2usize, 4, 8] {
            let (mut blue_e, mut ibn_e) = (0.0, 0.0);
            for seed in 0..4 {
                let blue = depth_offsets(DepthOffsets::BlueNoise, m, seed).unwrap();
                let ibn = depth_offsets(DepthOffsets::InterleavedBn, m, seed).unwrap();
                let (mut a, mut b) = (blue.clone(), ibn.clone());
                a.sort_by(f64::total_cmp);
                b.sort_by(f64::total_cmp);
                assert_eq!(a, b, "a permutation of the blue-noise offsets");
                blue_e += depth_energy(m, &blue);
                ibn_e += depth_energy(m, &ibn);
            }
            assert!(
                ibn_e < blue_e,
                "tile {m}: blue noise {blue_e}, interleaved-bn {ibn_e}"
            );
        }
    }

    #[test]
    fn covered_area_matches_clipping_the_pixel() {
        use crate::raster::{clip_plane, polygon_area};
        let square = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ];
        let mut rng = Stream::new(1, 2);
        for k in 0..2000 {
            // every 4th an axis-aligned normal, the closed form's special case
            let t = if k % 4 == 0 {
                0.25 * rng.below(4) as f64
            } else {
                rng.next_f64()
            } * std::f64::consts::TAU;
            let n = [t.cos(), t.sin()];
            let c = 3.0 * rng.next_f64() - 1.5;
            let clipped =
                polygon_area(&clip_plane(&square, |v| c - n[0] * v[0] - n[1] * v[1])).abs();
            let a = covered_area(n, c);
            assert!(
                (a - clipped).abs() < 1e-9,
                "n {n:?} c {c}: {a} vs {clipped}"
            );
        }
        let r = std::f64::consts::FRAC_1_SQRT_2;
        assert!((covered_area([r, r], r) - 0.5).abs() < 1e-12);
    }

    /// The energy of per-pixel random keys (no search) on the edges of `held`.
    fn random_keys_energy(held: &Search, n: usize, d: usize, m: usize, seed: u64) -> f64 {
        let s = Search::new(n, d, seed, [m, m]);
        let start: Vec<Vec<f64>> = (0..m * m).map(|c| s.local_points(s.key(c, 0))).collect();
        held.energy_of_pattern(&s.points(&start))
    }

    /// The correlation of the errors of 4-neighbouring pixels on the edges of `held`,
    /// ρ = mean over edges of Σ_pairs e_p e_q / mean of Σ_crossings e_p² × (crossings /
    /// pairs), and its standard error: the edges are independent draws, so the ratio
    /// estimator's error follows from the spread of the per-edge residuals
    /// P_e − ρ Q_e (the delta method).
    fn neighbour_correlation(held: &Search, p: &[f64]) -> (f64, f64) {
        let err = held.errors_of_pattern(p);
        let edges = held.by_edge.len() - 1;
        let (mut pe, mut qe) = (vec![0.0; edges], vec![0.0; edges]);
        let (mut pairs, mut cross) = (0usize, 0usize);
        for e in 0..edges {
            let r = held.by_edge[e]..held.by_edge[e + 1];
            for i in r.clone() {
                qe[e] += (err[i] as f64).powi(2);
                cross += 1;
                for j in r.clone() {
                    let (a, b) = (held.crossings[i].at, held.crossings[j].at);
                    let d = ((a[0] - b[0]) as i32).abs() + ((a[1] - b[1]) as i32).abs();
                    if d == 1 {
                        pe[e] += 0.5 * err[i] as f64 * err[j] as f64; // each pair seen twice
                        pairs += 1;
                    }
                }
            }
        }
        let n = edges as f64;
        let scale = cross as f64 / (pairs as f64 / 2.0);
        let (mp, mq) = (pe.iter().sum::<f64>() / n, qe.iter().sum::<f64>() / n);
        let rho = mp / mq;
        let var = pe
            .iter()
            .zip(&qe)
            .map(|(p, q)| (p - rho * q).powi(2))
            .sum::<f64>()
            / (n - 1.0);
        (rho * scale, (var / n).sqrt() / mq * scale)
    }

    #[test]
    fn neighbouring_pixels_have_anti_correlated_errors_on_unseen_edges() {
        // Fresh keys scramble every pixel independently and without bias: over patterns,
        // their neighbour correlation has mean 0 (one pattern's is not 0: its 16 pixels are
        // one draw). The searched patterns' must lie below by more than the spread of the
        // paired differences allows by chance.
        let (spp, m) = (4usize, 4usize);
        let n = spp * m * m;
        let seeds = 6u64;
        let (mut fresh, mut diff) = (Vec::new(), Vec::new());
        for seed in 0..seeds {
            let held = Search::new(n, 2, 2000 + seed, [m, m]);
            let s = Search::new(n, 2, seed, [m, m]);
            let start: Vec<Vec<f64>> = (0..m * m).map(|c| s.local_points(s.key(c, 0))).collect();
            let (r0, _) = neighbour_correlation(&held, &s.points(&start));
            let (r1, se1) = neighbour_correlation(&held, &s.run(Watch::none()).unwrap());
            eprintln!("seed {seed}: fresh {r0:.4}, searched {r1:.4} ± {se1:.4}");
            fresh.push(r0);
            diff.push(r1 - r0);
        }
        let mean_sd = |v: &[f64]| {
            let k = v.len() as f64;
            let mu = v.iter().sum::<f64>() / k;
            let var = v.iter().map(|x| (x - mu).powi(2)).sum::<f64>() / (k - 1.0);
            (mu, (var / k).sqrt())
        };
        let (f, sf) = mean_sd(&fresh);
        let (d, sd) = mean_sd(&diff);
        eprintln!("fresh {f:.4} ± {sf:.4}, searched − fresh {d:.4} ± {sd:.4}");
        assert!(f.abs() < 4.0 * sf, "fresh keys: {f} ± {sf}");
        assert!(d + 4.0 * sd < 0.0, "searched − fresh: {d} ± {sd}");
    }

    /// The mean number of distinct strata of height 1 / (2 spp) that the y of two pixels
    /// side by side occupy (the x of two pixels one above the other), over all such pairs.
    fn complementary_strata(p: &[f64], spp: usize, m: usize) -> f64 {
        let sets = Search::new(p.len() / 2, 2, 0, [m, m]).sets_of_pattern(p);
        let mut sum = 0usize;
        for c in 0..m * m {
            let (i, j) = (c % m, c / m);
            for (o, axis) in [((j * m + (i + 1) % m), 1), ((((j + 1) % m) * m + i), 0)] {
                let mut seen = vec![false; 2 * spp];
                for q in sets[c].iter().chain(&sets[o]) {
                    seen[(q[axis] * (2 * spp) as f32) as usize] = true;
                }
                sum += seen.iter().filter(|&&v| v).count();
            }
        }
        sum as f64 / (2 * m * m) as f64
    }

    #[test]
    fn neighbouring_pixels_take_complementary_strata() {
        // Fresh keys: each pixel has one y per 1/spp stratum, and within it the halves of
        // two pixels are independent fair coins, so a pair occupies spp + spp/2 of the 2 spp
        // finer strata on average (variance spp/4 a pair). The search must do better by
        // more than that spread allows by chance.
        let (spp, m) = (4usize, 4usize);
        let seeds = 4u64;
        let (mut fresh, mut searched) = (0.0, 0.0);
        for seed in 0..seeds {
            let s = Search::new(spp * m * m, 2, seed, [m, m]);
            let start: Vec<Vec<f64>> = (0..m * m).map(|c| s.local_points(s.key(c, 0))).collect();
            fresh += complementary_strata(&s.points(&start), spp, m) / seeds as f64;
            let p = s.run(Watch::none()).unwrap();
            searched += complementary_strata(&p, spp, m) / seeds as f64;
        }
        // pairs overlap (every pixel is in four), so the error of the mean is taken as if
        // only a quarter of them were independent
        let pairs = (2 * m * m) as f64 * seeds as f64 / 4.0;
        let se = (spp as f64 / 4.0 / pairs).sqrt();
        let expect = 1.5 * spp as f64;
        eprintln!("fresh {fresh:.3}, searched {searched:.3}, expected {expect} ± {se:.3}");
        assert!((fresh - expect).abs() < 4.0 * se, "fresh keys {fresh}");
        assert!(searched > expect + 4.0 * se, "searched {searched}");
    }

    #[test]
    fn the_search_lowers_the_low_passed_error_of_unseen_edges() {
        // edges of other seeds than the searches' own; 4 searches each, against fresh keys
        for (spp, m, d) in [(4usize, 4usize, 2usize), (16, 2, 3)] {
            let n = spp * m * m;
            let (mut searched, mut random) = (0.0, 0.0);
            for seed in 0..4 {
                let held = Search::new(n, d, 1000 + seed, [m, m]);
                let p = Search::new(n, d, seed, [m, m]).run(Watch::none()).unwrap();
                searched += held.energy_of_pattern(&p);
                random += random_keys_energy(&held, n, d, m, seed);
            }
            // measured: 0.71 (spp 4, tile 4) and 0.90 (spp 16, tile 2, moving edges)
            assert!(
                searched < 0.92 * random,
                "spp {spp} tile {m} dims {d}: {searched} against {random}"
            );
        }
    }

    #[test]
    fn wide_edges_keep_the_moving_dimensions_stratified_across_pixels() {
        // held-out edges that all move far (wide penumbrae, 4-D as for soft shadows): the search with
        // its share of wide edges against the same search without them, which trades the
        // start's joint stratification of neighbouring pixels for lower error on narrow edges
        for (spp, m) in [(4usize, 2usize), (4, 4)] {
            let n = spp * m * m;
            let (mut with, mut without) = (0.0, 0.0);
            for seed in 0..2 {
                let held = Search::with_wide(n, 4, 1000 + seed, [m, m], (1.0, WIDE.1));
                let p = Search::new(n, 4, seed, [m, m]).run(Watch::none()).unwrap();
                let q = Search::with_wide(n, 4, seed, [m, m], (0.0, WIDE.1))
                    .run(Watch::none())
                    .unwrap();
                with += held.energy_of_pattern(&p);
                without += held.energy_of_pattern(&q);
            }
            // measured: 0.60 (tile 2) and 0.74 (tile 4)
            assert!(
                with < 0.85 * without,
                "spp {spp} tile {m}: {with} with wide edges, {without} without"
            );
        }
    }
}
