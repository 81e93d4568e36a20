//! Segment costs: what a segment between two keys costs in the chosen
//! metric, with the segments that jump a locked frame forbidden.
//!
//! [`Costs`] is the one oracle every method and solver asks, whatever the
//! metric: a segment's cost, that cost only as far as it stays under a bound
//! (so the exact solver can refute long segments early), whether a segment
//! keeps every frame within a tolerance, the largest per-frame error of a key
//! set, and whether the exact solver can afford the clip. The metrics
//! themselves live in [`crate::cost::segment`] (channels, prefix sums) and
//! [`crate::cost::positions`] (joint positions after forward kinematics).

pub mod cubic;
pub mod interpolate;
pub mod locks;
pub mod objective;
pub mod per_channel;
pub mod positions;
pub mod segment;

use std::sync::Arc;

use crate::error::{Error, Result};
use crate::vocabulary::Metric;
use locks::Locks;
use positions::{Carry, ChordCosts, PositionCosts};
use segment::{SegmentCosts, coarse_to_fine};

/// Clips above this many frames need a gap limit for the exact solver.
pub const UNBOUNDED_LIMIT: usize = 20_000;

/// Clips above this many frames need a gap limit for the exact solver when
/// long segments are rebuilt frame by frame (`--metric positions`).
pub const UNBOUNDED_ON_DEMAND_LIMIT: usize = 5_000;

/// The error measure, as segment costs (sums over a segment's interior
/// frames), with the segments that jump a locked frame forbidden.
#[derive(Debug, Clone)]
pub struct Costs {
    backend: Backend,
    locks: Option<Arc<Locks>>,
}

/// The segment cost tables of one metric.
#[derive(Debug, Clone)]
pub enum Backend {
    /// Squared channel-space interpolation error (the paper's E).
    Channels(SegmentCosts),
    /// Squared joint-position error after forward kinematics.
    Positions(PositionCosts),
    /// The chord surrogate of the joint-position error (an estimate the
    /// heuristics search; see [`ChordCosts`]).
    Chord(ChordCosts),
}

/// Per-thread scratch space for [`Costs::bounded_cost`] and [`Costs::cost_within`].
#[derive(Debug, Default)]
pub struct Scratch {
    positions: Option<positions::Workspace>,
}

impl Costs {
    /// Costs of `backend`, no frame locked.
    pub fn new(backend: Backend) -> Self {
        Costs {
            backend,
            locks: None,
        }
    }

    /// These costs with segments longer than `gap` frames forbidden too.
    pub fn with_max_gap(mut self, gap: usize) -> Self {
        self.backend = match self.backend {
            Backend::Channels(c) => {
                let limit = c.max_gap().min(gap);
                Backend::Channels(c.with_max_gap(limit))
            }
            Backend::Positions(p) => Backend::Positions(p.with_limit(gap)),
            Backend::Chord(c) => Backend::Chord(c.with_limit(gap)),
        };
        self
    }

    /// These costs with `locks` forbidding the segments that jump them.
    pub fn with_locks(mut self, locks: Option<Locks>) -> Self {
        self.locks = locks.map(Arc::new);
        self
    }

    /// Cost of the interior of segment i..j (i < j); infinite when the
    /// segment is too long or jumps a locked frame.
    #[inline]
    pub fn cost(&self, i: usize, j: usize) -> f64 {
        if self.forbids(i, j) {
            return f64::INFINITY;
        }
        match &self.backend {
            Backend::Channels(c) => c.cost(i, j),
            Backend::Positions(p) => p.cost(i, j),
            Backend::Chord(c) => c.cost(i, j),
        }
    }

    /// Whether segment i..j jumps a locked frame.
    #[inline]
    fn forbids(&self, i: usize, j: usize) -> bool {
        self.locks.as_ref().is_some_and(|l| l.jumps(i, j))
    }

    /// The cost of i..j when it is at most `bound`, else `None` (also for a
    /// forbidden segment); when `Some`, equal to [`Self::cost`]. Segments
    /// rebuilt frame by frame stop as soon as they are certainly over the bound.
    pub fn bounded_cost(&self, i: usize, j: usize, bound: f64, work: &mut Scratch) -> Option<f64> {
        self.bounded_or_low(i, j, bound, false, work).ok()
    }

    /// The cost of i..j when it is at most `bound`, else `Err` with a lower
    /// bound on it above `bound` (infinite for a forbidden segment): what
    /// [`Self::bounded_cost`] learns, kept so it can be carried on
    /// ([`Self::carry`]). With `low_checked`, the caller has already found
    /// the lower bound of [`Self::lower_bound`] within `bound`.
    pub fn bounded_or_low(
        &self,
        i: usize,
        j: usize,
        bound: f64,
        low_checked: bool,
        work: &mut Scratch,
    ) -> std::result::Result<f64, f64> {
        if self.forbids(i, j) {
            return Err(f64::INFINITY);
        }
        match &self.backend {
            Backend::Channels(_) | Backend::Chord(_) => {
                let cost = self.cost(i, j);
                if cost <= bound { Ok(cost) } else { Err(cost) }
            }
            Backend::Positions(p) => {
                let w = work.positions.get_or_insert_with(|| p.workspace());
                p.bounded_or_low(i, j, bound, low_checked, w)
            }
        }
    }

    /// A lower bound `low` on the cost of i..j in the form that carries it
    /// to the longer segments from i without rebuilding a frame
    /// ([`Self::carried`]); `None` where costs are lookups anyway or the
    /// bound cannot be carried.
    /// A bound `work` has just found is carried point by point where it can be.
    pub fn carry(&self, i: usize, j: usize, low: f64, work: &Scratch) -> Option<Carry> {
        match &self.backend {
            Backend::Positions(p) => p.carry(i, j, low, work.positions.as_ref()),
            Backend::Channels(_) | Backend::Chord(_) => None,
        }
    }

    /// A lower bound on the cost of the carried segment's start to `j`
    /// (0 once the carried bound has worn off), exact as far as it is above
    /// `need`: one that cannot pass `need` may come back as 0.
    pub fn carried(&self, carry: &Carry, j: usize, need: f64, work: &mut Scratch) -> f64 {
        match &self.backend {
            Backend::Positions(p) => {
                let w = work.positions.get_or_insert_with(|| p.workspace());
                p.carried(carry, j, need, w)
            }
            Backend::Channels(_) | Backend::Chord(_) => 0.0,
        }
    }

    /// A lower bound on the cost of i..j that rebuilds no frame: the cost
    /// itself where it is a lookup (channels, tabulated segments), infinite
    /// for a forbidden segment. Given `most`, the cost a caller can use, a
    /// bound above it found cheaply may come back instead.
    pub fn lower_bound(&self, i: usize, j: usize, most: Option<f64>, work: &mut Scratch) -> f64 {
        if self.forbids(i, j) {
            return f64::INFINITY;
        }
        match &self.backend {
            Backend::Channels(_) | Backend::Chord(_) => self.cost(i, j),
            Backend::Positions(p) => {
                let w = work.positions.get_or_insert_with(|| p.workspace());
                p.lower_bound(i, j, most, w)
            }
        }
    }

    /// The cost of i..j when the segment is allowed and none of its interior
    /// frames has a per-frame error (see [`Self::largest_frame_error`]) above
    /// `tolerance`, else `None`. Frames are checked coarse to fine, so a
    /// segment that fails usually fails after a frame or two.
    pub fn cost_within(
        &self,
        i: usize,
        j: usize,
        tolerance: f64,
        work: &mut Scratch,
    ) -> Option<f64> {
        if j - i > self.max_gap() || self.forbids(i, j) {
            return None;
        }
        match &self.backend {
            Backend::Channels(c) => {
                let limit = tolerance * tolerance;
                let within = coarse_to_fine(j - i).all(|k| c.frame_error(i, j, i + k) <= limit);
                within.then(|| c.cost(i, j))
            }
            Backend::Positions(p) => {
                let w = work.positions.get_or_insert_with(|| p.workspace());
                p.cost_within(i, j, tolerance, w)
            }
            Backend::Chord(c) => {
                let p = c.exact();
                let w = work.positions.get_or_insert_with(|| p.workspace());
                p.cost_within(i, j, tolerance, w)
            }
        }
    }

    /// The largest per-frame error of sorted `keys` and its frame: the
    /// length of the channel error vector |F(n) - F'(n)|, or with the
    /// positions metric the largest single joint displacement.
    pub fn largest_frame_error(&self, keys: &[usize]) -> (f64, usize) {
        let (mut largest, mut at) = (0.0f64, keys.first().copied().unwrap_or(0));
        let mut work = self.scratch();
        for w in keys.windows(2) {
            let (e, n) = match &self.backend {
                Backend::Channels(c) => {
                    let (e, n) = (w[0] + 1..w[1])
                        .map(|n| (c.frame_error(w[0], w[1], n), n))
                        .fold((0.0f64, 0), |b, x| if x.0 > b.0 { x } else { b });
                    (e.sqrt(), n)
                }
                Backend::Positions(p) => {
                    let ws = work.positions.get_or_insert_with(|| p.workspace());
                    p.largest_in(w[0], w[1], ws)
                }
                Backend::Chord(c) => {
                    let p = c.exact();
                    let ws = work.positions.get_or_insert_with(|| p.workspace());
                    p.largest_in(w[0], w[1], ws)
                }
            };
            if e > largest {
                (largest, at) = (e, n);
            }
        }
        (largest, at)
    }

    /// Per-frame errors up to this are rounding, not error: 1e-10 of the
    /// largest (centred) channel value, or of the largest joint coordinate.
    pub fn noise_floor(&self) -> f64 {
        match &self.backend {
            Backend::Channels(c) => 1e-10 * (1.0 + c.largest_value()),
            Backend::Positions(p) => p.noise(),
            Backend::Chord(c) => c.exact().noise(),
        }
    }

    /// Refuses an exact solve this clip cannot afford without a gap limit:
    /// O(N^2) segment costs above [`UNBOUNDED_LIMIT`] frames, and segments
    /// rebuilt frame by frame above [`UNBOUNDED_ON_DEMAND_LIMIT`].
    pub fn check_exact_size(&self) -> Result<()> {
        let n = self.frames();
        let unlimited = self.max_gap() >= n;
        if self.evaluates_on_demand() && unlimited && n > UNBOUNDED_ON_DEMAND_LIMIT {
            return Err(Error::Config(format!(
                "the exact solver with --metric positions rebuilds frames for every pair of frames and \
                 this clip has {n} frames (at most {UNBOUNDED_ON_DEMAND_LIMIT}): give --max-gap G for an \
                 answer exact within it"
            )));
        }
        if n > UNBOUNDED_LIMIT && unlimited {
            return Err(Error::Config(format!(
                "the exact solver is O(N^2) and this clip has {n} frames: give --max-gap G \
                 (the longest distance between keys, e.g. 1000) for an answer exact within it"
            )));
        }
        Ok(())
    }

    /// Whether long segments are evaluated frame by frame when asked (so a
    /// solver should bound them, [`Self::bounded_cost`]) rather than looked up.
    pub fn evaluates_on_demand(&self) -> bool {
        match &self.backend {
            Backend::Channels(_) | Backend::Chord(_) => false,
            Backend::Positions(p) => p.max_gap() == usize::MAX,
        }
    }

    /// Fresh scratch space for one thread.
    pub fn scratch(&self) -> Scratch {
        Scratch::default()
    }

    /// The costs a heuristic searches: the chord surrogate of joint-position
    /// costs (same locks and gap limit), or `None` when these are cheap already.
    pub fn surrogate(&self) -> Option<Costs> {
        match &self.backend {
            Backend::Positions(p) => Some(Costs {
                backend: Backend::Chord(p.chord()),
                locks: self.locks.clone(),
            }),
            _ => None,
        }
    }

    /// Computes now, in parallel, every table a backend fills on demand:
    /// for callers that will read most segments (the exact solver), which
    /// would otherwise fill them one at a time as it scans.
    pub fn tabulate(&self) {
        match &self.backend {
            Backend::Channels(_) => {}
            Backend::Positions(p) => p.tabulate(),
            Backend::Chord(c) => c.tabulate(),
        }
    }

    /// The metric's tables.
    pub fn backend(&self) -> &Backend {
        &self.backend
    }

    /// The locked frames, if any.
    pub fn locks(&self) -> Option<&Locks> {
        self.locks.as_deref()
    }

    /// Number of frames N.
    pub fn frames(&self) -> usize {
        match &self.backend {
            Backend::Channels(c) => c.frames(),
            Backend::Positions(p) => p.frames(),
            Backend::Chord(c) => c.exact().frames(),
        }
    }

    /// Sum of segment costs over consecutive keys.
    pub fn total(&self, keys: &[usize]) -> f64 {
        keys.windows(2).map(|w| self.cost(w[0], w[1])).sum()
    }

    /// Longest allowed segment (`usize::MAX`: no limit).
    pub fn max_gap(&self) -> usize {
        match &self.backend {
            Backend::Channels(c) => c.max_gap(),
            Backend::Positions(p) => p.max_gap(),
            Backend::Chord(c) => c.exact().max_gap(),
        }
    }

    /// The error these costs measure (a surrogate measures as the costs it
    /// stands in for).
    pub fn metric(&self) -> Metric {
        match &self.backend {
            Backend::Channels(_) => Metric::Channels,
            Backend::Positions(_) | Backend::Chord(_) => Metric::Positions,
        }
    }
}
