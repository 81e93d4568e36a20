//! A segment's cost evaluated only as far as it can still fit a bound:
//! frames rebuilt coarse to fine, the rest bounded below stretch by stretch
//! by their chords and, on the shortest stretches, by how far a frame's
//! error can change from one frame to the next.

use glam::DVec3;

use super::Workspace;
use super::lanes::LANES;
use super::model::Model;
use crate::vocabulary::Interpolation;

/// Stretches between rebuilt frames shorter than this also get the
/// continuity bound. On longer ones the chord bound all but always wins
/// (the continuity bound allows every frame the whole body's step), and
/// walking their frames cost more than it refuted: on the CMU jump-and-turn
/// and the boxing clip the exact solve took 4.9 and 4.8 s with continuity
/// on stretches under 16 frames, 4.7 and 4.4 s under 4, 5.1 and 4.8 s
/// with none.
const CONTINUITY_STRETCH: usize = 4;

impl Model {
    /// The cost of i..j if at most `bound` (summed in frame order, as
    /// [`Self::segment`]), else `Err` with a lower bound on it above `bound`.
    ///
    /// Frames are rebuilt at the middle, then the quarters, and so on. From
    /// the quarters on, after each level the frames not rebuilt yet are
    /// bounded stretch by stretch: by the chord between the stretch's
    /// rebuilt ends ([`Self::stretch_bound`], nearly exact once stretches
    /// are short against the segment), and on the shortest stretches also
    /// by continuity. Write D(n) for the length of frame n's error vector
    /// E(n) (all points' displacements stacked), so the cost is the sum of
    /// D(n)^2. From one frame to the next, |D(n+1) - D(n)| <= |E(n+1) - E(n)|,
    /// which is at most the original points' move relative to the first
    /// root (`relative_steps`), plus sqrt(points) times the gap between that
    /// root's move and its lerped move v, plus the rebuilt points' drift
    /// from v (see [`Self::rate`]); so a frame not rebuilt has D at least
    /// max(0, D(s) - that distance) from its two nearest rebuilt frames s.
    /// The sum of exact and bounded terms is compared with `bound`.
    pub(super) fn bounded_segment(
        &self,
        i: usize,
        j: usize,
        bound: f64,
        w: &mut Workspace,
    ) -> Result<f64, f64> {
        let len = j - i;
        // The rebuild's drift, for the continuity bound: found when a
        // stretch short enough to need it first comes up.
        let mut drift = None;
        self.bends(i, j, w);
        // Only the offsets rebuilt so far are read: no need to clear the rest.
        if w.errors.len() < len + 1 {
            w.errors.resize(len + 1, 0.0);
        }
        w.errors[0] = 0.0;
        w.errors[len] = 0.0;
        // Each point's errors at the rebuilt frames, summed from here.
        w.point_errors.clear();
        w.point_errors.resize(self.points, 0.0);
        // Level l rebuilds the offsets len k / 2^l (rounded down) for odd k:
        // the middle first, then the quarters, and so on, until every frame
        // is rebuilt.
        // Frames are rebuilt four at a time ([`Model::rebuild_batch`]).
        let mut pending = [0usize; LANES];
        let mut waiting = 0;
        let mut level = 1;
        loop {
            let parts = 1usize << level;
            for k in (1..parts).step_by(2) {
                let offset = at(len, k, level);
                // Rounding down can land on an offset of the level before.
                if offset == at(len, k - 1, level) || offset == at(len, k + 1, level) {
                    continue;
                }
                pending[waiting] = offset;
                waiting += 1;
                if waiting == LANES {
                    self.rebuild_batch(i, j, &pending, true, w);
                    waiting = 0;
                }
            }
            // The middle alone refutes too seldom to pay for its bound:
            // bounds start from the quarters, and the middle is rebuilt
            // with them.
            if level == 1 && parts < len {
                level += 1;
                continue;
            }
            if waiting > 0 {
                self.rebuild_batch(i, j, &pending[..waiting], true, w);
                waiting = 0;
            }
            if parts >= len {
                break;
            }
            let low = self.least(i, len, level, &mut drift, w);
            // Compared with a margin, so rounding cannot refute a segment that fits.
            if low > bound * (1.0 + 1e-9) {
                self.keep_point_roots(i, len, low, w);
                return Err(low);
            }
            level += 1;
        }
        let total: f64 = w.errors[1..len].iter().sum();
        if total <= bound {
            Ok(total)
        } else {
            Err(total)
        }
    }

    /// A lower bound on the cost of segment i..i+len with the frames at
    /// the offsets of `level` rebuilt (`errors[offset]`): the sum of their
    /// squared errors and, over each stretch between them, the chord bound
    /// ([`Self::stretch_bound`]), or on the shortest stretches the larger
    /// of it and the continuity bound ([`Self::continuity`]). The whole
    /// bound is summed, not only as far as a limit, because a refuted
    /// segment's bound is carried to its longer neighbours (see
    /// [`super::carry`]), and the larger it is the longer it lasts.
    fn least(
        &self,
        i: usize,
        len: usize,
        level: u32,
        drift: &mut Option<(DVec3, f64)>,
        w: &mut Workspace,
    ) -> f64 {
        let mut total = 0.0;
        // Each point's shares of the stretches' bounds, summed afresh.
        w.stretch_shares.clear();
        w.stretch_shares.resize(self.chord_width(), 0.0);
        for k in 0..1usize << level {
            let (left, right) = (at(len, k, level), at(len, k + 1, level));
            if right == left {
                continue;
            }
            if right < len {
                total += w.errors[right];
            }
            let mut stretch = self.stretch_bound(i, len, left, right, w);
            if right - left < CONTINUITY_STRETCH {
                let ends = (w.errors[left].sqrt(), w.errors[right].sqrt());
                let drift = match *drift {
                    Some(d) => d,
                    None => *drift.insert(self.rate(i, i + len, w)),
                };
                stretch = stretch.max(self.continuity(i, left, right, ends, drift, w));
            }
            total += stretch;
        }
        total
    }

    /// The continuity bound on the summed squared errors of the frames
    /// strictly between offsets `left` and `right` of the segment from i,
    /// whose errors have lengths `ends`: each frame's D is at least an end's
    /// D less the steps between them (see [`Self::bounded_segment`]).
    fn continuity(
        &self,
        i: usize,
        left: usize,
        right: usize,
        ends: (f64, f64),
        drift: (DVec3, f64),
        w: &mut Workspace,
    ) -> f64 {
        let (v, rate) = drift;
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
        // The bound from the left falls with m and the one from the right
        // rises, so each is positive on one stretch at its own end.
        let lows = &mut w.lows;
        lows.clear();
        let mut stretch = 0.0;
        let mut reach = ends.0;
        let mut m = left + 1;
        while m < right {
            reach -= step(m - 1);
            if reach <= 0.0 {
                break;
            }
            lows.push(reach);
            m += 1;
        }
        let mut reach = ends.1;
        let mut back = right;
        while back > left + 1 {
            reach -= step(back - 1);
            back -= 1;
            if reach <= 0.0 {
                break;
            }
            match lows.get_mut(back - left - 1) {
                Some(low) => *low = low.max(reach),
                None => stretch += reach * reach,
            }
        }
        stretch + lows.iter().map(|l| l * l).sum::<f64>()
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
        let v = (self.translations[j * joints] - self.translations[i * joints]) * per_frame;
        let mut total = 0.0;
        self.turns.lerped(i, j, &mut w.speeds, &mut w.accels);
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
                w.speeds[k]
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
            if joint.end_site.is_some() {
                let end = moved + turned * self.end_lengths[k];
                total += end * end;
            }
        }
        (v, total.sqrt() * (1.0 + 1e-9))
    }
}

/// The k-th of the 2^level offsets that split a segment of `len` frames
/// evenly, rounded down.
#[inline]
fn at(len: usize, k: usize, level: u32) -> usize {
    (len * k) >> level
}
