//! What the animation stores: at each exported frame, the time in seconds and
//! every joint's local rotation (a unit quaternion) and, for joints that move,
//! translation, in metres.
//!
//! Rotations come from [`kinematics::local_transforms`], so they compose a
//! joint's Euler channels in its own axis order exactly as the forward
//! kinematics does. glTF's LINEAR interpolation of a rotation is slerp, and
//! a slerp from `q` to `-q'` takes the long way where `q'` would take the
//! short one, so each quaternion is given the sign nearer the one before it.
//! Times start at 0 at the first exported frame: frame `k` plays at
//! `(k - first) * frame_time`.

use glam::{DQuat, DVec3};

use crate::clip::Clip;
use crate::clip::kinematics;

/// Per-frame values of the exported frames.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Samples {
    /// Seconds from the first exported frame.
    pub times: Vec<f32>,
    /// Per joint: its local rotation at each time, when it has rotation channels.
    pub rotations: Vec<Option<Vec<[f32; 4]>>>,
    /// Per joint: its local translation (m) at each time, when it ever leaves its OFFSET.
    pub translations: Vec<Option<Vec<[f32; 3]>>>,
}

/// Samples `frames` (sorted, distinct, within the clip) of `clip`, lengths scaled by `scale`.
pub(crate) fn sample(clip: &Clip, frames: &[usize], scale: f64) -> Samples {
    let joints = &clip.skeleton.joints;
    let first = frames[0];
    let times = frames
        .iter()
        .map(|&k| ((k - first) as f64 * clip.frame_time) as f32)
        .collect();
    let mut rotations: Vec<Vec<DQuat>> = vec![Vec::with_capacity(frames.len()); joints.len()];
    let mut translations: Vec<Vec<DVec3>> = vec![Vec::with_capacity(frames.len()); joints.len()];
    for &k in frames {
        let locals = kinematics::local_transforms(&clip.skeleton, clip.motion.frame(k));
        for (j, (rotation, translation)) in locals.into_iter().enumerate() {
            let q = rotation.normalize();
            let q = match rotations[j].last() {
                Some(before) if before.dot(q) < 0.0 => -q,
                _ => q,
            };
            rotations[j].push(q);
            translations[j].push(translation);
        }
    }
    let rotations = joints
        .iter()
        .zip(rotations)
        .map(|(joint, qs)| {
            let turns = joint.channels.iter().any(|c| c.is_rotation());
            turns.then(|| {
                qs.iter()
                    .map(|q| [q.x as f32, q.y as f32, q.z as f32, q.w as f32])
                    .collect()
            })
        })
        .collect();
    let translations = joints
        .iter()
        .zip(translations)
        .map(|(joint, ts)| {
            let offset = DVec3::from_array(joint.offset);
            let moves = ts.iter().any(|&t| t != offset);
            moves.then(|| {
                ts.iter()
                    .map(|&t| (t * scale).as_vec3().to_array())
                    .collect()
            })
        })
        .collect();
    Samples {
        times,
        rotations,
        translations,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::clip::motion::Motion;
    use crate::clip::skeleton::{Channel, Joint, Skeleton};

    fn clip(rows: &[[f64; 4]]) -> Clip {
        use Channel::*;
        let joint = |name: &str, parent, channels: Vec<Channel>, first| Joint {
            name: name.into(),
            parent,
            offset: [0.0, 1.0, 0.0],
            channels,
            first_column: first,
            end_site: None,
            line: 0,
        };
        Clip {
            path: "t.bvh".into(),
            skeleton: Skeleton {
                joints: vec![
                    joint("root", None, vec![Xposition, Yposition, Zposition], 0),
                    joint("arm", Some(0), vec![Zrotation], 3),
                ],
            },
            motion: Motion::from_rows(rows.len(), 4, rows.iter().flatten().copied().collect()),
            frame_time: 0.5,
            header_frames: rows.len() as u64,
            warnings: Vec::new(),
            unit: None,
        }
    }

    #[test]
    fn times_start_at_the_first_frame_and_quaternions_keep_the_short_way() {
        // The arm turns 170, then 190 degrees: as quaternions of the angle
        // those are on opposite sides of w = 0, the same short step apart.
        let c = clip(&[
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 170.0],
            [0.0, 1.0, 0.0, 190.0],
        ]);
        let s = sample(&c, &[1, 2], 0.01);
        assert_eq!(s.times, vec![0.0, 0.5]);
        let r = s.rotations[1].as_ref().unwrap();
        let dot: f32 = (0..4).map(|i| r[0][i] * r[1][i]).sum();
        assert!(dot > 0.98, "{r:?}");
        for q in r {
            let n: f32 = q.iter().map(|v| v * v).sum();
            assert!((n - 1.0).abs() < 1e-6);
        }
        // The root never leaves its OFFSET (0, 1, 0); the arm has no position channels.
        assert_eq!(s.rotations[0], None);
        assert_eq!(s.translations, vec![None, None]);
    }

    #[test]
    fn a_joint_that_moves_gets_translations_in_metres() {
        let c = clip(&[[0.0, 1.0, 0.0, 0.0], [2.0, 1.0, 0.0, 0.0]]);
        let s = sample(&c, &[0, 1], 0.01);
        assert_eq!(
            s.translations[0],
            Some(vec![[0.0, 0.01, 0.0], [0.02, 0.01, 0.0]])
        );
    }
}
