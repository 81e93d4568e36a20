//! Pictures of keyframes: a contact sheet of the key poses as stick
//! figures (the paper's Figure 1) over a timeline of the per-frame joint
//! error and pose speed, and, for `compare`, every method's keys on one
//! timeline (the paper's Figure 2). Drawn as SVG with plotters' SVG backend,
//! and as PNG from that SVG (feature `png`).
//!
//! A sheet is [`layout::WIDTH`] pixels wide and at most
//! [`layout::MAX_HEIGHT`] tall at any key count: the figure cells narrow as
//! keys are added ([`layout::Layout`]), at most [`layout::MAX_POSES`] poses
//! are drawn (more keys are thinned evenly, and the key strip still shows
//! every one), and the timeline keeps its height. Per-channel keys are drawn
//! as the poses [`ChannelKeys::key_poses`] picks (at most
//! [`layout::CHANNEL_POSES`]), and their error curve is that of the
//! per-channel rebuild. Figures share one scale, each centred on its own
//! root, so similar motions give comparable sheets.

mod curves;
mod figures;
pub mod layout;
mod methods;
#[cfg(feature = "png")]
mod png;
mod ticks;
mod timeline;

use plotters::prelude::*;

use crate::clip::Clip;
use crate::clip::kinematics::{self, Pose};
use crate::clip::units::Units;
use crate::cost::per_channel::ChannelKeys;
use crate::error::{Error, Result};
use crate::vocabulary::Interpolation;
pub use curves::{Curves, Keys, Worst, curves};
pub use layout::Layout;
pub use methods::methods_timeline;
#[cfg(feature = "png")]
pub use png::{PNG_SCALE, Picture, to_png};

/// The plane the stick figures are drawn in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum View {
    /// Looking along X: Z to the right, Y up.
    Side,
    /// Looking along Z: X to the right, Y up.
    Front,
    /// Looking down Y: X to the right, Z up.
    Top,
    /// The side, front or top plane, whichever holds the most joint motion.
    Auto,
}

impl View {
    /// The two world axes drawn (right, up), as indices; `poses` holds every frame.
    fn axes(self, poses: &[Pose]) -> (usize, usize) {
        match self {
            View::Side => (2, 1),
            View::Front => (0, 1),
            View::Top => (0, 2),
            View::Auto => {
                // The plane holding the most motion of all joints over the clip.
                let mut sum = [0.0f64; 3];
                let mut sq = [0.0f64; 3];
                let mut count = 0.0;
                for pose in poses {
                    for p in pose {
                        for a in 0..3 {
                            sum[a] += p[a];
                            sq[a] += p[a] * p[a];
                        }
                        count += 1.0;
                    }
                }
                let var: Vec<f64> = (0..3)
                    .map(|a| sq[a] / count - (sum[a] / count).powi(2))
                    .collect();
                let planes = [
                    ((2, 1), var[2] + var[1]),
                    ((0, 1), var[0] + var[1]),
                    ((0, 2), var[0] + var[2]),
                ];
                planes
                    .iter()
                    .fold(planes[0], |best, p| if p.1 > best.1 { *p } else { best })
                    .0
            }
        }
    }
}

fn plot_error<E: std::fmt::Debug>(e: E) -> Error {
    Error::Config(format!("could not draw the plot: {e:?}"))
}

/// How a contact sheet is drawn.
#[derive(Debug, Clone)]
pub struct Sheet {
    /// How frames between keys are rebuilt for the error curve.
    pub interp: Interpolation,
    /// The plane of the stick figures.
    pub view: View,
    /// The clip's unit, for the error axis in centimetres.
    pub units: Units,
    /// The file frame of the clip's frame 0 (a range's start), for the labels.
    pub first_frame: usize,
}

/// Contact sheet of whole-pose `keys` (frames of `clip`) above a timeline, as an SVG document.
pub fn keyframe_sheet(clip: &Clip, keys: &[usize], how: &Sheet) -> Result<String> {
    sheet(clip, Keys::Poses(keys), how)
}

/// Contact sheet of per-channel keys (frames of `clip`): the poses
/// [`ChannelKeys::key_poses`] picks above the timeline of the per-channel
/// rebuild, as an SVG document.
pub fn channel_sheet(clip: &Clip, keys: &ChannelKeys, how: &Sheet) -> Result<String> {
    sheet(clip, Keys::Channels(keys), how)
}

/// The frames a sheet of `keys` draws as figures.
pub fn drawn_poses(keys: Keys<'_>) -> Vec<usize> {
    match keys {
        Keys::Poses(keys) => layout::thin(keys, layout::MAX_POSES),
        Keys::Channels(ck) => ck.key_poses(layout::CHANNEL_POSES),
    }
}

/// The sheet's title, two lines: what is drawn, and by which rule.
fn title(keys: Keys<'_>, drawn: &[usize], frames: usize, units: &Units) -> [String; 2] {
    let all = keys.frames();
    let lengths = format!(
        "Lengths in cm (file unit: {}{}).",
        units.unit.name(),
        if units.guessed { ", guessed" } else { "" }
    );
    match keys {
        Keys::Poses(k) if drawn.len() < k.len() => [
            format!(
                "{} of {} key poses drawn, evenly spread through the keys ({frames} frames; the strip marks every key)",
                drawn.len(),
                k.len()
            ),
            lengths,
        ],
        Keys::Poses(k) => [format!("{} key poses of {frames} frames", k.len()), lengths],
        Keys::Channels(ck) => {
            let head = format!(
                "Per-channel keys: {} groups keying {} of {frames} frames; {} drawn as poses. {lengths}",
                ck.groups.len(),
                all.len(),
                drawn.len()
            );
            let rule = if drawn.len() < all.len() {
                let span = all[all.len() - 1] - all[0];
                format!(
                    "Drawn: the first and last keyed frames, then the frames the most groups key, \
                     each more than {} frames from those taken.",
                    span / (2 * layout::CHANNEL_POSES)
                )
            } else {
                "Drawn: every keyed frame.".to_string()
            };
            [head, rule]
        }
    }
}

fn sheet(clip: &Clip, keys: Keys<'_>, how: &Sheet) -> Result<String> {
    let drawn = drawn_poses(keys);
    let layout = Layout::of(drawn.len());
    let (width, height) = (layout::WIDTH, layout.height());
    let all: Vec<Pose> = clip
        .motion
        .rows()
        .map(|row| kinematics::pose(&clip.skeleton, row))
        .collect();
    let curves = curves(clip, keys, how.interp, &how.units);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let (head, rest) = root.split_vertically(layout::TITLE_H);
        let (grid, timeline) = rest.split_vertically(layout.figures_h());
        let lines = title(keys, &drawn, clip.motion.frames(), &how.units);
        for (line, y) in lines.into_iter().zip([6, 24]) {
            head.draw(&Text::new(
                line,
                (12, y),
                ("sans-serif", 16).into_font().color(&BLACK),
            ))
            .map_err(plot_error)?;
        }
        figures::draw(
            &grid,
            clip,
            &all,
            &drawn,
            how.view,
            &layout,
            how.first_frame,
        )?;
        let marks = timeline::Marks {
            first: how.first_frame,
            drawn: &drawn,
            sets: keys.sets(),
        };
        timeline::draw(&timeline, &curves, &marks)?;
        root.present().map_err(plot_error)?;
    }
    Ok(svg)
}
