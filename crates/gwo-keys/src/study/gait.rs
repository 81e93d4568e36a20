//! Gait cycles of a walking clip, from where its feet go: foot contacts, heel
//! strikes and the phase of any frame within its cycle.
//!
//! The feet are the two End Sites lowest on average over the clip (the toe
//! tips on every skeleton in `../shared/mocap`); the reference foot is the one
//! whose chain is named left (`Left...`, `l...`, `..._L`), or the first in
//! skeleton order when neither is. A foot is a pair of points, its End Site
//! and the joint it hangs from (toe base or ankle). Y is up, as BVH has it.
//!
//! A frame is a contact when the foot is both low and still: its lower
//! point is within [`LOW`] of the foot's height range above its floor (the 5th
//! and 95th percentiles of its height over the clip), and its faster point
//! moves horizontally by at most [`STILL`] of the foot's usual swing speed
//! (the 95th percentile of that speed) to the next frame. Contact runs
//! separated by less than [`GAP_S`] are joined and runs shorter than
//! [`MIN_RUN_S`] are dropped, except at the clip's ends, where a run may be
//! cut short (a walk that ends at a strike keeps it). A heel strike is the first frame of a run (a run
//! already under way at frame 0 has no strike in view). A gait cycle runs
//! from one strike of the reference foot to the next, if it lasts at most
//! [`MAX_CYCLE_S`] (longer ones are pauses, not strides); a frame's phase is
//! its place in its cycle, in [0, 1).
//!
//! The thresholds are fractions of each clip's own ranges, so they need no
//! unit and hold for slow and fast walks alike.

use std::fmt;

use crate::clip::Clip;
use crate::clip::kinematics::{self, Pose};

/// A low frame is within this share of the foot's height range above its floor.
pub const LOW: f64 = 0.6;
/// A still frame moves at most this share of the foot's swing speed.
pub const STILL: f64 = 0.3;
/// Gaps in contact shorter than this (seconds) are closed.
pub const GAP_S: f64 = 0.1;
/// Contact runs shorter than this (seconds) are no contact.
pub const MIN_RUN_S: f64 = 0.1;
/// Strides longer than this (seconds) are no gait cycle.
pub const MAX_CYCLE_S: f64 = 2.5;

/// Why a clip has no gait cycle.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum NoGait {
    /// The skeleton has fewer than two End Sites to stand on.
    NoFeet,
    /// The reference foot struck fewer than twice within one stride's time.
    NoCycle {
        /// The reference foot's point name.
        foot: String,
        /// Heel strikes found.
        strikes: usize,
    },
}

impl fmt::Display for NoGait {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            NoGait::NoFeet => write!(f, "no gait: the skeleton has fewer than two End Sites"),
            NoGait::NoCycle { foot, strikes } => write!(
                f,
                "no gait cycle: {strikes} heel strike(s) of {foot}, and no two within {MAX_CYCLE_S} s"
            ),
        }
    }
}

/// The gait of one clip, on its frames.
#[derive(Debug, Clone, PartialEq)]
pub struct Gait {
    /// The reference foot's End Site, as named in a report.
    pub foot: String,
    /// Whether that foot's chain is named left (else it is the first foot).
    pub named_left: bool,
    /// Per frame: the reference foot is in contact.
    pub contact: Vec<bool>,
    /// Heel strikes of the reference foot, in frame order.
    pub strikes: Vec<usize>,
    /// Gait cycles: pairs of successive strikes at most a stride's time apart.
    pub cycles: Vec<(usize, usize)>,
}

impl Gait {
    /// Finds the gait of `clip` (on its frames, all of them).
    pub fn of(clip: &Clip) -> Result<Gait, NoGait> {
        let poses: Vec<Pose> = clip
            .motion
            .rows()
            .map(|row| kinematics::pose(&clip.skeleton, row))
            .collect();
        let names = kinematics::point_names(&clip.skeleton);
        let (foot, named_left) = reference_foot(clip, &poses).ok_or(NoGait::NoFeet)?;
        let contact = contacts(&poses, foot, clip.frame_time);
        let strikes: Vec<usize> = (1..contact.len())
            .filter(|&f| contact[f] && !contact[f - 1])
            .collect();
        let longest = MAX_CYCLE_S / clip.frame_time;
        let cycles: Vec<(usize, usize)> = strikes
            .windows(2)
            .map(|w| (w[0], w[1]))
            .filter(|&(a, b)| (b - a) as f64 <= longest)
            .collect();
        let foot = names[foot[0]].clone();
        if cycles.is_empty() {
            return Err(NoGait::NoCycle {
                foot,
                strikes: strikes.len(),
            });
        }
        Ok(Gait {
            foot,
            named_left,
            contact,
            strikes,
            cycles,
        })
    }

    /// The phase of `frame` in [0, 1) within its gait cycle, or `None` outside every cycle.
    pub fn phase(&self, frame: usize) -> Option<f64> {
        self.cycles
            .iter()
            .find(|&&(a, b)| (a..b).contains(&frame))
            .map(|&(a, b)| (frame - a) as f64 / (b - a) as f64)
    }

    /// The mean length of a cycle, in frames.
    pub fn mean_cycle(&self) -> f64 {
        let total: usize = self.cycles.iter().map(|(a, b)| b - a).sum();
        total as f64 / self.cycles.len() as f64
    }
}

/// True when a joint name says left: `Left...`, `LHip...`, `lFoot`, `Toes_L`, `foot.l`.
fn is_left(name: &str) -> bool {
    let lower = name.to_ascii_lowercase();
    let mut chars = name.chars();
    // `LHip`, `lFoot`: an L, then a capital that starts a word (not `LOWERBACK`).
    let capital_after_l = matches!(chars.next(), Some('l' | 'L'))
        && chars.next().is_some_and(char::is_uppercase)
        && chars.next().is_none_or(char::is_lowercase);
    lower.starts_with("left")
        || lower.ends_with("left")
        || lower.ends_with("_l")
        || lower.ends_with(".l")
        || capital_after_l
}

/// The reference foot's two points (End Site, then its joint), and whether it is named left.
fn reference_foot(clip: &Clip, poses: &[Pose]) -> Option<([usize; 2], bool)> {
    let joints = &clip.skeleton.joints;
    // End Site points follow the joints, in the order of their joints.
    let ends: Vec<(usize, usize)> = joints
        .iter()
        .enumerate()
        .filter(|(_, j)| j.end_site.is_some())
        .enumerate()
        .map(|(k, (j, _))| (joints.len() + k, j))
        .collect();
    if ends.len() < 2 || poses.is_empty() {
        return None;
    }
    let mean_height = |p: usize| poses.iter().map(|pose| pose[p].y).sum::<f64>();
    let mut lowest = ends.clone();
    lowest.sort_by(|a, b| mean_height(a.0).total_cmp(&mean_height(b.0)));
    let mut feet = [lowest[0], lowest[1]];
    feet.sort_by_key(|f| f.0);
    let chain_is_left = |mut j: usize| loop {
        if is_left(&joints[j].name) {
            return true;
        }
        match joints[j].parent {
            Some(p) => j = p,
            None => return false,
        }
    };
    let left = feet.iter().position(|f| chain_is_left(f.1));
    let (point, joint) = feet[left.unwrap_or(0)];
    Some(([point, joint], left.is_some()))
}

/// The `q`-quantile of `values` (nearest rank), 0 for none.
fn quantile(values: &[f64], q: f64) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

/// Per frame: whether `foot` (two points) is low and still, runs cleaned up.
fn contacts(poses: &[Pose], foot: [usize; 2], frame_time: f64) -> Vec<bool> {
    let n = poses.len();
    let height: Vec<f64> = poses
        .iter()
        .map(|p| p[foot[0]].y.min(p[foot[1]].y))
        .collect();
    // Horizontal travel to the next frame (from the previous one at the end).
    let speed: Vec<f64> = (0..n)
        .map(|f| {
            let (a, b) = if f + 1 < n {
                (f, f + 1)
            } else {
                (f.saturating_sub(1), f)
            };
            foot.iter()
                .map(|&p| {
                    let d = poses[b][p] - poses[a][p];
                    d.x.hypot(d.z)
                })
                .fold(0.0, f64::max)
        })
        .collect();
    let floor = quantile(&height, 0.05);
    let low = floor + LOW * (quantile(&height, 0.95) - floor);
    let still = STILL * quantile(&speed, 0.95);
    let mut contact: Vec<bool> = (0..n)
        .map(|f| height[f] <= low && speed[f] <= still)
        .collect();
    let frames_of = |seconds: f64| (seconds / frame_time).round() as usize;
    fill_runs(&mut contact, false, frames_of(GAP_S));
    fill_runs(&mut contact, true, frames_of(MIN_RUN_S));
    contact
}

/// Flips every run of `value` shorter than `shortest` that has the other
/// value on both sides: a run the clip's end cuts short may be longer than seen.
fn fill_runs(flags: &mut [bool], value: bool, shortest: usize) {
    let n = flags.len();
    let mut f = 0;
    while f < n {
        if flags[f] != value {
            f += 1;
            continue;
        }
        let start = f;
        while f < n && flags[f] == value {
            f += 1;
        }
        let inner = start > 0 && f < n;
        if f - start < shortest && inner {
            flags[start..f].iter_mut().for_each(|x| *x = !value);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn left_names() {
        for name in [
            "LeftFoot",
            "LHipJoint",
            "lFoot",
            "Toes_L",
            "foot.l",
            "leftToe",
        ] {
            assert!(is_left(name), "{name}");
        }
        for name in [
            "RightFoot",
            "rFoot",
            "lowerback",
            "LOWERBACK",
            "Hips",
            "Toes_R",
            "Head",
        ] {
            assert!(!is_left(name), "{name}");
        }
    }

    #[test]
    fn short_gaps_close_and_short_runs_go() {
        let mut flags = vec![true, false, true, true, false, false, false, true, false];
        fill_runs(&mut flags, false, 2);
        // The one-frame gap closes; the three-frame gap and the last frame stay.
        assert_eq!(
            flags,
            [true, true, true, true, false, false, false, true, false]
        );
        fill_runs(&mut flags, true, 2);
        assert_eq!(
            flags,
            [true, true, true, true, false, false, false, false, false]
        );
        // Runs at either end stay, however short: the clip cuts them.
        let mut ends = vec![true, false, false, true, false, false, true];
        fill_runs(&mut ends, true, 2);
        assert_eq!(ends, [true, false, false, false, false, false, true]);
    }

    #[test]
    fn quantiles_by_nearest_rank() {
        let v = [5.0, 1.0, 3.0, 2.0, 4.0];
        assert_eq!(quantile(&v, 0.0), 1.0);
        assert_eq!(quantile(&v, 0.5), 3.0);
        assert_eq!(quantile(&v, 1.0), 5.0);
        assert_eq!(quantile(&[], 0.5), 0.0);
    }
}
