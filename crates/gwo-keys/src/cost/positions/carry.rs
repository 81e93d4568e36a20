//! Carrying what is known of one segment to the longer segments from the
//! same start, without rebuilding a frame: once segment a..e is known to
//! cost at least `low`, the exact solver can refute a..t for the next ends t
//! at the price of one pass over the channels.
//!
//! Between the rebuilds a..e and a..t (t > e), every lerped channel at
//! frame n differs by exactly (n - a) g, with g the change of the channel's
//! mean slope, (c(t) - c(a)) / (t - a) - (c(e) - c(a)) / (e - a). A channel
//! change moves a point by at most its ancestors' turns (each joint's as
//! [`super::turn`] bounds it for angle changes g, summed along the chain)
//! times their bones' longest lengths, plus the translations' changes
//! (the move rate of g), so at frame n
//! every point, and all of them stacked, moves by at most (n - a) x that
//! rate. Over the interior of a..e the stacked error vectors of the two
//! rebuilds are then at most delta = rate x sqrt(sum of (n - a)^2) apart,
//! and by Minkowski's inequality cost(a..t) >= (sqrt(low) - delta)^2 (the
//! frames from e on add non-negative terms). The slope change is
//! taken exactly rather than bounded term by term, because for steady
//! motion the two slopes nearly cancel. Only straight-line rebuilds carry
//! (slerp's arc does not move this way).
//!
//! When the bound on a..e is a chord bound known point by point, the same
//! holds point by point, each with its own move rate: cost(a..t) >= the
//! sum over points of (sqrt(low_p) - delta_p)^2 where positive. As with
//! the chord bound itself, a hand's large move then no longer swallows
//! what the spine's share shows.

use super::Workspace;
use super::model::Model;
use crate::vocabulary::Interpolation;

/// A lower bound on the cost of segment `start..end`, ready to be carried to
/// longer segments from the same start ([`super::PositionCosts::carried`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Carry {
    start: usize,
    end: usize,
    /// The square root of the bound.
    root: f64,
    /// Per point (padded), the root of its share of the bound, when known,
    /// and the sum of their squares.
    points: Option<Box<[f64]>>,
    shares: f64,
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

impl Model {
    /// The bound `low` on the cost of `start..end`, to be carried, with
    /// each point's root of its share of it where known (`roots`); `None`
    /// when nothing can be carried (slerped rebuilds, no interior, no bound).
    pub(super) fn carry(
        &self,
        start: usize,
        end: usize,
        low: f64,
        roots: Option<&[f64]>,
    ) -> Option<Carry> {
        let usable = self.interp == Interpolation::Linear
            && end >= start + 2
            && low.is_finite()
            && low > 0.0;
        usable.then(|| Carry {
            start,
            end,
            root: low.sqrt(),
            points: roots.map(Box::from),
            shares: roots.map_or(0.0, |r| r.iter().map(|x| x * x).sum()),
        })
    }

    /// A lower bound on the cost of `carry.start..to` (0 when the carried
    /// bound has worn off, or `to` is not past the carried segment's end).
    /// Only a bound above `need` is of use to the caller: once the rebuilds
    /// are found to move apart too far for that, 0 is returned without
    /// finishing the sum, and once it passes `need`, the sum so far may be.
    /// An infinite `need` asks for the whole bound.
    // Inlined into its one caller, as it was when both were compiled together.
    #[inline]
    pub(super) fn carried(&self, carry: &Carry, to: usize, need: f64, w: &mut Workspace) -> f64 {
        let (start, end, root) = (carry.start, carry.end, carry.root);
        if to <= end {
            return 0.0;
        }
        // Sum of (n - start)^2 over the interior of start..end.
        let m = (end - start) as f64;
        let squares = (m - 1.0) * m * (2.0 * m - 1.0) / 6.0;
        let interior = (self.points as f64 * (m - 1.0)).sqrt();
        let stacked = |rate: f64| {
            let gap = root - (rate * squares.sqrt() + self.slack * interior);
            if gap > 0.0 {
                gap * gap * (1.0 - 1e-9)
            } else {
                0.0
            }
        };
        let Some(roots) = &carry.points else {
            if need.is_infinite() {
                let rate = self.move_rate_within(start, end, to, f64::INFINITY, w);
                return stacked(rate.expect("no limit"));
            }
            // The bound is (root - delta)^2, delta = rate sqrt(squares) +
            // slack x interior, so it stays above `need` (less a margin far
            // wider than rounding) only while the rate's square does not
            // pass `most`.
            let room = root - (need.max(0.0) * (1.0 - 1e-6)).sqrt() - self.slack * interior;
            if room <= 0.0 {
                return 0.0;
            }
            let most = (room / squares.sqrt()).powi(2) * (1.0 + 1e-6);
            return match self.move_rate_within(start, end, to, most, w) {
                Some(rate) => stacked(rate),
                None => 0.0,
            };
        };
        self.carried_by_points(carry, to, roots, need, w)
    }

    /// [`Self::carried`] point by point: the sum over points of (root of
    /// the point's share - its deviation)^2 where positive, each point's
    /// deviation from its own move rate. Summed along the chain, so it
    /// stops as soon as the sum passes `need` (the partial sum is a bound)
    /// or can no longer pass it (0).
    fn carried_by_points(
        &self,
        carry: &Carry,
        to: usize,
        roots: &[f64],
        need: f64,
        w: &mut Workspace,
    ) -> f64 {
        let (start, end) = (carry.start, carry.end);
        let m = (end - start) as f64;
        let scale = ((m - 1.0) * m * (2.0 * m - 1.0) / 6.0).sqrt() * (1.0 + 1e-9);
        let floor = self.slack * (m - 1.0).sqrt();
        // What the points not reached yet could still add: their whole
        // shares. An infinite need asks for the whole sum.
        let mut left = carry.shares;
        let whole = need.is_infinite();
        let want = if whole {
            f64::INFINITY
        } else {
            need * (1.0 + 1e-6) / (1.0 - 1e-9)
        };
        let mut total = 0.0;
        let share = |root: f64, rate: f64| {
            let gap = (root - (rate * scale + floor)).max(0.0);
            gap * gap
        };
        // The sum once it passes `want`, or 0 once it no longer can.
        let mut stopped = None;
        self.walk_rates((start, end, to), &mut w.drift, |(k, rate), site| {
            total += share(roots[k], rate);
            left -= roots[k] * roots[k];
            if let Some((p, rate)) = site {
                total += share(roots[p], rate);
                left -= roots[p] * roots[p];
            }
            if total > want {
                stopped = Some(total);
            } else if !whole && total + left * (1.0 + 1e-6) + 1e-9 * carry.shares <= want {
                stopped = Some(0.0);
            }
            stopped.is_none()
        });
        stopped.unwrap_or(total) * (1.0 - 1e-9)
    }

    /// Joint by joint along the chain, the move rate of the joint's point
    /// and of its End Site, if it has one, each with its index in pose
    /// order (joints, then End Sites), given to `visit`, which says whether
    /// to go on: how fast each point of the rebuilds of start..end and
    /// start..to moves apart per frame after `start`.
    #[inline(always)]
    fn walk_rates(
        &self,
        (start, end, to): (usize, usize, usize),
        chain: &mut [(f64, f64)],
        mut visit: impl FnMut((usize, f64), Option<(usize, f64)>) -> bool,
    ) {
        let mut end_site = self.joints;
        for (k, joint) in self.skeleton.joints.iter().enumerate() {
            let turn = self.turns.slope_change(k, start, end, to);
            let (moved, turned) = self.chain_step(k, (start, end, to), turn, chain);
            let site = if joint.end_site.is_some() {
                end_site += 1;
                Some((end_site - 1, moved + turned * self.end_lengths[k]))
            } else {
                None
            };
            if !visit((k, moved), site) {
                return;
            }
        }
    }

    /// One joint's step of the move-rate chain: how fast its position
    /// (`moved`) and rotation (`turned`) move apart between the rebuilds of
    /// start..end and start..to, per frame after `start`, from its parent's
    /// (already in `chain`), its slope change's turn `turn` and its own
    /// translation's change; stored in `chain[k]`.
    #[inline(always)]
    fn chain_step(
        &self,
        k: usize,
        (start, end, to): (usize, usize, usize),
        turn: f64,
        chain: &mut [(f64, f64)],
    ) -> (f64, f64) {
        let joints = self.joints;
        // A joint without position channels keeps its offset.
        let shift = if self.fixed_offsets[k].is_some() {
            0.0
        } else {
            let (old, new) = (1.0 / (end - start) as f64, 1.0 / (to - start) as f64);
            let (ta, te, tt) = (
                self.translations[start * joints + k],
                self.translations[end * joints + k],
                self.translations[to * joints + k],
            );
            ((tt - ta) * new - (te - ta) * old).length()
        };
        let step = match self.skeleton.joints[k].parent {
            None => (shift, turn),
            Some(p) => {
                let (pm, pt) = chain[p];
                (pm + pt * self.levers[k] + shift, pt + turn)
            }
        };
        chain[k] = step;
        step
    }

    #[cfg(test)]
    pub(super) fn move_rate(&self, start: usize, end: usize, to: usize, w: &mut Workspace) -> f64 {
        self.move_rate_within(start, end, to, f64::INFINITY, w)
            .expect("no limit")
    }

    /// Each point's own move rate (its share of [`Self::move_rate`]), in
    /// pose order: what [`Self::carried_by_points`] allows each point.
    #[cfg(test)]
    fn point_rates(&self, start: usize, end: usize, to: usize, w: &mut Workspace) -> Vec<f64> {
        let mut rates = vec![0.0; self.chord_width()];
        self.walk_rates((start, end, to), &mut w.drift, |(k, rate), site| {
            rates[k] = rate;
            if let Some((p, rate)) = site {
                rates[p] = rate;
            }
            true
        });
        rates
    }

    /// [`Self::move_rate`], or `None` as soon as the sum of its squares
    /// passes `most`.
    fn move_rate_within(
        &self,
        start: usize,
        end: usize,
        to: usize,
        most: f64,
        w: &mut Workspace,
    ) -> Option<f64> {
        let mut total = 0.0;
        let mut within = true;
        self.walk_rates((start, end, to), &mut w.drift, |(_, rate), site| {
            total += rate * rate;
            if let Some((_, rate)) = site {
                total += rate * rate;
            }
            if total > most {
                within = false;
            }
            within
        });
        if !within {
            return None;
        }
        Some(total.sqrt() * (1.0 + 1e-9))
    }
}

#[cfg(test)]
mod tests {
    use super::super::PositionCosts;
    use super::super::tests::clip;
    use crate::vocabulary::Interpolation;

    /// The carried bound is checked against the cost evaluated frame by
    /// frame, from the exact cost, from the bounds a refutation returns and
    /// from the chord bound (carried point by point).
    #[test]
    fn a_carried_bound_never_exceeds_the_longer_segments_cost() {
        for name in ["wave.bvh", "six_channels.bvh"] {
            let clip = clip(name);
            let n = clip.motion.frames();
            let costs =
                PositionCosts::new(&clip.motion, &clip.skeleton, Interpolation::Linear, None);
            let mut work = costs.workspace();
            let (mut carried, mut useful, mut by_points, mut higher) = (0, 0, 0, 0);
            for a in (0..n).step_by(7) {
                for e in (a + 2..n).step_by(5) {
                    let exact = costs.cost(a, e);
                    let mut carries = Vec::new();
                    carries.extend(costs.carry(a, e, exact, None));
                    if let Err(low) = costs.bounded_or_low(a, e, exact * 0.25, false, &mut work) {
                        carries.extend(costs.carry(a, e, low, Some(&work)));
                    }
                    let chord = costs.lower_bound(a, e, None, &mut work);
                    let point_wise = costs.carry(a, e, chord, Some(&work));
                    // Tabulated segments' bounds are their costs.
                    assert_eq!(
                        point_wise.as_ref().is_some_and(|c| c.points.is_some()),
                        e - a > costs.gap && chord > 0.0,
                        "{name} {a}..{e}"
                    );
                    if let Some(carry) = point_wise.as_ref().filter(|c| c.points.is_some()) {
                        // The same bound, not known point by point.
                        let whole = costs.carry(a, e, chord, None).expect("carried");
                        for t in e + 1..n.min(e + 40) {
                            let one = costs.carried(carry, t, f64::INFINITY, &mut work);
                            let other = costs.carried(&whole, t, f64::INFINITY, &mut work);
                            assert!(one >= other, "{name}: {a}..{e} to {t}");
                            higher += usize::from(one > other * 1.5);
                        }
                    }
                    carries.extend(point_wise);
                    for carry in carries {
                        let low = carry.low();
                        assert!(low <= exact * (1.0 + 1e-12) + 1e-300, "{name} {a}..{e}");
                        by_points += usize::from(carry.points.is_some());
                        for t in e + 1..n.min(e + 40) {
                            let bound = costs.carried(&carry, t, f64::INFINITY, &mut work);
                            // Given a need, the bound is 0 only where the
                            // whole would not pass it, and where it passes
                            // it, part of the whole above the need.
                            for need in [0.0, bound * 0.5, bound, bound * 2.0 + 1e-6] {
                                let early = costs.carried(&carry, t, need, &mut work);
                                assert!(early <= bound, "{name}: {a}..{e} to {t}");
                                if early == 0.0 {
                                    assert!(bound <= need * (1.0 + 1e-5), "{name}: {a}..{e}");
                                } else if early < bound {
                                    assert!(early > need, "{name}: {a}..{e} to {t}");
                                }
                                if bound > need * (1.0 + 1e-3) {
                                    assert!(early > need, "{name}: {a}..{e} to {t}");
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
            // The check means something only if bounds do carry, point by
            // point too, and carrying point by point gains somewhere.
            assert!(
                useful * 50 > carried,
                "{name}: {useful} of {carried} carried"
            );
            assert!(by_points > 10, "{name}: {by_points} carried point by point");
            assert!(higher > 0, "{name}: point by point never gains");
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
            let mut w = model.workspace();
            let mut tightest: f64 = 0.0;
            for a in (0..n).step_by(11) {
                for e in (a + 2..n).step_by(6) {
                    for t in (e + 1..n).step_by(5) {
                        let rate = model.move_rate(a, e, t, &mut w);
                        let rates = model.point_rates(a, e, t, &mut w);
                        for f in a + 1..e {
                            model.frame_errors(a, e, f, &mut one);
                            model.frame_errors(a, t, f, &mut two);
                            let ends = |x: &super::super::Workspace| {
                                let sites = model.end_sites.iter();
                                let ends = sites.map(|&(k, end)| x.pos[k] + x.rot[k] * end);
                                x.pos.iter().copied().chain(ends).collect::<Vec<_>>()
                            };
                            let (p, q) = (ends(&one), ends(&two));
                            let mut apart = 0.0;
                            for (k, (p, q)) in p.iter().zip(&q).enumerate() {
                                // Each point within its own rate.
                                let most = (f - a) as f64 * rates[k] * (1.0 + 1e-9) + model.slack;
                                assert!(p.distance(*q) <= most, "{name} {a}..{e} {t} point {k}");
                                apart += p.distance_squared(*q);
                            }
                            let apart: f64 = apart.sqrt();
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
        assert_eq!(costs.carry(0, 50, 1.0, None), None);
    }
}
