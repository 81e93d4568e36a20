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
//! search runs on the straight-line objective. Then [`crate::solve::cubic::polish`] moves,
//! removes and inserts keys on the true cubic cost, each move measured
//! exactly over the segments it touches.

use crate::clip::kinematics::{self, Pose};
use crate::clip::motion::Motion;
use crate::clip::skeleton::Skeleton;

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
    pub(crate) fn window(&self, keys: &[usize], (lo, hi): (usize, usize)) -> f64 {
        let mut s = keys.partition_point(|&k| k < lo);
        let mut total = 0.0;
        while s + 1 < keys.len() && keys[s + 1] <= hi {
            total += self.cost(Segment::of(keys, s));
            s += 1;
        }
        total
    }

    /// [`Self::window`], or `None` once it is known to exceed `bound`.
    pub(crate) fn window_below(
        &self,
        keys: &[usize],
        (lo, hi): (usize, usize),
        bound: f64,
    ) -> Option<f64> {
        let mut s = keys.partition_point(|&k| k < lo);
        let mut total = 0.0;
        while s + 1 < keys.len() && keys[s + 1] <= hi {
            total += self.cost_below(Segment::of(keys, s), bound - total)?;
            s += 1;
        }
        Some(total)
    }

    /// The largest frame error of the segments of `keys` within frames `lo..=hi`.
    pub(crate) fn window_worst(&self, keys: &[usize], (lo, hi): (usize, usize)) -> f64 {
        let mut s = keys.partition_point(|&k| k < lo);
        let mut worst = 0.0f64;
        while s + 1 < keys.len() && keys[s + 1] <= hi {
            worst = worst.max(self.largest(Segment::of(keys, s)).0);
            s += 1;
        }
        worst
    }
}
