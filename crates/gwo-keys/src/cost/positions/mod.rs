//! Segment costs in joint-position space (`--metric positions`).
//!
//! The cost of a segment is the sum over its interior frames of the squared
//! world-space distance between every joint (and End Site) of the original
//! pose and of the pose rebuilt between the two keys, with linear channel
//! interpolation or with slerp. Forward kinematics makes that nonlinear in
//! the channels, so there is no prefix-sum shortcut: segments are evaluated
//! frame by frame.
//!
//! Two forms:
//! - **limited** (`Some(gap)`): every segment of up to `gap` frames is
//!   evaluated once, when first asked for, into a banded table (or all at
//!   once, in parallel, by `tabulate`); longer segments are
//!   not allowed (infinite cost). The heuristics search this form.
//! - **unlimited** (`None`): short segments are tabulated and longer ones are
//!   evaluated when asked. [`PositionCosts::bounded_cost`] evaluates a
//!   segment coarse to fine and stops as soon as its partial sum exceeds a
//!   bound, which is what lets the exact solver consider every segment.

mod bound;
mod carry;
mod chord;
mod lanes;
mod line_distance;
mod model;
mod prefix;
mod trig;
mod turn;

use std::sync::{Arc, OnceLock};

use glam::{DQuat, DVec3};
use rayon::prelude::*;

use crate::clip::motion::Motion;
use crate::clip::skeleton::Skeleton;
use crate::cost::segment::coarse_to_fine;
use crate::vocabulary::Interpolation;
pub use carry::Carry;
use model::Model;

/// Largest table (entries) the positions metric builds: 1 GiB of f64.
pub const TABLE_LIMIT: usize = 1 << 27;

/// The gap the heuristics search within when `--max-gap` is not given.
pub const DEFAULT_SEARCH_GAP: usize = 64;

/// Segments tabulated by the unlimited form (longer ones are evaluated on demand).
const SHORT_GAP: usize = 8;

/// Banded table of joint-position segment costs.
#[derive(Debug, Clone)]
pub struct PositionCosts {
    model: Arc<Model>,
    frames: usize,
    /// Segments up to this length are in the table.
    gap: usize,
    /// Longest allowed segment; `None`: any.
    limit: Option<usize>,
    /// Row `i`: cost(i, i + len) at `len - 2`, len in 2..=gap, each row
    /// computed when first asked for ([`Self::tabulate`] computes them all
    /// at once, in parallel) and shared by every clone.
    table: Arc<[OnceLock<Box<[f64]>>]>,
    /// Sum over frames of the squared error with only the first and last frame as keys.
    ends_cost: f64,
    /// Mean over frames of the summed squared distance of the points to their mean.
    variance: f64,
}

impl PositionCosts {
    /// Limited to segments of `Some(gap)` frames (at least 1), all tabulated;
    /// or unlimited (`None`).
    pub fn new(
        motion: &Motion,
        skeleton: &Skeleton,
        interp: Interpolation,
        max_gap: Option<usize>,
    ) -> Self {
        let n = motion.frames();
        let model = Arc::new(Model::new(motion, skeleton, interp));
        let longest = n.saturating_sub(1).max(1);
        let gap = max_gap.unwrap_or(SHORT_GAP).max(1).min(longest);
        let limit = max_gap.filter(|&g| g < longest);
        let table = (0..n).map(|_| OnceLock::new()).collect::<Vec<_>>().into();
        let ends_cost = if n >= 3 {
            model.segment(0, n - 1, &mut model.workspace())
        } else {
            0.0
        };
        let variance = model.variance();
        PositionCosts {
            model,
            frames: n,
            gap,
            limit,
            table,
            ends_cost,
            variance,
        }
    }

    /// The tabulated costs of the segments from `i`: cost(i, i + len) at
    /// `len - 2` for len in 2..=gap (infinite past the clip's end).
    #[inline]
    fn row(&self, i: usize) -> &[f64] {
        self.table[i].get_or_init(|| self.compute_row(i))
    }

    fn compute_row(&self, i: usize) -> Box<[f64]> {
        let mut work = self.model.workspace();
        (2..=self.gap)
            .map(|len| {
                if i + len >= self.frames {
                    f64::INFINITY
                } else {
                    self.model.segment(i, i + len, &mut work)
                }
            })
            .collect()
    }

    /// Computes every row of the table now, in parallel: for callers that
    /// will read most of it (the exact solver).
    pub fn tabulate(&self) {
        self.table.par_iter().enumerate().for_each(|(i, row)| {
            row.get_or_init(|| self.compute_row(i));
        });
    }

    /// These costs with segments longer than `gap` frames forbidden too.
    pub fn with_limit(mut self, gap: usize) -> Self {
        let longest = self.frames.saturating_sub(1).max(1);
        let limit = self.limit.unwrap_or(usize::MAX).min(gap.max(1));
        self.limit = (limit < longest).then_some(limit);
        self
    }

    /// Number of frames N.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// How poses between keys are rebuilt.
    pub fn interp(&self) -> Interpolation {
        self.model.interp
    }

    /// Longest segment allowed (`usize::MAX` when any length is).
    pub fn max_gap(&self) -> usize {
        self.limit.unwrap_or(usize::MAX)
    }

    /// Summed squared joint-position error of the interior of `i..j`:
    /// infinite beyond the limit, evaluated frame by frame beyond the table.
    #[inline]
    pub fn cost(&self, i: usize, j: usize) -> f64 {
        let len = j - i;
        if self.limit.is_some_and(|g| len > g) {
            f64::INFINITY
        } else if len < 2 {
            0.0
        } else if len <= self.gap {
            self.row(i)[len - 2]
        } else {
            self.model.segment(i, j, &mut self.model.workspace())
        }
    }

    /// The cost of `i..j` when it is at most `bound`, else `None`; when
    /// `Some`, equal to [`Self::cost`]. See [`Self::bounded_or_low`].
    pub fn bounded_cost(
        &self,
        i: usize,
        j: usize,
        bound: f64,
        work: &mut Workspace,
    ) -> Option<f64> {
        self.bounded_or_low(i, j, bound, false, work).ok()
    }

    /// The cost of `i..j` when it is at most `bound` (equal to
    /// [`Self::cost`]), else `Err` with a lower bound on it that is above
    /// `bound` (infinite beyond the gap limit). Frames are rebuilt coarse to
    /// fine (the middle and the quarters first), and after each level the
    /// frames not yet rebuilt are bounded below by their stretches' chords
    /// and, on the shortest stretches, by continuity (see
    /// [`Model::bounded_segment`]), so a segment far worse than the bound is
    /// refuted after a few frames.
    /// With `low_checked`, the caller has already found the lower bound of
    /// [`Self::lower_bound`] within `bound`, and it is not computed again.
    pub fn bounded_or_low(
        &self,
        i: usize,
        j: usize,
        bound: f64,
        low_checked: bool,
        work: &mut Workspace,
    ) -> Result<f64, f64> {
        let len = j - i;
        if self.limit.is_some_and(|g| len > g) {
            return Err(f64::INFINITY);
        }
        let within = |c: f64| if c <= bound { Ok(c) } else { Err(c) };
        if len < 2 {
            return within(0.0);
        }
        if len <= self.gap {
            return within(self.row(i)[len - 2]);
        }
        if bound.is_finite() && !low_checked {
            let low = self.model.chord_bound(i, j, work);
            if low > bound {
                return Err(low);
            }
        }
        self.model.bounded_segment(i, j, bound, work)
    }

    /// The lower bound `low` on the cost of `i..j`, in the form that carries
    /// it to the longer segments from `i` ([`Self::carried`]); `None` when it
    /// cannot be carried (slerped rebuilds, no bound).
    /// When `low` is the chord bound on i..j that `work` computed last
    /// ([`Self::lower_bound`]), it is carried point by point.
    pub fn carry(&self, i: usize, j: usize, low: f64, work: Option<&Workspace>) -> Option<Carry> {
        let roots = work
            .filter(|w| w.roots_of == Some((i, j, low.to_bits())))
            .map(|w| &w.roots[..]);
        self.model.carry(i, j, low, roots)
    }

    /// A lower bound on the cost of `carry`'s start to `j`, from the carried
    /// bound alone (0 once it has worn off, or once it cannot pass `need`);
    /// infinite beyond the gap limit.
    pub fn carried(&self, carry: &Carry, j: usize, need: f64, work: &mut Workspace) -> f64 {
        if self.limit.is_some_and(|g| j - carry.start() > g) {
            return f64::INFINITY;
        }
        self.model.carried(carry, j, need, work)
    }

    /// A lower bound on [`Self::cost`] of i..j that rebuilds no frame: the
    /// chord bound of the key poses, or the cost where it is tabulated.
    /// When the roots alone already cost more than `most`, it is their
    /// share, found without the other points' bends.
    pub fn lower_bound(&self, i: usize, j: usize, most: Option<f64>, work: &mut Workspace) -> f64 {
        let len = j - i;
        if self.limit.is_some_and(|g| len > g) {
            return f64::INFINITY;
        } else if len < 2 {
            return 0.0;
        } else if len <= self.gap {
            return self.row(i)[len - 2];
        }
        if let Some(most) = most {
            let roots = self.model.roots_share(i, j);
            if roots > most {
                return roots;
            }
        }
        self.model.chord_bound(i, j, work)
    }

    /// The summed squared error of `i..j` when no interior frame has a point
    /// displaced by more than `tolerance`, else `None` (frames are checked
    /// coarse to fine, so a segment that fails usually fails fast).
    pub fn cost_within(
        &self,
        i: usize,
        j: usize,
        tolerance: f64,
        work: &mut Workspace,
    ) -> Option<f64> {
        if self.limit.is_some_and(|g| j - i > g) {
            return None;
        }
        let len = j - i;
        // Every frame within the tolerance keeps each point's share of the
        // segment's cost within (interior frames) x tolerance^2, so one
        // point's chord lower bound above that refutes the segment without
        // rebuilding a frame.
        if len > self.gap {
            let most = (len - 1) as f64 * tolerance * tolerance * (1.0 + 1e-9);
            if self.model.root_exceeds(i, j, most)
                || self.model.segment_chord(i, j, work).largest > most
            {
                return None;
            }
        }
        // The per-frame errors, summed in frame order once all are in.
        let mut errors = std::mem::take(&mut work.errors);
        errors.clear();
        errors.resize(len + 1, 0.0);
        let within = coarse_to_fine(len).all(|offset| {
            let (sum, largest) = self.model.frame_errors(i, j, i + offset, work);
            errors[offset] = sum;
            largest <= tolerance
        });
        let cost = within.then(|| errors.iter().sum());
        work.errors = errors;
        cost
    }

    /// The largest single point displacement over the interior frames of
    /// i..j, and its frame (i when the segment has no interior).
    pub fn largest_in(&self, i: usize, j: usize, work: &mut Workspace) -> (f64, usize) {
        (i + 1..j)
            .map(|n| (self.model.frame_errors(i, j, n, work).1, n))
            .fold((0.0, i), |best, x| if x.0 > best.0 { x } else { best })
    }

    /// Points per pose (joints and End Sites).
    pub fn points(&self) -> usize {
        self.model.points
    }

    /// Displacements below this are rounding (1e-10 of the largest coordinate).
    pub fn noise(&self) -> f64 {
        self.model.slack * 100.0
    }

    /// Reusable buffers for [`Self::bounded_cost`], one per thread.
    pub fn workspace(&self) -> Workspace {
        self.model.workspace()
    }

    /// The cost of the whole clip as one segment (any length).
    pub fn ends_cost(&self) -> f64 {
        self.ends_cost
    }

    /// Mean over frames of the points' summed squared distance to their mean positions.
    pub fn variance(&self) -> f64 {
        self.variance
    }
}

/// The chord surrogate of [`PositionCosts`]: each segment's cost were every
/// point to move along the straight line between its places at the two keys,
/// from prefix sums in O(points). Not a bound, an estimate, close to the
/// true cost once Euler angles are continuous; the heuristics search it, and
/// their result is then polished on the true costs.
#[derive(Debug, Clone)]
pub struct ChordCosts {
    /// The true costs it stands in for (feasibility and per-frame errors are theirs).
    exact: PositionCosts,
}

impl ChordCosts {
    /// [`PositionCosts::tabulate`] of the true costs.
    pub fn tabulate(&self) {
        self.exact.tabulate();
    }

    /// The estimate of segment i..j's cost (infinite beyond the gap limit).
    #[inline]
    pub fn cost(&self, i: usize, j: usize) -> f64 {
        let len = j - i;
        if self.exact.limit.is_some_and(|g| len > g) {
            f64::INFINITY
        } else if len < 2 {
            0.0
        } else {
            self.exact.model.chord_estimate(i, j)
        }
    }

    /// The true costs it stands in for.
    pub fn exact(&self) -> &PositionCosts {
        &self.exact
    }

    /// These costs with segments longer than `gap` frames forbidden too.
    pub fn with_limit(self, gap: usize) -> Self {
        ChordCosts {
            exact: self.exact.with_limit(gap),
        }
    }
}

impl PositionCosts {
    /// The chord surrogate of these costs, with the same gap limit.
    pub fn chord(&self) -> ChordCosts {
        ChordCosts {
            exact: self.clone(),
        }
    }
}

/// Reused buffers for rebuilding poses on one thread.
#[derive(Debug)]
pub struct Workspace {
    rot: Vec<DQuat>,
    pos: Vec<DVec3>,
    local_rot: Vec<DQuat>,
    local_pos: Vec<DVec3>,
    /// Squared error of each interior frame rebuilt so far (NaN: not yet).
    errors: Vec<f64>,
    /// Lower bounds on D over a stretch between rebuilt frames.
    lows: Vec<f64>,
    /// Per joint: bounds on how far its world position and rotation move per frame.
    drift: Vec<(f64, f64)>,
    /// Per joint: the bound on its rotation's angular speed, and on its
    /// world rotation's angular acceleration (for the bends).
    speeds: Vec<f64>,
    accels: Vec<f64>,
    /// Rebuilt points of the frames rebuilt so far (centred, by offset, in
    /// the layout of the chord's per-point sums), for the chord bound.
    rebuilt: Vec<f64>,
    /// Per point, the bound on its rebuilt path's second derivative over
    /// the segment, and that segment.
    bends: Vec<f64>,
    bends_of: Option<(usize, usize)>,
    /// Per point, the root of its share of the last chord bound, and that
    /// bound's segment and value (bits), for a carry point by point.
    roots: Vec<f64>,
    roots_of: Option<(usize, usize, u64)>,
    /// Per point, its squared errors summed over the frames rebuilt so far,
    /// and its shares of the stretches' chord bounds at the last level.
    point_errors: Vec<f64>,
    stretch_shares: Vec<f64>,
    /// Buffers for rebuilding four frames at once.
    batch: lanes::Batch,
    /// Whether this CPU has AVX2.
    avx2: bool,
    /// Half Euler angles of the frame being rebuilt, and their sines and cosines.
    half: Vec<f64>,
    sines: Vec<f64>,
    cosines: Vec<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A clip of `fixtures/`, for the tests of this module and its parts.
    pub(super) fn clip(name: &str) -> crate::clip::Clip {
        let path = format!("{}/../../fixtures/{name}", env!("CARGO_MANIFEST_DIR"));
        crate::io::bvh::load(std::path::Path::new(&path)).unwrap()
    }

    #[test]
    fn every_segment_up_to_the_gap_is_tabulated() {
        let clip = clip("static.bvh");
        let costs =
            PositionCosts::new(&clip.motion, &clip.skeleton, Interpolation::Linear, Some(5));
        for i in 0..20 {
            for j in i + 1..20 {
                let c = costs.cost(i, j);
                assert_eq!(c.is_finite(), j - i <= 5, "{i}..{j}: {c}");
            }
        }
    }

    #[test]
    fn unlimited_costs_agree_with_the_table_and_bounds_refute_only_above() {
        let clip = clip("wave.bvh");
        let n = clip.motion.frames();
        for interp in [Interpolation::Linear, Interpolation::Slerp] {
            let full = PositionCosts::new(&clip.motion, &clip.skeleton, interp, Some(n));
            let open = PositionCosts::new(&clip.motion, &clip.skeleton, interp, None);
            assert_eq!(open.max_gap(), usize::MAX);
            let mut work = open.workspace();
            for i in (0..n).step_by(13) {
                for j in (i + 1..n).step_by(7) {
                    let exact = full.cost(i, j);
                    let direct = open.cost(i, j);
                    assert!(
                        (direct - exact).abs() <= 1e-12 * exact.max(1e-300),
                        "{i}..{j}"
                    );
                    let tolerance = 1e-12 * exact;
                    let above = open.bounded_cost(i, j, exact * 1.001 + 1e-300, &mut work);
                    let c = above.unwrap_or_else(|| panic!("{i}..{j} refuted above its cost"));
                    assert!((c - exact).abs() <= tolerance, "{i}..{j}: {c} vs {exact}");
                    if exact > 0.0 {
                        assert_eq!(open.bounded_cost(i, j, exact * 0.999, &mut work), None);
                    }
                }
            }
        }
    }
}
