//! `simplify`: curve simplification of the frames x channels trajectory after
//! Lim and Thalmann (2001), a Ramer-Douglas-Peucker split: starting from the
//! first and last frame, repeatedly split the segment whose farthest frame
//! lies farthest from its chord, at that frame, until K keys are chosen.
//!
//! The distance of frame n is |F(n) - F'(n)|, F' the linear interpolation of
//! the segment's end frames at n (time-synchronous, so no time scaling is
//! needed). Splitting best-first gives the same keys as RDP with the
//! tolerance lowered until exactly K keys appear.

use std::collections::BinaryHeap;

use serde_json::{Map, Value};

use super::{Problem, Selection, Selector, count_params, resolve_count, trivial_keys};
use crate::clip::motion::Motion;
use crate::error::Result;

/// Best-first Ramer-Douglas-Peucker.
#[derive(Debug, Clone, PartialEq)]
pub struct Simplify {
    /// Number of keys; `None` uses the exact optimum's count.
    pub count: Option<usize>,
}

/// A segment waiting to be split, ordered by its farthest frame's distance.
#[derive(Debug, PartialEq)]
struct Candidate {
    distance: f64,
    at: usize,
    from: usize,
    to: usize,
}

impl Eq for Candidate {}

impl Ord for Candidate {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        // Farther first; among equals the earlier frame, so the result is deterministic.
        self.distance
            .total_cmp(&other.distance)
            .then(other.at.cmp(&self.at))
    }
}

impl PartialOrd for Candidate {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

/// The interior frame of from..to farthest from the chord, with its squared distance.
fn farthest(motion: &Motion, from: usize, to: usize) -> Option<Candidate> {
    let (a, b) = (motion.frame(from), motion.frame(to));
    let len = (to - from) as f64;
    let mut best: Option<Candidate> = None;
    for n in from + 1..to {
        let t = (n - from) as f64 / len;
        let d: f64 = motion
            .frame(n)
            .iter()
            .zip(a.iter().zip(b))
            .map(|(&f, (&x, &y))| {
                let e = f - (x + t * (y - x));
                e * e
            })
            .sum();
        if best.as_ref().is_none_or(|c| d > c.distance) {
            best = Some(Candidate {
                distance: d,
                at: n,
                from,
                to,
            });
        }
    }
    best
}

/// K keys by best-first splitting.
pub fn simplify_to_count(motion: &Motion, count: usize) -> Vec<usize> {
    let n = motion.frames();
    if let Some(keys) = trivial_keys(n) {
        return keys;
    }
    let mut keys = vec![0, n - 1];
    let mut heap = BinaryHeap::new();
    heap.extend(farthest(motion, 0, n - 1));
    while keys.len() < count {
        let Some(c) = heap.pop() else { break };
        keys.push(c.at);
        heap.extend(farthest(motion, c.from, c.at));
        heap.extend(farthest(motion, c.at, c.to));
    }
    keys.sort_unstable();
    keys
}

impl Selector for Simplify {
    fn name(&self) -> &'static str {
        "simplify"
    }

    fn params(&self) -> Map<String, Value> {
        count_params(self.count)
    }

    fn select(&self, problem: &Problem<'_>) -> Result<Selection> {
        let k = resolve_count(problem, self.count)?;
        Ok(Selection::direct(simplify_to_count(problem.motion, k)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splits_at_the_corners_of_a_polyline() {
        // Corners at 4 and 9; the larger bend (at 4) comes first.
        let values: Vec<f64> = (0..15)
            .map(|n| match n {
                0..=4 => n as f64 * 3.0,
                5..=9 => 12.0 - (n - 4) as f64,
                _ => 7.0 + (n - 9) as f64 * 2.0,
            })
            .collect();
        let m = Motion::from_rows(15, 1, values);
        assert_eq!(simplify_to_count(&m, 3), vec![0, 4, 14]);
        assert_eq!(simplify_to_count(&m, 4), vec![0, 4, 9, 14]);
    }
}
