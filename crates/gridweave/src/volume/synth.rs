//! Synthetic volumes that need no file: Marschner–Lobb and a 3-D head phantom.
use super::Volume;
use crate::error::{invalid, Result};
use rayon::prelude::*;
use std::f64::consts::PI;

/// Largest side of a synthetic volume.
const MAX_SIDE: usize = 1024;

fn side(n: usize) -> Result<usize> {
    if !(2..=MAX_SIDE).contains(&n) {
        return Err(invalid(format!(
            "a synthetic volume side must be between 2 and {MAX_SIDE}, got {n}"
        )));
    }
    Ok(n)
}

/// Fills an n³ volume over [−1, 1]³ (voxel centres at −1 + 2i/(n − 1)) with `f`, spacing 1;
/// with `supersample`, each voxel is the average of `f` at 2 × 2 × 2 points ±¼ voxel around
/// its centre (a box prefilter for signals with sharp edges).
fn fill(n: usize, supersample: bool, f: impl Fn(f64, f64, f64) -> f64 + Sync) -> Result<Volume> {
    let n = side(n)?;
    let h = 2.0 / (n - 1) as f64;
    let c = |i: usize| -1.0 + h * i as f64;
    let mut data = vec![0.0f32; n * n * n];
    data.par_chunks_mut(n * n)
        .enumerate()
        .for_each(|(k, slab)| {
            for j in 0..n {
                for i in 0..n {
                    let (x, y, z) = (c(i), c(j), c(k));
                    let v = if supersample {
                        let q = 0.25 * h;
                        let mut s = 0.0;
                        for (dx, dy, dz) in (0..8).map(|b| {
                            let sg = |bit: usize| if b >> bit & 1 == 1 { q } else { -q };
                            (sg(0), sg(1), sg(2))
                        }) {
                            s += f(x + dx, y + dy, z + dz);
                        }
                        s / 8.0
                    } else {
                        f(x, y, z)
                    };
                    slab[j * n + i] = v.clamp(0.0, 1.0) as f32;
                }
            }
        });
    Volume::new([n, n, n], [1.0; 3], data)
}

/// The Marschner–Lobb test signal (Marschner and Lobb 1994, "An evaluation of reconstruction
/// filters for volume rendering"), α = 0.25, f_M = 6, sampled on n³ points of [−1, 1]³
/// (the classic size is 41³). Values lie in [0, 1].
pub fn marschner_lobb(n: usize) -> Result<Volume> {
    const ALPHA: f64 = 0.25;
    const FM: f64 = 6.0;
    fill(n, false, |x, y, z| {
        let r = (x * x + y * y).sqrt();
        let rho_r = (2.0 * PI * FM * (PI * r / 2.0).cos()).cos();
        (1.0 - (PI * z / 2.0).sin() + ALPHA * (1.0 + rho_r)) / (2.0 * (1.0 + ALPHA))
    })
}

/// Ellipsoids (value, semi-axes a b c, centre x y z, rotation about z in degrees) of the
/// modified 3-D Shepp–Logan phantom (Shepp and Logan 1974; the 3-D extension of Kak and
/// Slaney 1988, with Toft's higher-contrast values).
const ELLIPSOIDS: [[f64; 8]; 10] = [
    [1.0, 0.69, 0.92, 0.81, 0.0, 0.0, 0.0, 0.0],
    [-0.8, 0.6624, 0.874, 0.78, 0.0, -0.0184, 0.0, 0.0],
    [-0.2, 0.11, 0.31, 0.22, 0.22, 0.0, 0.0, -18.0],
    [-0.2, 0.16, 0.41, 0.28, -0.22, 0.0, 0.0, 18.0],
    [0.1, 0.21, 0.25, 0.41, 0.0, 0.35, -0.15, 0.0],
    [0.1, 0.046, 0.046, 0.05, 0.0, 0.1, 0.25, 0.0],
    [0.1, 0.046, 0.046, 0.05, 0.0, -0.1, 0.25, 0.0],
    [0.1, 0.046, 0.023, 0.05, -0.08, -0.605, 0.0, 0.0],
    [0.1, 0.023, 0.023, 0.02, 0.0, -0.606, 0.0, 0.0],
    [0.1, 0.023, 0.046, 0.02, 0.06, -0.605, 0.0, 0.0],
];

/// A 3-D head phantom in the spirit of Shepp–Logan: a skull shell (value 1), brain (0.2),
/// two dark ventricles and small brighter features, on n³ points of [−1, 1]³. The z axis runs
/// from the chin (−1) to the top of the head (+1); y from back to front. Each voxel averages
/// 2 × 2 × 2 point samples, so the thin skull does not alias away at small n.
pub fn phantom(n: usize) -> Result<Volume> {
    fill(n, true, |x, y, z| {
        let mut v = 0.0;
        for e in &ELLIPSOIDS {
            let (a, b, c) = (e[1], e[2], e[3]);
            let (dx, dy, dz) = (x - e[4], y - e[5], z - e[6]);
            let (s, co) = e[7].to_radians().sin_cos();
            let (rx, ry) = (co * dx + s * dy, -s * dx + co * dy);
            if (rx / a).powi(2) + (ry / b).powi(2) + (dz / c).powi(2) <= 1.0 {
                v += e[0];
            }
        }
        v
    })
}
