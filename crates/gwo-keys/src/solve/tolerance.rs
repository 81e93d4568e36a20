//! The fewest keys whose largest per-frame error stays within a tolerance
//! (`--tolerance T`), exactly: the min-# polygonal approximation problem.
//!
//! The per-frame error is the length of the frame's channel-space error
//! vector |F(n) - F'(n)|, or with `--metric positions` the largest single
//! joint displacement of the frame. A segment i..j is *feasible* when none
//! of its interior frames exceeds T (and it jumps no locked frame and fits
//! the gap limit); the answer is a shortest path over feasible segments,
//! counting keys. Among key sets of that count it takes the one of least
//! summed squared error. Feasibility is checked coarse to fine, so a segment
//! that fails usually fails after a frame or two; a feasible one costs its
//! length.

use std::sync::atomic::{AtomicUsize, Ordering::Relaxed};

use rayon::prelude::*;

use crate::cost::objective::Objective;

/// Start frames checked per parallel task.
const CHUNK: usize = 64;

/// Sorted keys (first and last frame included) of the fewest-key set whose
/// every frame is within `tolerance`; ties go to the least summed squared error.
pub fn fewest_keys_within(objective: &Objective, tolerance: f64) -> Vec<usize> {
    let costs = objective.costs();
    let n = costs.frames();
    if n <= 2 {
        return (0..n).collect();
    }
    // Rounding alone must not make a tolerance of 0 key every frame.
    let tolerance = tolerance + costs.noise_floor();
    // best[j] = (keys, squared error) of the best set covering 0..=j.
    let mut best = vec![(usize::MAX, f64::INFINITY); n];
    let mut parent = vec![0usize; n];
    best[0] = (1, 0.0);
    for j in 1..n {
        // Starts with fewer keys first (nearest first among equals): once a
        // feasible start is found, no start with more keys can win, and every
        // thread skips those.
        let mut starts: Vec<usize> = (0..j).rev().collect();
        starts.sort_by_key(|&i| best[i].0);
        let fewest = AtomicUsize::new(usize::MAX);
        let found = starts
            .par_chunks(CHUNK)
            .map_init(
                || costs.scratch(),
                |work, chunk| {
                    let mut local: Option<((usize, f64), usize)> = None;
                    for &i in chunk {
                        let keys = best[i].0.saturating_add(1);
                        if local.is_some_and(|(b, _)| keys > b.0) || keys > fewest.load(Relaxed) {
                            continue;
                        }
                        if let Some(c) = costs.cost_within(i, j, tolerance, work) {
                            fewest.fetch_min(keys, Relaxed);
                            let candidate = (keys, best[i].1 + c);
                            // Start frames come in falling order: on a tie the earlier wins.
                            if local.is_none_or(|(b, _)| !lexically_below(b, candidate)) {
                                local = Some((candidate, i));
                            }
                        }
                    }
                    local
                },
            )
            .reduce(
                || None,
                |a, b| match (a, b) {
                    (Some(x), Some(y)) => {
                        Some(if lexically_below(y.0, x.0) || (y.0 == x.0 && y.1 < x.1) {
                            y
                        } else {
                            x
                        })
                    }
                    (x, None) => x,
                    (None, y) => y,
                },
            );
        // i = j - 1 is always feasible (no interior frames), so something is found.
        let (value, from) = found.expect("the neighbouring frame is always feasible");
        best[j] = value;
        parent[j] = from;
    }
    let mut keys = vec![n - 1];
    let mut j = n - 1;
    while j != 0 {
        j = parent[j];
        keys.push(j);
    }
    keys.reverse();
    keys
}

/// Fewer keys, or as many with less error.
fn lexically_below(a: (usize, f64), b: (usize, f64)) -> bool {
    a.0 < b.0 || (a.0 == b.0 && a.1 < b.1)
}

/// Keys within `tolerance` chosen greedily, as a quick upper bound on the
/// count [`fewest_keys_within`] finds: from each key the next is the
/// farthest frame found by doubling the step while the segment stays
/// within, then bisecting between the last step within and the first
/// beyond. Each key costs a logarithmic number of segment checks, so the
/// whole is O(N log N) checks of at most the segment's length, where the
/// exact answer considers every start of every frame.
pub fn greedy_keys_within(objective: &Objective, tolerance: f64) -> Vec<usize> {
    let costs = objective.costs();
    let n = costs.frames();
    if n <= 2 {
        return (0..n).collect();
    }
    let tolerance = tolerance + costs.noise_floor();
    let mut work = costs.scratch();
    let mut within = |i: usize, j: usize| costs.cost_within(i, j, tolerance, &mut work).is_some();
    let mut keys = vec![0];
    let mut at = 0;
    while at < n - 1 {
        // A segment of one step has no interior frame: always within.
        let (mut good, mut step) = (at + 1, 1);
        let mut bad = None;
        while good < n - 1 {
            let probe = (at + 2 * step).min(n - 1);
            if within(at, probe) {
                good = probe;
                step *= 2;
            } else {
                bad = Some(probe);
                break;
            }
        }
        if let Some(mut bad) = bad {
            while bad - good > 1 {
                let mid = good + (bad - good) / 2;
                if within(at, mid) {
                    good = mid;
                } else {
                    bad = mid;
                }
            }
        }
        keys.push(good);
        at = good;
    }
    keys
}
