//! Forward kinematics: world positions of every joint and End Site, per frame.
//!
//! A joint's local transform is a translation, then its rotation. The
//! translation is its OFFSET, except along axes it has position channels for:
//! those values replace the offset (as the root's position does, and as
//! exporters that put six channels on every joint write them). The rotation
//! composes the joint's rotation channels in the order written, so
//! `Zrotation Xrotation Yrotation` is Rz * Rx * Ry, angles in degrees.
//! Parents precede children in [`Skeleton::joints`], so one pass in order
//! computes the world transforms.

use glam::{DQuat, DVec3};

use crate::clip::skeleton::{Channel, Skeleton};

/// World-space points of one frame: the joints in skeleton order, then the
/// End Sites in the order of their joints.
pub type Pose = Vec<DVec3>;

/// Local rotation and translation of every joint for one row of channel values.
pub fn local_transforms(skeleton: &Skeleton, row: &[f64]) -> Vec<(DQuat, DVec3)> {
    skeleton
        .joints
        .iter()
        .map(|joint| {
            let mut translation = DVec3::from_array(joint.offset);
            let mut rotation = DQuat::IDENTITY;
            for (k, channel) in joint.channels.iter().enumerate() {
                let v = row[joint.first_column + k];
                match channel {
                    Channel::Xposition => translation.x = v,
                    Channel::Yposition => translation.y = v,
                    Channel::Zposition => translation.z = v,
                    Channel::Xrotation => rotation *= DQuat::from_rotation_x(v.to_radians()),
                    Channel::Yrotation => rotation *= DQuat::from_rotation_y(v.to_radians()),
                    Channel::Zrotation => rotation *= DQuat::from_rotation_z(v.to_radians()),
                }
            }
            (rotation, translation)
        })
        .collect()
}

/// World points from local transforms (as from [`local_transforms`]).
pub fn pose_from_locals(skeleton: &Skeleton, locals: &[(DQuat, DVec3)]) -> Pose {
    let joints = &skeleton.joints;
    let mut world: Vec<(DQuat, DVec3)> = Vec::with_capacity(joints.len());
    for (joint, &(rotation, translation)) in joints.iter().zip(locals) {
        let w = match joint.parent {
            None => (rotation, translation),
            Some(p) => {
                let (pr, pt) = world[p];
                (pr * rotation, pt + pr * translation)
            }
        };
        world.push(w);
    }
    let mut points: Pose = world.iter().map(|&(_, t)| t).collect();
    for (joint, &(r, t)) in joints.iter().zip(&world) {
        if let Some(end) = joint.end_site {
            points.push(t + r * DVec3::from_array(end));
        }
    }
    points
}

/// World points of one frame.
pub fn pose(skeleton: &Skeleton, row: &[f64]) -> Pose {
    pose_from_locals(skeleton, &local_transforms(skeleton, row))
}

/// Names of the points of a [`Pose`]: joint names, then `<joint> End Site`.
pub fn point_names(skeleton: &Skeleton) -> Vec<String> {
    let mut names: Vec<String> = skeleton.joints.iter().map(|j| j.name.clone()).collect();
    names.extend(
        skeleton
            .joints
            .iter()
            .filter(|j| j.end_site.is_some())
            .map(|j| format!("{} End Site", j.name)),
    );
    names
}

/// For every point but the roots, the index of the point it hangs from (its bone).
pub fn bones(skeleton: &Skeleton) -> Vec<(usize, usize)> {
    let joints = &skeleton.joints;
    let mut out: Vec<(usize, usize)> = joints
        .iter()
        .enumerate()
        .filter_map(|(j, joint)| joint.parent.map(|p| (p, j)))
        .collect();
    let mut end = joints.len();
    for (j, joint) in joints.iter().enumerate() {
        if joint.end_site.is_some() {
            out.push((j, end));
            end += 1;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::clip::skeleton::Joint;

    fn joint(
        name: &str,
        parent: Option<usize>,
        offset: [f64; 3],
        channels: Vec<Channel>,
        first: usize,
        end: Option<[f64; 3]>,
    ) -> Joint {
        Joint {
            name: name.into(),
            parent,
            offset,
            channels,
            first_column: first,
            end_site: end,
            line: 0,
        }
    }

    fn close(a: DVec3, b: [f64; 3]) -> bool {
        (a - DVec3::from_array(b)).length() < 1e-12
    }

    #[test]
    fn two_joints_by_hand() {
        use Channel::*;
        // Root at (1, 2, 3) turned 90 degrees about Z; child 2 units up the root's Y.
        let s = Skeleton {
            joints: vec![
                joint(
                    "root",
                    None,
                    [0.0; 3],
                    vec![Xposition, Yposition, Zposition, Zrotation],
                    0,
                    None,
                ),
                joint(
                    "tip",
                    Some(0),
                    [0.0, 2.0, 0.0],
                    vec![],
                    4,
                    Some([1.0, 0.0, 0.0]),
                ),
            ],
        };
        let p = pose(&s, &[1.0, 2.0, 3.0, 90.0]);
        assert!(close(p[0], [1.0, 2.0, 3.0]));
        // Rz(90) takes +Y to -X: the child sits at (1 - 2, 2, 3).
        assert!(close(p[1], [-1.0, 2.0, 3.0]), "{:?}", p[1]);
        // The End Site is +X of the child in the root's frame: Rz(90) takes +X to +Y.
        assert!(close(p[2], [-1.0, 3.0, 3.0]), "{:?}", p[2]);
    }

    #[test]
    fn three_joints_rotation_order_matters() {
        use Channel::*;
        // ZX order on the middle joint: R = Rz(90) * Rx(90).
        let s = Skeleton {
            joints: vec![
                joint("a", None, [0.0; 3], vec![], 0, None),
                joint(
                    "b",
                    Some(0),
                    [0.0, 0.0, 1.0],
                    vec![Zrotation, Xrotation],
                    0,
                    None,
                ),
                joint("c", Some(1), [0.0, 1.0, 0.0], vec![], 2, None),
            ],
        };
        let p = pose(&s, &[90.0, 90.0]);
        assert!(close(p[1], [0.0, 0.0, 1.0]));
        // Rx(90) takes +Y to +Z; Rz(90) leaves +Z alone: c = b + (0, 0, 1).
        assert!(close(p[2], [0.0, 0.0, 2.0]), "{:?}", p[2]);
        // The other order gives a different point: Rx(90) * Rz(90) takes +Y to -X... then Rx leaves X.
        let s2 = Skeleton {
            joints: vec![
                s.joints[0].clone(),
                joint(
                    "b",
                    Some(0),
                    [0.0, 0.0, 1.0],
                    vec![Xrotation, Zrotation],
                    0,
                    None,
                ),
                s.joints[2].clone(),
            ],
        };
        let q = pose(&s2, &[90.0, 90.0]);
        assert!(close(q[2], [-1.0, 0.0, 1.0]), "{:?}", q[2]);
    }

    #[test]
    fn position_channels_replace_the_offset_axis_by_axis() {
        use Channel::*;
        let s = Skeleton {
            joints: vec![joint("r", None, [5.0, 6.0, 7.0], vec![Yposition], 0, None)],
        };
        assert!(close(pose(&s, &[1.0])[0], [5.0, 1.0, 7.0]));
    }
}

#[cfg(test)]
mod glam_conventions {
    use glam::{DQuat, EulerRot};

    #[test]
    fn from_euler_is_intrinsic_in_the_order_named() {
        let (a, b, c) = (0.3, -0.7, 1.1);
        let q = DQuat::from_euler(EulerRot::ZXY, a, b, c);
        let r = DQuat::from_rotation_z(a) * DQuat::from_rotation_x(b) * DQuat::from_rotation_y(c);
        assert!(q.dot(r).abs() > 1.0 - 1e-12);
        let (x, y, z) = q.to_euler(EulerRot::ZXY);
        assert!((x - a).abs() < 1e-9 && (y - b).abs() < 1e-9 && (z - c).abs() < 1e-9);
    }
}
