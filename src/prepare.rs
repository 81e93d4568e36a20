//! Getting a clip ready for selection: the frame range to work on, a T-pose
//! lead-in, and Euler-angle wraps.
//!
//! - **Range** (`--range START:END`, both frames included, either end
//!   optional): keys are chosen within it, and both its ends are keys.
//! - **T-pose lead-in**: a first frame whose rotation channels are (nearly
//!   all) zero and that jumps sharply into frame 1 (every cgspeed CMU clip
//!   starts so).
//!   It is reported; `--skip-tpose` starts the range after it.
//! - **Wraps**: a rotation channel that steps by more than 180 degrees
//!   between neighbouring frames (+179 to -179 is a 2-degree turn). Linear
//!   interpolation across it sweeps the whole circle. `--unwrap` adds
//!   multiples of 360 along time so neighbours differ by at most 180; every
//!   pose is unchanged.
//!
//! The method then sees the prepared sub-clip, with frame 0 at the range's
//! start; [`Span::to_file`] maps its indices back to the file's, as
//! [`FileFrame`]s, a type of their own so the two cannot be mixed up.

use std::borrow::Cow;

use serde::Serialize;

use crate::bvh::Clip;
use crate::error::{Error, Result};
use crate::motion::Motion;
use crate::skeleton::Skeleton;

/// A rotation step above this (degrees) between neighbouring frames is a wrap.
pub const WRAP_STEP: f64 = 180.0;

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
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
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

/// How to prepare a clip.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Preparation {
    /// First and last frame to work on (inclusive); `None`: the clip's ends.
    pub range: (Option<usize>, Option<usize>),
    /// Start after a detected T-pose lead-in.
    pub skip_tpose: bool,
    /// Unwrap rotation channels along time.
    pub unwrap: bool,
}

/// A clip ready for selection.
#[derive(Debug, Clone)]
pub struct Prepared<'a> {
    /// The sub-clip the method sees (frame 0 = `span.start` in the file);
    /// the clip itself when nothing changes.
    pub clip: Cow<'a, Clip>,
    /// The file frames it holds.
    pub span: Span,
    /// Wraps found in the rotation channels of the range.
    pub wraps: usize,
    /// Whether the rotation channels were unwrapped.
    pub unwrapped: bool,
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
        if let Some(jump) = tpose_jump {
            if how.skip_tpose && start == 0 {
                start = 1;
                warnings.push(format!(
                    "frame 0 is a T-pose lead-in (rotations zero, {jump:.0} degrees from frame 1); skipped (--skip-tpose)"
                ));
            } else if start == 0 {
                warnings.push(format!(
                    "frame 0 looks like a T-pose lead-in (rotations zero, {jump:.0} degrees from frame 1); --skip-tpose leaves it out"
                ));
            }
        }
        if start > end {
            return Err(Error::Config(
                "--skip-tpose leaves no frames to extract from".into(),
            ));
        }
        // The whole clip as it is needs no copy.
        let sliced = (start > 0 || end + 1 < n).then(|| clip.motion.between(start, end));
        let source = sliced.as_ref().unwrap_or(&clip.motion);
        let wraps = count_wraps(source, &clip.skeleton);
        let prepared = if how.unwrap {
            if wraps > 0 {
                warnings.push(format!(
                    "unwrapped {wraps} Euler-angle wraps (steps over 180 degrees between frames)"
                ));
            }
            Some(unwrap(source, &clip.skeleton))
        } else {
            if wraps > 0 {
                warnings.push(format!(
                    "{wraps} Euler-angle wraps (steps over 180 degrees between frames) make linear \
                     interpolation sweep the whole circle; --unwrap removes them"
                ));
            }
            sliced
        };
        Ok(Prepared {
            clip: match prepared {
                Some(motion) => Cow::Owned(clip.with_motion(motion)),
                None => Cow::Borrowed(clip),
            },
            span: Span {
                start: FileFrame(start),
                end: FileFrame(end),
            },
            wraps,
            unwrapped: how.unwrap,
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

/// Columns of the rotation channels.
fn rotation_columns(skeleton: &Skeleton) -> Vec<usize> {
    skeleton
        .joints
        .iter()
        .flat_map(|j| {
            j.channels
                .iter()
                .enumerate()
                .filter(|(_, c)| c.is_rotation())
                .map(move |(k, _)| j.first_column + k)
        })
        .collect()
}

/// Steps of more than [`WRAP_STEP`] degrees between neighbouring frames, over all rotation channels.
pub fn count_wraps(motion: &Motion, skeleton: &Skeleton) -> usize {
    let cols = rotation_columns(skeleton);
    let rows: Vec<&[f64]> = motion.rows().collect();
    rows.windows(2)
        .map(|w| {
            cols.iter()
                .filter(|&&c| (w[1][c] - w[0][c]).abs() > WRAP_STEP)
                .count()
        })
        .sum()
}

/// `motion` with every rotation channel unwrapped along time: each frame's
/// angle moved by the multiple of 360 that brings it within 180 of the
/// previous frame's (unwrapped) angle. The first frame is kept as written.
pub fn unwrap(motion: &Motion, skeleton: &Skeleton) -> Motion {
    let channels = motion.channels();
    let mut values = motion.values().to_vec();
    for c in rotation_columns(skeleton) {
        let mut shift = 0.0;
        for n in 1..motion.frames() {
            let (prev, raw) = (values[(n - 1) * channels + c], motion.frame(n)[c]);
            let here = raw + shift;
            let turns = ((prev - here) / 360.0).round();
            if turns != 0.0 {
                shift += 360.0 * turns;
            }
            values[n * channels + c] = raw + shift;
        }
    }
    Motion::from_rows(motion.frames(), channels, values)
}

/// The size (degrees) of frame 0's jump into frame 1 when frame 0 is a
/// T-pose lead-in: at least [`TPOSE_ZEROS`] of its rotation channels exactly
/// zero, a jump of at least
/// [`TPOSE_JUMP`] in some rotation channel, and at least [`TPOSE_RATIO`] times
/// the median step among the next few frames.
pub fn tpose_lead_in(motion: &Motion, skeleton: &Skeleton) -> Option<f64> {
    let cols = rotation_columns(skeleton);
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
