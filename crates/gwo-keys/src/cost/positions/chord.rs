//! Lower bounds on a segment's joint-position cost from straight lines
//! (chords), computed from prefix sums in O(points) instead of by rebuilding
//! frames.
//!
//! Write P for a point's original positions over a stretch of frames, R for
//! the rebuilt ones and Q for the chord between R at the stretch's ends.
//! R - Q vanishes at both ends, so |R(t) - Q(t)| <= t (1 - t) / 2 sup |R''|.
//! - **Roots, exactly.** A root joint's rebuilt position is its lerped
//!   translation, so R = Q (up to rounding) and its share of the cost is a
//!   prefix-sum cost, as for channels.
//! - **Every other point, bounded.** Forward kinematics bounds R'': each
//!   joint's rotation turns at most at its speed W and accelerates at most
//!   by its own A ([`super::turn`]: for three Euler axes, the length of the
//!   angle changes rather than their sum, or the slerp arc). Along the
//!   chain from the root the world rotation turns at Omega, the sum of the
//!   W, and accelerates at most at C, the sum of the A and of each W times
//!   its ancestors' Omega; it moves an offset v with second derivative at
//!   most (Omega^2 + C) |v|. A point's R'' is then at most the sum over
//!   its chain of (Omega^2 + C) |offset| plus 2 Omega |offset change| (its
//!   bend, [`Model::bends`]). On a stretch of h of the segment's L frames
//!   the bound shrinks by (h / L)^2.
//!
//! By Minkowski's inequality over the stretch's frames, point by point,
//! |P - R| >= |P - Q| - |R - Q| ([`super::line_distance`]). Point by point rather
//! than all points stacked, because the bends are uneven: a hand's chain
//! turns far more than the spine's, and stacked, the hands' deviation would
//! swallow what the spine's chord shows (on the shared clips the bound before
//! any frame is rebuilt rose 3 to 10 times).
//!
//! Before any frame is rebuilt the stretch is the whole segment and Q the
//! chord between the key poses; once some frames are rebuilt, the stretches
//! between them give a tighter bound each (the curvature term falls as h^5).

use glam::DVec3;

use super::Workspace;
use super::line_distance::{Keep, LineBound, Stretch};
use super::model::Model;
use crate::vocabulary::Interpolation;

impl Model {
    /// A lower bound on the cost of segment i..j before any frame is
    /// rebuilt, with margins for rounding.
    pub(super) fn chord_bound(&self, i: usize, j: usize, w: &mut Workspace) -> f64 {
        self.segment_chord(i, j, w).low
    }

    /// The cost of segment i..j were every point to move along the chord:
    /// an estimate of the cost, not a bound.
    pub(super) fn chord_estimate(&self, i: usize, j: usize) -> f64 {
        self.chord.roots.cost(i, j) + self.chord.limbs.cost(i, j)
    }

    /// What the chord between the key poses shows of segment i..j, point
    /// by point: the lower bound [`Self::chord_bound`], and the largest
    /// point's share.
    /// Each point's root of its share of the bound is left in `w.roots`,
    /// for a carried bound ([`Model::carry`]).
    pub(super) fn segment_chord(&self, i: usize, j: usize, w: &mut Workspace) -> LineBound {
        self.bends(i, j, w);
        let lines = &self.chord.lines;
        let stretch = self.stretch(i, 0, j - i, j - i);
        w.roots.resize(lines.width(), 0.0);
        let (from, to) = (lines.frame(i), lines.frame(j));
        let chord = lines.bound(stretch, from, to, &w.bends, Keep::Roots(&mut w.roots));
        w.roots_of = Some((i, j, chord.low.to_bits()));
        chord
    }

    /// Whether some root's share of the cost of i..j is above `most`: a
    /// root is lerped, so its share is its distance from its chord, exactly
    /// and without a bend to compute.
    pub(super) fn root_exceeds(&self, i: usize, j: usize, most: f64) -> bool {
        let lines = &self.chord.lines;
        let (from, to) = (lines.frame(i), lines.frame(j));
        self.chord
            .root_points
            .iter()
            .any(|&p| lines.point_residual(p, i, j, from, to) > most)
    }

    /// The roots' share of the cost of i..j (exact, less rounding): a lower
    /// bound on the cost that needs no bends.
    pub(super) fn roots_share(&self, i: usize, j: usize) -> f64 {
        let lines = &self.chord.lines;
        let (from, to) = (lines.frame(i), lines.frame(j));
        self.chord
            .root_points
            .iter()
            .map(|&p| lines.point_residual(p, i, j, from, to))
            .sum()
    }

    /// The stretch of offsets a..b of segment i..i+len for [`Lines::bound`]:
    /// how far the rebuild can stray from the line between its ends there.
    fn stretch(&self, i: usize, a: usize, b: usize, len: usize) -> Stretch {
        Stretch {
            s: i + a,
            e: i + b,
            scale: stretch_factor(b - a, len).sqrt(),
            // Rounding puts a rebuilt point (a root's lerp too) up to
            // `slack` off where exact arithmetic would.
            floor: self.slack * ((b - a - 1) as f64).sqrt(),
        }
    }

    /// The lower bound on the cost of the frames strictly between offsets
    /// `a` and `b` of segment i..i+len, whose rebuilt points (centred) are
    /// stored in `w.rebuilt` (the keys' are the original ones), with the
    /// segment's bends in `w.bends` ([`Self::bends`]).
    pub(super) fn stretch_bound(
        &self,
        i: usize,
        len: usize,
        a: usize,
        b: usize,
        w: &mut Workspace,
    ) -> f64 {
        if b - a < 2 {
            return 0.0;
        }
        let lines = &self.chord.lines;
        let row = 3 * lines.width();
        let pose = |offset: usize| {
            if offset == 0 || offset == len {
                lines.frame(i + offset)
            } else {
                &w.rebuilt[offset * row..(offset + 1) * row]
            }
        };
        let stretch = self.stretch(i, a, b, len);
        let (from, to) = (pose(a), pose(b));
        // Each point's share is added to `w.stretch_shares`.
        if w.stretch_shares.len() < lines.width() {
            w.stretch_shares.resize(lines.width(), 0.0);
        }
        lines
            .bound(
                stretch,
                from,
                to,
                &w.bends,
                Keep::Shares(&mut w.stretch_shares),
            )
            .low
    }

    /// After segment i..i+len was refuted by the bound `low` from its
    /// rebuilt frames and the chord bounds of the stretches between them
    /// ([`Model::bounded_segment`]): each point's root of its share of a
    /// lower bound on the cost (its squared errors at the rebuilt frames
    /// plus its shares of the stretches' bounds; the continuity bound, not
    /// known point by point, left out), written to `w.roots` so that `low`
    /// can be carried point by point ([`Model::carry`]).
    pub(super) fn keep_point_roots(&self, i: usize, len: usize, low: f64, w: &mut Workspace) {
        let width = self.chord.lines.width();
        w.roots.clear();
        w.roots.resize(width, 0.0);
        for (p, r) in w.roots.iter_mut().enumerate().take(self.points) {
            *r = (w.point_errors[p] + w.stretch_shares[p]).sqrt() * (1.0 - 1e-9);
        }
        w.roots_of = Some((i, i + len, low.to_bits()));
    }

    /// Writes the workspace's last rebuilt pose ([`Model::frame_errors`]),
    /// centred, at `offset`, as [`Model::rebuild_batch`] does.
    #[cfg(test)]
    pub(super) fn keep_rebuilt(&self, offset: usize, w: &mut Workspace) {
        let (pos, rot) = (&w.pos, &w.rot);
        let points = pos
            .iter()
            .copied()
            .chain(self.end_sites.iter().map(|&(k, end)| pos[k] + rot[k] * end));
        self.keep_points(offset, points, &mut w.rebuilt);
    }

    /// Writes a rebuilt pose's `points` (joints, then End Sites), centred,
    /// at `offset` of `rebuilt`.
    pub(super) fn keep_points(
        &self,
        offset: usize,
        points: impl Iterator<Item = DVec3>,
        rebuilt: &mut Vec<f64>,
    ) {
        let lines = &self.chord.lines;
        let row = 3 * lines.width();
        if rebuilt.len() < (offset + 1) * row {
            rebuilt.resize((offset + 1) * row, 0.0);
        }
        lines.centre(points, &mut rebuilt[offset * row..(offset + 1) * row]);
    }

    /// Points per row of the per-point sums (padded).
    pub(super) fn chord_width(&self) -> usize {
        self.chord.lines.width()
    }

    /// Per point, the bound on |R''| for segment i..j (t running from 0 to
    /// 1 over the segment), written to `w.bends` (0 for a root, which is lerped).
    /// When `w.bends` already holds segment i..j's, they are kept.
    pub(super) fn bends(&self, i: usize, j: usize, w: &mut Workspace) {
        if w.bends_of == Some((i, j)) {
            return;
        }
        w.bends_of = Some((i, j));
        let joints = self.joints;
        w.bends.clear();
        w.bends.resize(self.chord.lines.width(), 0.0);
        let mut end_site = joints;
        // Per joint: (bound on |p''|, Omega), and the bound on its world
        // rotation's angular acceleration (first its own rotation's, then
        // its chain's); parents before children.
        self.turns.lerped(i, j, &mut w.speeds, &mut w.accels);
        let (chain, speeds, accels) = (&mut w.drift, &w.speeds, &mut w.accels);
        for (k, joint) in self.skeleton.joints.iter().enumerate() {
            let slerp = self.interp == Interpolation::Slerp && self.slerp_joint[k];
            let (speed, own) = if slerp {
                let (qa, qb) = (
                    self.rotations[i * joints + k],
                    self.rotations[j * joints + k],
                );
                let d = qa.conjugate() * qb;
                // glam blends nearly equal quaternions linearly: allow for it.
                let arc = 2.0 * d.xyz().length().atan2(d.w.abs()) * 1.001;
                // A slerp turns about one axis at a constant rate; half its
                // square covers a blend's small acceleration.
                (arc, 0.5 * arc * arc)
            } else {
                (speeds[k], accels[k])
            };
            let (bend, omega, accel) = match joint.parent {
                // A root's position is lerped: it has no second derivative.
                None => (0.0, speed, own),
                Some(p) => {
                    let (parent_bend, parent_omega) = chain[p];
                    let parent_accel = accels[p];
                    let (reach, shift) = match self.fixed_offsets[k] {
                        Some(length) => (length, 0.0),
                        None => {
                            let (ta, tb) = (
                                self.translations[i * joints + k],
                                self.translations[j * joints + k],
                            );
                            (ta.length().max(tb.length()), ta.distance(tb))
                        }
                    };
                    (
                        parent_bend
                            + (parent_omega * parent_omega + parent_accel) * reach
                            + 2.0 * parent_omega * shift,
                        parent_omega + speed,
                        parent_accel + parent_omega * speed + own,
                    )
                }
            };
            chain[k] = (bend, omega);
            accels[k] = accel;
            w.bends[k] = bend * (1.0 + 1e-9);
            if joint.end_site.is_some() {
                let end = bend + (omega * omega + accel) * self.end_lengths[k];
                w.bends[end_site] = end * (1.0 + 1e-9);
                end_site += 1;
            }
        }
    }
}

/// Sum over a stretch of h interior-bounding frames (of a segment of `len`)
/// of (u (1 - u) / 2)^2 (h / len)^4, u = offset / h: the curvature bound's
/// weight. Sum_{n=1}^{h-1} n^2 (h - n)^2 = (h^5 - h) / 30.
fn stretch_factor(h: usize, len: usize) -> f64 {
    let (h, len) = (h as f64, len as f64);
    (h.powi(5) - h) / 120.0 / len.powi(4)
}

#[cfg(test)]
mod tests {
    use super::super::PositionCosts;
    use super::super::tests::clip;
    use crate::vocabulary::Interpolation;

    /// The chord bounds, before any frame is rebuilt and over stretches
    /// between rebuilt frames, never exceed what the rebuild costs frame by
    /// frame; each point's share never exceeds its own; and they are not
    /// vacuous (somewhere they reach half the cost).
    #[test]
    fn chord_bounds_stay_under_the_frame_by_frame_costs() {
        for name in ["wave.bvh", "six_channels.bvh"] {
            let clip = clip(name);
            let n = clip.motion.frames();
            for interp in [Interpolation::Linear, Interpolation::Slerp] {
                let costs = PositionCosts::new(&clip.motion, &clip.skeleton, interp, None);
                let model = &costs.model;
                let mut w = model.workspace();
                let mut tightest: f64 = 0.0;
                let mut by_levels = 0;
                for i in (0..n).step_by(9) {
                    for j in (i + 3..n).step_by(7) {
                        let len = j - i;
                        // Every interior frame's error, point by point.
                        let mut per_point = vec![0.0; model.points];
                        let mut errors = vec![0.0; len + 1];
                        w.errors.resize(len + 1, 0.0);
                        for (offset, error) in errors.iter_mut().enumerate().take(len).skip(1) {
                            *error = model.frame_error(i, j, i + offset, &mut w);
                            model.keep_rebuilt(offset, &mut w);
                            let original = &model.poses[(i + offset) * model.points..];
                            let ends = model
                                .end_sites
                                .iter()
                                .map(|&(k, e)| w.pos[k] + w.rot[k] * e);
                            for (p, v) in w.pos.iter().copied().chain(ends).enumerate() {
                                per_point[p] += v.distance_squared(original[p]);
                            }
                        }
                        let cost: f64 = errors.iter().sum();
                        let chord = model.segment_chord(i, j, &mut w);
                        assert!(
                            chord.low <= cost * (1.0 + 1e-12),
                            "{name} {i}..{j}: {} > {cost}",
                            chord.low
                        );
                        let most = per_point.iter().fold(0.0f64, |m, v| m.max(*v));
                        assert!(chord.largest <= most * (1.0 + 1e-12), "{name} {i}..{j}");
                        // Each point's root of its share: of the chord
                        // bound, and of a bound found from rebuilt frames.
                        let shares_within = |w: &super::Workspace, low: f64| {
                            let squares: f64 = w.roots.iter().map(|r| r * r).sum();
                            assert!(squares <= low * (1.0 + 1e-9), "{name} {i}..{j}");
                            for (p, r) in w.roots.iter().enumerate().take(model.points) {
                                let own = per_point[p];
                                assert!(r * r <= own * (1.0 + 1e-12), "{name} {i}..{j} {p}");
                            }
                        };
                        shares_within(&w, chord.low);
                        if let Err(low) = model.bounded_segment(i, j, cost * 0.3, &mut w)
                            && w.roots_of == Some((i, j, low.to_bits()))
                        {
                            shares_within(&w, low);
                            by_levels += 1;
                        }
                        assert!(model.roots_share(i, j) <= cost * (1.0 + 1e-12));
                        tightest = tightest.max(chord.low / cost.max(1e-300));
                        // Stretches between every fourth frame.
                        let cuts: Vec<usize> = (0..len).step_by(4).chain([len]).collect();
                        for pair in cuts.windows(2) {
                            let (a, b) = (pair[0], pair[1]);
                            let inside: f64 = errors[a + 1..b].iter().sum();
                            let low = model.stretch_bound(i, len, a, b, &mut w);
                            assert!(
                                low <= inside * (1.0 + 1e-12) + 1e-300,
                                "{name} {i}..{j} {a}..{b}"
                            );
                        }
                    }
                }
                assert!(
                    tightest > 0.5,
                    "{name} {interp:?}: at best {tightest} of the cost"
                );
                assert!(
                    by_levels > 5,
                    "{name} {interp:?}: {by_levels} refuted by levels"
                );
            }
        }
    }
}
