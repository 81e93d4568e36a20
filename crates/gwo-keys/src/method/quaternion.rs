//! `quaternion`: keys where the pose has turned far enough from the last key,
//! after Li et al. (2015).
//!
//! Each joint's Euler rotation becomes a unit quaternion, composed in the
//! joint's channel order (`Zrotation Xrotation Yrotation` is Rz * Rx * Ry).
//! The distance between two poses is the sum over joints of the angle between
//! their quaternions, 2 acos |q1 . q2|. Walking the clip, a frame becomes a
//! key when its distance to the last key exceeds a threshold; the threshold
//! is bisected until exactly K keys come out (or as close as it gets, said in
//! the report's warnings).

use glam::DQuat;
use serde_json::{Map, Value};

use super::{Problem, Selection, Selector, count_params, resolve_count, trivial_keys};
use crate::clip::motion::Motion;
use crate::clip::skeleton::{Channel, Skeleton};
use crate::error::{Error, Result};

/// Threshold walk on quaternion pose distance.
#[derive(Debug, Clone, PartialEq)]
pub struct Quaternion {
    /// Number of keys; `None` uses the exact optimum's count.
    pub count: Option<usize>,
}

/// Per frame, one unit quaternion per joint that has rotation channels.
pub fn joint_rotations(motion: &Motion, skeleton: &Skeleton) -> Vec<Vec<DQuat>> {
    motion
        .rows()
        .map(|row| {
            skeleton
                .joints
                .iter()
                .filter(|j| j.channels.iter().any(|c| c.is_rotation()))
                .map(|j| {
                    j.channels
                        .iter()
                        .enumerate()
                        .fold(DQuat::IDENTITY, |q, (k, c)| {
                            let angle = row[j.first_column + k].to_radians();
                            let turn = match c {
                                Channel::Xrotation => DQuat::from_rotation_x(angle),
                                Channel::Yrotation => DQuat::from_rotation_y(angle),
                                Channel::Zrotation => DQuat::from_rotation_z(angle),
                                _ => return q,
                            };
                            q * turn
                        })
                })
                .collect()
        })
        .collect()
}

/// Sum over joints of the rotation angle between two poses, in radians.
pub fn pose_distance(a: &[DQuat], b: &[DQuat]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| 2.0 * p.dot(*q).abs().min(1.0).acos())
        .sum()
}

/// Keys from walking with `threshold`.
fn walk(poses: &[Vec<DQuat>], threshold: f64) -> Vec<usize> {
    let mut keys = vec![0];
    let mut last = 0;
    for n in 1..poses.len() - 1 {
        if pose_distance(&poses[n], &poses[last]) > threshold {
            keys.push(n);
            last = n;
        }
    }
    keys.push(poses.len() - 1);
    keys
}

impl Selector for Quaternion {
    fn name(&self) -> &'static str {
        "quaternion"
    }

    fn params(&self) -> Map<String, Value> {
        count_params(self.count)
    }

    fn select(&self, problem: &Problem<'_>) -> Result<Selection> {
        let n = problem.frames();
        let k = resolve_count(problem, self.count)?;
        if let Some(keys) = trivial_keys(n) {
            return Ok(Selection::direct(keys));
        }
        let skeleton = problem.skeleton.ok_or_else(|| {
            Error::Config("--method quaternion needs a skeleton (a BVH clip)".into())
        })?;
        let poses = joint_rotations(problem.motion, skeleton);
        // Upper bound: the largest distance from any frame to frame 0 or to its neighbour.
        let mut hi = (1..n)
            .map(|f| {
                pose_distance(&poses[f], &poses[0]).max(pose_distance(&poses[f], &poses[f - 1]))
            })
            .fold(0.0, f64::max)
            * 2.0
            + 1e-9;
        let mut lo = 0.0;
        let mut best = walk(&poses, hi);
        for _ in 0..100 {
            if best.len() == k {
                break;
            }
            let mid = 0.5 * (lo + hi);
            let keys = walk(&poses, mid);
            if keys.len().abs_diff(k) < best.len().abs_diff(k)
                || (keys.len().abs_diff(k) == best.len().abs_diff(k) && keys.len() < best.len())
            {
                best = keys.clone();
            }
            if keys.len() > k {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let mut sel = Selection::direct(best);
        if sel.keys.len() != k {
            sel.notes.push(format!(
                "quaternion: no threshold gives exactly {k} keys; closest is {}",
                sel.keys.len()
            ));
        }
        Ok(sel)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn composition_follows_channel_order() {
        // Zrotation 90 then Xrotation 90, as BVH composes them (Rz * Rx).
        let q =
            DQuat::from_rotation_z(90f64.to_radians()) * DQuat::from_rotation_x(90f64.to_radians());
        let v = q * glam::DVec3::Y;
        // Rx takes Y to Z; Rz leaves Z alone.
        assert!((v - glam::DVec3::Z).length() < 1e-12, "{v}");
    }

    #[test]
    fn distance_is_the_rotation_angle() {
        let a = [DQuat::IDENTITY];
        let b = [DQuat::from_rotation_y(0.5)];
        assert!((pose_distance(&a, &b) - 0.5).abs() < 1e-12);
        // q and -q are the same rotation.
        let c = [-DQuat::from_rotation_y(0.5)];
        assert!((pose_distance(&a, &c) - 0.5).abs() < 1e-12);
    }
}
