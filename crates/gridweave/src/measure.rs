//! Spatial measures of point sets: toroidal nearest-neighbour distances (psa's δ_X and δ̄_X)
//! and the closed-form L2 discrepancies.
use crate::error::{invalid, Result};
use crate::layout::Tile;
use crate::pattern::BasisPattern;
use crate::torus::TorusGrid;
use rayon::prelude::*;

pub use crate::pattern::hex_distance;

/// Toroidal distance from each point to its nearest other point, in the first `dims`
/// coordinates of an n × stride row-major array.
pub fn nearest_distances(points: &[f64], stride: usize, dims: usize) -> Result<Vec<f64>> {
    if stride == 0 || !points.len().is_multiple_of(stride) || dims == 0 || dims > stride {
        return Err(invalid(
            "nearest_distances needs an n × d array and 1 ≤ dims ≤ d",
        ));
    }
    let n = points.len() / stride;
    if n < 2 {
        return Err(invalid(
            "nearest-neighbour distances need at least 2 points",
        ));
    }
    let sub: Vec<f64> = (0..n)
        .flat_map(|i| points[i * stride..i * stride + dims].to_vec())
        .collect();
    let grid = TorusGrid::new(&sub, dims, 2.0);
    Ok((0..n)
        .into_par_iter()
        .map(|i| {
            grid.nearest(&sub[i * dims..(i + 1) * dims], Some(i))
                .map_or(0.0, |(_, d2)| d2.sqrt())
        })
        .collect())
}

/// psa's normalized global and average minimum distance (δ_X, δ̄_X) of the first two
/// dimensions: toroidal distances over the hexagonal packing distance √(2/(√3·N)).
pub fn min_distances(p: &BasisPattern) -> Result<(f64, f64)> {
    let nn = nearest_distances(p.as_slice(), p.dims(), 2)?;
    let h = hex_distance(nn.len());
    let min = nn.iter().copied().fold(f64::MAX, f64::min) / h;
    let avg = nn.iter().sum::<f64>() / nn.len() as f64 / h;
    Ok((min, avg))
}

/// How far a basis pattern is from repeating itself one pixel over on its tile: the mean,
/// over points, of the toroidal distance from the point shifted by one pixel (1/Tx or 1/Ty in
/// tile units) to the nearest point of the pattern, over the hexagonal distance; the smaller of
/// the two shifts. 0 means every pixel of the tile holds the same sub-pattern (an accumulation
/// buffer in disguise); blue noise gives about 0.5. Tiles narrower than 2 pixels give infinity.
pub fn pixel_shift_symmetry(p: &BasisPattern, tile: Tile) -> f64 {
    let n = p.len();
    if n < 2 {
        return f64::INFINITY;
    }
    let pts: Vec<f64> = (0..n)
        .flat_map(|i| [p.point(i)[0], p.point(i)[1]])
        .collect();
    let grid = TorusGrid::new(&pts, 2, 2.0);
    let h = hex_distance(n);
    let mut best = f64::INFINITY;
    for (dx, dy) in [(1.0 / tile.tx, 0.0), (0.0, 1.0 / tile.ty)] {
        if dx * 2.0 > 1.0 || dy * 2.0 > 1.0 {
            continue;
        }
        let sum: f64 = (0..n)
            .map(|i| {
                let q = [
                    (pts[2 * i] + dx).rem_euclid(1.0),
                    (pts[2 * i + 1] + dy).rem_euclid(1.0),
                ];
                grid.nearest(&q, None).map_or(0.0, |(_, d2)| d2.sqrt())
            })
            .sum();
        best = best.min(sum / n as f64 / h);
    }
    best
}

fn check(points: &[f64], dims: usize) -> Result<usize> {
    if dims == 0 || points.is_empty() || !points.len().is_multiple_of(dims) {
        return Err(invalid("a discrepancy needs a non-empty n × d array"));
    }
    Ok(points.len() / dims)
}

/// Pair sum Σ_i Σ_j f(x_i, x_j) computed row-parallel in a fixed order.
fn pair_sum(points: &[f64], d: usize, f: impl Fn(&[f64], &[f64]) -> f64 + Sync) -> f64 {
    let n = points.len() / d;
    let rows: Vec<f64> = (0..n)
        .into_par_iter()
        .map(|i| {
            let xi = &points[i * d..(i + 1) * d];
            (0..n).map(|j| f(xi, &points[j * d..(j + 1) * d])).sum()
        })
        .collect();
    rows.iter().sum()
}

/// L2-star discrepancy by Warnock's formula (the square root of the squared discrepancy).
pub fn l2_star(points: &[f64], d: usize) -> Result<f64> {
    let n = check(points, d)? as f64;
    let t1 = 3f64.powi(-(d as i32));
    let t2: f64 = points
        .chunks(d)
        .map(|x| x.iter().map(|v| 1.0 - v * v).product::<f64>())
        .sum();
    let t3 = pair_sum(points, d, |a, b| {
        a.iter().zip(b).map(|(x, y)| 1.0 - x.max(*y)).product()
    });
    let d2 = t1 - 2f64.powi(1 - d as i32) / n * t2 + t3 / (n * n);
    Ok(d2.max(0.0).sqrt())
}

/// Centered L2 discrepancy (Hickernell 1998), square root of the closed form.
pub fn centered_l2(points: &[f64], d: usize) -> Result<f64> {
    let n = check(points, d)? as f64;
    let t1 = (13.0f64 / 12.0).powi(d as i32);
    let t2: f64 = points
        .chunks(d)
        .map(|x| {
            x.iter()
                .map(|v| {
                    let a = (v - 0.5).abs();
                    1.0 + 0.5 * a - 0.5 * a * a
                })
                .product::<f64>()
        })
        .sum();
    let t3 = pair_sum(points, d, |a, b| {
        a.iter()
            .zip(b)
            .map(|(x, y)| 1.0 + 0.5 * (x - 0.5).abs() + 0.5 * (y - 0.5).abs() - 0.5 * (x - y).abs())
            .product()
    });
    let d2 = t1 - 2.0 / n * t2 + t3 / (n * n);
    Ok(d2.max(0.0).sqrt())
}
