//! `distance-curve`: keys at the most prominent extrema of the curve of each
//! frame's distance to the first frame.
//!
//! d(n) = |F(n) - F(0)| in channel space, lightly smoothed (sigma = 1 frame).
//! Its local maxima and minima are ranked by prominence; the K - 2 most
//! prominent, kept apart by non-maximum suppression (then, if too few, the
//! frames where d changes fastest), join the first and last frame.

use serde_json::{Map, Value, json};

use super::curves::{extrema_by_prominence, pick_strongest, smooth};
use super::{Problem, Selection, Selector, count_params, resolve_count, trivial_keys, with_ends};
use crate::clip::motion::Motion;
use crate::error::Result;

/// Extrema of the distance-to-first-frame curve.
#[derive(Debug, Clone, PartialEq)]
pub struct DistanceCurve {
    /// Number of keys; `None` uses the exact optimum's count.
    pub count: Option<usize>,
}

/// |F(n) - F(0)| for every frame.
pub fn distance_to_first(motion: &Motion) -> Vec<f64> {
    let first = motion.frame(0);
    motion
        .rows()
        .map(|row| {
            row.iter()
                .zip(first)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt()
        })
        .collect()
}

impl Selector for DistanceCurve {
    fn name(&self) -> &'static str {
        "distance-curve"
    }

    fn params(&self) -> Map<String, Value> {
        let mut p = count_params(self.count);
        p.insert("reference".into(), json!("first frame"));
        p
    }

    fn select(&self, problem: &Problem<'_>) -> Result<Selection> {
        let n = problem.frames();
        let k = resolve_count(problem, self.count)?;
        if let Some(keys) = trivial_keys(n) {
            return Ok(Selection::direct(keys));
        }
        let d = smooth(&distance_to_first(problem.motion), 1, 1.0);
        let want = k.saturating_sub(2);
        let gap = n / (4 * k.max(1));
        let mut inner = pick_strongest(extrema_by_prominence(&d), want, gap, &[0, n - 1]);
        if inner.len() < want {
            // Fewer extrema than keys: fill with the frames where d changes fastest.
            let mut taken = inner.clone();
            taken.extend([0, n - 1]);
            let slope: Vec<(usize, f64)> = (1..n - 1)
                .map(|f| (f, (d[f + 1] - d[f - 1]).abs()))
                .collect();
            inner.extend(pick_strongest(slope, want - inner.len(), gap, &taken));
        }
        let mut sel = Selection::direct(with_ends(n, inner));
        if sel.keys.len() != k {
            sel.notes.push(format!(
                "distance-curve found {} keys, not {k}",
                sel.keys.len()
            ));
        }
        Ok(sel)
    }
}
