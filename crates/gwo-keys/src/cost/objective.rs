//! The fitness of a key set, eqs. (9)-(12) of the paper, to be minimised.
//!
//! ```text
//! f = l * E/Emax + (1 - l) * R      (9)      R = keys / N            (10)
//! Emax = E({0, N-1})                (11)     E = sum_n |F(n) - F'(n)|^2 / N   (12)
//! ```
//!
//! (The paper says "maximum"; the method only makes sense minimised.) When the
//! clip never moves, or moves along a straight line in channel space, Emax = 0
//! and the error term is taken as 0; "0" here means at most
//! [`NEGLIGIBLE_EMAX`] times the clip's variance, since rounding alone leaves
//! a residue of about 1e-30 of it. Since both
//! terms are sums over segments, `f` is `key_weight * keys + segment_weight *
//! sum of segment costs`, which is what the optimizers and the exact solver use.

use crate::clip::motion::Motion;
use crate::clip::skeleton::Skeleton;
use crate::cost::locks::Locks;
use crate::cost::positions::PositionCosts;
use crate::cost::segment::SegmentCosts;
use crate::cost::{Backend, Costs};
use crate::vocabulary::{Interpolation, Metric};

/// Emax below this fraction of the clip's variance is rounding noise: the
/// clip is exactly two keys' worth of motion.
pub const NEGLIGIBLE_EMAX: f64 = 1e-20;

/// The error, compression and fitness of one key set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Score {
    /// Number of keys.
    pub count: usize,
    /// E of eq. (12): mean over frames of the squared interpolation error.
    pub error: f64,
    /// f of eq. (9).
    pub fitness: f64,
}

/// Scores key sets of one clip for one weight `l`.
#[derive(Debug, Clone)]
pub struct Objective {
    costs: Costs,
    weight: f64,
    error_max: f64,
    /// Emax is (numerically) zero, so the error term is dropped.
    linear: bool,
}

impl Objective {
    /// The paper's objective: channel error, no gap limit; `weight` is `l` in [0, 1].
    pub fn new(motion: &Motion, weight: f64) -> Self {
        Objective::from_backend(Backend::Channels(SegmentCosts::new(motion)), weight)
    }

    /// The objective for `metric` with segments of at most `max_gap` frames
    /// (`None`: any); `interp` (how poses between keys are rebuilt) matters
    /// for positions only. Emax is measured over the whole clip whatever the gap.
    pub fn build(
        motion: &Motion,
        skeleton: &Skeleton,
        weight: f64,
        metric: Metric,
        interp: Interpolation,
        max_gap: Option<usize>,
    ) -> Self {
        let backend = match metric {
            Metric::Channels => {
                let table = SegmentCosts::new(motion);
                Backend::Channels(match max_gap {
                    Some(g) => table.with_max_gap(g),
                    None => table,
                })
            }
            Metric::Positions => {
                Backend::Positions(PositionCosts::new(motion, skeleton, interp, max_gap))
            }
        };
        Objective::from_backend(backend, weight)
    }

    fn from_backend(backend: Backend, weight: f64) -> Self {
        let (error_max, linear) = match &backend {
            Backend::Channels(c) => {
                let n = c.frames();
                let error_max = if n >= 2 {
                    c.cost(0, n - 1) / n as f64
                } else {
                    0.0
                };
                (error_max, error_max <= NEGLIGIBLE_EMAX * c.variance())
            }
            Backend::Chord(c) => {
                return Objective::from_backend(Backend::Positions(c.exact().clone()), weight);
            }
            Backend::Positions(p) => {
                let error_max = p.ends_cost() / p.frames().max(1) as f64;
                // A clip whose points never move has no error to speak of, whatever
                // rounding left: none, a negligible share of the variance, or every
                // point within the rounding noise on average.
                let noise = p.noise() * p.noise() * p.points() as f64;
                let linear = p.variance() == 0.0
                    || error_max <= NEGLIGIBLE_EMAX * p.variance()
                    || error_max <= noise;
                (error_max, linear)
            }
        };
        Objective {
            costs: Costs::new(backend),
            weight,
            error_max,
            linear,
        }
    }

    /// The objective a heuristic searches instead of this one: the same
    /// weight, Emax and locks over the chord surrogate of the joint-position
    /// costs (see [`crate::cost::positions::ChordCosts`]), or `None` for costs
    /// that are cheap already.
    pub fn surrogate(&self) -> Option<Objective> {
        self.costs.surrogate().map(|costs| Objective {
            costs,
            weight: self.weight,
            error_max: self.error_max,
            linear: self.linear,
        })
    }

    /// Forbids segments longer than `gap` frames, in either metric.
    pub fn with_max_gap(mut self, gap: usize) -> Self {
        self.costs = self.costs.with_max_gap(gap);
        self
    }

    /// Forbids segments that jump over any of `frames` (`--lock`), so that
    /// they are keys of every finite-fitness key set. Emax is unchanged.
    pub fn with_locks(mut self, frames: &[usize]) -> Self {
        let n = self.frames();
        self.costs = self
            .costs
            .with_locks((!frames.is_empty()).then(|| Locks::new(frames, n)));
        self
    }

    /// Number of frames N.
    pub fn frames(&self) -> usize {
        self.costs.frames()
    }

    /// The weight `l` of eq. (9).
    pub fn weight(&self) -> f64 {
        self.weight
    }

    /// Emax of eq. (11).
    pub fn error_max(&self) -> f64 {
        self.error_max
    }

    /// True when Emax is zero up to rounding (a static or straight-line clip):
    /// the error term of eq. (9) is then 0.
    pub fn is_linear(&self) -> bool {
        self.linear
    }

    /// The segment cost oracle.
    pub fn costs(&self) -> &Costs {
        &self.costs
    }

    /// Fitness added per key: (1 - l) / N.
    pub fn key_weight(&self) -> f64 {
        (1.0 - self.weight) / self.frames() as f64
    }

    /// Fitness per unit of summed squared error: l / (N * Emax), or 0 for a static clip.
    pub fn segment_weight(&self) -> f64 {
        if !self.linear {
            self.weight / (self.frames() as f64 * self.error_max)
        } else {
            0.0
        }
    }

    /// f of eq. (9) for a key count and error E.
    pub fn fitness_of(&self, count: usize, error: f64) -> f64 {
        let normalised = if !self.linear {
            error / self.error_max
        } else {
            0.0
        };
        self.weight * normalised + (1.0 - self.weight) * count as f64 / self.frames() as f64
    }

    /// E of eq. (12) for sorted keys, in O(keys x channels).
    pub fn error(&self, keys: &[usize]) -> f64 {
        self.costs.total(keys) / self.frames() as f64
    }

    /// Scores sorted keys that include the first and last frame.
    pub fn score(&self, keys: &[usize]) -> Score {
        let error = self.error(keys);
        Score {
            count: keys.len(),
            error,
            fitness: self.fitness_of(keys.len(), error),
        }
    }

    /// Fitness only, the quantity the optimizers compare. Infinite when a
    /// segment is not allowed (longer than the positions metric's gap).
    pub fn fitness(&self, keys: &[usize]) -> f64 {
        self.key_weight() * keys.len() as f64
            + weighted(self.segment_weight(), self.costs.total(keys))
    }
}

/// `weight * cost`, keeping a forbidden (infinite) cost infinite even when
/// the weight is 0 (a static clip), where the product would be NaN.
#[inline]
pub fn weighted(weight: f64, cost: f64) -> f64 {
    if cost.is_infinite() {
        f64::INFINITY
    } else {
        weight * cost
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fitness_forms_agree() {
        let values: Vec<f64> = (0..40).map(|k| ((k * 13 % 7) as f64).sin()).collect();
        let m = Motion::from_rows(20, 2, values);
        let obj = Objective::new(&m, 0.3);
        let keys = [0, 4, 9, 19];
        let s = obj.score(&keys);
        assert!((s.fitness - obj.fitness(&keys)).abs() < 1e-12);
        let ends = obj.score(&[0, 19]);
        assert!((ends.error - obj.error_max()).abs() < 1e-12);
        assert!((ends.fitness - (0.3 + 0.7 * 2.0 / 20.0)).abs() < 1e-12);
    }

    #[test]
    fn straight_line_motion_counts_as_zero_emax() {
        // Emax is a rounding residue here, not motion.
        let values: Vec<f64> = (0..100).flat_map(|n| [0.1 * n as f64, 3.0]).collect();
        let obj = Objective::new(&Motion::from_rows(100, 2, values), 0.3);
        assert!(obj.is_linear());
        assert_eq!(obj.segment_weight(), 0.0);
        assert!((obj.fitness(&[0, 99]) - 0.7 * 2.0 / 100.0).abs() < 1e-15);
    }

    #[test]
    fn static_clip_has_zero_error_term() {
        let m = Motion::from_rows(5, 1, vec![2.0; 5]);
        let obj = Objective::new(&m, 0.3);
        assert_eq!(obj.error_max(), 0.0);
        assert!((obj.score(&[0, 4]).fitness - 0.7 * 2.0 / 5.0).abs() < 1e-15);
    }
}
