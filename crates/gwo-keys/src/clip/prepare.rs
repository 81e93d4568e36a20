//! Getting a clip ready for selection: the frame range to work on, a T-pose
//! lead-in, and continuous Euler angles.
//!
//! - **Range** (`--range START:END`, both frames included, either end
//!   optional): keys are chosen within it, and both its ends are keys.
//! - **T-pose lead-in**: a first frame whose rotation channels are (nearly
//!   all) zero and that jumps sharply into frame 1 (every cgspeed CMU clip
//!   starts so). It is left out by default; `--keep-tpose` keeps it.
//! - **Continuous angles** ([`crate::clip::euler`]): each joint's rotation channels
//!   are rewritten so that neighbouring frames differ as little as the
//!   rotations allow (no 179 to -179 wraps, no gimbal flips); every pose is
//!   unchanged. `--raw-angles` keeps the file's angles.
//!
//! The method then sees the prepared sub-clip, with frame 0 at the range's
//! start; [`Span::to_file`] maps its indices back to the file's, as
//! [`FileFrame`]s, a type of their own so the two cannot be mixed up.

use std::borrow::Cow;

use serde::{Deserialize, Serialize};

use crate::clip::Clip;
use crate::clip::motion::Motion;
use crate::clip::skeleton::Skeleton;
use crate::error::{Error, Result};

/// A T-pose lead-in has at least this share of its rotation channels exactly
/// zero (the cgspeed CMU conversions keep a few arm angles) ...
pub const TPOSE_ZEROS: f64 = 0.75;
/// ... jumps by at least this much (degrees, largest channel) into frame 1 ...
pub const TPOSE_JUMP: f64 = 20.0;
/// ... and by at least this many times the median step among the next frames.
pub const TPOSE_RATIO: f64 = 4.0;
/// Frames after the jump that set the usual step.
const TPOSE_WINDOW: usize = 10;

/// A frame index in the file (as opposed to an index within the range
/// extracted from, which is a plain `usize` counted from the range's start).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(transparent)]
pub struct FileFrame(pub usize);

impl std::fmt::Display for FileFrame {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// The frames extracted from: file frames `start..=end`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Span {
    /// The range's first frame.
    pub start: FileFrame,
    /// The range's last frame.
    pub end: FileFrame,
}

impl Span {
    /// Number of frames in the range.
    pub fn frames(&self) -> usize {
        self.end.0 + 1 - self.start.0
    }

    /// The file frame of the range's frame `k`.
    pub fn to_file(&self, k: usize) -> FileFrame {
        FileFrame(self.start.0 + k)
    }

    /// The range's index of file frame `f`, if the range holds it.
    pub fn to_local(&self, f: FileFrame) -> Option<usize> {
        (self.start <= f && f <= self.end).then(|| f.0 - self.start.0)
    }

    /// Whether the range is the whole of a clip of `file_frames` frames.
    pub fn is_whole(&self, file_frames: usize) -> bool {
        self.start.0 == 0 && self.end.0 + 1 == file_frames
    }
}

/// How to prepare a clip. The default is the command line's: the whole
/// clip, a T-pose lead-in left out, continuous angles.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Preparation {
    /// First and last frame to work on (inclusive); `None`: the clip's ends.
    pub range: (Option<usize>, Option<usize>),
    /// Keep a detected T-pose lead-in (`--keep-tpose`).
    pub keep_tpose: bool,
    /// Keep the file's Euler angles as written (`--raw-angles`).
    pub raw_angles: bool,
}

impl Preparation {
    /// The paper's literal form: the file's angles as written (a T-pose
    /// lead-in is still left out; the paper's Walk row has no T-pose frame).
    pub fn paper() -> Self {
        Preparation {
            raw_angles: true,
            ..Preparation::default()
        }
    }
}

/// A clip ready for selection.
#[derive(Debug, Clone)]
pub struct Prepared<'a> {
    /// The sub-clip the method sees (frame 0 = `span.start` in the file);
    /// the clip itself when nothing changes.
    pub clip: Cow<'a, Clip>,
    /// The file frames it holds.
    pub span: Span,
    /// Wraps (steps over 180 degrees) in the file's rotation channels within the range.
    pub wraps: usize,
    /// Frames of the range where continuous angles repaired a wrap or a flip.
    pub euler_fixes: usize,
    /// Whether the file's angles were kept as written.
    pub raw_angles: bool,
    /// Size in degrees of the T-pose lead-in's jump, when there is one.
    pub tpose_jump: Option<f64>,
    /// Notes for the report's warnings.
    pub warnings: Vec<String>,
}

impl<'a> Prepared<'a> {
    /// Prepares `clip` as `how` says; errors name the flag.
    pub fn new(clip: &'a Clip, how: &Preparation) -> Result<Self> {
        let n = clip.motion.frames();
        let tpose_jump = tpose_lead_in(&clip.motion, &clip.skeleton);
        let mut warnings = Vec::new();
        let (first, last) = how.range;
        let mut start = first.unwrap_or(0);
        let end = last.unwrap_or(n.saturating_sub(1));
        if end >= n {
            return Err(Error::Config(format!(
                "--range ends at frame {end}, but the clip's last frame is {}",
                n.saturating_sub(1)
            )));
        }
        if start > end {
            return Err(Error::Config(format!(
                "--range starts at frame {start}, after its end {end}"
            )));
        }
        if let Some(jump) = tpose_jump
            && start == 0
            && first.is_none()
        {
            if how.keep_tpose {
                warnings.push(format!(
                    "frame 0 is a T-pose lead-in (rotations zero, {jump:.0} degrees from frame 1); kept (--keep-tpose)"
                ));
            } else if end >= 1 {
                start = 1;
                warnings.push(format!(
                    "frame 0 is a T-pose lead-in (rotations zero, {jump:.0} degrees from frame 1); left out (--keep-tpose keeps it)"
                ));
            }
        }
        let (continuous, changed) = if how.raw_angles {
            (None, Vec::new())
        } else {
            crate::clip::euler::continuous(&clip.motion, &clip.skeleton)
        };
        let euler_fixes = changed
            .get(start + 1..=end)
            .map_or(0, |c| c.iter().filter(|&&f| f).count());
        let source = continuous.as_ref().unwrap_or(&clip.motion);
        // The whole clip as it is needs no copy.
        let whole = start == 0 && end + 1 == n;
        let motion = match (whole, continuous.is_some()) {
            (true, false) => None,
            _ => Some(source.between(start, end)),
        };
        let wraps = crate::clip::euler::count_wraps(&clip.motion, &clip.skeleton, start, end);
        if how.raw_angles && wraps > 0 {
            warnings.push(format!(
                "{wraps} Euler-angle wraps (steps over 180 degrees between frames) make linear \
                 interpolation sweep the whole circle; without --raw-angles the angles are made continuous"
            ));
        }
        Ok(Prepared {
            clip: match motion {
                Some(motion) => Cow::Owned(clip.with_motion(motion)),
                None => Cow::Borrowed(clip),
            },
            span: Span {
                start: FileFrame(start),
                end: FileFrame(end),
            },
            wraps,
            euler_fixes,
            raw_angles: how.raw_angles,
            tpose_jump,
            warnings,
        })
    }
}

/// Parses `START:END`, either side optional (`120:`, `:300`).
pub fn parse_range(text: &str) -> Result<(Option<usize>, Option<usize>)> {
    let bad = || {
        Error::Config(format!(
            "--range must be START:END in frames (either may be left out), got '{text}'"
        ))
    };
    let (a, b) = text.split_once(':').ok_or_else(bad)?;
    let side = |s: &str| -> Result<Option<usize>> {
        match s.trim() {
            "" => Ok(None),
            t => t.parse().map(Some).map_err(|_| bad()),
        }
    };
    Ok((side(a)?, side(b)?))
}

/// The size (degrees) of frame 0's jump into frame 1 when frame 0 is a
/// T-pose lead-in: at least [`TPOSE_ZEROS`] of its rotation channels exactly
/// zero, a jump of at least
/// [`TPOSE_JUMP`] in some rotation channel, and at least [`TPOSE_RATIO`] times
/// the median step among the next few frames.
pub fn tpose_lead_in(motion: &Motion, skeleton: &Skeleton) -> Option<f64> {
    let cols = skeleton.rotation_columns();
    if motion.frames() < 3 || cols.is_empty() {
        return None;
    }
    let f0 = motion.frame(0);
    let zeros = cols.iter().filter(|&&c| f0[c] == 0.0).count();
    if (zeros as f64) < TPOSE_ZEROS * cols.len() as f64 {
        return None;
    }
    // Steps are measured the short way round, so a wrap is not a jump.
    let step = |a: &[f64], b: &[f64]| {
        cols.iter()
            .map(|&c| {
                let d = (b[c] - a[c]).rem_euclid(360.0);
                d.min(360.0 - d)
            })
            .fold(0.0, f64::max)
    };
    let jump = step(f0, motion.frame(1));
    let last = motion.frames().min(TPOSE_WINDOW + 2);
    let mut steps: Vec<f64> = (1..last - 1)
        .map(|n| step(motion.frame(n), motion.frame(n + 1)))
        .collect();
    steps.sort_by(f64::total_cmp);
    let usual = steps[steps.len() / 2];
    (jump >= TPOSE_JUMP && jump >= TPOSE_RATIO * usual).then_some(jump)
}
