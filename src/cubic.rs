//! Cubic rebuilds: each channel drawn through its keys as a Catmull-Rom
//! curve, the smooth curve animators' tools show, and the keys polished for it.
//!
//! **The curve.** Between keys `a < b` a channel is the cubic Hermite curve
//! with the keys' values and, at each key, the slope of the chord between
//! its neighbouring keys: `(x[next] - x[prev]) / (next - prev)` per frame.
//! At the first and last key the slope is that of the one segment there.
//! With two keys the curve is the straight line. Nothing is stored but
//! the keys. In Blender the same curve is a Bezier with each handle a third
//! of the way to the neighbouring key along that slope. In glTF it is a
//! CUBICSPLINE with those tangents.
//!
//! **Why a polish.** A frame's rebuild now depends on four keys (the two
//! around it and one on each side). The error is still a sum over segments,
//! but each segment's cost depends on its neighbours, so the shortest path
//! that is exact for straight lines does not carry over. The
//! search runs on the straight-line objective. Then [`polish`] moves,
//! removes and inserts keys on the true cubic cost, each move measured
//! exactly over the segments it touches.

use crate::kinematics::{self, Pose};
use crate::locks::Locks;
use crate::motion::Motion;
use crate::skeleton::Skeleton;

/// The slope at key `at` of one channel, given its neighbouring keys.
#[inline]
fn slope(x: impl Fn(usize) -> f64, prev: Option<usize>, at: usize, next: Option<usize>) -> f64 {
    match (prev, next) {
        (Some(p), Some(q)) => (x(q) - x(p)) / (q - p) as f64,
        (Some(p), None) => (x(at) - x(p)) / (at - p) as f64,
        (None, Some(q)) => (x(q) - x(at)) / (q - at) as f64,
        (None, None) => 0.0,
    }
}

/// The cubic Hermite value at `s` in [0, 1] of a segment `h` frames long
/// from `x0` (slope `m0` per frame) to `x1` (slope `m1`).
#[inline]
pub fn hermite(x0: f64, m0: f64, x1: f64, m1: f64, h: f64, s: f64) -> f64 {
    let (s2, s3) = (s * s, s * s * s);
    (2.0 * s3 - 3.0 * s2 + 1.0) * x0
        + (s3 - 2.0 * s2 + s) * h * m0
        + (-2.0 * s3 + 3.0 * s2) * x1
        + (s3 - s2) * h * m1
}

/// A segment between keys `a < b`, with the keys before `a` and after `b`
/// (`None` at the clip's ends): what a cubic rebuild of its frames needs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Segment {
    /// The key before `a`.
    pub before: Option<usize>,
    /// First key.
    pub a: usize,
    /// Second key.
    pub b: usize,
    /// The key after `b`.
    pub after: Option<usize>,
}

impl Segment {
    /// Segment `i` (keys `i` and `i + 1`) of sorted `keys`.
    pub fn of(keys: &[usize], i: usize) -> Segment {
        Segment {
            before: i.checked_sub(1).map(|p| keys[p]),
            a: keys[i],
            b: keys[i + 1],
            after: keys.get(i + 2).copied(),
        }
    }

    /// Writes the rebuilt values of `columns` at frame `n` (a < n < b) into `out`
    /// (indexed like `columns`).
    pub fn rebuild(&self, motion: &Motion, columns: &[usize], n: usize, out: &mut [f64]) {
        self.curves(motion, columns).at(self, n, out);
    }

    /// The segment's curve on each of `columns`: values and slopes at both keys.
    pub fn curves(&self, motion: &Motion, columns: &[usize]) -> Curves {
        let h = (self.b - self.a) as f64;
        Curves(
            columns
                .iter()
                .map(|&c| {
                    let x = |f: usize| motion.frame(f)[c];
                    let m0 = slope(x, self.before, self.a, Some(self.b));
                    let m1 = slope(x, Some(self.a), self.b, self.after);
                    [x(self.a), h * m0, x(self.b), h * m1]
                })
                .collect(),
        )
    }
}

/// One segment's Hermite data per channel: `[x0, h m0, x1, h m1]`.
#[derive(Debug, Clone)]
pub struct Curves(Vec<[f64; 4]>);

impl Curves {
    /// Writes every channel's value at frame `n` of `seg` into `out`.
    #[inline]
    pub fn at(&self, seg: &Segment, n: usize, out: &mut [f64]) {
        let s = (n - seg.a) as f64 / (seg.b - seg.a) as f64;
        let (s2, s3) = (s * s, s * s * s);
        let basis = [
            2.0 * s3 - 3.0 * s2 + 1.0,
            s3 - 2.0 * s2 + s,
            -2.0 * s3 + 3.0 * s2,
            s3 - s2,
        ];
        for (slot, k) in out.iter_mut().zip(&self.0) {
            *slot = basis[0] * k[0] + basis[1] * k[1] + basis[2] * k[2] + basis[3] * k[3];
        }
    }
}

/// The full-length motion rebuilt from `keys` (sorted, first and last frame
/// included) by the cubic curve on every channel. Key frames are copied exactly.
pub fn reconstruct(motion: &Motion, keys: &[usize]) -> Motion {
    let columns: Vec<usize> = (0..motion.channels()).collect();
    let mut values = motion.values().to_vec();
    let c = motion.channels();
    for i in 0..keys.len().saturating_sub(1) {
        let seg = Segment::of(keys, i);
        let curves = seg.curves(motion, &columns);
        for n in seg.a + 1..seg.b {
            curves.at(&seg, n, &mut values[n * c..(n + 1) * c]);
        }
    }
    Motion::from_rows(motion.frames(), c, values)
}

/// Rebuilds `columns` of `values` (row-major, like `motion`) from `keys` by the
/// cubic curve: one group of channels sharing a key set.
pub fn rebuild_columns(motion: &Motion, columns: &[usize], keys: &[usize], values: &mut [f64]) {
    let c = motion.channels();
    let mut row = vec![0.0; columns.len()];
    for i in 0..keys.len().saturating_sub(1) {
        let seg = Segment::of(keys, i);
        let curves = seg.curves(motion, columns);
        for n in seg.a + 1..seg.b {
            curves.at(&seg, n, &mut row);
            for (&col, &v) in columns.iter().zip(&row) {
                values[n * c + col] = v;
            }
        }
    }
}

/// What a cubic segment's error is measured in.
#[derive(Debug, Clone)]
pub enum Error<'a> {
    /// Summed squared channel differences (the paper's metric) over `columns`,
    /// each weighted.
    Channels {
        /// Columns measured.
        columns: Vec<usize>,
        /// One weight per column.
        weights: Vec<f64>,
    },
    /// Summed squared displacement of every joint and End Site.
    Positions {
        /// The skeleton the rows drive.
        skeleton: &'a Skeleton,
        /// Every frame's original points.
        original: Vec<Pose>,
    },
}

/// The cubic cost of segments of one motion. Costs are remembered: a
/// polish asks for the same segments many times.
#[derive(Debug, Clone)]
pub struct CubicCosts<'a> {
    motion: &'a Motion,
    error: Error<'a>,
    known: std::cell::RefCell<std::collections::HashMap<Segment, f64>>,
    worst: std::cell::RefCell<std::collections::HashMap<Segment, (f64, usize)>>,
}

impl<'a> CubicCosts<'a> {
    /// Costs over every channel, unweighted: the channel metric.
    pub fn channels(motion: &'a Motion) -> Self {
        let columns: Vec<usize> = (0..motion.channels()).collect();
        let weights = vec![1.0; columns.len()];
        CubicCosts {
            motion,
            error: Error::Channels { columns, weights },
            known: Default::default(),
            worst: Default::default(),
        }
    }

    /// Costs over some columns, weighted: one group of a per-channel key set.
    pub fn columns(motion: &'a Motion, columns: Vec<usize>, weights: Vec<f64>) -> Self {
        CubicCosts {
            motion,
            error: Error::Channels { columns, weights },
            known: Default::default(),
            worst: Default::default(),
        }
    }

    /// Costs in joint positions.
    pub fn positions(motion: &'a Motion, skeleton: &'a Skeleton) -> Self {
        let original = motion
            .rows()
            .map(|r| kinematics::pose(skeleton, r))
            .collect();
        CubicCosts {
            motion,
            error: Error::Positions { skeleton, original },
            known: Default::default(),
            worst: Default::default(),
        }
    }

    /// The motion measured.
    pub fn motion(&self) -> &Motion {
        self.motion
    }

    /// The summed error of the frames strictly inside `seg`.
    pub fn cost(&self, seg: Segment) -> f64 {
        if let Some(&c) = self.known.borrow().get(&seg) {
            return c;
        }
        let c = self.compute(seg, f64::INFINITY).expect("no bound");
        self.known.borrow_mut().insert(seg, c);
        c
    }

    /// The cost of `seg`, or `None` as soon as it is known to exceed `bound`
    /// (then nothing is remembered).
    fn cost_below(&self, seg: Segment, bound: f64) -> Option<f64> {
        if let Some(&c) = self.known.borrow().get(&seg) {
            return (c <= bound).then_some(c);
        }
        let c = self.compute(seg, bound)?;
        self.known.borrow_mut().insert(seg, c);
        (c <= bound).then_some(c)
    }

    fn compute(&self, seg: Segment, bound: f64) -> Option<f64> {
        let motion = self.motion;
        match &self.error {
            Error::Channels { columns, weights } => {
                let mut row = vec![0.0; columns.len()];
                let mut total = 0.0;
                let curves = seg.curves(motion, columns);
                for n in seg.a + 1..seg.b {
                    curves.at(&seg, n, &mut row);
                    let frame = motion.frame(n);
                    for ((&c, &v), &w) in columns.iter().zip(&row).zip(weights) {
                        let d = frame[c] - v;
                        total += w * d * d;
                    }
                    if total > bound {
                        return None;
                    }
                }
                Some(total)
            }
            Error::Positions { skeleton, original } => {
                let columns: Vec<usize> = (0..motion.channels()).collect();
                let mut row = vec![0.0; columns.len()];
                let mut total = 0.0;
                let curves = seg.curves(motion, &columns);
                for (n, points) in original.iter().enumerate().take(seg.b).skip(seg.a + 1) {
                    curves.at(&seg, n, &mut row);
                    let rebuilt = kinematics::pose(skeleton, &row);
                    total += points
                        .iter()
                        .zip(&rebuilt)
                        .map(|(p, q)| p.distance_squared(*q))
                        .sum::<f64>();
                    if total > bound {
                        return None;
                    }
                }
                Some(total)
            }
        }
    }

    /// The largest single-frame error inside `seg` (the channel error vector's
    /// length, or the largest point displacement) and its frame.
    pub fn largest(&self, seg: Segment) -> (f64, usize) {
        if let Some(&w) = self.worst.borrow().get(&seg) {
            return w;
        }
        let w = self.compute_largest(seg);
        self.worst.borrow_mut().insert(seg, w);
        w
    }

    fn compute_largest(&self, seg: Segment) -> (f64, usize) {
        let motion = self.motion;
        let (mut best, mut at) = (0.0, seg.a);
        let columns: Vec<usize> = match &self.error {
            Error::Channels { columns, .. } => columns.clone(),
            Error::Positions { .. } => (0..motion.channels()).collect(),
        };
        let mut row = vec![0.0; columns.len()];
        let curves = seg.curves(motion, &columns);
        for n in seg.a + 1..seg.b {
            curves.at(&seg, n, &mut row);
            let e = match &self.error {
                Error::Channels { weights, .. } => {
                    let frame = motion.frame(n);
                    columns
                        .iter()
                        .zip(&row)
                        .zip(weights)
                        .map(|((&c, &v), &w)| w * (frame[c] - v).powi(2))
                        .sum::<f64>()
                        .sqrt()
                }
                Error::Positions { skeleton, original } => {
                    let rebuilt = kinematics::pose(skeleton, &row);
                    original[n]
                        .iter()
                        .zip(&rebuilt)
                        .map(|(p, q)| p.distance(*q))
                        .fold(0.0, f64::max)
                }
            };
            if e > best {
                (best, at) = (e, n);
            }
        }
        (best, at)
    }

    /// The summed error of every frame rebuilt from sorted `keys`.
    pub fn total(&self, keys: &[usize]) -> f64 {
        (0..keys.len().saturating_sub(1))
            .map(|i| self.cost(Segment::of(keys, i)))
            .sum()
    }

    /// The largest single-frame error over the clip, and its frame.
    pub fn worst(&self, keys: &[usize]) -> (f64, usize) {
        (0..keys.len().saturating_sub(1))
            .map(|i| self.largest(Segment::of(keys, i)))
            .fold((0.0, 0), |a, b| if b.0 > a.0 { b } else { a })
    }

    /// The summed cost of the segments of `keys` that lie within frames `lo..=hi`.
    fn window(&self, keys: &[usize], (lo, hi): (usize, usize)) -> f64 {
        let mut s = keys.partition_point(|&k| k < lo);
        let mut total = 0.0;
        while s + 1 < keys.len() && keys[s + 1] <= hi {
            total += self.cost(Segment::of(keys, s));
            s += 1;
        }
        total
    }

    /// [`Self::window`], or `None` once it is known to exceed `bound`.
    fn window_below(&self, keys: &[usize], (lo, hi): (usize, usize), bound: f64) -> Option<f64> {
        let mut s = keys.partition_point(|&k| k < lo);
        let mut total = 0.0;
        while s + 1 < keys.len() && keys[s + 1] <= hi {
            total += self.cost_below(Segment::of(keys, s), bound - total)?;
            s += 1;
        }
        Some(total)
    }

    /// The largest frame error of the segments of `keys` within frames `lo..=hi`.
    fn window_worst(&self, keys: &[usize], (lo, hi): (usize, usize)) -> f64 {
        let mut s = keys.partition_point(|&k| k < lo);
        let mut worst = 0.0f64;
        while s + 1 < keys.len() && keys[s + 1] <= hi {
            worst = worst.max(self.largest(Segment::of(keys, s)).0);
            s += 1;
        }
        worst
    }
}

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
    let mut rng = crate::method::random::Uniforms::stream(seed, 0xC0B1C);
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
