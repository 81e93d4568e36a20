//! Per-channel keys (`--per-channel`): each curve gets its own key frames,
//! under one budget of stored key points, so keys go where each curve bends
//! instead of every channel being keyed on the same frames.
//!
//! **Groups.** A joint's position channels share one key set (a key stores
//! all three: they are one translation, and tools such as Blender keep
//! translations in the bone's own axes, a mix of the file's). Each rotation
//! channel has its own key set; with `--interp slerp`, which interpolates a
//! joint's rotation as one quaternion, a joint's rotation channels share one
//! too. A key of a group stores one value per channel, its *key points*.
//!
//! **The exact answer, channels metric.** The error is a sum over groups of
//! each group's own error, so with one price `λ` per key point every group's
//! best keys are its own shortest path (frames as nodes, a segment's
//! straight-line error plus `λ` times the group's channels per key). Raising
//! `λ` never adds points, so bisecting it meets a budget. At a price where
//! the points total the budget, the result is the exact least error for
//! that budget. Otherwise the nearest price below the budget is taken and
//! the remaining points are added one at a time where they lower the error
//! most, and the Lagrangian bound says how far from exact that can be
//! ([`Chosen::error_bound`]). The default target (the fitness, eq. 9 with
//! key points over frames x channels as compression) fixes `λ` directly:
//! one shortest path per group, exact.
//!
//! **Joint positions.** The joint error does not split over channels. Each
//! channel is weighted by how far its change moves the points it carries,
//! to first order:
//! - a rotation channel of a joint by the squared distance (per degree) of
//!   the points below the joint from it;
//! - a position channel by the number of points it moves.
//!
//! Those weights are averaged over the clip, and the weighted channel error
//! is solved exactly as above. The report then gives the true joint error of
//! the rebuild. The experiment found this linearised error good
//! enough to beat Blender's own decimation at equal key points.
//!
//! **Cubic.** Each group's keys are then polished for the cubic
//! ([`crate::solve::cubic`], per group at the same price). For a `--count`
//! budget only shifts are made, so the points stay the budget.

mod choose;
mod group_costs;

use serde::{Deserialize, Serialize};

use crate::clip::kinematics;
use crate::clip::motion::Motion;
use crate::clip::skeleton::Skeleton;
use crate::cost::interpolate::{reconstruct_with, spanning};
use crate::vocabulary::Interpolation;
use crate::vocabulary::Metric;
pub use choose::{Budget, Chosen, choose, ends_error};
pub use group_costs::{LineCosts, Segment, Spans};

/// The channels of one group sharing a key set, and its keys.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Group {
    /// The joint the channels belong to.
    pub joint: String,
    /// Channel names, in file order (`Xposition`, `Zrotation`, ...).
    pub channels: Vec<String>,
    /// Motion columns of those channels.
    pub columns: Vec<usize>,
    /// Sorted key frames (indices of the frames extracted from, or the file's in a report).
    pub keys: Vec<usize>,
}

/// A key set per group of channels.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChannelKeys {
    /// One entry per group, in column order.
    pub groups: Vec<Group>,
}

impl ChannelKeys {
    /// Stored key points: one per key and channel of its group.
    pub fn key_points(&self) -> usize {
        self.groups
            .iter()
            .map(|g| g.keys.len() * g.columns.len())
            .sum()
    }

    /// The first group naming a column a motion of `channels` channels does
    /// not have (keys read from a file for another clip).
    pub fn group_past(&self, channels: usize) -> Option<&Group> {
        self.groups
            .iter()
            .find(|g| g.columns.iter().any(|&c| c >= channels))
    }

    /// Every frame that is a key of some group, sorted.
    pub fn union(&self) -> Vec<usize> {
        let mut all: Vec<usize> = self
            .groups
            .iter()
            .flat_map(|g| g.keys.iter().copied())
            .collect();
        all.sort_unstable();
        all.dedup();
        all
    }

    /// At most `max` frames that stand for the key set as whole poses (the
    /// viewer's and the contact sheet's pose strip), sorted. The rule: the
    /// union's first and last frames, then, most-keyed first, the frames
    /// where the most groups have a key (ties to the earlier frame), each
    /// more than `span / (2 max)` frames (rounded down) from every frame
    /// already taken, where `span` runs from the union's first to last frame. A union of at most `max`
    /// frames is returned whole.
    pub fn key_poses(&self, max: usize) -> Vec<usize> {
        let union = self.union();
        if union.len() <= max {
            return union;
        }
        let (first, last) = (union[0], union[union.len() - 1]);
        let mut keyed: std::collections::BTreeMap<usize, usize> = Default::default();
        for k in self.groups.iter().flat_map(|g| g.keys.iter()) {
            *keyed.entry(*k).or_default() += 1;
        }
        let mut ranked: Vec<(usize, usize)> = keyed.into_iter().collect();
        ranked.sort_by_key(|&(frame, groups)| (std::cmp::Reverse(groups), frame));
        let spacing = (last - first) / (2 * max.max(1));
        let mut taken: Vec<usize> = vec![first, last];
        taken.truncate(max);
        for (frame, _) in ranked {
            if taken.len() >= max {
                break;
            }
            if taken.iter().all(|&t| t.abs_diff(frame) > spacing) {
                taken.push(frame);
            }
        }
        taken.sort_unstable();
        taken
    }

    /// The same groups with every key shifted by `offset` (to file frames from range ones).
    pub fn shifted(&self, offset: usize) -> ChannelKeys {
        self.map_keys(|k| k + offset)
    }

    /// The same groups with every key counted from `first` (to range frames
    /// from file ones); keys before `first` are not allowed.
    pub fn relative_to(&self, first: usize) -> ChannelKeys {
        self.map_keys(|k| k - first)
    }

    fn map_keys(&self, f: impl Fn(usize) -> usize) -> ChannelKeys {
        ChannelKeys {
            groups: self
                .groups
                .iter()
                .map(|g| Group {
                    keys: g.keys.iter().map(|&k| f(k)).collect(),
                    ..g.clone()
                })
                .collect(),
        }
    }

    /// The full-length motion rebuilt group by group with `interp`; key
    /// values are copied exactly. Columns in no group are kept as they are.
    pub fn rebuild(&self, motion: &Motion, skeleton: &Skeleton, interp: Interpolation) -> Motion {
        let c = motion.channels();
        let mut values = motion.values().to_vec();
        for g in &self.groups {
            match interp {
                Interpolation::Cubic => {
                    crate::cost::cubic::rebuild_columns(motion, &g.columns, &g.keys, &mut values)
                }
                Interpolation::Linear => {
                    for w in g.keys.windows(2) {
                        let (i, j) = (w[0], w[1]);
                        for n in i + 1..j {
                            let t = (n - i) as f64 / (j - i) as f64;
                            for &col in &g.columns {
                                let (a, b) = (motion.frame(i)[col], motion.frame(j)[col]);
                                values[n * c + col] = a + t * (b - a);
                            }
                        }
                    }
                }
                Interpolation::Slerp => {
                    // Frames outside the group's keys are kept, as above.
                    let keys = crate::cost::interpolate::spanning(&g.keys, motion.frames());
                    let joint = reconstruct_with(motion, skeleton, &keys, interp);
                    for n in 0..motion.frames() {
                        for &col in &g.columns {
                            values[n * c + col] = joint.frame(n)[col];
                        }
                    }
                }
            }
        }
        Motion::from_rows(motion.frames(), c, values)
    }
}

/// The full-length rebuild of stored keys: per-channel keys group by group
/// ([`ChannelKeys::rebuild`]), else whole-pose `keys` over their span
/// ([`crate::cost::interpolate::spanning`]), frames outside it kept as they are.
pub fn rebuild_stored(
    motion: &Motion,
    skeleton: &Skeleton,
    keys: &[usize],
    channel_keys: Option<&ChannelKeys>,
    interp: Interpolation,
) -> Motion {
    match channel_keys {
        Some(ck) => ck.rebuild(motion, skeleton, interp),
        None => reconstruct_with(motion, skeleton, &spanning(keys, motion.frames()), interp),
    }
}

/// The groups of a skeleton's channels for `interp` (see the module comment), with no keys.
pub fn groups(skeleton: &Skeleton, interp: Interpolation) -> Vec<Group> {
    let mut out = Vec::new();
    for joint in &skeleton.joints {
        let mut positions = Group {
            joint: joint.name.clone(),
            channels: Vec::new(),
            columns: Vec::new(),
            keys: Vec::new(),
        };
        let mut rotations = positions.clone();
        for (k, ch) in joint.channels.iter().enumerate() {
            let column = joint.first_column + k;
            if !ch.is_rotation() {
                positions.channels.push(ch.name().to_string());
                positions.columns.push(column);
            } else if interp == Interpolation::Slerp {
                rotations.channels.push(ch.name().to_string());
                rotations.columns.push(column);
            } else {
                out.push(Group {
                    joint: joint.name.clone(),
                    channels: vec![ch.name().to_string()],
                    columns: vec![column],
                    keys: Vec::new(),
                });
            }
        }
        if !positions.columns.is_empty() {
            out.push(positions);
        }
        if !rotations.columns.is_empty() {
            out.push(rotations);
        }
    }
    out.sort_by_key(|g| g.columns[0]);
    out
}

/// The fewest key points a clip of `frames` frames can have per channel:
/// every group keyed at both ends and on the `locks` locked frames.
pub fn fewest_points(
    skeleton: &Skeleton,
    interp: Interpolation,
    frames: usize,
    locks: usize,
) -> usize {
    let keys = frames.min(2 + locks);
    groups(skeleton, interp)
        .iter()
        .map(|g| keys * g.columns.len())
        .sum()
}

/// Per-column weights that make the channel error approximate the summed
/// squared joint displacement (see the module comment); all 1 for channels.
pub fn weights(motion: &Motion, skeleton: &Skeleton, metric: Metric) -> Vec<f64> {
    let c = motion.channels();
    if metric == Metric::Channels {
        return vec![1.0; c];
    }
    let joints = &skeleton.joints;
    // The points each joint carries: itself, its descendants and their End Sites.
    let points = kinematics::point_names(skeleton).len();
    let mut carried: Vec<Vec<usize>> = vec![Vec::new(); joints.len()];
    let mut end = joints.len();
    for (j, joint) in joints.iter().enumerate() {
        let mut own = vec![j];
        if joint.end_site.is_some() {
            own.push(end);
            end += 1;
        }
        let mut at = Some(j);
        while let Some(a) = at {
            carried[a].extend(&own);
            at = joints[a].parent;
        }
    }
    debug_assert_eq!(end, points);
    let per_degree = (std::f64::consts::PI / 180.0).powi(2);
    let mut w = vec![0.0; c];
    let step = (motion.frames() / 200).max(1);
    let mut samples = 0.0f64;
    for row in motion.rows().step_by(step) {
        let pose = kinematics::pose(skeleton, row);
        samples += 1.0;
        for (j, joint) in joints.iter().enumerate() {
            let spread: f64 = carried[j]
                .iter()
                .map(|&q| pose[q].distance_squared(pose[j]))
                .sum();
            for (k, ch) in joint.channels.iter().enumerate() {
                w[joint.first_column + k] += if ch.is_rotation() {
                    spread * per_degree
                } else {
                    carried[j].len() as f64
                };
            }
        }
    }
    w.iter().map(|v| v / samples.max(1.0)).collect()
}
