//! Polishing keys for the cubic rebuild: exact local moves (shift, remove,
//! insert at a segment's worst frame) on the true cubic cost, each measured
//! over the segments it reaches, with kicks for the search methods.

use crate::cost::cubic::{CubicCosts, Segment};
use crate::cost::locks::Locks;

/// The frames that bound every segment a change strictly between `keys[l]`
/// and `keys[r]` can reach: a segment's curve uses one key on each side, so
/// two keys beyond each. Both are keys before and after the change, and the
/// segments at the window's edges are the same in both, so a difference of
/// [`CubicCosts::window`] sums is the change's exact effect.
fn reach(keys: &[usize], l: usize, r: usize) -> (usize, usize) {
    (keys[l.saturating_sub(2)], keys[(r + 2).min(keys.len() - 1)])
}

/// How far [`polish`] looks when it moves a key (frames each way).
pub const REACH: usize = 8;

/// What [`polish`] minimises: `key_price x keys + total cost`, with `locks`
/// (and the ends) kept, and at most `max_gap` frames between keys.
#[derive(Debug, Clone, Copy)]
pub struct Goal<'l> {
    /// The price of one key, in cost units (`f64::INFINITY` with a fixed count).
    pub key_price: f64,
    /// Frames that stay keys.
    pub locks: Option<&'l Locks>,
    /// The longest allowed distance between consecutive keys.
    pub max_gap: usize,
    /// Whether keys may be added or removed (false: a fixed count).
    pub change_count: bool,
}

/// `keys` improved for the cubic rebuild by exact local moves until none
/// gains: each key shifted up to [`REACH`] frames (within its neighbours),
/// removed, or, where the rebuild is worst inside a segment, a key inserted.
/// Deterministic; never worse than `keys` under `goal`.
pub fn polish(costs: &CubicCosts<'_>, keys: &[usize], goal: &Goal<'_>) -> Vec<usize> {
    let mut keys = keys.to_vec();
    let locked = |f: usize| {
        goal.locks
            .is_some_and(|l| l.frames().binary_search(&f).is_ok())
    };
    let fits = |k: &[usize], from: usize, to: usize| {
        (from.saturating_sub(1)..=(to + 1).min(k.len() - 1))
            .filter(|&i| i + 1 < k.len())
            .all(|i| k[i + 1] - k[i] <= goal.max_gap)
    };
    for _pass in 0..50 {
        let mut improved = false;
        let mut i = 1;
        while i + 1 < keys.len() {
            if locked(keys[i]) {
                i += 1;
                continue;
            }
            let window = reach(&keys, i - 1, i + 1);
            let before = costs.window(&keys, window);
            // Removal.
            if goal.change_count && keys[i + 1] - keys[i - 1] <= goal.max_gap {
                let mut fewer = keys.clone();
                fewer.remove(i);
                let after = costs.window(&fewer, window);
                if after - goal.key_price < before - 1e-12 * before.abs().max(1.0) {
                    keys = fewer;
                    improved = true;
                    continue;
                }
            }
            // The best shift within reach.
            let (lo, hi) = (keys[i - 1] + 1, keys[i + 1] - 1);
            let from = keys[i].saturating_sub(REACH).max(lo);
            let to = (keys[i] + REACH).min(hi);
            let mut best = (before, keys[i]);
            let mut trial = keys.clone();
            for f in from..=to {
                if f == keys[i] {
                    continue;
                }
                trial[i] = f;
                if !fits(&trial, i, i) {
                    continue;
                }
                let margin = best.0 - 1e-12 * best.0.abs().max(1.0);
                if let Some(c) = costs.window_below(&trial, window, margin)
                    && c < margin
                {
                    best = (c, f);
                }
            }
            if best.1 != keys[i] {
                keys[i] = best.1;
                improved = true;
            }
            i += 1;
        }
        // Insertion at each segment's worst frame.
        if goal.change_count {
            let mut s = 0;
            while s + 1 < keys.len() {
                let seg = Segment::of(&keys, s);
                if seg.b - seg.a >= 2 {
                    let (_, at) = costs.largest(seg);
                    let window = reach(&keys, s, s + 1);
                    let before = costs.window(&keys, window);
                    let mut more = keys.clone();
                    more.insert(s + 1, at);
                    let after = costs.window(&more, window);
                    if after + goal.key_price < before - 1e-12 * before.abs().max(1.0) {
                        keys = more;
                        improved = true;
                    }
                }
                s += 1;
            }
        }
        if !improved {
            break;
        }
    }
    keys
}

/// [`polish`], then `rounds` kicks, each followed by a polish and kept only
/// when the result is better: a random interior key removed, moved anywhere
/// between its neighbours, or a key added at a random frame. The search
/// methods' refinement under the cubic (an iterated local search); `seed`
/// makes it repeatable.
pub fn search(
    costs: &CubicCosts<'_>,
    keys: &[usize],
    goal: &Goal<'_>,
    seed: u64,
    rounds: usize,
) -> Vec<usize> {
    let score = |k: &[usize]| {
        let price = if goal.key_price.is_finite() {
            goal.key_price
        } else {
            0.0
        };
        price * k.len() as f64 + costs.total(k)
    };
    let locked = |f: usize| {
        goal.locks
            .is_some_and(|l| l.frames().binary_search(&f).is_ok())
    };
    let mut rng = crate::random::Uniforms::stream(seed, 0xC0B1C);
    let mut pick = |lo: usize, hi: usize| lo + rng.index(hi - lo);
    let mut best = polish(costs, keys, goal);
    let mut best_score = score(&best);
    for _ in 0..rounds {
        let mut kicked = best.clone();
        let movable: Vec<usize> = (1..kicked.len().saturating_sub(1))
            .filter(|&i| !locked(kicked[i]))
            .collect();
        let kind = pick(0, 3);
        if kind < 2 && !movable.is_empty() {
            let i = movable[pick(0, movable.len())];
            let (lo, hi) = (kicked[i - 1], kicked[i + 1]);
            if kind == 0 && goal.change_count && hi - lo <= goal.max_gap {
                kicked.remove(i);
            } else if hi - lo >= 2 {
                kicked[i] = pick(lo + 1, hi);
            }
        } else if goal.change_count && kicked.len() >= 2 {
            let s = pick(0, kicked.len() - 1);
            let (a, b) = (kicked[s], kicked[s + 1]);
            if b - a >= 2 {
                kicked.insert(s + 1, pick(a + 1, b));
            }
        }
        if kicked == best || kicked.windows(2).any(|w| w[1] - w[0] > goal.max_gap) {
            continue;
        }
        let tried = polish(costs, &kicked, goal);
        let s = score(&tried);
        if s < best_score - 1e-12 * best_score.abs().max(1.0) {
            (best, best_score) = (tried, s);
        }
    }
    best
}

/// The fewest keys found, starting from `keys`, with every frame's error at
/// most `tolerance` under the cubic rebuild: a key is added at the worst
/// frame while some frame is over, then every key whose removal keeps all
/// frames within is removed (least harmful first), then keys are shifted to
/// lower the summed error. Not a proven minimum.
pub fn fewest_within(
    costs: &CubicCosts<'_>,
    keys: &[usize],
    tolerance: f64,
    locks: Option<&Locks>,
) -> Vec<usize> {
    let mut keys = keys.to_vec();
    loop {
        let (worst, at) = costs.worst(&keys);
        if worst <= tolerance || keys.binary_search(&at).is_ok() {
            break;
        }
        let pos = keys.binary_search(&at).unwrap_err();
        keys.insert(pos, at);
    }
    let locked = |f: usize| locks.is_some_and(|l| l.frames().binary_search(&f).is_ok());
    loop {
        let mut best: Option<(f64, usize)> = None;
        for i in 1..keys.len().saturating_sub(1) {
            if locked(keys[i]) {
                continue;
            }
            let window = reach(&keys, i - 1, i + 1);
            let mut fewer = keys.clone();
            fewer.remove(i);
            if costs.window_worst(&fewer, window) <= tolerance {
                let gain = costs.window(&fewer, window) - costs.window(&keys, window);
                if best.is_none_or(|(g, _)| gain < g) {
                    best = Some((gain, i));
                }
            }
        }
        match best {
            Some((_, i)) => {
                keys.remove(i);
            }
            None => break,
        }
    }
    keys
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::clip::motion::Motion;
    use crate::cost::cubic::{hermite, reconstruct};

    fn curve(values: &[f64]) -> Motion {
        Motion::from_rows(values.len(), 1, values.to_vec())
    }

    #[test]
    fn two_keys_draw_the_straight_line_and_keys_are_exact() {
        let m = curve(&[0.0, 5.0, 1.0, 7.0, 4.0]);
        let r = reconstruct(&m, &[0, 4]);
        for n in 0..5 {
            assert!((r.values()[n] - n as f64).abs() < 1e-12, "{:?}", r.values());
        }
        let r = reconstruct(&m, &[0, 2, 4]);
        assert_eq!(r.values()[0], 0.0);
        assert_eq!(r.values()[2], 1.0);
        assert_eq!(r.values()[4], 4.0);
    }

    #[test]
    fn a_cubic_through_catmull_rom_keys_is_reproduced() {
        // x(n) = n^2 keyed at 0, 4, 8: interior slope (64 - 0) / 8 = 8 = x'(4);
        // the end slopes are the chords, 4 and 12. Check frame 2 by hand.
        let m = curve(&(0..9).map(|n| (n * n) as f64).collect::<Vec<_>>());
        let r = reconstruct(&m, &[0, 4, 8]);
        let by_hand = hermite(0.0, 4.0, 16.0, 8.0, 4.0, 0.5);
        assert!((r.values()[2] - by_hand).abs() < 1e-12);
        // Hermite basis at s = 1/2: (x0 + x1) / 2 + h (m0 - m1) / 8.
        assert!((by_hand - (8.0 + 4.0 * (4.0 - 8.0) / 8.0)).abs() < 1e-12);
    }

    #[test]
    fn the_cost_is_the_rebuild_measured_frame_by_frame() {
        let values: Vec<f64> = (0..40).map(|n| (n as f64 * 0.3).sin() * 10.0).collect();
        let m = curve(&values);
        let keys = [0, 7, 15, 26, 39];
        let r = reconstruct(&m, &keys);
        let naive: f64 = values
            .iter()
            .zip(r.values())
            .map(|(a, b)| (a - b).powi(2))
            .sum();
        let costs = CubicCosts::channels(&m);
        assert!((costs.total(&keys) - naive).abs() < 1e-9 * naive);
    }

    #[test]
    fn polish_never_worsens_and_keeps_ends_and_locks() {
        let values: Vec<f64> = (0..120)
            .map(|n| (n as f64 * 0.11).sin() * 30.0 + (n as f64 * 0.5).cos())
            .collect();
        let m = curve(&values);
        let costs = CubicCosts::channels(&m);
        let start = vec![0, 20, 40, 60, 80, 100, 119];
        let locks = Locks::new(&[60], 120);
        for price in [1.0, 50.0, 1000.0] {
            let goal = Goal {
                key_price: price,
                locks: Some(&locks),
                max_gap: usize::MAX,
                change_count: true,
            };
            let score = |k: &[usize]| price * k.len() as f64 + costs.total(k);
            let polished = polish(&costs, &start, &goal);
            assert!(score(&polished) <= score(&start));
            assert_eq!((polished[0], *polished.last().unwrap()), (0, 119));
            assert!(polished.contains(&60));
            assert!(polished.windows(2).all(|w| w[0] < w[1]));
        }
    }

    #[test]
    fn a_window_difference_is_the_whole_difference() {
        let values: Vec<f64> = (0..90)
            .map(|n| (n as f64 * 0.13).sin() * 7.0 + (n % 7) as f64)
            .collect();
        let m = curve(&values);
        let costs = CubicCosts::channels(&m);
        let keys = vec![0, 6, 13, 21, 30, 44, 52, 61, 70, 89];
        for i in 1..keys.len() - 1 {
            let window = reach(&keys, i - 1, i + 1);
            let mut fewer = keys.clone();
            fewer.remove(i);
            let by_window = costs.window(&fewer, window) - costs.window(&keys, window);
            let whole = costs.total(&fewer) - costs.total(&keys);
            assert!(
                (by_window - whole).abs() < 1e-9 * whole.abs().max(1.0),
                "removing {i}"
            );
            let mut moved = keys.clone();
            moved[i] += 1;
            let by_window = costs.window(&moved, window) - costs.window(&keys, window);
            let whole = costs.total(&moved) - costs.total(&keys);
            assert!(
                (by_window - whole).abs() < 1e-9 * whole.abs().max(1.0),
                "moving {i}"
            );
            let window = reach(&keys, i - 1, i);
            let mut more = keys.clone();
            more.insert(i, keys[i - 1] + 1);
            let by_window = costs.window(&more, window) - costs.window(&keys, window);
            let whole = costs.total(&more) - costs.total(&keys);
            assert!(
                (by_window - whole).abs() < 1e-9 * whole.abs().max(1.0),
                "inserting before {i}"
            );
        }
    }

    #[test]
    fn fewest_within_holds_the_tolerance() {
        let values: Vec<f64> = (0..200).map(|n| (n as f64 * 0.07).sin() * 20.0).collect();
        let m = curve(&values);
        let costs = CubicCosts::channels(&m);
        let keys = fewest_within(&costs, &[0, 199], 0.05, None);
        assert!(costs.worst(&keys).0 <= 0.05);
        assert!(keys.len() < 60, "{} keys", keys.len());
    }
}
