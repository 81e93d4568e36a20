//! Local refinement of a key set: improve it while the fitness falls.
//!
//! Two kinds of move, both exact in the prefix-sum cost:
//! - single-key moves: each interior key to its best position between its
//!   neighbours, or removed; the best single insertion into each segment
//!   (a pass is O(frames x channels));
//! - window moves (`window` >= 2): the keys strictly inside every run of
//!   `window` consecutive segments are re-solved exactly with the segment
//!   dynamic programme, keeping the run's two end keys. Only runs that
//!   contain a key changed since they were last solved are solved again.
//!
//! Passes repeat until neither kind improves (single-key passes also stop
//! once a pass gains almost nothing, see [`PASS_GAIN`]), so the result is
//! close to a local optimum under both. Deterministic; no random numbers.

use crate::cost::Costs;
use crate::cost::objective::{Objective, weighted};

/// Largest number of refinement rounds per call.
const ROUNDS: usize = 100;

/// `keys` refined for `objective` with windows of `window` segments (below 2: single-key moves only).
pub(crate) fn polish(objective: &Objective, keys: &[usize], window: usize) -> Vec<usize> {
    let mut keys = keys.to_vec();
    Refiner::new(
        objective.costs(),
        objective.key_weight(),
        objective.segment_weight(),
        window,
    )
    .refine(&mut keys, ROUNDS);
    keys
}

/// `keys` brought to exactly `count` keys (best effort, not exact): the
/// interior key whose removal adds the least error is removed, or the single
/// insertion that removes the most error is made, one key at a time; then
/// keys move between their neighbours while the error falls. Locked frames
/// stay. `count` must be at least 2 (or the clip's frame count if smaller).
pub(crate) fn to_count(costs: &Costs, keys: &[usize], count: usize) -> Vec<usize> {
    let mut keys = keys.to_vec();
    let locked = |f: usize| {
        costs
            .locks()
            .is_some_and(|l| l.frames().binary_search(&f).is_ok())
    };
    let cost = |a: usize, b: usize| costs.cost(a, b);
    // Forbidden segments are split first (at their lock, else in the middle),
    // so no later step starts from a key set that breaks the limits.
    while let Some(p) = keys
        .windows(2)
        .position(|w| w[1] - w[0] >= 2 && cost(w[0], w[1]).is_infinite())
    {
        let (a, b) = (keys[p], keys[p + 1]);
        let q = costs
            .locks()
            .and_then(|l| l.inside(a, b))
            .unwrap_or(a + (b - a) / 2);
        keys.insert(p + 1, q);
    }
    while keys.len() > count.max(2) {
        // Only removals that leave an allowed segment; the cheapest first.
        let best = (1..keys.len() - 1)
            .filter(|&p| !locked(keys[p]))
            .filter_map(|p| {
                let (a, k, b) = (keys[p - 1], keys[p], keys[p + 1]);
                let merged = cost(a, b);
                merged
                    .is_finite()
                    .then(|| (merged - cost(a, k) - cost(k, b), p))
            })
            .min_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        match best {
            Some((_, p)) => {
                keys.remove(p);
            }
            None => break,
        }
    }
    let refiner = Refiner::new(costs, 0.0, 1.0, 0);
    while keys.len() < count {
        // The insertion that removes the most error.
        let pick = keys
            .windows(2)
            .enumerate()
            .filter_map(|(p, w)| {
                let (q, v) = refiner.best_split(w[0], w[1], None)?;
                Some((v - cost(w[0], w[1]), p, q))
            })
            .min_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)))
            .map(|(_, p, q)| (p, q));
        match pick {
            Some((p, q)) => keys.insert(p + 1, q),
            None => break,
        }
    }
    for _ in 0..ROUNDS {
        let mut moved = false;
        for p in 1..keys.len().saturating_sub(1) {
            let (a, k, b) = (keys[p - 1], keys[p], keys[p + 1]);
            if locked(k) {
                continue;
            }
            let current = cost(a, k) + cost(k, b);
            if let Some((q, v)) = refiner.best_split(a, b, Some(k))
                && v < current * (1.0 - TOLERANCE)
            {
                keys[p] = q;
                moved = true;
            }
        }
        if !moved {
            break;
        }
    }
    keys
}

/// Runs spanning more frames than this are not re-solved: the window solve is
/// O(span^2), and such spans are long static stretches where one-key moves
/// already do well.
const MAX_WINDOW_SPAN: usize = 768;

/// Single-key passes stop once a pass gains less than this fraction of one
/// key's fitness (they relax long key chains slowly, a frame or two per pass).
const PASS_GAIN: f64 = 0.05;

/// ... or less than this fraction of the fitness (on long clips one key is
/// a tiny part of the fitness, and the first rule alone would let the
/// number of passes grow with the clip).
const PASS_SHARE: f64 = 1e-3;

/// Changes smaller than this fraction of one key's fitness are not
/// improvements, so rounding cannot make passes cycle.
const TOLERANCE: f64 = 1e-12;

/// Refines sorted key sets of one clip.
pub(crate) struct Refiner<'a> {
    costs: &'a Costs,
    key_weight: f64,
    segment_weight: f64,
    window: usize,
    slack: f64,
    /// Frames whose key changed since the windows around them were solved.
    dirty: Vec<bool>,
    /// Frames whose key changed since the single-key moves around them were
    /// last tried (`touched` collects changes for the next pass, `active`
    /// holds those of the last pass and this one): moves around unchanged
    /// keys would find nothing new.
    touched: Vec<bool>,
    active: Vec<bool>,
    /// Single-key sweeps so far (odd: left to right).
    sweeps: usize,
    best: Vec<f64>,
    parent: Vec<usize>,
}

impl<'a> Refiner<'a> {
    pub(crate) fn new(
        costs: &'a Costs,
        key_weight: f64,
        segment_weight: f64,
        window: usize,
    ) -> Self {
        Refiner {
            costs,
            key_weight,
            segment_weight,
            window,
            slack: TOLERANCE * key_weight,
            dirty: vec![false; costs.frames()],
            touched: vec![false; costs.frames()],
            active: vec![false; costs.frames()],
            sweeps: 0,
            best: Vec::new(),
            parent: Vec::new(),
        }
    }

    /// Refines `keys` in place, at most `max_rounds` rounds of (single-key passes, window pass).
    pub(crate) fn refine(&mut self, keys: &mut Vec<usize>, max_rounds: usize) {
        self.dirty.fill(false);
        self.touched.fill(false);
        for &k in keys.iter() {
            self.dirty[k] = true;
            self.touched[k] = true;
        }
        for _ in 0..max_rounds {
            let mut fitness = self.fitness(keys);
            for _ in 0..max_rounds {
                if !self.single_pass(keys) {
                    break;
                }
                let after = self.fitness(keys);
                // Once a whole pass gains less than a fraction of one key,
                // more passes only shuffle keys by a frame or two.
                if fitness.is_finite()
                    && fitness - after < (PASS_GAIN * self.key_weight).max(PASS_SHARE * after)
                {
                    break;
                }
                fitness = after;
            }
            if self.window < 2 || !self.window_pass(keys) {
                break;
            }
        }
    }

    /// Fitness of a key set.
    fn fitness(&self, keys: &[usize]) -> f64 {
        self.key_weight * keys.len() as f64 + weighted(self.segment_weight, self.costs.total(keys))
    }

    /// Fitness of segment a..b plus the key at b.
    #[inline]
    fn link(&self, a: usize, b: usize) -> f64 {
        weighted(self.segment_weight, self.costs.cost(a, b)) + self.key_weight
    }

    /// Best split of a..b by one key: (position, fitness of a..q..b without the key at b).
    fn best_split(&self, a: usize, b: usize, skip: Option<usize>) -> Option<(usize, f64)> {
        let mut best: Option<(usize, f64)> = None;
        for q in a + 1..b {
            if Some(q) == skip {
                continue;
            }
            let v = self.link(a, q) + weighted(self.segment_weight, self.costs.cost(q, b));
            if best.is_none_or(|(_, bv)| v < bv) {
                best = Some((q, v));
            }
        }
        best
    }

    fn mark(&mut self, frames: &[usize]) {
        for &f in frames {
            self.dirty[f] = true;
            self.touched[f] = true;
            self.active[f] = true;
        }
    }

    /// The best single-key move for key `k` between kept neighbours `a` and
    /// `b`: `None` to keep it, `Some(None)` to drop it, `Some(Some(q))` to
    /// move it to q.
    fn single_move(&mut self, a: usize, k: usize, b: usize) -> Option<Option<usize>> {
        if !(self.active[a] || self.active[k] || self.active[b]) {
            return None;
        }
        let current = self.link(a, k) + weighted(self.segment_weight, self.costs.cost(k, b));
        let dropped = weighted(self.segment_weight, self.costs.cost(a, b));
        let moved = self
            .best_split(a, b, Some(k))
            .filter(|&(_, v)| v < current - self.slack);
        let best_kept = moved.map_or(current, |(_, v)| v);
        if dropped < best_kept - self.slack {
            self.mark(&[a, b]);
            return Some(None);
        }
        let (q, _) = moved?;
        self.mark(&[a, q, b]);
        Some(Some(q))
    }

    /// One sweep of single-key moves; returns whether anything changed.
    /// Each half rebuilds the key list into `out` in one pass (a removal or
    /// insertion in place would shift the rest: quadratic on long clips).
    fn single_pass(&mut self, keys: &mut Vec<usize>) -> bool {
        std::mem::swap(&mut self.active, &mut self.touched);
        self.touched.fill(false);
        let mut changed = false;
        // Sweep directions alternate, so a change travels the whole clip in
        // one pass either way (one direction alone relaxes long key chains
        // slowly: the number of passes would grow with the clip).
        self.sweeps += 1;
        let forward = self.sweeps % 2 == 1;
        let mut out = Vec::with_capacity(keys.len() + 1);
        let last = keys.len() - 1;
        out.push(if forward { keys[0] } else { keys[last] });
        for step in 1..last {
            // The neighbour already swept is the last key kept so far, as an
            // in-place sweep would see it.
            let (a, k, b) = if forward {
                (*out.last().expect("first key"), keys[step], keys[step + 1])
            } else {
                let p = last - step;
                (keys[p - 1], keys[p], *out.last().expect("last key"))
            };
            match self.single_move(a, k, b) {
                None => out.push(k),
                Some(moved) => {
                    changed = true;
                    out.extend(moved);
                }
            }
        }
        if keys.len() > 1 {
            out.push(if forward { keys[last] } else { keys[0] });
        }
        if !forward {
            out.reverse();
        }
        std::mem::swap(keys, &mut out);
        out.clear();
        out.push(keys[0]);
        let mut ends = Vec::new();
        for p in 1..keys.len() {
            let mut a = keys[p - 1];
            if !(self.active[a] || self.active[keys[p]]) {
                out.push(keys[p]);
                continue;
            }
            ends.push(keys[p]);
            while let Some(mut b) = ends.pop() {
                loop {
                    let whole = weighted(self.segment_weight, self.costs.cost(a, b));
                    if whole.is_infinite() && b - a >= 2 {
                        // A segment the costs forbid: at a locked frame it jumps,
                        // else (too long for the metric) in the middle, left half
                        // first, until every part is allowed, whatever that
                        // costs in keys.
                        let q = self
                            .costs
                            .locks()
                            .and_then(|l| l.inside(a, b))
                            .unwrap_or(a + (b - a) / 2);
                        self.mark(&[a, q, b]);
                        changed = true;
                        ends.push(b);
                        b = q;
                        continue;
                    }
                    if let Some((q, v)) = self.best_split(a, b, None)
                        && v < whole - self.slack
                    {
                        out.push(q);
                        self.mark(&[a, q, b]);
                        changed = true;
                    }
                    break;
                }
                out.push(b);
                a = b;
            }
        }
        *keys = out;
        self.active.fill(false);
        changed
    }

    /// Re-solves every run of `window` segments that holds a dirty key.
    fn window_pass(&mut self, keys: &mut Vec<usize>) -> bool {
        let window = self.window;
        let todo = std::mem::replace(&mut self.dirty, vec![false; self.costs.frames()]);
        let mut changed = false;
        let mut p = 0;
        while p + window < keys.len() {
            if !keys[p..=p + window]
                .iter()
                .any(|&k| todo[k] || self.dirty[k])
            {
                p += 1;
                continue;
            }
            let (lo, hi) = (keys[p], keys[p + window]);
            if hi - lo > MAX_WINDOW_SPAN {
                p += 1;
                continue;
            }
            let current: f64 = keys[p..=p + window]
                .windows(2)
                .map(|w| self.link(w[0], w[1]))
                .sum();
            let (value, inner) = self.solve_span(lo, hi);
            if value < current - self.slack {
                self.mark(&inner);
                self.mark(&[lo, hi]);
                let added = inner.len();
                keys.splice(p + 1..p + window, inner);
                changed = true;
                p += added.max(1);
            } else {
                p += 1;
            }
        }
        changed
    }

    /// Exact best keys strictly between `lo` and `hi` (both kept): (fitness, keys).
    fn solve_span(&mut self, lo: usize, hi: usize) -> (f64, Vec<usize>) {
        let span = hi - lo;
        self.best.clear();
        self.best.resize(span + 1, f64::INFINITY);
        self.parent.clear();
        self.parent.resize(span + 1, 0);
        self.best[0] = 0.0;
        for j in 1..=span {
            let (mut value, mut from) = (f64::INFINITY, 0);
            for i in 0..j {
                let v =
                    self.best[i] + weighted(self.segment_weight, self.costs.cost(lo + i, lo + j));
                if v < value {
                    value = v;
                    from = i;
                }
            }
            self.best[j] = value + self.key_weight;
            self.parent[j] = from;
        }
        let mut inner = Vec::new();
        let mut j = self.parent[span];
        while j != 0 {
            inner.push(lo + j);
            j = self.parent[j];
        }
        inner.reverse();
        (self.best[span], inner)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::clip::motion::Motion;
    use crate::cost::objective::Objective;

    #[test]
    fn single_moves_find_a_single_corner() {
        // A V shape: the exact answer is [0, 10, 20].
        let values: Vec<f64> = (0..21).map(|n| (n as f64 - 10.0).abs()).collect();
        let m = Motion::from_rows(21, 1, values);
        let obj = Objective::new(&m, 0.3);
        let mut keys = vec![0, 3, 4, 17, 20];
        let before = obj.fitness(&keys);
        Refiner::new(obj.costs(), obj.key_weight(), obj.segment_weight(), 0).refine(&mut keys, 50);
        assert!(obj.fitness(&keys) <= before);
        assert_eq!(keys, vec![0, 10, 20]);
    }

    #[test]
    fn a_window_spanning_the_clip_is_the_exact_optimum() {
        let values: Vec<f64> = (0..60).map(|n| ((n as f64) * 0.37).sin() * 5.0).collect();
        let m = Motion::from_rows(60, 1, values);
        let obj = Objective::new(&m, 0.5);
        let exact = crate::solve::optimal::minimum_fitness_keys(&obj);
        let mut refiner = Refiner::new(obj.costs(), obj.key_weight(), obj.segment_weight(), 2);
        let mut whole = vec![0, 59];
        let (value, inner) = refiner.solve_span(0, 59);
        whole.splice(1..1, inner);
        assert!((obj.fitness(&whole) - obj.fitness(&exact)).abs() < 1e-12);
        assert!((value + obj.key_weight() - obj.fitness(&exact)).abs() < 1e-12);
    }

    #[test]
    fn window_refinement_never_worsens_and_ends_at_a_local_optimum() {
        let values: Vec<f64> = (0..200)
            .map(|n| ((n as f64) * 0.13).sin() * 5.0 + ((n as f64) * 0.031).cos() * 9.0)
            .collect();
        let obj = Objective::new(&Motion::from_rows(200, 1, values), 0.3);
        let mut keys: Vec<usize> = (0..200).step_by(37).chain([199]).collect();
        let before = obj.fitness(&keys);
        let mut refiner = Refiner::new(obj.costs(), obj.key_weight(), obj.segment_weight(), 3);
        refiner.refine(&mut keys, 100);
        let after = obj.fitness(&keys);
        assert!(after < before);
        assert!(keys.windows(2).all(|w| w[0] < w[1]));
        assert_eq!((keys[0], *keys.last().unwrap()), (0, 199));
        // Nothing left to gain from another round.
        let mut again = keys.clone();
        refiner.refine(&mut again, 100);
        assert_eq!(again, keys);
    }
}
