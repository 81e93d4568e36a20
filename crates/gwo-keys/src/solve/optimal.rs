//! The exact optimum, as a shortest path over frames.
//!
//! Because the fitness is `key_weight` per key plus `segment_weight` times each
//! segment's cost, the best key set ending at frame j is the best over i < j
//! of (best ending at i) + (segment i..j): a dynamic programme over frames
//! with O(N^2) segment costs of O(channels) each. With `count` fixed the same
//! recursion runs once per key, minimising the error alone.
//!
//! Segment costs are computed a block of rows at a time in parallel (they do
//! not depend on the recursion) and scanned sequentially, so memory stays
//! O(block x N) and the answer does not depend on the thread count. For the
//! fixed-count form the whole triangle is cached when it is small enough, and
//! the back-pointers take (count - 1) x N u32s, which is bounded.

use std::sync::atomic::AtomicU64;
use std::sync::atomic::Ordering::Relaxed;

use rayon::prelude::*;

use super::trivial_keys;
use crate::cost::Costs;
use crate::cost::objective::{Objective, weighted};
use crate::cost::positions::Carry;
use crate::error::{Error, Result};

/// Rows of segment costs computed together.
const BLOCK: usize = 64;
/// Largest cost triangle (entries) kept in memory for the fixed-count solver (128 MiB).
const TRIANGLE_LIMIT: usize = 16 << 20;
/// Largest (keys - 1) x frames parent table of the fixed-count solver (1 GiB of u32).
const PARENT_LIMIT: usize = 1 << 28;

/// The key set of least fitness (eq. 9). Ties go to the longer last segment.
/// Segments longer than the objective's gap are not considered: O(N x gap).
pub fn minimum_fitness_keys(objective: &Objective) -> Vec<usize> {
    let n = objective.frames();
    if let Some(keys) = trivial_keys(n) {
        return keys;
    }
    let key_weight = objective.key_weight();
    let segment_weight = objective.segment_weight();
    if segment_weight == 0.0 {
        return fewest_allowed_keys(objective.costs());
    }
    if objective.costs().evaluates_on_demand() {
        return pruned_fitness_keys(objective.costs(), key_weight, segment_weight);
    }
    let mut best = vec![f64::INFINITY; n];
    let mut parent = vec![0usize; n];
    best[0] = key_weight;
    let mut block = vec![0.0; BLOCK * n];
    for start in (1..n).step_by(BLOCK) {
        let end = (start + BLOCK).min(n);
        fill_rows(objective.costs(), start, end, n, &mut block);
        for j in start..end {
            let lo = j.saturating_sub(objective.costs().max_gap());
            let row = &block[(j - start) * n + lo..(j - start) * n + j];
            let (mut value, mut from) = (f64::INFINITY, 0);
            for (i, cost) in (lo..).zip(row) {
                let candidate = best[i] + weighted(segment_weight, *cost);
                if candidate < value {
                    value = candidate;
                    from = i;
                }
            }
            best[j] = value + key_weight;
            parent[j] = from;
        }
    }
    backtrack(&parent, n - 1)
}

/// The optimum when the error term weighs nothing (a static or straight-line
/// clip, or `--weight 0`): the fewest keys whose segments are all allowed
/// (within the gap limit, jumping no locked frame), each segment as long as
/// allowed from the start, so no segment cost is ever computed.
fn fewest_allowed_keys(costs: &Costs) -> Vec<usize> {
    let n = costs.frames();
    let gap = costs.max_gap().max(1);
    let mut keys = vec![0];
    let mut at = 0;
    while at + 1 < n {
        let mut next = at.saturating_add(gap).min(n - 1);
        if let Some(lock) = costs.locks().and_then(|l| l.inside(at, next)) {
            next = lock;
        }
        keys.push(next);
        at = next;
    }
    keys
}

/// [`minimum_fitness_keys`] over segments of any length whose costs are
/// evaluated frame by frame ([`Costs::evaluates_on_demand`]): see
/// [`pruned_over`], with every frame a candidate.
fn pruned_fitness_keys(costs: &Costs, key_weight: f64, segment_weight: f64) -> Vec<usize> {
    let frames: Vec<usize> = (0..costs.frames()).collect();
    pruned_over(costs, key_weight, segment_weight, &frames)
}

/// The key set of least fitness whose keys are all among `frames` (sorted,
/// holding the first and last frame and every locked one): exact over those.
/// With every frame a candidate it is the exact optimum; with the frames
/// near a good key set (a corridor) it polishes that set exactly within it.
pub fn minimum_fitness_keys_among(objective: &Objective, frames: &[usize]) -> Vec<usize> {
    pruned_over(
        objective.costs(),
        objective.key_weight(),
        objective.segment_weight(),
        frames,
    )
}

/// The shortest path over the candidate `frames`: the best key set ending at
/// candidate j is found over the earlier candidates, and each segment i..j
/// is evaluated only as far as it can still beat the best so far at j. The
/// bound is seeded with the candidate that is usually best, and a candidate
/// whose lower bound (from prefix sums, or carried from an earlier end)
/// cannot beat it is refuted without rebuilding a frame. Exact: a refuted
/// candidate's partial sum already exceeds the best, and every partial sum
/// is a lower bound of its cost. Ties go to the longer last segment, as in
/// [`minimum_fitness_keys`]; the answer does not depend on how the
/// candidates are split between threads.
fn pruned_over(
    costs: &Costs,
    key_weight: f64,
    segment_weight: f64,
    frames: &[usize],
) -> Vec<usize> {
    let m = frames.len();
    if m <= 2 {
        return frames.to_vec();
    }
    let locks = costs.locks();
    // best[a] and parent[a] for candidate a (an index into `frames`).
    let mut best = vec![f64::INFINITY; m];
    let mut parent = vec![0usize; m];
    best[0] = key_weight;
    // Per start: the latest lower bound learnt on a segment from it, carried
    // to the later ends (see `Costs::carried`), so a start that was far too
    // costly at one end is refuted at the next ends without a frame rebuilt.
    let mut carried: Vec<Option<Carry>> = vec![None; m];
    let mut work = costs.scratch();
    for b in 1..m {
        let j = frames[b];
        // Seed the bound with the candidate that is usually best: the last
        // key before the previous candidate in its best set.
        let (mut seed, mut seed_from) = (f64::INFINITY, b - 1);
        for a in [b - 1, parent[b - 1]] {
            if let Ok(c) = costs.bounded_or_low(frames[a], j, f64::INFINITY, false, &mut work) {
                let candidate = best[a] + segment_weight * c;
                if candidate < seed || (candidate == seed && a < seed_from) {
                    (seed, seed_from) = (candidate, a);
                }
                if let Some(carry) = costs.carry(frames[a], j, c, &work) {
                    carried[a] = Some(carry);
                }
            }
        }
        // No segment may jump a locked frame: start at the last one before j.
        let floor = locks
            .and_then(|l| {
                let below = l.frames().partition_point(|&f| f < j);
                below.checked_sub(1).map(|k| l.frames()[k])
            })
            .map_or(0, |lock| frames.partition_point(|&f| f < lock));
        // Rounding room, so that a candidate that rounds to a tie is never refuted.
        let threshold = seed + 4.0 * f64::EPSILON * seed;
        // Every other start in one parallel pass. A start is refuted
        // without rebuilding a frame when its carried bound, or else its
        // chord bound (both from prefix sums), cannot beat the seed; the
        // rest are evaluated at once against the best value found so far by
        // any thread, which the seed nearly always remains (an evaluation
        // stops as soon as the segment cannot tie it). Each start's carried
        // bound is updated in place with what was learnt about it here.
        let floor = floor.min(b - 1);
        // The best value found so far by any thread: only ever a true
        // candidate's value, so never below the optimum, and a candidate
        // that ties the optimum is never refuted by it.
        let shared = AtomicU64::new(seed.to_bits());
        let (value, from) = carried[floor..b - 1]
            .par_iter_mut()
            .enumerate()
            .map_init(
                || costs.scratch(),
                |work, (k, slot)| {
                    let none = (f64::INFINITY, usize::MAX);
                    let a = floor + k;
                    if a == seed_from || best[a] > seed {
                        return none;
                    }
                    // The most i..j may cost and still beat the seed.
                    let most = (threshold - best[a]) / segment_weight;
                    // A carried bound only falls as it is carried: one
                    // that could not refute as it stands is not carried.
                    if let Some(carry) = slot.as_ref()
                        && best[a] + segment_weight * carry.low() > threshold
                        && best[a] + segment_weight * costs.carried(carry, j, most, work)
                            > threshold
                    {
                        return none;
                    }
                    let mut low = costs.lower_bound(frames[a], j, Some(most), work);
                    let mut found = none;
                    if best[a] + segment_weight * low <= threshold {
                        let known = f64::from_bits(shared.load(Relaxed));
                        // Rounding room, so that a candidate that rounds to
                        // a tie is never refuted.
                        let slack = 4.0 * f64::EPSILON * known;
                        if best[a] + segment_weight * low <= known + slack {
                            // The most cost i..j may have and still tie the best so far.
                            let room = (known - best[a]) + slack;
                            let bound = room / segment_weight * (1.0 + 1e-12);
                            low = match costs.bounded_or_low(frames[a], j, bound, true, work) {
                                Ok(c) => {
                                    let candidate = best[a] + segment_weight * c;
                                    shared.fetch_min_f64(candidate);
                                    found = (candidate, a);
                                    c
                                }
                                Err(low) => low,
                            };
                        }
                    }
                    if let Some(carry) = costs.carry(frames[a], j, low, work) {
                        *slot = Some(carry);
                    }
                    found
                },
            )
            .reduce(|| (seed, seed_from), better);
        best[b] = value + key_weight;
        parent[b] = from;
    }
    backtrack(&parent, m - 1)
        .into_iter()
        .map(|a| frames[a])
        .collect()
}

/// The lower value, or the earlier frame between equals.
fn better(a: (f64, usize), b: (f64, usize)) -> (f64, usize) {
    match a.0.total_cmp(&b.0) {
        std::cmp::Ordering::Less => a,
        std::cmp::Ordering::Greater => b,
        std::cmp::Ordering::Equal => (a.0, a.1.min(b.1)),
    }
}

/// Lowers a non-negative f64 stored as bits (its bits order as the values do).
trait FetchMinF64 {
    fn fetch_min_f64(&self, value: f64);
}

impl FetchMinF64 for AtomicU64 {
    fn fetch_min_f64(&self, value: f64) {
        self.fetch_min(value.to_bits(), Relaxed);
    }
}

/// The least-error key set with exactly `count` keys (first and last included).
pub fn minimum_error_keys(objective: &Objective, count: usize) -> Result<Vec<usize>> {
    let n = objective.frames();
    let lowest = n.min(2);
    if count < lowest || count > n {
        return Err(Error::Config(format!(
            "--count must be between {lowest} and {n} for a clip of {n} frames, got {count}"
        )));
    }
    if count == n {
        return Ok((0..n).collect());
    }
    if n <= 2 {
        return Ok(trivial_keys(n).expect("n <= 2"));
    }
    if (count - 1).saturating_mul(n) > PARENT_LIMIT {
        return Err(Error::Config(format!(
            "--count {count} on {n} frames needs more than 1 GiB for the exact solver's \
             back-pointers (keys x frames must stay below {PARENT_LIMIT})"
        )));
    }
    let mut layers = Layers::new(objective.costs());
    // best[j] after layer k: least error of k+1 keys ending at j.
    let mut best = vec![f64::INFINITY; n];
    best[0] = 0.0;
    let mut parents: Vec<Vec<u32>> = Vec::with_capacity(count - 1);
    for layer in 1..count {
        // Key `layer` sits at j in layer..=n-count+layer so that the rest still fit.
        let (lo, hi) = (layer, n - count + layer);
        let mut next = vec![f64::INFINITY; n];
        let mut parent = vec![0u32; n];
        for (j, (value, from)) in (lo..=hi).zip(layers.relax(&best, layer, lo, hi)) {
            next[j] = value;
            parent[j] = from;
        }
        best = next;
        parents.push(parent);
    }
    if !best[n - 1].is_finite() {
        let gap = objective.costs().max_gap();
        let limit = if gap == usize::MAX {
            String::new()
        } else {
            format!(
                " within {gap} frames (the gap limit: --max-gap, 64 by default with --metric positions)"
            )
        };
        return Err(Error::Config(format!(
            "--count {count} cannot keep every gap between keys{limit} and every locked frame a key; use more keys"
        )));
    }
    let mut keys = vec![n - 1];
    let mut j = n - 1;
    for parent in parents.iter().rev() {
        j = parent[j] as usize;
        keys.push(j);
    }
    keys.reverse();
    debug_assert_eq!(keys[0], 0);
    Ok(keys)
}

/// The least E (eq. 12) for every key count from 2 to `max_count` (index =
/// count; entries below 2 are infinite unless the clip is that short). One
/// pass of the layered recursion serves all counts.
pub fn minimum_errors_up_to(objective: &Objective, max_count: usize) -> Vec<f64> {
    let n = objective.frames();
    let max_count = max_count.min(n);
    let mut out = vec![f64::INFINITY; max_count + 1];
    if n <= 2 {
        if max_count >= n {
            out[n] = 0.0;
        }
        return out;
    }
    let mut layers = Layers::new(objective.costs());
    let mut best = vec![f64::INFINITY; n];
    best[0] = 0.0;
    for layer in 1..max_count {
        let mut next = vec![f64::INFINITY; n];
        for (j, (value, _)) in (layer..n).zip(layers.relax(&best, layer, layer, n - 1)) {
            next[j] = value;
        }
        best = next;
        out[layer + 1] = best[n - 1] / n as f64;
    }
    out
}

/// The segment costs of the fixed-count recursion, cached as a triangle when
/// small enough, else recomputed a block of rows at a time for each layer.
struct Layers<'a> {
    costs: &'a Costs,
    triangle: Option<Vec<f64>>,
    block: Vec<f64>,
}

impl<'a> Layers<'a> {
    fn new(costs: &'a Costs) -> Self {
        let n = costs.frames();
        let triangle = (n * (n - 1) / 2 <= TRIANGLE_LIMIT).then(|| cost_triangle(costs));
        let block = vec![0.0; if triangle.is_some() { 0 } else { BLOCK * n }];
        Layers {
            costs,
            triangle,
            block,
        }
    }

    /// For each j in lo..=hi: the least best[i] + cost(i, j) over i >= layer - 1
    /// within the gap, and that i (the first among equals).
    fn relax(&mut self, best: &[f64], layer: usize, lo: usize, hi: usize) -> Vec<(f64, u32)> {
        let (n, gap) = (self.costs.frames(), self.costs.max_gap());
        let pick = |j: usize, row: &[f64]| -> (f64, u32) {
            let (mut value, mut from) = (f64::INFINITY, 0u32);
            for i in (layer - 1).max(j.saturating_sub(gap))..j {
                let candidate = best[i] + row[i];
                if candidate < value {
                    value = candidate;
                    from = i as u32;
                }
            }
            (value, from)
        };
        match &self.triangle {
            Some(tri) => (lo..=hi)
                .into_par_iter()
                .map(|j| pick(j, &tri[j * (j - 1) / 2..j * (j - 1) / 2 + j]))
                .collect(),
            None => {
                let mut out = Vec::with_capacity(hi + 1 - lo);
                for start in (lo..=hi).step_by(BLOCK) {
                    let end = (start + BLOCK).min(hi + 1);
                    fill_rows(self.costs, start, end, n, &mut self.block);
                    for j in start..end {
                        out.push(pick(j, &self.block[(j - start) * n..(j - start) * n + j]));
                    }
                }
                out
            }
        }
    }
}

/// Writes cost(i, j) for i < j into row `j - start` (stride `n`) for j in start..end.
fn fill_rows(costs: &Costs, start: usize, end: usize, n: usize, block: &mut [f64]) {
    block
        .par_chunks_mut(n)
        .take(end - start)
        .enumerate()
        .for_each(|(r, row)| {
            let j = start + r;
            let lo = j.saturating_sub(costs.max_gap());
            for (i, slot) in (lo..).zip(row[lo..j].iter_mut()) {
                *slot = costs.cost(i, j);
            }
        });
}

/// All segment costs, row j (holding i = 0..j) starting at j(j-1)/2.
fn cost_triangle(costs: &Costs) -> Vec<f64> {
    let n = costs.frames();
    let mut rows: Vec<Vec<f64>> = (0..n)
        .into_par_iter()
        .map(|j| (0..j).map(|i| costs.cost(i, j)).collect())
        .collect();
    let mut tri = Vec::with_capacity(n * (n - 1) / 2);
    for row in &mut rows {
        tri.append(row);
    }
    tri
}

/// Follows parent links from `last` back to frame 0.
fn backtrack(parent: &[usize], last: usize) -> Vec<usize> {
    let mut keys = vec![last];
    let mut j = last;
    while j != 0 {
        j = parent[j];
        keys.push(j);
    }
    keys.reverse();
    keys
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::clip::motion::Motion;

    /// Piecewise-linear motion with corners at 0, 7, 15, 29.
    fn corners() -> Motion {
        let corners = [
            (0usize, [0.0, 0.0]),
            (7, [7.0, -3.0]),
            (15, [2.0, 5.0]),
            (29, [20.0, 5.0]),
        ];
        let mut values = Vec::new();
        for n in 0..30 {
            let seg = corners
                .windows(2)
                .find(|w| n <= w[1].0)
                .expect("n in range");
            let ((i, a), (j, b)) = (seg[0], seg[1]);
            let t = (n - i) as f64 / (j - i) as f64;
            values.extend([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
        }
        Motion::from_rows(30, 2, values)
    }

    #[test]
    fn fixed_count_recovers_exact_corners() {
        let obj = Objective::new(&corners(), 0.3);
        assert_eq!(minimum_error_keys(&obj, 4).unwrap(), vec![0, 7, 15, 29]);
    }

    #[test]
    fn minimum_fitness_keeps_exactly_the_corners() {
        let obj = Objective::new(&corners(), 0.3);
        assert_eq!(minimum_fitness_keys(&obj), vec![0, 7, 15, 29]);
    }

    #[test]
    fn all_counts_at_once_match_one_count_at_a_time() {
        let obj = Objective::new(&corners(), 0.3);
        let all = minimum_errors_up_to(&obj, 12);
        for (k, &least) in all.iter().enumerate().skip(2) {
            let keys = minimum_error_keys(&obj, k).unwrap();
            let e = obj.error(&keys);
            assert!(
                (least - e).abs() <= 1e-9 * e.max(1e-9),
                "{k}: {least} vs {e}"
            );
        }
    }

    #[test]
    fn cached_and_recomputed_costs_relax_alike() {
        let obj = Objective::new(&corners(), 0.3).with_max_gap(9);
        let mut cached = Layers::new(obj.costs());
        let mut blocks = Layers::new(obj.costs());
        blocks.triangle = None;
        blocks.block = vec![0.0; BLOCK * obj.frames()];
        let mut best = vec![f64::INFINITY; obj.frames()];
        best[0] = 0.0;
        for layer in 1..5 {
            let a = cached.relax(&best, layer, layer, obj.frames() - 1);
            let b = blocks.relax(&best, layer, layer, obj.frames() - 1);
            assert_eq!(a, b);
            best = vec![f64::INFINITY; obj.frames()];
            for (j, (v, _)) in (layer..).zip(&a) {
                best[j] = *v;
            }
        }
    }

    #[test]
    fn count_out_of_range_names_the_flag() {
        let obj = Objective::new(&corners(), 0.3);
        let err = minimum_error_keys(&obj, 31).unwrap_err().to_string();
        assert_eq!(
            err,
            "--count must be between 2 and 30 for a clip of 30 frames, got 31"
        );
    }
}
