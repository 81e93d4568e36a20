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

use rayon::prelude::*;

use crate::motion::Motion;
use crate::objective::Objective;
use crate::positions::coarse_to_fine;

/// Start frames checked per parallel task.
const CHUNK: usize = 64;

/// Sorted keys (first and last frame included) of the fewest-key set whose
/// every frame is within `tolerance`; ties go to the least summed squared error.
pub fn fewest_keys_within(objective: &Objective, motion: &Motion, tolerance: f64) -> Vec<usize> {
    let n = motion.frames();
    if n <= 2 {
        return (0..n).collect();
    }
    // Rounding alone must not make a tolerance of 0 key every frame.
    let tolerance = tolerance + noise_floor(objective, motion);
    let costs = objective.costs();
    let gap = costs.max_gap();
    // Per thread: the positions workspace, or the channels' error buffer.
    type Work = (Option<crate::positions::Workspace>, Vec<f64>);
    let feasible = |i: usize, j: usize, work: &mut Work| {
        if j - i > gap || costs.locks().is_some_and(|l| l.jumps(i, j)) {
            return None;
        }
        match costs.positions() {
            Some(p) => {
                let work = work.0.get_or_insert_with(|| p.workspace());
                p.cost_within(i, j, tolerance, work)
            }
            None => channel_cost_within(motion, i, j, tolerance, &mut work.1),
        }
    };
    // best[j] = (keys, squared error) of the best set covering 0..=j.
    let mut best = vec![(usize::MAX, f64::INFINITY); n];
    let mut parent = vec![0usize; n];
    best[0] = (1, 0.0);
    for j in 1..n {
        let starts: Vec<usize> = (0..j).rev().collect();
        let found = starts
            .par_chunks(CHUNK)
            .map_init(
                || (None, Vec::new()),
                |work, chunk| {
                    let mut local: Option<((usize, f64), usize)> = None;
                    for &i in chunk {
                        let keys = best[i].0.saturating_add(1);
                        if local.is_some_and(|(b, _)| keys > b.0) {
                            continue;
                        }
                        if let Some(c) = feasible(i, j, work) {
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

/// Per-frame errors up to this are rounding, not error: 1e-10 of the
/// largest channel value (or joint coordinate with the positions metric).
pub fn noise_floor(objective: &Objective, motion: &Motion) -> f64 {
    match objective.costs().positions() {
        Some(p) => p.noise(),
        None => {
            let largest = motion.values().iter().fold(0.0f64, |m, v| m.max(v.abs()));
            1e-10 * (1.0 + largest)
        }
    }
}

/// Fewer keys, or as many with less error.
fn lexically_below(a: (usize, f64), b: (usize, f64)) -> bool {
    a.0 < b.0 || (a.0 == b.0 && a.1 < b.1)
}

/// The summed squared channel error of `i..j` when every interior frame's
/// error vector is at most `tolerance` long, else `None`. `errors` is scratch.
fn channel_cost_within(
    motion: &Motion,
    i: usize,
    j: usize,
    tolerance: f64,
    errors: &mut Vec<f64>,
) -> Option<f64> {
    let (a, b) = (motion.frame(i), motion.frame(j));
    let limit = tolerance * tolerance;
    let len = j - i;
    errors.clear();
    errors.resize(len + 1, 0.0);
    for offset in coarse_to_fine(len) {
        let t = offset as f64 / len as f64;
        let f = motion.frame(i + offset);
        let e: f64 = f
            .iter()
            .zip(a.iter().zip(b))
            .map(|(&v, (&x, &y))| {
                let d = v - (x + t * (y - x));
                d * d
            })
            .sum();
        if e > limit {
            return None;
        }
        errors[offset] = e;
    }
    Some(errors.iter().sum())
}
