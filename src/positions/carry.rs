//! Carrying what is known of one segment to the longer segments from the
//! same start, without rebuilding a frame: once segment a..e is known to
//! cost at least `low`, the exact solver can refute a..t for the next ends t
//! at the price of one pass over the channels.
//!
//! Between the rebuilds a..e and a..t (t > e), every lerped channel at
//! frame n differs by exactly (n - a) g, with g the change of the channel's
//! mean slope, (c(t) - c(a)) / (t - a) - (c(e) - c(a)) / (e - a). A channel
//! change moves a point by at most its ancestors' turns (the sum of their
//! angle changes along the chain) times their bones' longest lengths, plus
//! the translations' changes ([`Model::move_rate`] of g), so at frame n
//! every point, and all of them stacked, moves by at most (n - a) x that
//! rate. Over the interior of a..e the stacked error vectors of the two
//! rebuilds are then at most delta = rate x sqrt(sum of (n - a)^2) apart,
//! and by Minkowski's inequality cost(a..t) >= (sqrt(low) - delta)^2 (the
//! frames from e on add non-negative terms). The slope change is
//! taken exactly rather than bounded term by term, because for steady
//! motion the two slopes nearly cancel. Only straight-line rebuilds carry
//! (slerp's arc does not move this way).

use glam::DVec3;

use super::model::Model;
use crate::interpolate::Interpolation;

/// A lower bound on the cost of segment `start..end`, ready to be carried to
/// longer segments from the same start ([`super::PositionCosts::carried`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Carry {
    start: usize,
    end: usize,
    /// The square root of the bound.
    root: f64,
}

impl Carry {
    /// The segment's first key.
    pub fn start(&self) -> usize {
        self.start
    }

    /// The bound itself: what it carries to a later end can only be less.
    pub fn low(&self) -> f64 {
        self.root * self.root
    }
}

/// Per joint, the longest local translation over every frame: the bone
/// length a rebuilt pose can have.
pub(super) fn levers(translations: &[DVec3], joints: usize) -> Vec<f64> {
    let mut lever = vec![0.0f64; joints];
    for frame in translations.chunks(joints.max(1)) {
        for (l, t) in lever.iter_mut().zip(frame) {
            *l = l.max(t.length());
        }
    }
    lever
}

impl Model {
    /// The bound `low` on the cost of `start..end`, to be carried; `None`
    /// when nothing can be carried (slerped rebuilds, no interior, no bound).
    pub(super) fn carry(&self, start: usize, end: usize, low: f64) -> Option<Carry> {
        let usable = self.interp == Interpolation::Linear
            && end >= start + 2
            && low.is_finite()
            && low > 0.0;
        usable.then(|| Carry {
            start,
            end,
            root: low.sqrt(),
        })
    }

    /// A lower bound on the cost of `carry.start..to` (0 when the carried
    /// bound has worn off, or `to` is not past the carried segment's end).
    /// Only a bound above `need` is of use to the caller: once the rebuilds
    /// are found to move apart too far for that, 0 is returned without
    /// finishing the sum.
    pub(super) fn carried(
        &self,
        carry: &Carry,
        to: usize,
        need: f64,
        chain: &mut [(f64, f64)],
        speeds: &mut [f64],
    ) -> f64 {
        let Carry { start, end, root } = *carry;
        if to <= end {
            return 0.0;
        }
        // Sum of (n - start)^2 over the interior of start..end.
        let m = (end - start) as f64;
        let squares = (m - 1.0) * m * (2.0 * m - 1.0) / 6.0;
        let interior = (self.points as f64 * (m - 1.0)).sqrt();
        // The bound is (root - delta)^2, delta = rate sqrt(squares) + slack
        // x interior, so it stays above `need` (less a margin far wider
        // than rounding) only while the rate's square does not pass `most`.
        let room = root - (need.max(0.0) * (1.0 - 1e-6)).sqrt() - self.slack * interior;
        if room <= 0.0 {
            return 0.0;
        }
        let most = (room / squares.sqrt()).powi(2) * (1.0 + 1e-6);
        let Some(rate) = self.move_rate_within(start, end, to, most, chain, speeds) else {
            return 0.0;
        };
        let delta = rate * squares.sqrt() + self.slack * interior;
        let gap = root - delta;
        if gap > 0.0 {
            gap * gap * (1.0 - 1e-9)
        } else {
            0.0
        }
    }

    /// The bound, per frame after `start`, on how far the rebuilds of
    /// start..end and start..to move apart, stacked over every point (and so
    /// for each point alone): the chain bound of the change g of each
    /// channel's mean slope. A point moves by at most its parent's move,
    /// plus the parent's turn times the bone's longest length, plus its own
    /// translation's change; a joint turns by its parent's turn plus the sum
    /// of its own angle changes.
    #[cfg(test)]
    pub(super) fn move_rate(
        &self,
        start: usize,
        end: usize,
        to: usize,
        chain: &mut [(f64, f64)],
        speeds: &mut [f64],
    ) -> f64 {
        self.move_rate_within(start, end, to, f64::INFINITY, chain, speeds)
            .expect("no limit")
    }

    /// [`Self::move_rate`], or `None` as soon as the sum of its squares
    /// passes `most`.
    fn move_rate_within(
        &self,
        start: usize,
        end: usize,
        to: usize,
        most: f64,
        chain: &mut [(f64, f64)],
        speeds: &mut [f64],
    ) -> Option<f64> {
        let joints = self.joints;
        let (old, new) = (1.0 / (end - start) as f64, 1.0 / (to - start) as f64);
        self.turns.slope_changes(start, end, to, speeds);
        let mut total = 0.0;
        for (k, joint) in self.skeleton.joints.iter().enumerate() {
            let turn = speeds[k];
            // A joint without position channels keeps its offset.
            let shift = if self.fixed_offsets[k].is_some() {
                0.0
            } else {
                let (ta, te, tt) = (
                    self.translations[start * joints + k],
                    self.translations[end * joints + k],
                    self.translations[to * joints + k],
                );
                ((tt - ta) * new - (te - ta) * old).length()
            };
            let (moved, turned) = match joint.parent {
                None => (shift, turn),
                Some(p) => {
                    let (pm, pt) = chain[p];
                    (pm + pt * self.levers[k] + shift, pt + turn)
                }
            };
            chain[k] = (moved, turned);
            total += moved * moved;
            if joint.end_site.is_some() {
                let end = moved + turned * self.end_lengths[k];
                total += end * end;
            }
            if total > most {
                return None;
            }
        }
        Some(total.sqrt() * (1.0 + 1e-9))
    }
}

#[cfg(test)]
mod tests {
    use super::super::PositionCosts;
    use super::super::tests::clip;
    use crate::interpolate::Interpolation;

    /// The carried bound is checked against the cost evaluated frame by
    /// frame, from the exact cost and from the bounds a refutation returns.
    #[test]
    fn a_carried_bound_never_exceeds_the_longer_segments_cost() {
        for name in ["wave.bvh", "six_channels.bvh"] {
            let clip = clip(name);
            let n = clip.motion.frames();
            let costs =
                PositionCosts::new(&clip.motion, &clip.skeleton, Interpolation::Linear, None);
            let mut work = costs.workspace();
            let (mut carried, mut useful) = (0, 0);
            for a in (0..n).step_by(7) {
                for e in (a + 2..n).step_by(5) {
                    let exact = costs.cost(a, e);
                    let refuted = costs.bounded_or_low(a, e, exact * 0.25, false, &mut work);
                    for low in [Some(exact), refuted.err()].into_iter().flatten() {
                        assert!(low <= exact * (1.0 + 1e-12) + 1e-300, "{name} {a}..{e}");
                        let Some(carry) = costs.carry(a, e, low) else {
                            continue;
                        };
                        for t in e + 1..n.min(e + 40) {
                            let bound = costs.carried(&carry, t, 0.0, &mut work);
                            // Given a need, the bound is the same where it
                            // passes it, and 0 only where it would not.
                            for need in [bound * 0.5, bound, bound * 2.0 + 1e-6] {
                                let early = costs.carried(&carry, t, need, &mut work);
                                if early != bound {
                                    assert_eq!(early, 0.0, "{name}: {a}..{e} to {t}");
                                    assert!(bound <= need * (1.0 + 1e-9), "{name}: {a}..{e}");
                                }
                                if bound > need * (1.0 + 1e-3) {
                                    assert_eq!(early, bound, "{name}: {a}..{e} to {t}");
                                }
                            }
                            let truth = costs.cost(a, t);
                            assert!(
                                bound <= truth * (1.0 + 1e-12),
                                "{name}: {a}..{e} carried to {t}: {bound} > {truth}"
                            );
                            carried += 1;
                            useful += usize::from(bound > 0.0);
                        }
                    }
                }
            }
            // The check means something only if bounds do carry.
            assert!(
                useful * 50 > carried,
                "{name}: {useful} of {carried} carried"
            );
        }
    }

    /// The inequality the carry rests on: at interior frame n of a..e,
    /// the rebuilds a..e and a..t put the joints (stacked) no farther apart
    /// than (n - a) x the move rate. It is also close to tight somewhere,
    /// so a bound made too small fails here.
    #[test]
    fn rebuilds_move_apart_no_faster_than_the_move_rate() {
        for name in ["wave.bvh", "six_channels.bvh"] {
            let clip = clip(name);
            let n = clip.motion.frames();
            let costs =
                PositionCosts::new(&clip.motion, &clip.skeleton, Interpolation::Linear, None);
            let model = &costs.model;
            let (mut one, mut two) = (model.workspace(), model.workspace());
            let mut chain = vec![(0.0, 0.0); model.joints];
            let mut speeds = vec![0.0; model.joints];
            let mut tightest: f64 = 0.0;
            for a in (0..n).step_by(11) {
                for e in (a + 2..n).step_by(6) {
                    for t in (e + 1..n).step_by(5) {
                        let rate = model.move_rate(a, e, t, &mut chain, &mut speeds);
                        for f in a + 1..e {
                            model.frame_errors(a, e, f, &mut one);
                            model.frame_errors(a, t, f, &mut two);
                            let joints = one.pos.iter().zip(&two.pos);
                            let mut apart: f64 = joints.map(|(p, q)| p.distance_squared(*q)).sum();
                            for &(k, end) in &model.end_sites {
                                let p = one.pos[k] + one.rot[k] * end;
                                let q = two.pos[k] + two.rot[k] * end;
                                apart += p.distance_squared(q);
                            }
                            let apart = apart.sqrt();
                            let most = (f - a) as f64 * rate + model.slack;
                            assert!(apart <= most, "{name} {a}..{e} vs {a}..{t} at {f}");
                            tightest = tightest.max(apart / most);
                        }
                    }
                }
            }
            assert!(tightest > 0.5, "{name}: at most {tightest} of the bound");
        }
    }

    #[test]
    fn slerped_rebuilds_carry_nothing() {
        let clip = clip("wave.bvh");
        let costs = PositionCosts::new(&clip.motion, &clip.skeleton, Interpolation::Slerp, None);
        assert_eq!(costs.carry(0, 50, 1.0), None);
    }
}
