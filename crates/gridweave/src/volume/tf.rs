//! Transfer functions: piecewise-linear RGBA over the normalised value, with opacity
//! correction for the sample spacing.
use crate::error::{invalid, Result};
use std::sync::Mutex;

/// Entries of a transfer function's lookup table over [0, 1].
pub const LUT_SIZE: usize = 4096;

/// Largest opacity a control point may give: an opacity of exactly 1 has infinite extinction.
const MAX_ALPHA: f32 = 0.999_999;

/// A piecewise-linear map from the normalised value v ∈ [0, 1] to (r, g, b, α).
///
/// α is the opacity of one sample at the reference distance (the volume's smallest voxel
/// spacing); a sample at distance Δ gets α′ = 1 − (1 − α)^(Δ / reference), so the image does
/// not depend on the number of planes except through the discretization. Colours are
/// emission, composited premultiplied.
#[derive(Clone, Debug, PartialEq)]
pub struct TransferFunction {
    points: Vec<[f32; 5]>,
}

impl TransferFunction {
    /// Control points (v, r, g, b, α), v strictly increasing in [0, 1], every component in [0, 1].
    /// Values below the first point take its colour, above the last the last one's.
    pub fn new(points: Vec<[f32; 5]>) -> Result<Self> {
        if points.is_empty() {
            return Err(invalid(
                "a transfer function needs at least one control point",
            ));
        }
        for (i, p) in points.iter().enumerate() {
            if let Some(c) = p.iter().find(|c| !(0.0..=1.0).contains(*c)) {
                return Err(invalid(format!(
                    "transfer-function point {i} has component {c}; every value, colour and opacity must lie in [0, 1]"
                )));
            }
            if i > 0 && p[0] <= points[i - 1][0] {
                return Err(invalid(format!(
                    "transfer-function values must increase: point {i} has {} after {}",
                    p[0],
                    points[i - 1][0]
                )));
            }
        }
        Ok(TransferFunction { points })
    }

    /// A constant colour and opacity for every value.
    pub fn constant(rgba: [f32; 4]) -> Result<Self> {
        TransferFunction::new(vec![[0.0, rgba[0], rgba[1], rgba[2], rgba[3]]])
    }

    /// Names of the presets.
    pub const PRESETS: [&'static str; 5] =
        ["ct-bone", "ct-skin-bone", "mr-head", "mlobb", "phantom"];

    /// A preset by name: `ct-bone`, `ct-skin-bone`, `mr-head`, `mlobb`, `phantom`.
    pub fn preset(name: &str) -> Result<Self> {
        let p: Vec<[f32; 5]> = match name.trim().to_ascii_lowercase().as_str() {
            // CT normalised by its range (CThead: 0–3272; soft tissue near 0.32, bone above 0.4).
            "ct-bone" => vec![
                [0.0, 0.0, 0.0, 0.0, 0.0],
                [0.38, 0.9, 0.85, 0.75, 0.0],
                [0.45, 1.0, 0.95, 0.85, 0.04],
                [1.0, 1.0, 1.0, 0.95, 0.1],
            ],
            // Skin as a faint shell, bone semi-transparent.
            "ct-skin-bone" => vec![
                [0.0, 0.0, 0.0, 0.0, 0.0],
                [0.14, 0.9, 0.55, 0.4, 0.0],
                [0.22, 0.9, 0.6, 0.45, 0.012],
                [0.3, 0.9, 0.65, 0.5, 0.004],
                [0.38, 0.9, 0.85, 0.75, 0.0],
                [0.45, 1.0, 0.95, 0.85, 0.03],
                [1.0, 1.0, 1.0, 0.95, 0.08],
            ],
            // MR (FLAIR, normalised by its range): tissue semi-transparent, bright lesions denser.
            "mr-head" => vec![
                [0.0, 0.0, 0.0, 0.0, 0.0],
                [0.1, 0.4, 0.3, 0.5, 0.0],
                [0.3, 0.8, 0.55, 0.45, 0.004],
                [0.5, 1.0, 0.85, 0.7, 0.015],
                [1.0, 1.0, 1.0, 1.0, 0.05],
            ],
            // A thin shell around the iso-value 0.5, the usual Marschner–Lobb rendering.
            "mlobb" => vec![
                [0.0, 0.0, 0.0, 0.0, 0.0],
                [0.42, 0.3, 0.5, 1.0, 0.0],
                [0.5, 1.0, 0.9, 0.6, 0.5],
                [0.58, 1.0, 0.4, 0.2, 0.0],
                [1.0, 1.0, 0.4, 0.2, 0.0],
            ],
            // The synthetic phantom: faint skull and brain, the brighter features visible.
            "phantom" => vec![
                [0.0, 0.0, 0.0, 0.0, 0.0],
                [0.1, 0.2, 0.3, 0.8, 0.0],
                [0.2, 0.4, 0.5, 0.9, 0.004],
                [0.3, 1.0, 0.7, 0.3, 0.05],
                [0.5, 1.0, 0.9, 0.8, 0.004],
                [1.0, 1.0, 1.0, 1.0, 0.01],
            ],
            _ => {
                return Err(invalid(format!(
                    "unknown transfer function '{name}'; presets: {}",
                    Self::PRESETS.join(", ")
                )))
            }
        };
        TransferFunction::new(p)
    }

    /// The control points.
    pub fn points(&self) -> &[[f32; 5]] {
        &self.points
    }

    /// (r, g, b, α) at value `v` (linear between control points, clamped outside).
    pub fn eval(&self, v: f32) -> [f32; 4] {
        let p = &self.points;
        let rgba = |q: &[f32; 5]| [q[1], q[2], q[3], q[4]];
        if v <= p[0][0] {
            return rgba(&p[0]);
        }
        for w in p.windows(2) {
            if v <= w[1][0] {
                let t = (v - w[0][0]) / (w[1][0] - w[0][0]);
                return [1, 2, 3, 4].map(|c| w[0][c] + t * (w[1][c] - w[0][c]));
            }
        }
        rgba(&p[p.len() - 1])
    }

    /// Lookup table of premultiplied (r·α′, g·α′, b·α′, α′) for samples `ratio` reference
    /// distances apart (α′ = 1 − (1 − α)^ratio). The last few tables made are kept (one
    /// `powf` per entry is most of a small render's set-up): a table is reused only for the
    /// same control points and ratio, bit for bit.
    pub fn lut(&self, ratio: f64) -> Vec<[f32; 4]> {
        recalled(self, Some(ratio), || self.lut_of(ratio))
    }

    /// [`lut`](Self::lut), computed.
    pub(crate) fn lut_of(&self, ratio: f64) -> Vec<[f32; 4]> {
        (0..LUT_SIZE)
            .map(|i| {
                let c = self.eval(i as f32 / (LUT_SIZE - 1) as f32);
                let a = c[3].min(MAX_ALPHA) as f64;
                let a2 = (1.0 - (1.0 - a).powf(ratio)) as f32;
                [c[0] * a2, c[1] * a2, c[2] * a2, a2]
            })
            .collect()
    }

    /// Lookup table of (r, g, b, σ) with σ = −ln(1 − α) the extinction per reference distance,
    /// for rays whose sample distance varies (perspective slicing); kept as [`lut`](Self::lut)'s.
    pub fn extinction_lut(&self) -> Vec<[f32; 4]> {
        recalled(self, None, || self.extinction_lut_of())
    }

    /// [`extinction_lut`](Self::extinction_lut), computed.
    pub(crate) fn extinction_lut_of(&self) -> Vec<[f32; 4]> {
        (0..LUT_SIZE)
            .map(|i| {
                let c = self.eval(i as f32 / (LUT_SIZE - 1) as f32);
                [
                    c[0],
                    c[1],
                    c[2],
                    -(1.0 - c[3].min(MAX_ALPHA) as f64).ln() as f32,
                ]
            })
            .collect()
    }
}

/// Lookup tables kept across renders: the most recent first.
const KEPT_LUTS: usize = 8;

/// What a kept table was made of: the control points' bits and the ratio's (`None`: the
/// extinction table).
type LutKey = (Vec<[u32; 5]>, Option<u64>);

type KeptLuts = Vec<(LutKey, Vec<[f32; 4]>)>;

static LUTS: Mutex<KeptLuts> = Mutex::new(Vec::new());

/// The table of `tf` and `ratio` from the kept ones, or made by `make` and kept. Keys compare
/// bits (0.0 and −0.0 differ, as the tables they give do).
fn recalled(
    tf: &TransferFunction,
    ratio: Option<f64>,
    make: impl FnOnce() -> Vec<[f32; 4]>,
) -> Vec<[f32; 4]> {
    let key: LutKey = (
        tf.points.iter().map(|p| p.map(f32::to_bits)).collect(),
        ratio.map(f64::to_bits),
    );
    // a poisoned lock (a panic elsewhere while it was held) still holds whole entries
    let mut kept = LUTS.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(i) = kept.iter().position(|(k, _)| *k == key) {
        let e = kept.remove(i);
        let lut = e.1.clone();
        kept.insert(0, e);
        return lut;
    }
    drop(kept);
    let lut = make();
    let mut kept = LUTS.lock().unwrap_or_else(|e| e.into_inner());
    // another render may have made the same table meanwhile: keep one copy
    kept.retain(|(k, _)| *k != key);
    kept.insert(0, (key, lut.clone()));
    kept.truncate(KEPT_LUTS);
    lut
}

/// The affine map from an interpolated stored value to its position in a lookup table:
/// position = (v − low)·scale + ½, with scale = (LUT_SIZE − 1)/(high − low) for the volume's
/// window (low, high), so that the nearest entry is the truncation of the position.
/// Interpolating stored values and then mapping them equals interpolating the normalised
/// values (the map is affine) up to f32 rounding. The subtraction comes first: v − low is
/// exact when v lies within a factor 2 of low (Sterbenz), whereas v·scale + (½ − low·scale)
/// loses the digits of a window far from 0 in the sum of two large terms. The window [0, 1]
/// gives v·(LUT_SIZE − 1) + ½ exactly, as before.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct LutMap {
    pub(crate) low: f32,
    pub(crate) scale: f32,
}

impl LutMap {
    /// The map of window (low, high) (checked by the volume: finite in f32, low < high).
    pub(crate) fn of_window([lo, hi]: [f64; 2]) -> Self {
        LutMap {
            low: lo as f32,
            scale: ((LUT_SIZE - 1) as f64 / (hi - lo)) as f32,
        }
    }
    /// Index of (interpolated stored) value `v`: the nearest entry; values outside the
    /// window clamp to the end entries. Monotone in `v` (f32 rounding is), so a block's
    /// value range maps to the index range of its samples. The one place the map is
    /// computed, for the samples and for the block ranges alike.
    #[inline(always)]
    pub(crate) fn index(&self, v: f32) -> usize {
        lut_slot((v - self.low) * self.scale + 0.5)
    }
}

/// Index of value `v` in [0, 1] in a lookup table (nearest entry; values outside [0, 1] clamp).
#[cfg(test)]
#[inline(always)]
pub(crate) fn lut_index(v: f32) -> usize {
    LutMap::of_window([0.0, 1.0]).index(v)
}

/// The entry at LUT position `x` (truncated; clamped into the table).
#[inline(always)]
pub(crate) fn lut_slot(x: f32) -> usize {
    // comparisons instead of max/min: NaN (never produced by finite volumes) maps to 0
    let x = if x > 0.0 { x } else { 0.0 };
    let x = if x < (LUT_SIZE - 1) as f32 {
        x
    } else {
        (LUT_SIZE - 1) as f32
    };
    // SAFETY: x is in [0, LUT_SIZE − 1], so its truncation fits a u32.
    unsafe { x.to_int_unchecked::<u32>() as usize }
}
