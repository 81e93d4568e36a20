//! Polishing a key set found on a cheap surrogate cost, on the true one.
//!
//! The heuristics search the chord surrogate of the joint-position cost
//! (prefix sums, as fast as channels); its keys are close to the true
//! optimum's but not on it. Polishing makes exact moves on the true cost
//! while the fitness falls: each interior key moves to the best frame within
//! [`RADIUS`] of it (or the surrogate's best split of its neighbours' span),
//! or goes; each segment takes a key at the surrogate's best split of it.
//! Segment costs are evaluated only as far as they can still improve on the
//! current key set (see [`Costs::bounded_cost`]) and cached, so a pass costs
//! a few rebuilt frames per candidate. Deterministic: keys are visited in
//! order, ties keep the current key set.

use std::collections::HashMap;

use crate::cost::objective::Objective;
use crate::cost::{Costs, Scratch};

/// Frames on either side of a key that a move may take it to, per pass.
pub const RADIUS: usize = 8;

/// Passes at most (each visits every key and segment once).
const PASSES: usize = 30;

/// Changes smaller than this share of one key's fitness are not improvements.
const TOLERANCE: f64 = 1e-9;

/// Exact segment costs computed so far, and how they are computed.
struct Segments<'a> {
    costs: &'a Costs,
    work: Scratch,
    known: HashMap<(usize, usize), f64>,
    /// Lower bounds proven by refutations: cost(i, j) > value.
    above: HashMap<(usize, usize), f64>,
}

impl<'a> Segments<'a> {
    fn new(costs: &'a Costs) -> Self {
        Segments {
            costs,
            work: costs.scratch(),
            known: HashMap::new(),
            above: HashMap::new(),
        }
    }

    /// cost(i, j) if it is at most `bound`, else `None`.
    fn at_most(&mut self, i: usize, j: usize, bound: f64) -> Option<f64> {
        if let Some(&c) = self.known.get(&(i, j)) {
            return (c <= bound).then_some(c);
        }
        if self.above.get(&(i, j)).is_some_and(|&low| low >= bound) {
            return None;
        }
        match self.costs.bounded_cost(i, j, bound, &mut self.work) {
            Some(c) => {
                self.known.insert((i, j), c);
                Some(c)
            }
            None => {
                let low = self.above.entry((i, j)).or_insert(bound);
                *low = low.max(bound);
                None
            }
        }
    }

    /// cost(i, j), exactly.
    fn exact(&mut self, i: usize, j: usize) -> f64 {
        self.at_most(i, j, f64::INFINITY).unwrap_or(f64::INFINITY)
    }
}

/// `keys` improved by exact moves on `objective` while its fitness falls;
/// `surrogate` (the same clip's cheap cost) proposes where to split.
pub fn polish(objective: &Objective, surrogate: &Objective, keys: &[usize]) -> Vec<usize> {
    let costs = objective.costs();
    let (kw, sw) = (objective.key_weight(), objective.segment_weight());
    if sw == 0.0 || keys.len() < 2 {
        return keys.to_vec();
    }
    let locked = |f: usize| {
        costs
            .locks()
            .is_some_and(|l| l.frames().binary_search(&f).is_ok())
    };
    let cheap = surrogate.costs();
    // The surrogate's best split of a..b (None when there is no interior).
    let split = |a: usize, b: usize| {
        (a + 1..b).min_by(|&p, &q| {
            let cp = cheap.cost(a, p) + cheap.cost(p, b);
            let cq = cheap.cost(a, q) + cheap.cost(q, b);
            cp.total_cmp(&cq).then(p.cmp(&q))
        })
    };
    let mut seg = Segments::new(costs);
    let mut keys = keys.to_vec();
    let slack = TOLERANCE * kw / sw;
    for _ in 0..PASSES {
        let mut changed = false;
        // Moves and removals of interior keys.
        let mut p = 1;
        while p + 1 < keys.len() {
            let (a, k, b) = (keys[p - 1], keys[p], keys[p + 1]);
            if locked(k) {
                p += 1;
                continue;
            }
            let current = seg.exact(a, k) + seg.exact(k, b);
            // Removal pays when the merged segment costs less than one key.
            if seg.at_most(a, b, current + kw / sw - slack).is_some() {
                keys.remove(p);
                changed = true;
                continue;
            }
            let mut best = (current - slack, k);
            let near = k.saturating_sub(RADIUS).max(a + 1)..=(k + RADIUS).min(b - 1);
            for q in near.chain(split(a, b)) {
                if q == k || q == best.1 {
                    continue;
                }
                let Some(left) = seg.at_most(a, q, best.0) else {
                    continue;
                };
                if let Some(right) = seg.at_most(q, b, best.0 - left) {
                    best = (left + right, q);
                }
            }
            if best.1 != k {
                keys[p] = best.1;
                changed = true;
            }
            p += 1;
        }
        // Two neighbouring keys merged into one, where the surrogate splits their span best.
        let mut p = 1;
        while p + 2 < keys.len() {
            let (a, b, c, d) = (keys[p - 1], keys[p], keys[p + 1], keys[p + 2]);
            if locked(b) || locked(c) {
                p += 1;
                continue;
            }
            let current = seg.exact(a, b) + seg.exact(b, c) + seg.exact(c, d);
            let budget = current + kw / sw - slack;
            let merged = split(a, d).and_then(|q| {
                let left = seg.at_most(a, q, budget)?;
                seg.at_most(q, d, budget - left).map(|_| q)
            });
            match merged {
                Some(q) => {
                    keys.splice(p..p + 2, [q]);
                    changed = true;
                }
                None => p += 1,
            }
        }
        // Insertions where a key pays for itself.
        let mut p = 0;
        while p + 1 < keys.len() {
            let (a, b) = (keys[p], keys[p + 1]);
            if let Some(q) = split(a, b) {
                let whole = seg.exact(a, b);
                let budget = whole - kw / sw - slack;
                if budget > 0.0
                    && let Some(left) = seg.at_most(a, q, budget)
                    && seg.at_most(q, b, budget - left).is_some()
                {
                    keys.insert(p + 1, q);
                    changed = true;
                }
            }
            p += 1;
        }
        if !changed {
            break;
        }
    }
    keys
}
