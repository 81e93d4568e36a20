//! Rebuilding poses between two keys and measuring them against the
//! original: the skeleton, the key frames' local transforms, the original
//! world points, and the per-frame steps the continuity bound needs.

use glam::{DQuat, DVec3};

use super::Workspace;
use super::turn::Turns;
use crate::clip::kinematics;
use crate::clip::motion::Motion;
use crate::clip::skeleton::{Channel, Skeleton};
use crate::vocabulary::Interpolation;

/// What rebuilding a pose between two keys needs: the skeleton, the key
/// frames' channels and local transforms, and the original world points.
#[derive(Debug)]
pub(super) struct Model {
    pub(super) skeleton: Skeleton,
    pub(super) motion: Motion,
    pub(super) interp: Interpolation,
    /// Per joint: slerped (three distinct rotation axes) or interpolated linearly, as `reconstruct_with` does.
    pub(super) slerp_joint: Vec<bool>,
    /// Local rotation and translation of joint k at frame n, at `n * joints + k`.
    pub(super) rotations: Vec<DQuat>,
    pub(super) translations: Vec<DVec3>,
    pub(super) joints: usize,
    /// World points (joints, then End Sites) of frame n, at `n * points ..`.
    pub(super) poses: Vec<DVec3>,
    pub(super) points: usize,
    /// Stacked length of the original points' moves from frame n to n + 1,
    /// less the first root's move.
    pub(super) relative_steps: Vec<f64>,
    /// The first root's move from frame n to n + 1.
    pub(super) root_steps: Vec<DVec3>,
    /// Absolute margin on a step's bound: 1e-12 of the largest coordinate.
    pub(super) slack: f64,
    /// Prefix sums of the original points, for the chord bound.
    pub(super) chord: super::prefix::Chord,
    /// Per End Site (in pose order): its joint and offset.
    pub(super) end_sites: Vec<(usize, DVec3)>,
    /// The rotation channels rebuilt as lerped Euler angles (column, axis),
    /// joint by joint, and per joint the range of its own (`usize::MAX`:
    /// the joint is slerped).
    pub(super) euler: Vec<(usize, Channel)>,
    pub(super) euler_joint: Vec<(usize, usize)>,
    /// Per joint, its longest local translation over every frame (for [`super::carry`]).
    pub(super) levers: Vec<f64>,
    /// Per joint without position channels, the length of its offset
    /// (its local translation at every frame); `None` for the others.
    pub(super) fixed_offsets: Vec<Option<f64>>,
    /// Per joint, the length of its End Site's offset (0 without one).
    pub(super) end_lengths: Vec<f64>,
    /// Every rotation channel in radians, and how fast each joint's lerped
    /// rotation can turn ([`super::turn`]).
    pub(super) turns: Turns,
}

impl Model {
    pub(super) fn new(motion: &Motion, skeleton: &Skeleton, interp: Interpolation) -> Self {
        let n = motion.frames();
        let joints = skeleton.joints.len();
        let mut rotations = Vec::with_capacity(n * joints);
        let mut translations = Vec::with_capacity(n * joints);
        let mut poses = Vec::new();
        let mut points = 0;
        for row in motion.rows() {
            let local = kinematics::local_transforms(skeleton, row);
            let pose = kinematics::pose_from_locals(skeleton, &local);
            points = pose.len();
            poses.extend(pose);
            for (r, t) in local {
                rotations.push(r);
                translations.push(t);
            }
        }
        let slerp_joint: Vec<bool> = skeleton
            .joints
            .iter()
            .map(|j| crate::cost::interpolate::slerps(&j.channels))
            .collect();
        let mut relative_steps = Vec::with_capacity(n);
        let mut root_steps = Vec::with_capacity(n);
        for f in 1..n {
            let (a, b) = (
                &poses[(f - 1) * points..f * points],
                &poses[f * points..(f + 1) * points],
            );
            // A skeleton without joints has no points, and no root to follow.
            let root = match (a.first(), b.first()) {
                (Some(p), Some(q)) => *q - *p,
                _ => DVec3::ZERO,
            };
            let moved: f64 = a
                .iter()
                .zip(b)
                .map(|(p, q)| (*q - *p - root).length_squared())
                .sum();
            relative_steps.push(moved.sqrt());
            root_steps.push(root);
        }
        let largest = poses
            .iter()
            .map(|p| p.abs().max_element())
            .fold(0.0, f64::max);
        let roots: Vec<usize> = (0..joints)
            .filter(|&k| skeleton.joints[k].parent.is_none())
            .collect();
        let end_sites = skeleton
            .joints
            .iter()
            .enumerate()
            .filter_map(|(k, j)| j.end_site.map(|e| (k, DVec3::from_array(e))))
            .collect();
        let mut euler = Vec::new();
        let mut euler_joint = Vec::with_capacity(joints);
        for (k, joint) in skeleton.joints.iter().enumerate() {
            if interp == Interpolation::Slerp && slerp_joint[k] {
                euler_joint.push((usize::MAX, usize::MAX));
                continue;
            }
            let first = euler.len();
            for (c, channel) in joint.channels.iter().enumerate() {
                if channel.is_rotation() {
                    euler.push((joint.first_column + c, *channel));
                }
            }
            euler_joint.push((first, euler.len()));
        }
        Model {
            turns: Turns::new(skeleton, motion),
            levers: levers(&translations, joints),
            end_lengths: skeleton
                .joints
                .iter()
                .map(|j| j.end_site.map_or(0.0, |e| DVec3::from_array(e).length()))
                .collect(),
            fixed_offsets: skeleton
                .joints
                .iter()
                .map(|j| {
                    let moves = j.channels.iter().any(|c| !c.is_rotation());
                    (!moves).then(|| DVec3::from_array(j.offset).length())
                })
                .collect(),
            euler,
            euler_joint,
            chord: super::prefix::Chord::new(&poses, points, n, &roots),
            end_sites,
            relative_steps,
            root_steps,
            slack: 1e-12 * (1.0 + largest),
            skeleton: skeleton.clone(),
            motion: motion.clone(),
            interp,
            slerp_joint,
            rotations,
            translations,
            joints,
            poses,
            points,
        }
    }

    pub(super) fn workspace(&self) -> Workspace {
        Workspace {
            rot: vec![DQuat::IDENTITY; self.joints],
            pos: vec![DVec3::ZERO; self.joints],
            local_rot: vec![DQuat::IDENTITY; self.joints],
            local_pos: vec![DVec3::ZERO; self.joints],
            errors: Vec::new(),
            lows: Vec::new(),
            drift: vec![(0.0, 0.0); self.joints],
            accels: vec![0.0; self.joints],
            speeds: vec![0.0; self.joints],
            rebuilt: Vec::new(),
            bends: Vec::new(),
            bends_of: None,
            roots: Vec::new(),
            roots_of: None,
            point_errors: Vec::new(),
            stretch_shares: Vec::new(),
            batch: Default::default(),
            avx2: crate::cpu::has_avx2(),
            half: Vec::new(),
            sines: Vec::new(),
            cosines: Vec::new(),
        }
    }

    /// Mean over frames of the summed squared distance of the points to their mean.
    pub(super) fn variance(&self) -> f64 {
        let (n, points) = (self.motion.frames(), self.points);
        if n == 0 || points == 0 {
            return 0.0;
        }
        let mut mean = vec![DVec3::ZERO; points];
        for pose in self.poses.chunks(points) {
            for (m, v) in mean.iter_mut().zip(pose) {
                *m += *v / n as f64;
            }
        }
        self.poses
            .chunks(points)
            .map(|p| {
                p.iter()
                    .zip(&mean)
                    .map(|(v, m)| v.distance_squared(*m))
                    .sum::<f64>()
            })
            .sum::<f64>()
            / n as f64
    }

    /// Summed squared distance of frame n's points from the pose rebuilt between keys i and j.
    #[cfg(test)]
    pub(super) fn frame_error(&self, i: usize, j: usize, n: usize, s: &mut Workspace) -> f64 {
        self.frame_errors(i, j, n, s).0
    }

    /// Frame n's points against the pose rebuilt between keys i and j: the
    /// summed squared distance and the largest single distance.
    pub(super) fn frame_errors(
        &self,
        i: usize,
        j: usize,
        n: usize,
        s: &mut Workspace,
    ) -> (f64, f64) {
        let joints = self.joints;
        let (ra, rb) = (
            &self.rotations[i * joints..(i + 1) * joints],
            &self.rotations[j * joints..(j + 1) * joints],
        );
        let (ta, tb) = (
            &self.translations[i * joints..(i + 1) * joints],
            &self.translations[j * joints..(j + 1) * joints],
        );
        let (fa, fb) = (self.motion.frame(i), self.motion.frame(j));
        let t = (n - i) as f64 / (j - i) as f64;
        // Every Euler angle's half, lerped, then all sines and cosines at once.
        let count = self.euler.len();
        s.half.resize(count, 0.0);
        s.sines.resize(count, 0.0);
        s.cosines.resize(count, 0.0);
        for (h, &(col, _)) in s.half.iter_mut().zip(&self.euler) {
            *h = 0.5 * (fa[col] + t * (fb[col] - fa[col])).to_radians();
        }
        super::trig::sin_cos_many(&s.half, &mut s.sines, &mut s.cosines);
        for k in 0..joints {
            // a + t (b - a): exact when both keys agree, unlike a (1 - t) + b t.
            s.local_pos[k] = ta[k] + (tb[k] - ta[k]) * t;
            let (first, last) = self.euler_joint[k];
            s.local_rot[k] = if first == usize::MAX {
                let b = if ra[k].dot(rb[k]) < 0.0 {
                    -rb[k]
                } else {
                    rb[k]
                };
                ra[k].slerp(b, t)
            } else {
                let mut q = DQuat::IDENTITY;
                for e in first..last {
                    q = turn_by(q, self.euler[e].1, s.sines[e], s.cosines[e]);
                }
                q
            };
        }
        let original = &self.poses[n * self.points..(n + 1) * self.points];
        let mut total = 0.0;
        let mut largest: f64 = 0.0;
        for (k, joint) in self.skeleton.joints.iter().enumerate() {
            let (r, p) = match joint.parent {
                None => (s.local_rot[k], s.local_pos[k]),
                Some(parent) => (
                    s.rot[parent] * s.local_rot[k],
                    s.pos[parent] + s.rot[parent] * s.local_pos[k],
                ),
            };
            s.rot[k] = r;
            s.pos[k] = p;
            let d = p.distance_squared(original[k]);
            total += d;
            largest = largest.max(d);
        }
        let mut end = joints;
        for (k, joint) in self.skeleton.joints.iter().enumerate() {
            if let Some(e) = joint.end_site {
                let p = s.pos[k] + s.rot[k] * DVec3::from_array(e);
                let d = p.distance_squared(original[end]);
                total += d;
                largest = largest.max(d);
                end += 1;
            }
        }
        (total, largest.sqrt())
    }
}

/// Per joint, the longest local translation over every frame: the bone
/// length a rebuilt pose can have.
fn levers(translations: &[DVec3], joints: usize) -> Vec<f64> {
    let mut lever = vec![0.0f64; joints];
    for frame in translations.chunks(joints.max(1)) {
        for (l, t) in lever.iter_mut().zip(frame) {
            *l = l.max(t.length());
        }
    }
    lever
}

/// `q` times the rotation by `angle` about the channel's axis (unchanged
/// for a position channel): the product with a one-axis quaternion, written
/// out so it takes 8 multiplications instead of 16.
#[cfg(test)]
pub(super) fn turn(q: DQuat, channel: Channel, angle: f64) -> DQuat {
    let (s, c) = super::trig::sin_cos(0.5 * angle);
    turn_by(q, channel, s, c)
}

/// [`turn`] with the sine and cosine of half the angle given.
#[inline(always)]
fn turn_by(q: DQuat, channel: Channel, s: f64, c: f64) -> DQuat {
    let (x, y, z, w) = (q.x, q.y, q.z, q.w);
    match channel {
        Channel::Xrotation => {
            DQuat::from_xyzw(x * c + w * s, y * c + z * s, z * c - y * s, w * c - x * s)
        }
        Channel::Yrotation => {
            DQuat::from_xyzw(x * c - z * s, y * c + w * s, z * c + x * s, w * c - y * s)
        }
        Channel::Zrotation => {
            DQuat::from_xyzw(x * c + y * s, y * c - x * s, z * c + w * s, w * c - z * s)
        }
        _ => q,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_axis_turns_match_the_quaternion_product() {
        let q = DQuat::from_xyzw(0.3, -0.5, 0.1, 0.8).normalize();
        let cases = [
            (Channel::Xrotation, DQuat::from_rotation_x(0.7)),
            (Channel::Yrotation, DQuat::from_rotation_y(0.7)),
            (Channel::Zrotation, DQuat::from_rotation_z(0.7)),
            (Channel::Xposition, DQuat::IDENTITY),
        ];
        for (channel, axis) in cases {
            let (a, b) = (turn(q, channel, 0.7), q * axis);
            assert!(a.abs_diff_eq(b, 1e-15), "{channel:?}: {a:?} vs {b:?}");
        }
    }
}
