//! `salient`: the exact minimax selection of Salient Poses (Roberts, Lewis,
//! Anjyo, Seo and Seol, "Optimal and interactive keyframe selection for
//! motion capture", 2019): of all key sets with K keys, one whose largest
//! distance of a frame from the straight line between its keys is least.
//!
//! A frame's distance is measured in the pose features of the metric
//! (`features.rs`): channel values, or world joint positions with
//! `--metric positions` (there the line is the chord of the joint positions,
//! not the rebuild of the channels; Roberts et al. also measure poses as
//! points). Let M(i, j) be the largest squared distance of a frame inside
//! segment i..j from the segment's chord. The least largest distance with k
//! keys ending at frame j is min over i of max(D(k-1, i), M(i, j)), a
//! dynamic programme over frames that gives every count at once;
//! [`minimax_levels`] reads it off for K = 2..max. Among key sets with the
//! same largest distance the recursion prefers the smaller summed error
//! along the way (a tie-break only: the largest distance is exact, the
//! summed error is not minimised).
//!
//! M(i, j) is a maximum over the segment's frames, O(N^3) for the whole
//! triangle. For one count the work is cut by a bound: any K-key set's
//! largest distance bounds the answer (the better of best-first RDP on the
//! features and `decimate`, both cheap), so frames are checked middle first
//! and a segment is dropped at the first frame above the bound. With the
//! channel metric a segment's cost is the sum of its frames' squared
//! distances, so a cost above (frames x bound) drops it before any frame is
//! looked at (with a margin for the rounding of the prefix sums, so that no
//! segment within the bound is lost). Segments that jump a locked frame or
//! exceed the gap limit are never used.

use rayon::prelude::*;
use serde_json::{Map, Value};

use super::decimate::decimate_to_count;
use super::features::Features;
use super::simplify::simplify_to_count;
use super::{Problem, Selection, Selector, count_params, resolve_count, trivial_keys};
use crate::clip::motion::Motion;
use crate::cost::segment::coarse_to_fine;
use crate::cost::{Costs, Backend};
use crate::error::{Error, Result};

/// Largest number of frame checks (times the feature width) an unbounded
/// table may take (the whole triangle of a clip of about 1,200 frames of 60
/// channels): beyond it the caller is asked for a gap limit.
const WORK_LIMIT: f64 = 2e10;

/// The exact minimax selection.
#[derive(Debug, Clone, PartialEq)]
pub struct Salient {
    /// Number of keys; `None` uses the exact optimum's count.
    pub count: Option<usize>,
}

/// The segments ending at each frame that are allowed and stay within the
/// bound: (start, largest squared distance, cost in the objective).
struct Segments {
    ends: Vec<Vec<(u32, f64, f64)>>,
}

/// The largest squared chord distance inside i..j, or `None` as soon as one
/// frame is above `bound`.
fn segment_max(features: &Features, i: usize, j: usize, bound: f64) -> Option<f64> {
    let mut largest = 0.0f64;
    let chord = features.chord(i, j);
    for k in coarse_to_fine(j - i) {
        let d = chord.distance(i + k);
        if d > bound {
            return None;
        }
        largest = largest.max(d);
    }
    Some(largest)
}

/// Whether `costs` allows segment i..j (gap limit, locks).
fn allowed(costs: &Costs, i: usize, j: usize) -> bool {
    j - i <= costs.max_gap() && costs.locks().is_none_or(|l| !l.jumps(i, j))
}

/// The largest squared chord distance of sorted `keys`, infinite when a
/// segment is not allowed.
fn largest_of(features: &Features, costs: &Costs, keys: &[usize]) -> f64 {
    keys.windows(2)
        .map(|w| {
            if allowed(costs, w[0], w[1]) {
                segment_max(features, w[0], w[1], f64::INFINITY).expect("no bound")
            } else {
                f64::INFINITY
            }
        })
        .fold(0.0, f64::max)
}

impl Segments {
    /// Every allowed segment whose largest squared distance is at most `bound`.
    fn new(features: &Features, costs: &Costs, bound: f64) -> Result<Self> {
        let n = features.frames();
        let gap = costs.max_gap().min(n.saturating_sub(1));
        if bound.is_infinite() {
            // Frame checks of the whole triangle within the gap.
            let (nf, g) = (n as f64, gap as f64);
            let checks = (nf - g) * g * g / 2.0 + g * g * g / 6.0;
            if checks * features.width().max(1) as f64 > WORK_LIMIT {
                return Err(Error::Config(format!(
                    "--method salient measures every segment frame by frame and this clip of {n} \
                     frames is too long for that without a gap limit: give --max-gap G (e.g. 200)"
                )));
            }
        }
        // The costs are the features' summed squared distances (channels only):
        // the rounding they may carry, from prefix sums over the whole clip.
        let rounding = match costs.backend() {
            Backend::Channels(c) if bound.is_finite() => {
                let scale = 1.0 + c.largest_value();
                Some(1e-8 * n as f64 * scale * scale)
            }
            _ => None,
        };
        let ends = (0..n)
            .into_par_iter()
            .map(|j| {
                let first = j.saturating_sub(gap);
                (first..j)
                    .filter(|&i| allowed(costs, i, j))
                    .filter_map(|i| {
                        let cost = costs.cost(i, j);
                        let inside = (j - i - 1) as f64;
                        if rounding.is_some_and(|r| cost - r > inside * bound * (1.0 + 1e-9)) {
                            return None;
                        }
                        let m = segment_max(features, i, j, bound)?;
                        cost.is_finite().then_some((i as u32, m, cost))
                    })
                    .collect()
            })
            .collect();
        Ok(Segments { ends })
    }

    /// One more key: from the best (largest, summed) of k keys ending at each
    /// frame, the best of k + 1, with the start each came from.
    fn relax(&self, best: &[(f64, f64)]) -> (Vec<(f64, f64)>, Vec<u32>) {
        self.ends
            .par_iter()
            .map(|starts| {
                let mut out = ((f64::INFINITY, f64::INFINITY), 0u32);
                for &(i, m, cost) in starts {
                    let (before, summed) = best[i as usize];
                    if before.is_infinite() {
                        continue;
                    }
                    let candidate = (before.max(m), summed + cost);
                    if below(candidate, out.0) {
                        out = (candidate, i);
                    }
                }
                out
            })
            .unzip()
    }
}

/// Lexical order: the largest distance first, then the summed error.
fn below(a: (f64, f64), b: (f64, f64)) -> bool {
    a.0 < b.0 || (a.0 == b.0 && a.1 < b.1)
}

/// The start of the recursion: one key, at frame 0.
fn first_layer(n: usize) -> Vec<(f64, f64)> {
    let mut best = vec![(f64::INFINITY, f64::INFINITY); n];
    best[0] = (0.0, 0.0);
    best
}

/// Sorted keys, `count` of them, whose largest distance from the chords is
/// least (among those, the recursion's tie-break), for the features and
/// segment costs of `problem`.
pub fn minimax_keys(problem: &Problem<'_>, count: usize) -> Result<Vec<usize>> {
    let n = problem.frames();
    if let Some(keys) = trivial_keys(n) {
        return Ok(keys);
    }
    if count < 2 {
        return Err(Error::Config(format!(
            "--count must be at least 2 (the first and last frame), got {count}"
        )));
    }
    if count >= n {
        return Ok((0..n).collect());
    }
    let features = Features::of(problem);
    let costs = problem.objective.costs();
    let bound = bound_for(&features, costs, count);
    let segments = Segments::new(&features, costs, bound)?;
    let mut best = first_layer(n);
    let mut parents = Vec::with_capacity(count - 1);
    for _ in 1..count {
        let (next, parent) = segments.relax(&best);
        best = next;
        parents.push(parent);
    }
    if best[n - 1].0.is_infinite() {
        return Err(Error::Config(format!(
            "--count {count} cannot keep every gap between keys within the gap limit and every \
             locked frame a key; use more keys"
        )));
    }
    let mut keys = vec![n - 1];
    for parent in parents.iter().rev() {
        let at = *keys.last().expect("one key at least");
        keys.push(parent[at] as usize);
    }
    keys.reverse();
    debug_assert_eq!(keys[0], 0);
    Ok(keys)
}

/// The least largest squared distance any cheap K-key set reaches: best-first
/// RDP on the features, and `decimate` on the costs (which honours locks and
/// the gap limit).
fn bound_for(features: &Features, costs: &Costs, count: usize) -> f64 {
    let motion = Motion::from_rows(
        features.frames(),
        features.width(),
        (0..features.frames())
            .flat_map(|n| features.row(n).iter().copied())
            .collect(),
    );
    [
        simplify_to_count(&motion, count),
        decimate_to_count(costs, count),
    ]
    .iter()
    .filter(|keys| keys.len() == count)
    .map(|keys| largest_of(features, costs, keys))
    .fold(f64::INFINITY, f64::min)
}

/// The least largest distance of a frame from its chord (not squared) for
/// every key count from 2 to `max_count` (index = count; entries below 2, and
/// counts the locks or the gap limit rule out, are infinite).
pub fn minimax_levels(problem: &Problem<'_>, max_count: usize) -> Result<Vec<f64>> {
    let n = problem.frames();
    let max_count = max_count.min(n);
    let mut out = vec![f64::INFINITY; max_count + 1];
    if n <= 2 {
        if max_count >= n {
            out[n] = 0.0;
        }
        return Ok(out);
    }
    let features = Features::of(problem);
    let segments = Segments::new(&features, problem.objective.costs(), f64::INFINITY)?;
    let mut best = first_layer(n);
    for level in out.iter_mut().skip(2) {
        best = segments.relax(&best).0;
        *level = best[n - 1].0.sqrt();
    }
    Ok(out)
}

impl Selector for Salient {
    fn name(&self) -> &'static str {
        "salient"
    }

    fn params(&self) -> Map<String, Value> {
        count_params(self.count)
    }

    fn select(&self, problem: &Problem<'_>) -> Result<Selection> {
        let k = resolve_count(problem, self.count)?;
        Ok(Selection::direct(minimax_keys(problem, k)?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cost::objective::Objective;

    #[test]
    fn a_polyline_is_cut_at_its_corners_with_no_distance_left() {
        let values: Vec<f64> = (0..15)
            .map(|n| match n {
                0..=4 => n as f64 * 3.0,
                5..=9 => 12.0 - (n - 4) as f64,
                _ => 7.0 + (n - 9) as f64 * 2.0,
            })
            .collect();
        let m = Motion::from_rows(15, 1, values);
        let obj = Objective::new(&m, 0.3);
        let problem = Problem::new(&m, &obj);
        assert_eq!(minimax_keys(&problem, 4).unwrap(), vec![0, 4, 9, 14]);
        let levels = minimax_levels(&problem, 5).unwrap();
        assert_eq!(levels[4], 0.0);
        assert!(levels[2] > levels[3] && levels[3] > 0.0, "{levels:?}");
        assert_eq!(
            minimax_keys(&problem, 1).unwrap_err().to_string(),
            "--count must be at least 2 (the first and last frame), got 1"
        );
    }
}
