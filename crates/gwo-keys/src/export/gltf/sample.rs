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

/// One animated property of one joint: its key times and values.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Track<T> {
    /// Seconds from the first exported frame.
    pub times: Vec<f32>,
    /// The value at each time.
    pub values: Vec<T>,
}

/// What the animation stores, per joint.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Samples {
    /// Per joint: its local rotations, when it has rotation channels.
    pub rotations: Vec<Option<Track<[f32; 4]>>>,
    /// Per joint: its local translations (m), when it ever leaves its OFFSET.
    pub translations: Vec<Option<Track<[f32; 3]>>>,
}

/// The frames (file frames) each joint's rotation and translation are keyed
/// at; `None` leaves the property out (it never moves).
#[derive(Debug, Clone, PartialEq)]
pub struct TrackKeys {
    /// Per joint: the frames of its rotation track.
    pub rotations: Vec<Option<Vec<usize>>>,
    /// Per joint: the frames of its translation track.
    pub translations: Vec<Option<Vec<usize>>>,
}

impl TrackKeys {
    /// Every joint keyed at `frames`.
    pub fn shared(joints: usize, frames: &[usize]) -> TrackKeys {
        TrackKeys {
            rotations: vec![Some(frames.to_vec()); joints],
            translations: vec![Some(frames.to_vec()); joints],
        }
    }

    /// The earliest keyed frame (time 0), and the latest.
    pub fn span(&self) -> Option<(usize, usize)> {
        let all = self.rotations.iter().chain(&self.translations).flatten();
        let first = all.clone().filter_map(|k| k.first()).min()?;
        let last = all.filter_map(|k| k.last()).max()?;
        Some((*first, *last))
    }
}

/// Samples `frames` (sorted, distinct, within the clip) of `clip` for every
/// joint, lengths scaled by `scale`.
#[cfg(test)]
pub(crate) fn sample(clip: &Clip, frames: &[usize], scale: f64) -> Samples {
    sample_tracks(
        clip,
        &TrackKeys::shared(clip.skeleton.joints.len(), frames),
        scale,
    )
}

/// Samples each joint's tracks at their own frames (sorted, distinct,
/// within the clip), times from the earliest frame of any track.
pub(crate) fn sample_tracks(clip: &Clip, keys: &TrackKeys, scale: f64) -> Samples {
    let joints = &clip.skeleton.joints;
    let first = keys.span().map_or(0, |(first, _)| first);
    let time = |k: usize| ((k - first) as f64 * clip.frame_time) as f32;
    // Each frame's local transforms, computed once however many tracks use it.
    let mut cache: std::collections::BTreeMap<usize, Vec<(DQuat, DVec3)>> = Default::default();
    let mut local = |k: usize, j: usize| {
        cache
            .entry(k)
            .or_insert_with(|| kinematics::local_transforms(&clip.skeleton, clip.motion.frame(k)))
            [j]
    };
    let mut rotations = Vec::with_capacity(joints.len());
    let mut translations = Vec::with_capacity(joints.len());
    for (j, joint) in joints.iter().enumerate() {
        let turns = joint.channels.iter().any(|c| c.is_rotation());
        let rotation = keys.rotations[j].as_ref().filter(|_| turns).map(|frames| {
            let mut values: Vec<[f32; 4]> = Vec::with_capacity(frames.len());
            let mut before: Option<DQuat> = None;
            for &k in frames {
                let q = local(k, j).0.normalize();
                let q = match before {
                    Some(b) if b.dot(q) < 0.0 => -q,
                    _ => q,
                };
                before = Some(q);
                values.push([q.x as f32, q.y as f32, q.z as f32, q.w as f32]);
            }
            Track {
                times: frames.iter().map(|&k| time(k)).collect(),
                values,
            }
        });
        let offset = DVec3::from_array(joint.offset);
        let translation = keys.translations[j].as_ref().and_then(|frames| {
            let ts: Vec<DVec3> = frames.iter().map(|&k| local(k, j).1).collect();
            ts.iter().any(|&t| t != offset).then(|| Track {
                times: frames.iter().map(|&k| time(k)).collect(),
                values: ts
                    .iter()
                    .map(|&t| (t * scale).as_vec3().to_array())
                    .collect(),
            })
        });
        rotations.push(rotation);
        translations.push(translation);
    }
    Samples {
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
        assert_eq!(s.rotations[1].as_ref().unwrap().times, vec![0.0, 0.5]);
        let r = &s.rotations[1].as_ref().unwrap().values;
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
            s.translations[0].as_ref().map(|t| t.values.clone()),
            Some(vec![[0.0, 0.01, 0.0], [0.02, 0.01, 0.0]])
        );
    }
}
