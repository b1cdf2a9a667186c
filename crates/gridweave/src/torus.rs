//! A uniform cell grid on the unit torus [0,1)^d for nearest-neighbour queries with
//! wrap-around distances. Used by the relaxations (Lloyd, FPO) and by the measures.

/// Wrapped difference a − b on the unit circle, in [−0.5, 0.5).
#[inline]
pub(crate) fn wrap(d: f64) -> f64 {
    d - (d + 0.5).floor()
}

/// Squared toroidal distance between two points of dimension `a.len()`.
#[inline]
pub(crate) fn dist2(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| wrap(x - y).powi(2)).sum()
}

pub(crate) struct TorusGrid {
    d: usize,
    c: usize,
    cells: Vec<Vec<u32>>,
    pts: Vec<f64>,
}

impl TorusGrid {
    /// Builds a grid over `pts` (n × d, row-major) with about `per_cell` points a cell.
    pub(crate) fn new(pts: &[f64], d: usize, per_cell: f64) -> Self {
        let n = pts.len() / d;
        let mut g = TorusGrid::empty(n, d, per_cell);
        for i in 0..n {
            g.insert(i, &pts[i * d..(i + 1) * d]);
        }
        g
    }

    /// A grid sized for `n` points of which none is inserted yet.
    pub(crate) fn empty(n: usize, d: usize, per_cell: f64) -> Self {
        let c = ((n as f64 / per_cell).powf(1.0 / d as f64).floor() as usize).clamp(1, 1 << 12);
        let total = c.pow(d as u32);
        TorusGrid {
            d,
            c,
            cells: vec![Vec::new(); total],
            pts: vec![0.0; n * d],
        }
    }

    /// Inserts point `i` (not yet in the grid) at `p`.
    pub(crate) fn insert(&mut self, i: usize, p: &[f64]) {
        let cell = self.cell_of(p);
        self.cells[cell].push(i as u32);
        let d = self.d;
        self.pts[i * d..(i + 1) * d].copy_from_slice(p);
    }

    pub(crate) fn point(&self, i: usize) -> &[f64] {
        &self.pts[i * self.d..(i + 1) * self.d]
    }

    fn coord(&self, x: f64) -> usize {
        ((x.rem_euclid(1.0) * self.c as f64) as usize).min(self.c - 1)
    }

    fn cell_of(&self, p: &[f64]) -> usize {
        p.iter()
            .rev()
            .fold(0, |acc, &x| acc * self.c + self.coord(x))
    }

    /// Moves point `i` to `p` (already wrapped into [0,1)).
    pub(crate) fn move_point(&mut self, i: usize, p: &[f64]) {
        let old = self.cell_of(self.point(i));
        let new = self.cell_of(p);
        if old != new {
            let cell = &mut self.cells[old];
            if let Some(pos) = cell.iter().position(|&j| j as usize == i) {
                cell.swap_remove(pos);
            }
            self.cells[new].push(i as u32);
        }
        let d = self.d;
        self.pts[i * d..(i + 1) * d].copy_from_slice(p);
    }

    /// Calls `f(j)` for every point in the cells within Chebyshev cell distance `r` of the
    /// cell of `q` (each cell once, even when the ring wraps around the torus).
    fn for_ring(&self, q: &[f64], r: usize, exact_ring: bool, f: &mut impl FnMut(usize)) {
        let d = self.d;
        let c = self.c as isize;
        let base: Vec<isize> = q.iter().map(|&x| self.coord(x) as isize).collect();
        let span = (2 * r + 1).min(self.c);
        let lo = if 2 * r + 1 > self.c { 0 } else { -(r as isize) };
        let mut off = vec![0usize; d];
        loop {
            let offs = off.iter().map(|&o| o as isize + lo);
            let on_ring =
                !exact_ring || span < 2 * r + 1 || offs.clone().any(|o| o.unsigned_abs() == r);
            if on_ring {
                let mut cell = 0isize;
                for (k, o) in offs.enumerate().rev() {
                    let coord = if span < 2 * r + 1 {
                        o - lo
                    } else {
                        (base[k] + o).rem_euclid(c)
                    };
                    cell = cell * c + coord;
                }
                for &j in &self.cells[cell as usize] {
                    f(j as usize);
                }
            }
            // odometer over span^d cells
            let mut k = 0;
            loop {
                if k == d {
                    return;
                }
                off[k] += 1;
                if off[k] < span {
                    break;
                }
                off[k] = 0;
                k += 1;
            }
        }
    }

    /// Nearest point to `q` other than `exclude`: (index, squared toroidal distance).
    pub(crate) fn nearest(&self, q: &[f64], exclude: Option<usize>) -> Option<(usize, f64)> {
        let h = 1.0 / self.c as f64;
        let mut best: Option<(usize, f64)> = None;
        let mut r = 0;
        loop {
            let full = 2 * r + 1 >= self.c;
            self.for_ring(q, r, !full, &mut |j| {
                if Some(j) == exclude {
                    return;
                }
                let d2 = dist2(q, self.point(j));
                if best.is_none_or(|(_, b)| d2 < b) {
                    best = Some((j, d2));
                }
            });
            if full {
                return best;
            }
            // Every point not yet seen lies at least r·h away.
            if let Some((_, b)) = best {
                let bound = r as f64 * h;
                if bound * bound >= b {
                    return best;
                }
            }
            r += 1;
        }
    }

    /// Calls `f(j, delta)` for every point j ≠ exclude within toroidal distance `radius` of
    /// `q`, with `delta` the wrapped vector from q to point j.
    pub(crate) fn within(
        &self,
        q: &[f64],
        radius: f64,
        exclude: Option<usize>,
        f: &mut impl FnMut(usize, &[f64]),
    ) {
        let r = (radius * self.c as f64).ceil() as usize;
        let mut delta = vec![0.0; self.d];
        let r2 = radius * radius;
        self.for_ring(q, r, false, &mut |j| {
            if Some(j) == exclude {
                return;
            }
            let p = self.point(j);
            let mut s = 0.0;
            for k in 0..self.d {
                delta[k] = wrap(p[k] - q[k]);
                s += delta[k] * delta[k];
            }
            if s <= r2 {
                f(j, &delta);
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::uniform;

    #[test]
    fn nearest_matches_brute_force() {
        for d in 2..4 {
            let n = 500;
            let pts: Vec<f64> = (0..n * d)
                .map(|i| uniform(1, d as u64, i as u64, 0))
                .collect();
            let g = TorusGrid::new(&pts, d, 2.0);
            for q in 0..200 {
                let qp: Vec<f64> = (0..d).map(|k| uniform(2, q, k as u64, 0)).collect();
                let (_, b) = g.nearest(&qp, None).unwrap();
                let brute = (0..n)
                    .map(|j| dist2(&qp, &pts[j * d..j * d + d]))
                    .fold(f64::MAX, f64::min);
                assert_eq!(b, brute);
            }
        }
    }
}
