//! What the timeline shows, as numbers: the per-frame joint error of the
//! rebuild the keys give, the pose speed, the worst frame, and how many key
//! sets key each frame.

use crate::clip::Clip;
use crate::clip::kinematics::{self, Pose};
use crate::clip::units::Units;
use crate::cost::interpolate::reconstruct_with;
use crate::cost::per_channel::ChannelKeys;
use crate::vocabulary::Interpolation;

/// The keys a sheet is drawn for, as frames of the clip drawn.
#[derive(Debug, Clone, Copy)]
pub enum Keys<'a> {
    /// Whole-pose keys, sorted.
    Poses(&'a [usize]),
    /// Per-channel keys (`--per-channel`), a key set per group of channels.
    Channels(&'a ChannelKeys),
}

impl<'a> Keys<'a> {
    /// Per-channel keys when there are some, else the whole-pose `keys`.
    pub fn of(keys: &'a [usize], channels: Option<&'a ChannelKeys>) -> Keys<'a> {
        match channels {
            Some(ck) => Keys::Channels(ck),
            None => Keys::Poses(keys),
        }
    }

    /// Every frame some key set keys, sorted.
    pub fn frames(&self) -> Vec<usize> {
        match self {
            Keys::Poses(keys) => keys.to_vec(),
            Keys::Channels(ck) => ck.union(),
        }
    }

    /// How many key sets there are (one for whole-pose keys).
    pub fn sets(&self) -> usize {
        match self {
            Keys::Poses(_) => 1,
            Keys::Channels(ck) => ck.groups.len(),
        }
    }
}

/// The frame with the largest joint displacement.
#[derive(Debug, Clone, PartialEq)]
pub struct Worst {
    /// Frame of the clip drawn (the first of equal ones).
    pub frame: usize,
    /// The displacement, centimetres.
    pub cm: f64,
    /// The joint or End Site displaced most.
    pub point: String,
}

/// The timeline's numbers.
#[derive(Debug, Clone, PartialEq)]
pub struct Curves {
    /// Per frame: the largest displacement of any joint or End Site between
    /// the clip and its rebuild from the keys, centimetres.
    pub error_cm: Vec<f64>,
    /// Per frame: the speed of the fastest joint or End Site, cm/s.
    pub speed_cm_s: Vec<f64>,
    /// Where `error_cm` peaks.
    pub worst: Worst,
    /// Per frame: how many key sets have a key there.
    pub keyed: Vec<usize>,
}

/// The curves of `keys` on `clip`: whole-pose keys rebuilt as the report
/// measures them, per-channel keys group by group ([`ChannelKeys::rebuild`]).
pub fn curves(clip: &Clip, keys: Keys<'_>, interp: Interpolation, units: &Units) -> Curves {
    let (motion, skeleton) = (&clip.motion, &clip.skeleton);
    let rebuilt = match keys {
        Keys::Poses(keys) => reconstruct_with(motion, skeleton, keys, interp),
        Keys::Channels(ck) => ck.rebuild(motion, skeleton, interp),
    };
    let poses: Vec<Pose> = motion
        .rows()
        .map(|r| kinematics::pose(skeleton, r))
        .collect();
    let mut worst = (0.0f64, 0usize, 0usize);
    let error_cm = poses
        .iter()
        .zip(rebuilt.rows())
        .enumerate()
        .map(|(f, (p, row))| {
            let q = kinematics::pose(skeleton, row);
            let mut largest = 0.0f64;
            for (point, (a, b)) in p.iter().zip(&q).enumerate() {
                let d = a.distance(*b);
                largest = largest.max(d);
                if d > worst.0 {
                    worst = (d, f, point);
                }
            }
            units.cm(largest)
        })
        .collect();
    let speed_cm_s = crate::study::speed::pose_speed(&poses)
        .into_iter()
        .map(|v| units.cm(v) / clip.frame_time)
        .collect();
    let mut keyed = vec![0usize; motion.frames()];
    let mut count = |frames: &[usize]| {
        for &k in frames {
            if let Some(slot) = keyed.get_mut(k) {
                *slot += 1;
            }
        }
    };
    match keys {
        Keys::Poses(keys) => count(keys),
        Keys::Channels(ck) => ck.groups.iter().for_each(|g| count(&g.keys)),
    }
    let names = kinematics::point_names(skeleton);
    Curves {
        error_cm,
        speed_cm_s,
        worst: Worst {
            frame: worst.1,
            cm: units.cm(worst.0),
            point: names.get(worst.2).cloned().unwrap_or_default(),
        },
        keyed,
    }
}
