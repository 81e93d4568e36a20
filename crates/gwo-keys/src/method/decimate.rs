//! `decimate`: keys by greedy frame decimation after Liu et al.: start with
//! every frame a key and repeatedly remove the key whose removal adds the
//! least error, until K remain.
//!
//! Removing key m between its neighbours a and b changes the summed error by
//! cost(a, b) - cost(a, m) - cost(m, b), in the objective's own segment costs
//! (channels, or the joint-position chord surrogate). The candidates sit in a
//! heap; after a removal only the two neighbours' prices change, so they are
//! pushed again and stale entries are skipped when they surface, O(N log N)
//! segment costs in all. A segment that jumps a locked frame or exceeds the
//! gap limit costs infinity, so locked frames are never removed and no gap
//! grows past the limit; when nothing more can go, the result keeps more
//! keys and a note says so.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use serde_json::{Map, Value};

use super::{Problem, Selection, Selector, count_params, resolve_count, trivial_keys};
use crate::cost::Costs;
use crate::error::Result;

/// Greedy removal of the cheapest key.
#[derive(Debug, Clone, PartialEq)]
pub struct Decimate {
    /// Number of keys; `None` uses the exact optimum's count.
    pub count: Option<usize>,
}

/// A key that could be removed, cheapest first, the earlier frame among equals.
#[derive(Debug, PartialEq)]
struct Removal {
    price: f64,
    frame: usize,
    /// The neighbours the price was computed with; stale once either changed.
    version: u32,
}

impl Eq for Removal {}

impl Ord for Removal {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.price
            .total_cmp(&other.price)
            .then(self.frame.cmp(&other.frame))
    }
}

impl PartialOrd for Removal {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

/// What removing `m` from between `a` and `b` adds to the summed error.
fn price(costs: &Costs, a: usize, m: usize, b: usize) -> f64 {
    let merged = costs.cost(a, b);
    if merged.is_infinite() {
        return f64::INFINITY;
    }
    merged - costs.cost(a, m) - costs.cost(m, b)
}

/// Sorted keys left after removing the cheapest key until `count` remain or
/// every further removal would cost infinity.
pub fn decimate_to_count(costs: &Costs, count: usize) -> Vec<usize> {
    let n = costs.frames();
    if let Some(keys) = trivial_keys(n) {
        return keys;
    }
    // A doubly linked list over the frames still keys.
    let mut prev: Vec<usize> = (0..n).map(|i| i.saturating_sub(1)).collect();
    let mut next: Vec<usize> = (0..n).map(|i| (i + 1).min(n - 1)).collect();
    let mut version = vec![0u32; n];
    let mut alive = vec![true; n];
    let mut heap: BinaryHeap<Reverse<Removal>> = (1..n - 1)
        .map(|m| {
            Reverse(Removal {
                price: price(costs, m - 1, m, m + 1),
                frame: m,
                version: 0,
            })
        })
        .collect();
    let mut left = n;
    while left > count.max(2) {
        let Some(Reverse(r)) = heap.pop() else { break };
        if !alive[r.frame] || r.version != version[r.frame] {
            continue;
        }
        if r.price.is_infinite() {
            break;
        }
        let (a, b) = (prev[r.frame], next[r.frame]);
        alive[r.frame] = false;
        next[a] = b;
        prev[b] = a;
        left -= 1;
        for m in [a, b] {
            if m == 0 || m == n - 1 {
                continue;
            }
            version[m] += 1;
            heap.push(Reverse(Removal {
                price: price(costs, prev[m], m, next[m]),
                frame: m,
                version: version[m],
            }));
        }
    }
    (0..n).filter(|&i| alive[i]).collect()
}

impl Selector for Decimate {
    fn name(&self) -> &'static str {
        "decimate"
    }

    fn params(&self) -> Map<String, Value> {
        count_params(self.count)
    }

    fn select(&self, problem: &Problem<'_>) -> Result<Selection> {
        let k = resolve_count(problem, self.count)?;
        let keys = decimate_to_count(problem.objective.costs(), k);
        let mut selection = Selection::direct(keys);
        if selection.keys.len() > k {
            selection.notes.push(format!(
                "decimate stopped at {} keys: removing any other would jump a locked frame or \
                 exceed the gap limit",
                selection.keys.len()
            ));
        }
        Ok(selection)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::clip::motion::Motion;
    use crate::cost::objective::Objective;

    fn polyline() -> Motion {
        // Straight pieces with corners at 4 and 9.
        let values: Vec<f64> = (0..15)
            .map(|n| match n {
                0..=4 => n as f64 * 3.0,
                5..=9 => 12.0 - (n - 4) as f64,
                _ => 7.0 + (n - 9) as f64 * 2.0,
            })
            .collect();
        Motion::from_rows(15, 1, values)
    }

    #[test]
    fn removes_the_frames_on_straight_pieces_first() {
        let obj = Objective::new(&polyline(), 0.3);
        assert_eq!(decimate_to_count(obj.costs(), 4), vec![0, 4, 9, 14]);
        assert_eq!(obj.error(&decimate_to_count(obj.costs(), 4)), 0.0);
        assert_eq!(decimate_to_count(obj.costs(), 15).len(), 15);
    }

    #[test]
    fn locked_frames_stay_and_the_gap_limit_holds() {
        let obj = Objective::new(&polyline(), 0.3).with_locks(&[6]);
        let keys = decimate_to_count(obj.costs(), 4);
        assert!(keys.contains(&6), "{keys:?}");
        assert_eq!(keys.len(), 4);
        let obj = Objective::new(&polyline(), 0.3).with_max_gap(5);
        let keys = decimate_to_count(obj.costs(), 2);
        assert!(keys.windows(2).all(|w| w[1] - w[0] <= 5), "{keys:?}");
        assert!(keys.len() >= 4, "{keys:?}");
    }
}
