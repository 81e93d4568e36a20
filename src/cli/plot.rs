//! `gwo-keys plot`: the key poses as stick figures above a timeline, as SVG.

use std::path::PathBuf;

use clap::Args;

use super::args::choice;
use super::{check_paths, emit, svg_path};
use gwo_keys::Result;
use gwo_keys::clip::Clip;
use gwo_keys::clip::units::{UnitChoice, Units};
use gwo_keys::export::plot::{Sheet, View};
use gwo_keys::report::stored::StoredKeys;
use gwo_keys::vocabulary::Interpolation;

#[derive(Debug, Args)]
pub(crate) struct PlotArgs {
    /// Clip the keys belong to (BVH, ASF/AMC, glTF; - reads standard input).
    input: PathBuf,

    #[command(flatten)]
    pub(super) read: super::args::ReadArgs,

    /// Keys: a JSON report from extract (its `keyframes`) or a JSON array of frame indices.
    #[arg(long, value_name = "FILE")]
    keys: PathBuf,

    /// Write the SVG here (atomically) instead of stdout.
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,

    /// Plane of the stick figures.
    #[arg(long, value_parser = choice::<View>(), default_value = "auto")]
    view: View,

    /// How frames between keys are rebuilt for the error curve.
    #[arg(long, value_parser = choice::<Interpolation>(), default_value = "linear")]
    interp: Interpolation,

    /// The file's unit of length, for the error axis in centimetres.
    #[arg(long, value_parser = choice::<UnitChoice>(), default_value = "auto")]
    units: UnitChoice,
}

pub(crate) fn run(args: PlotArgs) -> Result<()> {
    if let Some(path) = &args.output {
        svg_path("-o", path)?;
    }
    check_paths(
        &args
            .read
            .with_skeleton(&[("the input clip", &args.input), ("--keys", &args.keys)]),
        &[("-o", args.output.as_deref())],
    )?;
    let file = gwo_keys::io::load_clip(&args.input, &args.read.options()?)?;
    // The error curve is of the rebuild from continuous angles, as extract measures it.
    let clip = gwo_keys::clip::euler::continuous_clip(&file);
    let stored = StoredKeys::read(&args.keys, &clip)?;
    let svg = sheet(&clip, &stored.keys, args.interp, args.view, args.units)?;
    emit(args.output.as_ref(), svg.as_bytes())
}

/// The contact sheet of `keys`, over the frames from the first key to the
/// last (the range of a ranged report).
pub(super) fn sheet(
    clip: &Clip,
    keys: &[usize],
    interp: Interpolation,
    view: View,
    units: UnitChoice,
) -> Result<String> {
    let (start, end) = (keys[0], keys[keys.len() - 1]);
    let how = Sheet {
        interp,
        view,
        units: Units::resolve(units, &clip.skeleton, clip.unit),
        first_frame: start,
    };
    if start == 0 && end + 1 == clip.motion.frames() {
        return gwo_keys::export::plot::keyframe_sheet(clip, keys, &how);
    }
    let local: Vec<usize> = keys.iter().map(|k| k - start).collect();
    let range = clip.with_motion(clip.motion.between(start, end));
    gwo_keys::export::plot::keyframe_sheet(&range, &local, &how)
}
