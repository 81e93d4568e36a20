//! How a clip's skeleton is drawn as a stick figure: which bones, and which
//! point a picture centres the figure on.
//!
//! Every parent-child link of [`kinematics::bones`] is drawn but the ones a
//! joint's own position channels really move: such a child is placed by the
//! data, not hung from its parent. Bandai-Namco's clips, for one, have a
//! `joint_Root` resting at the origin with the `Hips` walking about on their
//! own translation; the link between them is not a body part, and drawn it
//! is a line across the floor that also throws the figure's framing off.
//! Exporters that write six channels on every joint with constant
//! translations keep all their bones.

use crate::clip::Clip;
use crate::clip::kinematics;

/// A child whose translation ranges over more than this fraction of its
/// bone's length (at frame 0) is moved by the data rather than hung.
const FREE_FRACTION: f64 = 0.5;

/// The drawing of one clip's skeleton.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Point index pairs (as in [`kinematics::Pose`]) drawn as bones.
    pub bones: Vec<(usize, usize)>,
    /// The point figures are centred on: the top of the largest connected
    /// part (the root, or the `Hips` under an anchor root).
    pub root: usize,
    /// Whether each point is part of the drawing (in a bone, or the root).
    pub drawn: Vec<bool>,
}

impl Figure {
    /// The figure of `clip`.
    pub fn of(clip: &Clip) -> Figure {
        let skeleton = &clip.skeleton;
        let joints = &skeleton.joints;
        let first = kinematics::pose(skeleton, clip.motion.frame(0));
        let free: Vec<bool> = joints
            .iter()
            .enumerate()
            .map(|(j, joint)| {
                let Some(parent) = joint.parent else {
                    return false;
                };
                let length = first[parent].distance(first[j]).max(1e-9);
                let range = joint
                    .channels
                    .iter()
                    .enumerate()
                    .filter(|(_, c)| !c.is_rotation())
                    .map(|(k, _)| {
                        let column = joint.first_column + k;
                        let (lo, hi) = clip
                            .motion
                            .rows()
                            .map(|r| r[column])
                            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                                (lo.min(v), hi.max(v))
                            });
                        hi - lo
                    })
                    .fold(0.0, f64::max);
                range > FREE_FRACTION * length
            })
            .collect();
        let bones: Vec<(usize, usize)> = kinematics::bones(skeleton)
            .into_iter()
            .filter(|&(_, b)| b >= joints.len() || !free[b])
            .collect();
        // The top of each joint's connected part, and the part sizes.
        let points = first.len();
        let mut top: Vec<usize> = (0..points).collect();
        for &(a, b) in &bones {
            // Parents come first, so `a`'s top is final when `b` is reached.
            top[b] = top[a];
        }
        let mut size = vec![0usize; points];
        for &t in &top {
            size[t] += 1;
        }
        let root = (0..points)
            .max_by_key(|&p| (size[p], std::cmp::Reverse(p)))
            .unwrap_or(0);
        let mut drawn = vec![false; points];
        drawn[root] = true;
        for &(a, b) in &bones {
            drawn[a] = true;
            drawn[b] = true;
        }
        Figure { bones, root, drawn }
    }

    /// The indices of the points drawn.
    pub fn points(&self) -> impl Iterator<Item = usize> + '_ {
        self.drawn
            .iter()
            .enumerate()
            .filter(|(_, d)| **d)
            .map(|(p, _)| p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn fixture(name: &str) -> Clip {
        crate::io::bvh::load(
            &Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../../fixtures")
                .join(name),
        )
        .unwrap()
    }

    #[test]
    fn an_ordinary_skeleton_draws_every_bone_around_its_root() {
        let clip = fixture("wave.bvh");
        let figure = Figure::of(&clip);
        assert_eq!(figure.bones, kinematics::bones(&clip.skeleton));
        assert_eq!(figure.root, 0);
        assert!(figure.drawn.iter().all(|d| *d));
    }

    #[test]
    fn a_joint_moved_by_its_own_translation_hangs_from_nothing() {
        // A fixed anchor root with a walking hips below it, as Bandai's clips.
        let text = "HIERARCHY\nROOT anchor\n{\n OFFSET 0 0 0\n CHANNELS 3 Xposition Yposition Zposition\n \
                    JOINT hips\n {\n  OFFSET 0 90 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n  \
                    JOINT chest\n  {\n   OFFSET 0 40 0\n   CHANNELS 3 Zrotation Xrotation Yrotation\n   \
                    End Site\n   {\n    OFFSET 0 20 0\n   }\n  }\n }\n}\n\
                    MOTION\nFrames: 3\nFrame Time: 0.1\n\
                    0 0 0 0 90 0 0 0 0 0 0 0\n0 0 0 100 90 0 0 0 0 0 0 0\n0 0 0 200 90 0 0 0 0 0 0 0\n";
        let clip = crate::io::bvh::parse(text.as_bytes(), Path::new("anchor.bvh")).unwrap();
        let figure = Figure::of(&clip);
        // Points: anchor 0, hips 1, chest 2, chest's End Site 3.
        assert_eq!(figure.bones, vec![(1, 2), (2, 3)]);
        assert_eq!(figure.root, 1);
        assert_eq!(figure.drawn, vec![false, true, true, true]);
    }
}
