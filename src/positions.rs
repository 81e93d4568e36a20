//! Segment costs in joint-position space (`--metric positions`).
//!
//! The cost of a segment is the sum over its interior frames of the squared
//! world-space distance between every joint (and End Site) of the original
//! pose and of the pose rebuilt between the two keys, with linear channel
//! interpolation or with slerp. Forward kinematics makes that nonlinear in
//! the channels, so there is no prefix-sum shortcut: every segment up to
//! `max_gap` frames long is evaluated frame by frame once, in parallel, into
//! a banded table. Longer segments are not allowed (infinite cost), so every
//! method, and the exact solver, works within that gap.

use glam::{DQuat, DVec3};
use rayon::prelude::*;

use crate::interpolate::Interpolation;
use crate::kinematics;
use crate::motion::Motion;
use crate::skeleton::{Channel, Skeleton};

/// Largest table (entries) the positions metric builds: 1 GiB of f64.
pub const TABLE_LIMIT: usize = 1 << 27;

/// Banded table of joint-position segment costs.
#[derive(Debug, Clone)]
pub struct PositionCosts {
    interp: Interpolation,
    frames: usize,
    gap: usize,
    /// cost(i, i + len) at `i * width + (len - 2)`, len in 2..=gap.
    table: Vec<f64>,
    width: usize,
    /// Sum over frames of the squared error with only the first and last frame as keys.
    ends_cost: f64,
    /// Mean over frames of the summed squared distance of the points to their mean.
    variance: f64,
}

/// Per-frame local transforms, for rebuilding poses between keys.
struct Locals {
    rotations: Vec<DQuat>,
    translations: Vec<DVec3>,
    joints: usize,
}

impl PositionCosts {
    /// Tabulates every segment of up to `max_gap` frames (at least 1).
    pub fn new(
        motion: &Motion,
        skeleton: &Skeleton,
        interp: Interpolation,
        max_gap: usize,
    ) -> Self {
        let n = motion.frames();
        let gap = max_gap.max(1).min(n.saturating_sub(1).max(1));
        let joints = skeleton.joints.len();
        let mut rotations = Vec::with_capacity(n * joints);
        let mut translations = Vec::with_capacity(n * joints);
        let mut poses: Vec<Vec<DVec3>> = Vec::with_capacity(n);
        for row in motion.rows() {
            let local = kinematics::local_transforms(skeleton, row);
            poses.push(kinematics::pose_from_locals(skeleton, &local));
            for (r, t) in local {
                rotations.push(r);
                translations.push(t);
            }
        }
        let locals = Locals {
            rotations,
            translations,
            joints,
        };
        let points = poses.first().map_or(0, Vec::len);
        let mut mean = vec![DVec3::ZERO; points];
        for p in &poses {
            for (m, v) in mean.iter_mut().zip(p) {
                *m += *v / n as f64;
            }
        }
        let variance = poses
            .iter()
            .map(|p| {
                p.iter()
                    .zip(&mean)
                    .map(|(v, m)| v.distance_squared(*m))
                    .sum::<f64>()
            })
            .sum::<f64>()
            / n.max(1) as f64;
        let width = gap.saturating_sub(1).max(1);
        let mut table = vec![f64::INFINITY; n * width];
        let slerp_joint = skeleton
            .joints
            .iter()
            .map(|j| crate::interpolate::slerps(&j.channels))
            .collect();
        let ctx = Context {
            slerp_joint,
            motion,
            skeleton,
            interp,
            locals: &locals,
            poses: &poses,
        };
        table
            .par_chunks_mut(width)
            .enumerate()
            .for_each(|(i, row)| {
                let mut scratch = Scratch::new(joints, points);
                for len in 2..=gap {
                    if i + len >= n {
                        break;
                    }
                    row[len - 2] = ctx.segment(i, i + len, &mut scratch);
                }
            });
        let ends_cost = if n >= 3 {
            ctx.segment(0, n - 1, &mut Scratch::new(joints, points))
        } else {
            0.0
        };
        PositionCosts {
            interp,
            frames: n,
            gap,
            table,
            width,
            ends_cost,
            variance,
        }
    }

    /// Number of frames N.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// How poses between keys are rebuilt.
    pub fn interp(&self) -> Interpolation {
        self.interp
    }

    /// Longest segment allowed (`usize::MAX` when the limit covers the whole clip).
    pub fn max_gap(&self) -> usize {
        if self.gap >= self.frames.saturating_sub(1) {
            usize::MAX
        } else {
            self.gap
        }
    }

    /// Summed squared joint-position error of the interior of `i..j`; infinite beyond the gap.
    #[inline]
    pub fn cost(&self, i: usize, j: usize) -> f64 {
        let len = j - i;
        if len < 2 {
            0.0
        } else if len > self.gap {
            f64::INFINITY
        } else {
            self.table[i * self.width + len - 2]
        }
    }

    /// The cost of the whole clip as one segment (any length).
    pub fn ends_cost(&self) -> f64 {
        self.ends_cost
    }

    /// Mean over frames of the points' summed squared distance to their mean positions.
    pub fn variance(&self) -> f64 {
        self.variance
    }
}

struct Context<'a> {
    /// Per joint: slerped (three distinct rotation axes) or interpolated linearly, as `reconstruct_with` does.
    slerp_joint: Vec<bool>,
    motion: &'a Motion,
    skeleton: &'a Skeleton,
    interp: Interpolation,
    locals: &'a Locals,
    poses: &'a [Vec<DVec3>],
}

/// Reused buffers for one thread.
struct Scratch {
    rot: Vec<DQuat>,
    pos: Vec<DVec3>,
    local_rot: Vec<DQuat>,
    local_pos: Vec<DVec3>,
    points: Vec<DVec3>,
}

impl Scratch {
    fn new(joints: usize, points: usize) -> Self {
        Scratch {
            rot: vec![DQuat::IDENTITY; joints],
            pos: vec![DVec3::ZERO; joints],
            local_rot: vec![DQuat::IDENTITY; joints],
            local_pos: vec![DVec3::ZERO; joints],
            points: Vec::with_capacity(points),
        }
    }
}

impl Context<'_> {
    /// Sum over the interior frames of i..j of the squared point distances.
    fn segment(&self, i: usize, j: usize, s: &mut Scratch) -> f64 {
        let joints = self.locals.joints;
        let (ra, rb) = (
            &self.locals.rotations[i * joints..(i + 1) * joints],
            &self.locals.rotations[j * joints..(j + 1) * joints],
        );
        let (ta, tb) = (
            &self.locals.translations[i * joints..(i + 1) * joints],
            &self.locals.translations[j * joints..(j + 1) * joints],
        );
        let (fa, fb) = (self.motion.frame(i), self.motion.frame(j));
        let mut total = 0.0;
        for n in i + 1..j {
            let t = (n - i) as f64 / (j - i) as f64;
            for (k, joint) in self.skeleton.joints.iter().enumerate() {
                // a + t (b - a): exact when both keys agree, unlike a (1 - t) + b t.
                s.local_pos[k] = ta[k] + (tb[k] - ta[k]) * t;
                let slerp = self.interp == Interpolation::Slerp && self.slerp_joint[k];
                s.local_rot[k] = match slerp {
                    true => {
                        let b = if ra[k].dot(rb[k]) < 0.0 {
                            -rb[k]
                        } else {
                            rb[k]
                        };
                        ra[k].slerp(b, t)
                    }
                    false => {
                        let mut q = DQuat::IDENTITY;
                        for (c, channel) in joint.channels.iter().enumerate() {
                            let col = joint.first_column + c;
                            let angle = (fa[col] + t * (fb[col] - fa[col])).to_radians();
                            match channel {
                                Channel::Xrotation => q *= DQuat::from_rotation_x(angle),
                                Channel::Yrotation => q *= DQuat::from_rotation_y(angle),
                                Channel::Zrotation => q *= DQuat::from_rotation_z(angle),
                                _ => {}
                            }
                        }
                        q
                    }
                };
            }
            s.points.clear();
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
                s.points.push(p);
            }
            for (k, joint) in self.skeleton.joints.iter().enumerate() {
                if let Some(e) = joint.end_site {
                    s.points.push(s.pos[k] + s.rot[k] * DVec3::from_array(e));
                }
            }
            total += s
                .points
                .iter()
                .zip(&self.poses[n])
                .map(|(a, b)| a.distance_squared(*b))
                .sum::<f64>();
        }
        total
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_segment_up_to_the_gap_is_tabulated() {
        let clip = crate::bvh::load(std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/fixtures/static.bvh"
        )))
        .unwrap();
        let costs = PositionCosts::new(&clip.motion, &clip.skeleton, Interpolation::Linear, 5);
        for i in 0..20 {
            for j in i + 1..20 {
                let c = costs.cost(i, j);
                assert_eq!(c.is_finite(), j - i <= 5, "{i}..{j}: {c}");
            }
        }
    }
}
