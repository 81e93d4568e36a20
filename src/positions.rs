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
//!   evaluated once, in parallel, into a banded table; longer segments are
//!   not allowed (infinite cost). The heuristics search this form.
//! - **unlimited** (`None`): short segments are tabulated and longer ones are
//!   evaluated when asked. [`PositionCosts::bounded_cost`] evaluates a
//!   segment coarse to fine and stops as soon as its partial sum exceeds a
//!   bound, which is what lets the exact solver consider every segment.

use std::sync::Arc;

use glam::{DQuat, DVec3};
use rayon::prelude::*;

use crate::interpolate::Interpolation;
use crate::kinematics;
use crate::motion::Motion;
use crate::skeleton::{Channel, Skeleton};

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
    /// cost(i, i + len) at `i * width + (len - 2)`, len in 2..=gap.
    table: Vec<f64>,
    width: usize,
    /// Sum over frames of the squared error with only the first and last frame as keys.
    ends_cost: f64,
    /// Mean over frames of the summed squared distance of the points to their mean.
    variance: f64,
}

/// What rebuilding a pose between two keys needs: the skeleton, the key
/// frames' channels and local transforms, and the original world points.
#[derive(Debug)]
struct Model {
    skeleton: Skeleton,
    motion: Motion,
    interp: Interpolation,
    /// Per joint: slerped (three distinct rotation axes) or interpolated linearly, as `reconstruct_with` does.
    slerp_joint: Vec<bool>,
    /// Local rotation and translation of joint k at frame n, at `n * joints + k`.
    rotations: Vec<DQuat>,
    translations: Vec<DVec3>,
    joints: usize,
    /// World points (joints, then End Sites) of frame n, at `n * points ..`.
    poses: Vec<DVec3>,
    points: usize,
    /// Stacked length of the original points' moves from frame n to n + 1,
    /// less the first root's move.
    relative_steps: Vec<f64>,
    /// The first root's move from frame n to n + 1.
    root_steps: Vec<DVec3>,
    /// Absolute margin on a step's bound: 1e-12 of the largest coordinate.
    slack: f64,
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
        let width = gap.saturating_sub(1).max(1);
        let mut table = vec![f64::INFINITY; n * width];
        table
            .par_chunks_mut(width)
            .enumerate()
            .for_each(|(i, row)| {
                let mut work = model.workspace();
                for len in 2..=gap {
                    if i + len >= n {
                        break;
                    }
                    row[len - 2] = model.segment(i, i + len, &mut work);
                }
            });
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
            width,
            ends_cost,
            variance,
        }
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
        if len < 2 {
            0.0
        } else if len <= self.gap {
            self.table[i * self.width + len - 2]
        } else if self.limit.is_some_and(|g| len > g) {
            f64::INFINITY
        } else {
            self.model.segment(i, j, &mut self.model.workspace())
        }
    }

    /// The cost of `i..j` when it is at most `bound`, else `None`; when
    /// `Some`, equal to [`Self::cost`]. Frames are rebuilt coarse to fine
    /// (the middle first), and after each level the frames not yet rebuilt
    /// are bounded below by continuity (see [`Model::bounded_segment`]), so
    /// a segment far worse than the bound is refuted after a few frames.
    pub fn bounded_cost(
        &self,
        i: usize,
        j: usize,
        bound: f64,
        work: &mut Workspace,
    ) -> Option<f64> {
        let len = j - i;
        if len < 2 {
            return (0.0 <= bound).then_some(0.0);
        }
        if len <= self.gap {
            let c = self.table[i * self.width + len - 2];
            return (c <= bound).then_some(c);
        }
        if self.limit.is_some_and(|g| len > g) {
            return None;
        }
        self.model.bounded_segment(i, j, bound, work)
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
}

impl Model {
    fn new(motion: &Motion, skeleton: &Skeleton, interp: Interpolation) -> Self {
        let n = motion.frames();
        let joints = skeleton.joints.len();
        let mut rotations = Vec::with_capacity(n * joints);
        let mut translations = Vec::with_capacity(n * joints);
        let mut poses = Vec::new();
        let mut points = 0;
        for row in motion.rows() {
            let local = kinematics::local_transforms(skeleton, row);
            let pose = kinematics::pose_from_locals(skeleton, &local);
            points = pose.len();
            poses.extend(pose);
            for (r, t) in local {
                rotations.push(r);
                translations.push(t);
            }
        }
        let slerp_joint = skeleton
            .joints
            .iter()
            .map(|j| crate::interpolate::slerps(&j.channels))
            .collect();
        let mut relative_steps = Vec::with_capacity(n);
        let mut root_steps = Vec::with_capacity(n);
        for f in 1..n {
            let (a, b) = (
                &poses[(f - 1) * points..f * points],
                &poses[f * points..(f + 1) * points],
            );
            let root = b[0] - a[0];
            let moved: f64 = a
                .iter()
                .zip(b)
                .map(|(p, q)| (*q - *p - root).length_squared())
                .sum();
            relative_steps.push(moved.sqrt());
            root_steps.push(root);
        }
        let largest = poses
            .iter()
            .map(|p| p.abs().max_element())
            .fold(0.0, f64::max);
        Model {
            relative_steps,
            root_steps,
            slack: 1e-12 * (1.0 + largest),
            skeleton: skeleton.clone(),
            motion: motion.clone(),
            interp,
            slerp_joint,
            rotations,
            translations,
            joints,
            poses,
            points,
        }
    }

    fn workspace(&self) -> Workspace {
        Workspace {
            rot: vec![DQuat::IDENTITY; self.joints],
            pos: vec![DVec3::ZERO; self.joints],
            local_rot: vec![DQuat::IDENTITY; self.joints],
            local_pos: vec![DVec3::ZERO; self.joints],
            errors: Vec::new(),
            lows: Vec::new(),
            drift: vec![(0.0, 0.0); self.joints],
        }
    }

    /// Mean over frames of the summed squared distance of the points to their mean.
    fn variance(&self) -> f64 {
        let (n, points) = (self.motion.frames(), self.points);
        if n == 0 || points == 0 {
            return 0.0;
        }
        let mut mean = vec![DVec3::ZERO; points];
        for pose in self.poses.chunks(points) {
            for (m, v) in mean.iter_mut().zip(pose) {
                *m += *v / n as f64;
            }
        }
        self.poses
            .chunks(points)
            .map(|p| {
                p.iter()
                    .zip(&mean)
                    .map(|(v, m)| v.distance_squared(*m))
                    .sum::<f64>()
            })
            .sum::<f64>()
            / n as f64
    }

    /// The cost of i..j if at most `bound` (summed in frame order, as
    /// [`Self::segment`]), else `None`.
    ///
    /// Write D(n) for the length of frame n's error vector E(n) (all points'
    /// displacements stacked), so the cost is the sum of D(n)^2. From one
    /// frame to the next, |D(n+1) - D(n)| <= |E(n+1) - E(n)|, which is at
    /// most the original points' move relative to the first root
    /// (`relative_steps`), plus sqrt(points) times the gap between that
    /// root's move and its lerped move v, plus the rebuilt points' drift
    /// from v (see [`Self::rate`]). Frames are rebuilt at the middle, then the quarters,
    /// and so on; after each level every frame not rebuilt yet gets the lower
    /// bound max(0, D(s) - that distance) from its two nearest rebuilt frames
    /// s, and the sum of exact and bounded terms is compared with `bound`.
    fn bounded_segment(&self, i: usize, j: usize, bound: f64, w: &mut Workspace) -> Option<f64> {
        let len = j - i;
        let drift = self.rate(i, j, w);
        w.errors.clear();
        w.errors.resize(len + 1, f64::NAN);
        w.errors[0] = 0.0;
        w.errors[len] = 0.0;
        let mut stride = len.next_power_of_two() / 2;
        let mut first = true;
        while stride >= 1 {
            let step = if first { stride } else { 2 * stride };
            let mut offset = stride;
            while offset < len {
                let e = self.frame_error(i, j, i + offset, w);
                w.errors[offset] = e;
                offset += step;
            }
            first = false;
            if stride > 1 && self.exceeds(i, drift, w, bound) {
                return None;
            }
            stride /= 2;
        }
        let total: f64 = w.errors[1..len].iter().sum();
        (total <= bound).then_some(total)
    }

    /// Whether the segment starting at `i` certainly costs more than `bound`:
    /// the sum over its interior of the squared errors where known
    /// (`errors[offset]`, NaN where not) and, where not, of the squared
    /// continuity bound from the nearest known frames on either side.
    fn exceeds(&self, i: usize, drift: (DVec3, f64), w: &mut Workspace, bound: f64) -> bool {
        let (v, rate) = drift;
        let len = w.errors.len() - 1;
        let root_weight = (self.points as f64).sqrt();
        // How much D can change from frame i + s to i + s + 1.
        // Relative margin, plus an absolute one for the rounding of positions
        // (about 1e-16 of their size) when the steps themselves are near 0.
        let step = |s: usize| {
            (self.relative_steps[i + s]
                + root_weight * (self.root_steps[i + s] - v).length()
                + rate)
                * (1.0 + 1e-9)
                + self.slack
        };
        // Compared against the sum with a margin, so rounding cannot refute a segment that fits.
        let limit = bound * (1.0 + 1e-9);
        let errors = &w.errors;
        let lows = &mut w.lows;
        let mut total = 0.0;
        let mut left = 0;
        while left < len {
            let right = (left + 1..=len)
                .find(|&k| !errors[k].is_nan())
                .expect("the last frame is known");
            let (da, db) = (errors[left].sqrt(), errors[right].sqrt());
            // The bound from the left falls with m and the one from the right
            // rises, so each is positive on one stretch at its own end.
            lows.clear();
            let mut reach = da;
            let mut m = left + 1;
            while m < right {
                reach -= step(m - 1);
                if reach <= 0.0 {
                    break;
                }
                lows.push(reach);
                m += 1;
            }
            let mut reach = db;
            let mut k = right;
            while k > left + 1 {
                reach -= step(k - 1);
                k -= 1;
                if reach <= 0.0 {
                    break;
                }
                match lows.get_mut(k - left - 1) {
                    Some(low) => *low = low.max(reach),
                    None => total += reach * reach,
                }
            }
            total += lows.iter().map(|l| l * l).sum::<f64>();
            if right < len {
                total += errors[right];
            }
            if total > limit {
                return true;
            }
            left = right;
        }
        false
    }

    /// The rebuilt pose's motion between keys i and j, relative to the
    /// first root's: that root moves by the constant `v` per frame (it is
    /// lerped), and every point moves by `v` plus at most `rate` (stacked
    /// length over all points) from one frame to the next. Every factor of a
    /// joint's rotation turns by a fixed angle per frame (each Euler angle
    /// linearly, or the slerp arc), and rotation angles add along the chain,
    /// so a point's drift is at most (its parent's drift) + (the parent's
    /// turn) x (its offset) + (its own translation's move).
    fn rate(&self, i: usize, j: usize, w: &mut Workspace) -> (DVec3, f64) {
        let joints = self.joints;
        let per_frame = 1.0 / (j - i) as f64;
        let (fa, fb) = (self.motion.frame(i), self.motion.frame(j));
        let v = (self.translations[j * joints] - self.translations[i * joints]) * per_frame;
        let mut total = 0.0;
        for (k, joint) in self.skeleton.joints.iter().enumerate() {
            let (ta, tb) = (
                self.translations[i * joints + k],
                self.translations[j * joints + k],
            );
            let slerp = self.interp == Interpolation::Slerp && self.slerp_joint[k];
            let turn = if slerp {
                let (qa, qb) = (
                    self.rotations[i * joints + k],
                    self.rotations[j * joints + k],
                );
                // The angle of qa^-1 qb, by atan2 (well conditioned near 0,
                // unlike acos of the dot product). glam blends nearly equal
                // quaternions linearly, which turns up to about 1e-4 faster
                // than slerp at mid-segment: allow 1e-3.
                let d = qa.conjugate() * qb;
                2.0 * d.xyz().length().atan2(d.w.abs()) * 1.001
            } else {
                joint
                    .channels
                    .iter()
                    .enumerate()
                    .filter(|(_, c)| c.is_rotation())
                    .map(|(c, _)| {
                        let col = joint.first_column + c;
                        (fb[col] - fa[col]).to_radians().abs()
                    })
                    .sum()
            } * per_frame;
            let shift = ta.distance(tb) * per_frame;
            let (moved, turned) = match joint.parent {
                None if k == 0 => (0.0, turn),
                None => (shift + v.length(), turn),
                Some(p) => {
                    let (pm, pt) = w.drift[p];
                    (pm + pt * ta.length().max(tb.length()) + shift, pt + turn)
                }
            };
            w.drift[k] = (moved, turned);
            total += moved * moved;
            if let Some(e) = joint.end_site {
                let end = moved + turned * DVec3::from_array(e).length();
                total += end * end;
            }
        }
        (v, total.sqrt() * (1.0 + 1e-9))
    }

    /// Sum over the interior frames of i..j of the squared point distances, in frame order.
    fn segment(&self, i: usize, j: usize, work: &mut Workspace) -> f64 {
        (i + 1..j).map(|n| self.frame_error(i, j, n, work)).sum()
    }

    /// Summed squared distance of frame n's points from the pose rebuilt between keys i and j.
    fn frame_error(&self, i: usize, j: usize, n: usize, s: &mut Workspace) -> f64 {
        self.frame_errors(i, j, n, s).0
    }

    /// Frame n's points against the pose rebuilt between keys i and j: the
    /// summed squared distance and the largest single distance.
    fn frame_errors(&self, i: usize, j: usize, n: usize, s: &mut Workspace) -> (f64, f64) {
        let joints = self.joints;
        let (ra, rb) = (
            &self.rotations[i * joints..(i + 1) * joints],
            &self.rotations[j * joints..(j + 1) * joints],
        );
        let (ta, tb) = (
            &self.translations[i * joints..(i + 1) * joints],
            &self.translations[j * joints..(j + 1) * joints],
        );
        let (fa, fb) = (self.motion.frame(i), self.motion.frame(j));
        let t = (n - i) as f64 / (j - i) as f64;
        for (k, joint) in self.skeleton.joints.iter().enumerate() {
            // a + t (b - a): exact when both keys agree, unlike a (1 - t) + b t.
            s.local_pos[k] = ta[k] + (tb[k] - ta[k]) * t;
            let slerp = self.interp == Interpolation::Slerp && self.slerp_joint[k];
            s.local_rot[k] = match slerp {
                true => {
                    let b = if ra[k].dot(rb[k]) < 0.0 {
                        -rb[k]
                    } else {
                        rb[k]
                    };
                    ra[k].slerp(b, t)
                }
                false => {
                    let mut q = DQuat::IDENTITY;
                    for (c, channel) in joint.channels.iter().enumerate() {
                        let col = joint.first_column + c;
                        let angle = (fa[col] + t * (fb[col] - fa[col])).to_radians();
                        q = turn(q, *channel, angle);
                    }
                    q
                }
            };
        }
        let original = &self.poses[n * self.points..(n + 1) * self.points];
        let mut total = 0.0;
        let mut largest: f64 = 0.0;
        for (k, joint) in self.skeleton.joints.iter().enumerate() {
            let (r, p) = match joint.parent {
                None => (s.local_rot[k], s.local_pos[k]),
                Some(parent) => (
                    s.rot[parent] * s.local_rot[k],
                    s.pos[parent] + s.rot[parent] * s.local_pos[k],
                ),
            };
            s.rot[k] = r;
            s.pos[k] = p;
            let d = p.distance_squared(original[k]);
            total += d;
            largest = largest.max(d);
        }
        let mut end = joints;
        for (k, joint) in self.skeleton.joints.iter().enumerate() {
            if let Some(e) = joint.end_site {
                let p = s.pos[k] + s.rot[k] * DVec3::from_array(e);
                let d = p.distance_squared(original[end]);
                total += d;
                largest = largest.max(d);
                end += 1;
            }
        }
        (total, largest.sqrt())
    }
}

/// The interior offsets 1..len of a segment, the middle first, then the
/// quarters, and so on.
pub fn coarse_to_fine(len: usize) -> impl Iterator<Item = usize> {
    let top = len.next_power_of_two() / 2;
    std::iter::successors((top > 0).then_some(top), |&s| (s > 1).then_some(s / 2)).flat_map(
        move |stride| {
            let step = if stride == top { stride } else { 2 * stride };
            (stride..len).step_by(step.max(1))
        },
    )
}

/// `q` times the rotation by `angle` about the channel's axis (unchanged
/// for a position channel): the product with a one-axis quaternion, written
/// out so it takes 8 multiplications instead of 16.
#[inline]
fn turn(q: DQuat, channel: Channel, angle: f64) -> DQuat {
    let (s, c) = (0.5 * angle).sin_cos();
    let (x, y, z, w) = (q.x, q.y, q.z, q.w);
    match channel {
        Channel::Xrotation => {
            DQuat::from_xyzw(x * c + w * s, y * c + z * s, z * c - y * s, w * c - x * s)
        }
        Channel::Yrotation => {
            DQuat::from_xyzw(x * c - z * s, y * c + w * s, z * c + x * s, w * c - y * s)
        }
        Channel::Zrotation => {
            DQuat::from_xyzw(x * c + y * s, y * c - x * s, z * c + w * s, w * c - z * s)
        }
        _ => q,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn clip(name: &str) -> crate::bvh::Clip {
        let path = format!("{}/fixtures/{name}", env!("CARGO_MANIFEST_DIR"));
        crate::bvh::load(std::path::Path::new(&path)).unwrap()
    }

    #[test]
    fn coarse_to_fine_visits_every_interior_offset_once() {
        for len in 0..40 {
            let mut seen: Vec<usize> = coarse_to_fine(len).collect();
            if len >= 2 {
                assert_eq!(seen[0], len.next_power_of_two() / 2, "{len}");
            }
            seen.sort_unstable();
            assert_eq!(seen, (1..len).collect::<Vec<_>>(), "{len}");
        }
    }

    #[test]
    fn one_axis_turns_match_the_quaternion_product() {
        let q = DQuat::from_xyzw(0.3, -0.5, 0.1, 0.8).normalize();
        let cases = [
            (Channel::Xrotation, DQuat::from_rotation_x(0.7)),
            (Channel::Yrotation, DQuat::from_rotation_y(0.7)),
            (Channel::Zrotation, DQuat::from_rotation_z(0.7)),
            (Channel::Xposition, DQuat::IDENTITY),
        ];
        for (channel, axis) in cases {
            let (a, b) = (turn(q, channel, 0.7), q * axis);
            assert!(a.abs_diff_eq(b, 1e-15), "{channel:?}: {a:?} vs {b:?}");
        }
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
