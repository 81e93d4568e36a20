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

use std::sync::Arc;

use crate::interpolate::Interpolation;
use crate::locks::Locks;
use crate::motion::Motion;
use crate::positions::PositionCosts;
use crate::segment::SegmentCosts;
use crate::skeleton::Skeleton;

/// The error measure, as segment costs (sums over a segment's interior
/// frames), with the segments that jump a locked frame forbidden.
#[derive(Debug, Clone)]
pub struct Costs {
    measure: Measure,
    locks: Option<Arc<Locks>>,
}

/// The segment cost tables of one metric.
#[derive(Debug, Clone)]
pub enum Measure {
    /// Squared channel-space interpolation error (the paper's E).
    Channels(SegmentCosts),
    /// Squared joint-position error after forward kinematics.
    Positions(PositionCosts),
}

impl Costs {
    /// Cost of the interior of segment i..j (i < j); infinite when the
    /// segment is too long or jumps a locked frame.
    #[inline]
    pub fn cost(&self, i: usize, j: usize) -> f64 {
        if let Some(locks) = &self.locks
            && locks.jumps(i, j)
        {
            return f64::INFINITY;
        }
        match &self.measure {
            Measure::Channels(c) => c.cost(i, j),
            Measure::Positions(p) => p.cost(i, j),
        }
    }

    /// The metric's tables.
    pub fn measure(&self) -> &Measure {
        &self.measure
    }

    /// The joint-position tables, with `--metric positions`.
    pub fn positions(&self) -> Option<&PositionCosts> {
        match &self.measure {
            Measure::Positions(p) => Some(p),
            Measure::Channels(_) => None,
        }
    }

    /// The locked frames, if any.
    pub fn locks(&self) -> Option<&Locks> {
        self.locks.as_deref()
    }

    /// Number of frames N.
    pub fn frames(&self) -> usize {
        match &self.measure {
            Measure::Channels(c) => c.frames(),
            Measure::Positions(p) => p.frames(),
        }
    }

    /// Sum of segment costs over consecutive keys.
    pub fn total(&self, keys: &[usize]) -> f64 {
        keys.windows(2).map(|w| self.cost(w[0], w[1])).sum()
    }

    /// Longest allowed segment (`usize::MAX`: no limit).
    pub fn max_gap(&self) -> usize {
        match &self.measure {
            Measure::Channels(c) => c.max_gap(),
            Measure::Positions(p) => p.max_gap(),
        }
    }

    /// The metric's name in reports.
    pub fn metric(&self) -> &'static str {
        match &self.measure {
            Measure::Channels(_) => "channels",
            Measure::Positions(_) => "positions",
        }
    }
}

/// Which error the objective measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Metric {
    /// Channel space, the paper's E.
    Channels,
    /// Joint positions after forward kinematics.
    Positions {
        /// Longest allowed distance between consecutive keys (`None`: any;
        /// only the exact solver searches that form efficiently).
        max_gap: Option<usize>,
    },
}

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
    /// Prepares the prefix sums of `motion`; `weight` is `l` in [0, 1].
    pub fn new(motion: &Motion, weight: f64) -> Self {
        let costs = SegmentCosts::new(motion);
        let frames = motion.frames();
        let error_max = if frames >= 2 {
            costs.cost(0, frames - 1) / frames as f64
        } else {
            0.0
        };
        let linear = error_max <= NEGLIGIBLE_EMAX * costs.variance();
        Objective {
            costs: Costs {
                measure: Measure::Channels(costs),
                locks: None,
            },
            weight,
            error_max,
            linear,
        }
    }

    /// The objective for `metric`; `interp` matters for positions only.
    pub fn build(
        motion: &Motion,
        skeleton: &Skeleton,
        weight: f64,
        metric: Metric,
        interp: Interpolation,
    ) -> Self {
        match metric {
            Metric::Channels => Objective::new(motion, weight),
            Metric::Positions { max_gap } => {
                Objective::positions(motion, skeleton, weight, interp, max_gap)
            }
        }
    }

    /// Forbids segments longer than `gap` frames in the channel metric
    /// (the positions metric has its own gap).
    pub fn with_max_gap(mut self, gap: usize) -> Self {
        if let Measure::Channels(c) = self.costs.measure {
            self.costs.measure = Measure::Channels(c.with_max_gap(gap));
        }
        self
    }

    /// Forbids segments that jump over any of `frames` (`--lock`), so that
    /// they are keys of every finite-fitness key set. Emax is unchanged.
    pub fn with_locks(mut self, frames: &[usize]) -> Self {
        self.costs.locks =
            (!frames.is_empty()).then(|| Arc::new(Locks::new(frames, self.frames())));
        self
    }

    /// The objective on joint positions (`--metric positions`): segments of at
    /// most `max_gap` frames (any with `None`), rebuilt with `interp`. Emax is
    /// measured over the whole clip whatever the gap.
    pub fn positions(
        motion: &Motion,
        skeleton: &Skeleton,
        weight: f64,
        interp: Interpolation,
        max_gap: Option<usize>,
    ) -> Self {
        let costs = PositionCosts::new(motion, skeleton, interp, max_gap);
        let error_max = costs.ends_cost() / motion.frames().max(1) as f64;
        // A clip whose points never move has no error to speak of, whatever
        // rounding left: none, a negligible share of the variance, or every
        // point within the rounding noise on average.
        let noise = costs.noise() * costs.noise() * costs.points() as f64;
        let linear = costs.variance() == 0.0
            || error_max <= NEGLIGIBLE_EMAX * costs.variance()
            || error_max <= noise;
        Objective {
            costs: Costs {
                measure: Measure::Positions(costs),
                locks: None,
            },
            weight,
            error_max,
            linear,
        }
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
