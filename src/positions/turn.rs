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

use crate::skeleton::{Channel, Skeleton};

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

/// A bound on how a rotation turns along a path (t from 0 to 1): the most
/// its angular velocity can be, and the most its angular acceleration can
/// be from its own angles' rates (a chain adds its parents' cross terms).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Turn {
    pub(super) speed: f64,
    pub(super) accel: f64,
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

/// Per joint, how its rotation channels combine, and per frame the middle
/// angles of the three-axis joints.
#[derive(Debug)]
pub(super) struct Turns {
    kinds: Vec<Kind>,
    joints: usize,
    /// At `n * joints + k`: joint k's middle angle at frame n (default
    /// unless joint k is [`Kind::Three`]).
    middle: Vec<Middle>,
}

/// Relative and absolute room for rounding in the speed and acceleration.
const ROOM: f64 = 1e-9;

impl Turns {
    /// The kinds of `skeleton`'s joints, and the middle angles read from
    /// `radians` (`frames` rows of every rotation channel, joint by joint,
    /// joint k's at `ranges[k]`).
    pub(super) fn new(skeleton: &Skeleton, radians: &[f64], ranges: &[(usize, usize)]) -> Self {
        let joints = skeleton.joints.len();
        let kinds: Vec<Kind> = skeleton
            .joints
            .iter()
            .map(|joint| {
                let axes: Vec<Channel> = joint
                    .channels
                    .iter()
                    .copied()
                    .filter(|c| c.is_rotation())
                    .collect();
                let distinct = axes.iter().enumerate().all(|(i, a)| !axes[..i].contains(a));
                match (axes.len(), distinct) {
                    (0 | 1, _) => Kind::One,
                    (2, true) => Kind::Two,
                    (3, true) => Kind::Three,
                    _ => Kind::Other,
                }
            })
            .collect();
        let per_frame: usize = ranges.last().map_or(0, |r| r.1);
        let frames = radians.len().checked_div(per_frame).unwrap_or(0);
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
            middle,
        }
    }

    /// Joint k lerped from frame a to frame b, from angles `from` to
    /// angles `to` (radians, channel order).
    #[inline]
    pub(super) fn lerped(&self, k: usize, a: usize, b: usize, from: &[f64], to: &[f64]) -> Turn {
        let kind = self.kinds[k];
        if let (Kind::Three, &[a1, a2, a3], &[b1, b2, b3]) = (kind, from, to) {
            let (x, y) = (
                self.middle[a * self.joints + k],
                self.middle[b * self.joints + k],
            );
            // Between two peaks |sin| is largest at an end of the range.
            let sin = if x.sin_piece == y.sin_piece {
                (x.sin.max(y.sin) + ROOM).min(1.0)
            } else {
                1.0
            };
            let cos = if x.cos_piece == y.cos_piece {
                (x.cos.max(y.cos) + ROOM).min(1.0)
            } else {
                1.0
            };
            return three(b1 - a1, b2 - a2, b3 - a3, sin, cos);
        }
        let mut d = [0.0; 3];
        if from.len() <= 3 {
            for ((d, x), y) in d.iter_mut().zip(from).zip(to) {
                *d = y - x;
            }
            return self.bound(k, &d[..from.len()]);
        }
        let d: Vec<f64> = from.iter().zip(to).map(|(x, y)| y - x).collect();
        self.bound(k, &d)
    }

    /// The most joint k's rotation can turn when its angles change by `d`,
    /// from any angles: the speed of [`Self::lerped`] with the middle
    /// angle's sine at its largest.
    #[inline]
    pub(super) fn change(&self, k: usize, d: &[f64]) -> f64 {
        self.bound(k, d).speed
    }

    /// The bounds for angle changes `d`, the middle angle anywhere.
    #[inline(always)]
    fn bound(&self, k: usize, d: &[f64]) -> Turn {
        match (self.kinds[k], d) {
            (Kind::Two, &[d1, d2]) => with_room(Turn {
                speed: (d1 * d1 + d2 * d2).sqrt(),
                accel: (d1 * d2).abs(),
            }),
            (Kind::Three, &[d1, d2, d3]) => three(d1, d2, d3, 1.0, 1.0),
            _ => {
                // Any axes: the rates add, and so do their pairwise products.
                let (mut speed, mut accel) = (0.0, 0.0);
                for x in d {
                    accel += speed * x.abs();
                    speed += x.abs();
                }
                with_room(Turn { speed, accel })
            }
        }
    }
}

/// The bounds of a three-axis joint whose angles change by d1, d2, d3,
/// with the middle angle's |sin| and |cos| at most `sin` and `cos`.
#[inline(always)]
fn three(d1: f64, d2: f64, d3: f64, sin: f64, cos: f64) -> Turn {
    let ends = (d1 * d3).abs();
    with_room(Turn {
        speed: (d1 * d1 + d2 * d2 + d3 * d3 + 2.0 * ends * sin).sqrt(),
        accel: (d1 * d2).abs() + (d2 * d3).abs() + ends * cos,
    })
}

/// Room for rounding.
#[inline(always)]
fn with_room(turn: Turn) -> Turn {
    Turn {
        speed: turn.speed * (1.0 + ROOM),
        accel: turn.accel * (1.0 + ROOM),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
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
        let repeated: &[Channel] = &[Z, X, Z];
        let mut seed = 7u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let (mut tightest_speed, mut tightest_accel) = (0.0f64, 0.0f64);
        for axes in orders.iter().copied().chain([repeated]) {
            let joint = crate::skeleton::Joint {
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
                let a: Vec<f64> = axes.iter().map(|_| 3.0 * next()).collect();
                let b: Vec<f64> = a.iter().map(|x| x + 2.0 * next()).collect();
                let radians: Vec<f64> = a.iter().chain(&b).copied().collect();
                let turns = Turns::new(&skeleton, &radians, &[(0, axes.len())]);
                let d: Vec<f64> = a.iter().zip(&b).map(|(x, y)| y - x).collect();
                let bound = turns.lerped(0, 0, 1, &a, &b);
                assert!(turns.change(0, &d) >= bound.speed);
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
                    assert!(speed <= bound.speed * (1.0 + 1e-5), "{axes:?} speed");
                    tightest_speed = tightest_speed.max(speed / bound.speed.max(1e-12));
                    // Acceleration on unit vectors: |R''v| <= |w|^2 + |w'|.
                    for v in [DVec3::X, DVec3::Y, DVec3::Z] {
                        let second = (r2 * v - 2.0 * (r1 * v) + r0 * v).length() / (h * h);
                        let most = bound.speed * bound.speed + bound.accel;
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
