//! `saliency`: multiscale motion saliency after Halit and Capin (2011).
//!
//! The motion is reduced to its leading principal components (a curve in a
//! few dimensions). At each scale sigma the curve is smoothed and its
//! curvature taken; the centre-surround difference |G_sigma * k - G_2sigma * k|
//! of that curvature, normalised per scale, is summed over scales. The K - 2
//! most salient frames, kept apart by non-maximum suppression, join the first
//! and last frame.

use serde_json::{Map, Value, json};

use super::curves::{pick_strongest, principal_curve, smooth};
use super::{Problem, Selection, Selector, count_params, resolve_count, trivial_keys, with_ends};
use crate::clip::motion::Motion;
use crate::error::Result;

/// Principal components kept.
const DIMS: usize = 5;
/// Gaussian scales, in frames.
const SCALES: [f64; 4] = [1.0, 2.0, 4.0, 8.0];

/// Multiscale curvature saliency.
#[derive(Debug, Clone, PartialEq)]
pub struct Saliency {
    /// Number of keys; `None` uses the exact optimum's count.
    pub count: Option<usize>,
}

/// Curvature |x'|^2 |x''|^2 - (x'.x'')^2, over |x'|^3, of a smoothed curve,
/// regularised where the curve hardly moves.
fn curvature(curve: &[f64], dims: usize) -> Vec<f64> {
    let n = curve.len() / dims;
    let at = |f: usize, d: usize| curve[f * dims + d];
    let mut speed_sum = 0.0;
    let mut raw = vec![(0.0, 0.0); n];
    for (f, slot) in raw.iter_mut().enumerate().take(n.saturating_sub(1)).skip(1) {
        let (mut v2, mut a2, mut va) = (0.0, 0.0, 0.0);
        for d in 0..dims {
            let v = (at(f + 1, d) - at(f - 1, d)) / 2.0;
            let a = at(f + 1, d) - 2.0 * at(f, d) + at(f - 1, d);
            v2 += v * v;
            a2 += a * a;
            va += v * a;
        }
        speed_sum += v2.sqrt();
        *slot = ((v2 * a2 - va * va).max(0.0).sqrt(), v2.sqrt());
    }
    let eps = 0.1 * speed_sum / n.max(1) as f64 + 1e-12;
    raw.iter()
        .map(|&(cross, speed)| cross / (speed + eps).powi(3))
        .collect()
}

/// Saliency of every frame.
pub fn saliency_curve(motion: &Motion) -> Vec<f64> {
    let (curve, dims) = principal_curve(motion, DIMS);
    let n = motion.frames();
    let mut total = vec![0.0; n];
    for sigma in SCALES {
        let k = curvature(&smooth(&curve, dims, sigma), dims);
        let centre = smooth(&k, 1, sigma);
        let surround = smooth(&k, 1, 2.0 * sigma);
        let diff: Vec<f64> = centre
            .iter()
            .zip(&surround)
            .map(|(c, s)| (c - s).abs())
            .collect();
        let peak = diff.iter().copied().fold(0.0, f64::max);
        if peak > 0.0 {
            for (t, d) in total.iter_mut().zip(&diff) {
                *t += d / peak;
            }
        }
    }
    total
}

impl Selector for Saliency {
    fn name(&self) -> &'static str {
        "saliency"
    }

    fn params(&self) -> Map<String, Value> {
        let mut p = count_params(self.count);
        p.insert("components".into(), json!(DIMS));
        p.insert("scales".into(), json!(SCALES));
        p
    }

    fn select(&self, problem: &Problem<'_>) -> Result<Selection> {
        let n = problem.frames();
        let k = resolve_count(problem, self.count)?;
        if let Some(keys) = trivial_keys(n) {
            return Ok(Selection::direct(keys));
        }
        let s = saliency_curve(problem.motion);
        let scored: Vec<(usize, f64)> = (1..n - 1).map(|f| (f, s[f])).collect();
        let gap = n / (2 * k.max(1));
        let inner = pick_strongest(scored, k.saturating_sub(2), gap, &[0, n - 1]);
        Ok(Selection::direct(with_ends(n, inner)))
    }
}
