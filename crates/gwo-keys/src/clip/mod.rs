//! The clip model, format-neutral: a [`Clip`] is a skeleton
//! ([`skeleton`]), one row of channel values per frame ([`motion`]) and a
//! frame time. Around it: forward kinematics, continuous Euler angles, units
//! of length, the preparation a clip gets before selection, and how its
//! skeleton is drawn. Readers and writers of file formats live in
//! [`crate::io`].

pub mod euler;
pub mod figure;
pub mod kinematics;
pub mod motion;
pub mod prepare;
pub mod skeleton;
pub mod units;

use std::path::PathBuf;

use motion::Motion;
use skeleton::Skeleton;

/// A loaded, validated clip: a skeleton, its motion and its timing, whatever
/// file format it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Clip {
    /// File the clip came from, as given by the user.
    pub path: PathBuf,
    /// Joint hierarchy.
    pub skeleton: Skeleton,
    /// One row of channel values per frame, in file order.
    pub motion: Motion,
    /// Seconds per frame (`Frame Time:`), always positive.
    pub frame_time: f64,
    /// The frame count the `Frames:` header claimed.
    pub header_frames: u64,
    /// Things that loaded but deserve the user's attention.
    pub warnings: Vec<String>,
    /// The unit of length the file declares (glTF: metres); `None` when the
    /// format carries none (BVH), and `--units auto` guesses it.
    pub unit: Option<units::Unit>,
}

impl Clip {
    /// This clip's file, skeleton and frame time with other `motion` (its
    /// warnings stay behind): a range, or unwrapped channels.
    pub fn with_motion(&self, motion: Motion) -> Clip {
        Clip {
            path: self.path.clone(),
            skeleton: self.skeleton.clone(),
            motion,
            frame_time: self.frame_time,
            header_frames: self.header_frames,
            warnings: Vec::new(),
            unit: self.unit,
        }
    }
}
