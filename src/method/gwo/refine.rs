//! Local refinement of a key set: move, drop or insert single keys while the
//! fitness falls.
//!
//! Each pass tries, for every interior key, its best position between its two
//! neighbours (or removing it), then the best single insertion into every
//! segment. All moves are exact in the prefix-sum cost, so a pass is
//! O(frames x channels). Passes repeat until none improves: the result is a
//! local optimum under one-key moves. This is the `refine` improvement of the
//! GWO driver; it is deterministic and draws no random numbers.

use crate::segment::SegmentCosts;

/// Changes smaller than this fraction of the fitness are not improvements,
/// so rounding cannot make passes cycle.
const TOLERANCE: f64 = 1e-12;

/// Refines `keys` in place; returns the number of passes that changed something.
pub(crate) fn refine(
    costs: &SegmentCosts,
    key_weight: f64,
    segment_weight: f64,
    keys: &mut Vec<usize>,
    max_passes: usize,
) -> usize {
    let mut changed_passes = 0;
    for _ in 0..max_passes {
        let slack = TOLERANCE * key_weight;
        let mut changed = false;
        // Move or drop each interior key.
        let mut p = 1;
        while p + 1 < keys.len() {
            let (a, k, b) = (keys[p - 1], keys[p], keys[p + 1]);
            let current = segment_weight * (costs.cost(a, k) + costs.cost(k, b)) + key_weight;
            let dropped = segment_weight * costs.cost(a, b);
            let (mut best_q, mut best) = (k, current);
            for q in a + 1..b {
                if q == k {
                    continue;
                }
                let v = segment_weight * (costs.cost(a, q) + costs.cost(q, b)) + key_weight;
                if v < best - slack {
                    best = v;
                    best_q = q;
                }
            }
            if dropped < best - slack {
                keys.remove(p);
                changed = true;
                continue;
            }
            if best_q != k {
                keys[p] = best_q;
                changed = true;
            }
            p += 1;
        }
        // Insert the best key into each segment where that pays.
        let mut p = 0;
        while p + 1 < keys.len() {
            let (a, b) = (keys[p], keys[p + 1]);
            if b - a >= 2 {
                let whole = segment_weight * costs.cost(a, b);
                let (mut best_q, mut best) = (a, whole);
                for q in a + 1..b {
                    let v = segment_weight * (costs.cost(a, q) + costs.cost(q, b)) + key_weight;
                    if v < best - slack {
                        best = v;
                        best_q = q;
                    }
                }
                if best_q != a {
                    keys.insert(p + 1, best_q);
                    changed = true;
                }
            }
            p += 1;
        }
        if !changed {
            break;
        }
        changed_passes += 1;
    }
    changed_passes
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::Motion;
    use crate::objective::Objective;

    #[test]
    fn refinement_never_worsens_and_finds_a_single_corner() {
        // A V shape: the exact answer is [0, 10, 20].
        let values: Vec<f64> = (0..21).map(|n| (n as f64 - 10.0).abs()).collect();
        let m = Motion::from_rows(21, 1, values);
        let obj = Objective::new(&m, 0.3);
        let mut keys = vec![0, 3, 4, 17, 20];
        let before = obj.fitness(&keys);
        refine(obj.costs(), obj.key_weight(), obj.segment_weight(), &mut keys, 50);
        assert!(obj.fitness(&keys) <= before);
        assert_eq!(keys, vec![0, 10, 20]);
    }
}
