//! How fast a joint's lerped Euler rotation can turn: the angular speed and
//! acceleration bounds that the chord, carry and continuity bounds rest on.
//!
//! A joint's local rotation is R1(a1) R2(a2) R3(a3) in channel order. When
//! the angles change at rates d1, d2, d3 (lerped: constant over a segment,
//! t from 0 to 1), its angular velocity is
//! w = d1 e1 + d2 R1 e2 + d3 R1 R2 e3. Summing the rates, |w| <= |d1| +
//! |d2| + |d3|, holds for any axes. For three distinct axes (X, Y and Z in
//! any order) much of that sum cannot happen at once: e1 . R1 e2 = 0,
//! R1 e2 . R1 R2 e3 = 0 and e1 . R1 R2 e3 = +-sin a2, so
//!
//! ```text
//! |w|^2 = d1^2 + d2^2 + d3^2 +- 2 d1 d3 sin a2
//! |w'| <= |d1 d2| + |d2 d3| + |d1 d3| |cos a2|
//! ```
//!
//! with the sine and cosine at their largest over the middle angle's range.
//! For a typical joint, turning mostly about one axis with a small middle
//! angle, |w| is then the length of (d1, d2, d3) rather than its sum, and
//! a point's bend (which grows with the square of the chain's turn) falls
//! by up to half.

use crate::clip::motion::Motion;
use crate::clip::skeleton::Skeleton;

/// How one joint's rotation channels combine.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    /// One rotation channel, or none.
    One,
    /// Two channels about different axes: |w|^2 = d1^2 + d2^2 exactly.
    Two,
    /// Three channels about the three axes: the bounds of the module docs,
    /// with the middle angle at this index of the joint's own angles.
    Three,
    /// Anything else (a repeated axis, more channels): the summed rates.
    Other,
}

/// The middle angle of a three-axis joint at one frame: what the largest
/// |sin| and |cos| over a range of it need.
#[derive(Debug, Clone, Copy, Default)]
struct Middle {
    sin: f64,
    cos: f64,
    /// Which half-turn between peaks of |sin| (at pi/2 + k pi) and of
    /// |cos| (at k pi) the angle is in.
    sin_piece: f64,
    cos_piece: f64,
}

/// Every rotation channel in radians, how each joint's channels combine,
/// and per frame the middle angles of the three-axis joints.
#[derive(Debug)]
pub(super) struct Turns {
    kinds: Vec<Kind>,
    joints: usize,
    /// Every rotation channel's value in radians, frame by frame
    /// (`per_frame` per frame, joint by joint), and per joint the range of
    /// its own.
    radians: Vec<f64>,
    per_frame: usize,
    ranges: Vec<(usize, usize)>,
    /// At `n * joints + k`: joint k's middle angle at frame n (default
    /// unless joint k is [`Kind::Three`]).
    middle: Vec<Middle>,
}

/// Relative and absolute room for rounding in the speed and acceleration.
const ROOM: f64 = 1e-9;

impl Turns {
    /// The rotation channels of `motion`, and how `skeleton`'s joints turn.
    pub(super) fn new(skeleton: &Skeleton, motion: &Motion) -> Self {
        let joints = skeleton.joints.len();
        let mut columns = Vec::new();
        let mut ranges = Vec::with_capacity(joints);
        let mut kinds = Vec::with_capacity(joints);
        for joint in &skeleton.joints {
            let first = columns.len();
            let mut axes = Vec::new();
            for (c, channel) in joint.channels.iter().enumerate() {
                if channel.is_rotation() {
                    columns.push(joint.first_column + c);
                    axes.push(*channel);
                }
            }
            ranges.push((first, columns.len()));
            let distinct = axes.iter().enumerate().all(|(i, a)| !axes[..i].contains(a));
            kinds.push(match (axes.len(), distinct) {
                (0 | 1, _) => Kind::One,
                (2, true) => Kind::Two,
                (3, true) => Kind::Three,
                _ => Kind::Other,
            });
        }
        let radians: Vec<f64> = motion
            .rows()
            .flat_map(|row| columns.iter().map(|&c| row[c].to_radians()))
            .collect();
        let per_frame = columns.len();
        let frames = motion.frames();
        let mut middle = vec![Middle::default(); frames * joints];
        for n in 0..frames {
            for (k, &kind) in kinds.iter().enumerate() {
                if kind == Kind::Three {
                    let a = radians[n * per_frame + ranges[k].0 + 1];
                    let (sin, cos) = a.sin_cos();
                    middle[n * joints + k] = Middle {
                        sin: sin.abs(),
                        cos: cos.abs(),
                        sin_piece: ((a - std::f64::consts::FRAC_PI_2) / std::f64::consts::PI)
                            .floor(),
                        cos_piece: (a / std::f64::consts::PI).floor(),
                    };
                }
            }
        }
        Turns {
            kinds,
            joints,
            radians,
            per_frame,
            ranges,
            middle,
        }
    }

    /// Joint k's rotation channels (radians) at frame n.
    #[cfg(test)]
    pub(super) fn joint(&self, k: usize, n: usize) -> &[f64] {
        let (first, last) = self.ranges[k];
        let row = n * self.per_frame;
        &self.radians[row + first..row + last]
    }

    /// Every joint lerped from frame a to frame b: its most angular speed
    /// into `speeds` and its own angles' most angular acceleration into
    /// `accels` (one per joint; t from 0 to 1 over the segment).
    pub(super) fn lerped(&self, a: usize, b: usize, speeds: &mut [f64], accels: &mut [f64]) {
        let (ra, rb) = (self.row(a), self.row(b));
        let (ma, mb) = (self.middles(a), self.middles(b));
        for (k, &kind) in self.kinds.iter().enumerate() {
            let (first, last) = self.ranges[k];
            let (from, to) = (&ra[first..last], &rb[first..last]);
            (speeds[k], accels[k]) = match (kind, from, to) {
                (Kind::Three, &[a1, a2, a3], &[b1, b2, b3]) => {
                    let (x, y) = (ma[k], mb[k]);
                    // Between two of its peaks, |sin| (or |cos|) is largest
                    // at an end of the range; across one, it reaches 1.
                    let largest = |same: bool, at_x: f64, at_y: f64| {
                        if same {
                            (at_x.max(at_y) + ROOM).min(1.0)
                        } else {
                            1.0
                        }
                    };
                    let sin = largest(x.sin_piece == y.sin_piece, x.sin, y.sin);
                    let cos = largest(x.cos_piece == y.cos_piece, x.cos, y.cos);
                    three(b1 - a1, b2 - a2, b3 - a3, sin, cos)
                }
                _ => other(kind, from.iter().zip(to).map(|(x, y)| y - x)),
            };
        }
        finish(speeds, accels);
    }

    /// Joint k's most angular speed when each of its angles c changes by
    /// the change of its mean slope from segment start..end to start..to,
    /// (c(to) - c(start)) / (to - start) less (c(end) - c(start)) / (end -
    /// start), from any angles. One joint at a time, so that a bound summed
    /// along the chain can stop early.
    #[inline(always)]
    pub(super) fn slope_change(&self, k: usize, start: usize, end: usize, to: usize) -> f64 {
        let (old, new) = (1.0 / (end - start) as f64, 1.0 / (to - start) as f64);
        let (first, last) = self.ranges[k];
        let (ra, re, rt) = (self.row(start), self.row(end), self.row(to));
        let slope = |c: usize| (rt[c] - ra[c]) * new - (re[c] - ra[c]) * old;
        let squared = match self.kinds[k] {
            Kind::Three => three(slope(first), slope(first + 1), slope(first + 2), 1.0, 1.0).0,
            kind => other(kind, (first..last).map(slope)).0,
        };
        squared.sqrt() * (1.0 + ROOM)
    }

    fn row(&self, n: usize) -> &[f64] {
        &self.radians[n * self.per_frame..(n + 1) * self.per_frame]
    }

    fn middles(&self, n: usize) -> &[Middle] {
        &self.middle[n * self.joints..(n + 1) * self.joints]
    }
}

/// The square of the most angular speed, and the most acceleration, of a
/// three-axis joint whose angles change by d1, d2, d3, with the middle
/// angle's |sin| and |cos| at most `sin` and `cos`.
#[inline(always)]
fn three(d1: f64, d2: f64, d3: f64, sin: f64, cos: f64) -> (f64, f64) {
    let ends = (d1 * d3).abs();
    (
        d1 * d1 + d2 * d2 + d3 * d3 + 2.0 * ends * sin,
        (d1 * d2).abs() + (d2 * d3).abs() + ends * cos,
    )
}

/// [`three`] for the other kinds of joint.
#[inline(always)]
fn other(kind: Kind, d: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut speed, mut accel, mut squares) = (0.0, 0.0, 0.0);
    for x in d {
        // Any axes: the rates add, and so do their pairwise products.
        accel += speed * x.abs();
        speed += x.abs();
        squares += x * x;
    }
    match kind {
        // About different axes, two rates are at right angles.
        Kind::Two => (squares, accel),
        _ => (speed * speed, accel),
    }
}

/// Square roots of the squared speeds, and room for rounding.
#[inline(always)]
fn finish(speeds: &mut [f64], accels: &mut [f64]) {
    for s in speeds.iter_mut() {
        *s = s.sqrt() * (1.0 + ROOM);
    }
    for a in accels.iter_mut() {
        *a *= 1.0 + ROOM;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::clip::skeleton::Channel;
    use glam::{DQuat, DVec3};

    fn rotation(axes: &[Channel], angles: &[f64]) -> DQuat {
        axes.iter().zip(angles).fold(DQuat::IDENTITY, |r, (c, &a)| {
            r * match c {
                Channel::Xrotation => DQuat::from_rotation_x(a),
                Channel::Yrotation => DQuat::from_rotation_y(a),
                _ => DQuat::from_rotation_z(a),
            }
        })
    }

    /// Finite differences of lerped rotations never turn faster, or
    /// accelerate more, than the bounds, for every axis order, and come
    /// close somewhere (so the bounds are not loose by a constant).
    #[test]
    fn lerped_rotations_turn_within_the_bounds() {
        use Channel::{Xrotation as X, Yrotation as Y, Zrotation as Z};
        let orders: [&[Channel]; 6] = [
            &[X, Y, Z],
            &[Z, X, Y],
            &[Y, Z, X],
            &[Z, Y, X],
            &[X],
            &[Y, X],
        ];
        // Repeated axes: proper Euler angles, two channels about one axis,
        // four channels, and a pre-rotation written as three more channels.
        let repeated: [&[Channel]; 4] = [&[Z, X, Z], &[X, X], &[Y, X, Y, Z], &[Z, Y, X, Z, Y, X]];
        let mut seed = 7u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let (mut tightest_speed, mut tightest_accel) = (0.0f64, 0.0f64);
        for axes in orders.iter().copied().chain(repeated) {
            let joint = crate::clip::skeleton::Joint {
                name: "j".into(),
                parent: None,
                offset: [0.0; 3],
                channels: axes.to_vec(),
                first_column: 0,
                end_site: None,
                line: 1,
            };
            let skeleton = Skeleton {
                joints: vec![joint],
            };
            for _ in 0..300 {
                let degrees: Vec<f64> = axes.iter().map(|_| 170.0 * next()).collect();
                let later: Vec<f64> = degrees.iter().map(|x| x + 115.0 * next()).collect();
                let rows = degrees.iter().chain(&later).copied().collect();
                let turns = Turns::new(&skeleton, &Motion::from_rows(2, axes.len(), rows));
                let (a, b) = (turns.joint(0, 0), turns.joint(0, 1));
                let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| y - x).collect();
                let (mut speed, mut accel) = ([0.0], [0.0]);
                turns.lerped(0, 1, &mut speed, &mut accel);
                let bound = (speed[0], accel[0]);
                // From segment 0..1 to 0..2 with frame 2 at 4 d, the slope
                // changes by 4 d / 2 - d = d: its bound holds for any angles.
                let far = degrees.iter().zip(&later).map(|(x, y)| x + 4.0 * (y - x));
                let rows = degrees.iter().chain(&later).copied().chain(far).collect();
                let motion = Motion::from_rows(3, axes.len(), rows);
                let change = Turns::new(&skeleton, &motion).slope_change(0, 0, 1, 2);
                assert!(change >= bound.0 - 1e-12, "{axes:?}: {change} vs {bound:?}");
                let at = |t: f64| {
                    let angles: Vec<f64> = a.iter().zip(&d).map(|(x, dx)| x + t * dx).collect();
                    rotation(axes, &angles)
                };
                let h = 1e-4;
                for step in 1..100 {
                    let t = step as f64 / 100.0;
                    let (r0, r1, r2) = (at(t - h), at(t), at(t + h));
                    // Angular speed from the relative rotation over one step.
                    let step = r1.conjugate() * r2;
                    let speed = 2.0 * step.xyz().length().atan2(step.w.abs()) / h;
                    assert!(speed <= bound.0 * (1.0 + 1e-5), "{axes:?} speed");
                    tightest_speed = tightest_speed.max(speed / bound.0.max(1e-12));
                    // Acceleration on unit vectors: |R''v| <= |w|^2 + |w'|.
                    for v in [DVec3::X, DVec3::Y, DVec3::Z] {
                        let second = (r2 * v - 2.0 * (r1 * v) + r0 * v).length() / (h * h);
                        let most = bound.0 * bound.0 + bound.1;
                        assert!(second <= most * (1.0 + 1e-4) + 1e-6, "{axes:?} accel");
                        tightest_accel = tightest_accel.max(second / most.max(1e-12));
                    }
                }
            }
        }
        assert!(
            tightest_speed > 0.95,
            "speed bound at best {tightest_speed}"
        );
        assert!(tightest_accel > 0.8, "accel bound at best {tightest_accel}");
    }
}
