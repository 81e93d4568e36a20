//! Continuous Euler angles: each joint's rotation channels rewritten along
//! time so that neighbouring frames differ as little as the rotations allow,
//! with every pose unchanged.
//!
//! A rotation has many Euler triples. For a joint whose three rotation
//! channels name three distinct axes (angles a, b, c in the joint's own
//! order), R(a, b, c) = R(a + 180, 180 - b, c + 180), and each angle may move
//! by any multiple of 360. Exporters pick one triple per frame by rule, so a
//! smooth turn can jump from 179 to -179, or flip to the other form near
//! gimbal lock; linear interpolation across such a jump sweeps the long way
//! round. Here each frame takes, among its triples, the one nearest (least
//! squared difference) the previous frame's; frame 0 is kept as written.
//! Joints with fewer rotation channels, or a repeated axis (any number of
//! rotation channels: `ZXZ`, or a fixed pre-rotation written as three more),
//! only move by multiples of 360, which leaves each factor of their
//! rotation, and so the pose, as it was.

use crate::clip::motion::Motion;
use crate::clip::skeleton::Skeleton;

/// A rotation step above this (degrees) between neighbouring frames is a wrap.
pub const WRAP_STEP: f64 = 180.0;

/// The motion with continuous rotation channels (`None` when it already
/// is), and per frame whether some joint's triple was changed differently
/// from the frame before: a wrap or a flip repaired there.
pub fn continuous(motion: &Motion, skeleton: &Skeleton) -> (Option<Motion>, Vec<bool>) {
    let channels = motion.channels();
    let mut values = motion.values().to_vec();
    let mut changed = vec![false; motion.frames()];
    for joint in &skeleton.joints {
        let cols: Vec<usize> = joint
            .channels
            .iter()
            .enumerate()
            .filter(|(_, c)| c.is_rotation())
            .map(|(k, _)| joint.first_column + k)
            .collect();
        let axes: Vec<&str> = joint
            .channels
            .iter()
            .filter(|c| c.is_rotation())
            .map(|c| &c.name()[..1])
            .collect();
        let flips =
            cols.len() == 3 && axes[0] != axes[1] && axes[1] != axes[2] && axes[0] != axes[2];
        // What was added to the written angles at the frame before: the
        // triple's form (flipped or not) and each angle's shift, one per
        // rotation channel (a joint may have any number, see the module docs).
        let mut before: (bool, Vec<f64>) = (false, vec![0.0; cols.len()]);
        for n in 1..motion.frames() {
            let prev: Vec<f64> = cols
                .iter()
                .map(|&c| values[(n - 1) * channels + c])
                .collect();
            let raw: Vec<f64> = cols.iter().map(|&c| motion.frame(n)[c]).collect();
            let written = nearest(&raw, &prev);
            let mut best = (distance(&written, &prev), written, false);
            if flips {
                let flipped = [raw[0] + 180.0, 180.0 - raw[1], raw[2] + 180.0];
                let other = nearest(&flipped, &prev);
                let d = distance(&other, &prev);
                if d < best.0 {
                    best = (d, other, true);
                }
            }
            let (_, chosen, flipped) = best;
            let mut shift = vec![0.0; cols.len()];
            for (k, (&c, &v)) in cols.iter().zip(&chosen).enumerate() {
                values[n * channels + c] = v;
                let base = match (flipped, k) {
                    (true, 0) | (true, 2) => raw[k] + 180.0,
                    (true, _) => 180.0 - raw[k],
                    (false, _) => raw[k],
                };
                shift[k] = v - base;
            }
            if flipped != before.0 || shift != before.1 {
                changed[n] = true;
            }
            before = (flipped, shift);
        }
    }
    let motion = changed
        .iter()
        .any(|&c| c)
        .then(|| Motion::from_rows(motion.frames(), channels, values));
    (motion, changed)
}

/// `clip` with continuous rotation channels (borrowed when they already are).
pub fn continuous_clip(clip: &crate::clip::Clip) -> std::borrow::Cow<'_, crate::clip::Clip> {
    match continuous(&clip.motion, &clip.skeleton).0 {
        Some(motion) => std::borrow::Cow::Owned(clip.with_motion(motion)),
        None => std::borrow::Cow::Borrowed(clip),
    }
}

/// Each angle of `raw` moved by the multiple of 360 that brings it nearest `prev`.
fn nearest(raw: &[f64], prev: &[f64]) -> Vec<f64> {
    raw.iter()
        .zip(prev)
        .map(|(&v, &p)| v + 360.0 * ((p - v) / 360.0).round())
        .collect()
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// Steps of more than [`WRAP_STEP`] degrees between neighbouring frames of
/// `first..=last`, over all rotation channels.
pub fn count_wraps(motion: &Motion, skeleton: &Skeleton, first: usize, last: usize) -> usize {
    let cols = skeleton.rotation_columns();
    (first + 1..=last)
        .map(|n| {
            let (a, b) = (motion.frame(n - 1), motion.frame(n));
            cols.iter()
                .filter(|&&c| (b[c] - a[c]).abs() > WRAP_STEP)
                .count()
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::clip::skeleton::{Channel, Joint};

    fn one_joint(channels: Vec<Channel>) -> Skeleton {
        Skeleton {
            joints: vec![Joint {
                name: "j".into(),
                parent: None,
                offset: [0.0; 3],
                channels,
                first_column: 0,
                end_site: None,
                line: 0,
            }],
        }
    }

    #[test]
    fn wraps_and_flips_become_small_steps() {
        use Channel::*;
        let s = one_joint(vec![Zrotation, Xrotation, Yrotation]);
        // A wrap of the first angle, then the flipped form of the same rotation.
        let rows = vec![
            170.0,
            10.0,
            5.0, //
            -175.0,
            11.0,
            6.0, //
            -175.0 + 180.0,
            180.0 - 12.0,
            7.0 + 180.0,
        ];
        let m = Motion::from_rows(3, 3, rows);
        let (c, changed) = continuous(&m, &s);
        let c = c.unwrap();
        assert_eq!(c.frame(0), &[170.0, 10.0, 5.0]);
        assert_eq!(c.frame(1), &[185.0, 11.0, 6.0]);
        let f2 = c.frame(2);
        assert!(
            (f2[0] - 185.0).abs() < 1e-9 && (f2[1] - 12.0).abs() < 1e-9,
            "{f2:?}"
        );
        assert!((f2[2] - 7.0).abs() < 1e-9, "{f2:?}");
        assert_eq!(changed, vec![false, true, true]);
    }

    #[test]
    fn a_repeated_axis_only_unwraps() {
        use Channel::*;
        let s = one_joint(vec![Zrotation, Xrotation, Zrotation]);
        let m = Motion::from_rows(2, 3, vec![179.0, 0.0, 0.0, -179.0, 0.0, 0.0]);
        let (c, changed) = continuous(&m, &s);
        assert_eq!(c.unwrap().frame(1), &[181.0, 0.0, 0.0]);
        assert_eq!(changed, vec![false, true]);
        // Angles already continuous are left as they are.
        let smooth = Motion::from_rows(2, 3, vec![10.0, 0.0, 0.0, 12.0, 0.0, 0.0]);
        assert_eq!(continuous(&smooth, &s).0, None);
    }

    /// Regression: a joint with more than three rotation channels indexed
    /// a fixed array of three shifts and panicked.
    #[test]
    fn more_than_three_rotation_channels_unwrap_every_channel() {
        use Channel::*;
        let s = one_joint(vec![
            Zrotation, Yrotation, Xrotation, Zrotation, Xrotation, Yrotation,
        ]);
        let rows = vec![
            10.0, 20.0, 30.0, 170.0, 5.0, -175.0, //
            10.0, 20.0, 30.0, -170.0, 6.0, 178.0, //
            10.0, 20.0, 30.0, -160.0, 7.0, 176.0,
        ];
        let m = Motion::from_rows(3, 6, rows);
        let (c, changed) = continuous(&m, &s);
        let c = c.unwrap();
        assert_eq!(c.frame(1), &[10.0, 20.0, 30.0, 190.0, 6.0, -182.0]);
        assert_eq!(c.frame(2), &[10.0, 20.0, 30.0, 200.0, 7.0, -184.0]);
        // Frame 1 repaired two wraps; frame 2 kept the same shifts.
        assert_eq!(changed, vec![false, true, false]);
    }
}
