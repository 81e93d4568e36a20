//! `gwo-keys plot`: the key poses as stick figures above a timeline, as SVG or PNG.

use std::path::PathBuf;

use clap::Args;

use super::args::choice;
use super::{check_paths, emit, picture_path};
use gwo_keys::Result;
use gwo_keys::clip::Clip;
use gwo_keys::clip::units::{UnitChoice, Units};
use gwo_keys::export::plot::{Keys, Picture, Sheet, View};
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

    /// Write the picture here (atomically; .svg or .png) instead of SVG on stdout.
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,

    /// The plane the stick figures are drawn in (--view is an older name for it).
    #[arg(long, alias = "view", value_parser = choice::<View>(), default_value = "auto")]
    plane: View,

    /// How frames between keys are rebuilt for the error curve [default: the report's, else linear].
    #[arg(long, value_parser = choice::<Interpolation>())]
    interp: Option<Interpolation>,

    /// The file's unit of length, for the error axis in centimetres.
    #[arg(long, value_parser = choice::<UnitChoice>(), default_value = "auto")]
    units: UnitChoice,
}

pub(crate) fn run(args: PlotArgs) -> Result<()> {
    let picture = match &args.output {
        Some(path) => picture_path("-o", path)?,
        None => Picture::Svg,
    };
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
    let interp = args
        .interp
        .or(stored.interp)
        .unwrap_or(Interpolation::Linear);
    let keys = Keys::of(&stored.keys, stored.channels.as_ref());
    let bytes = sheet(&clip, keys, interp, args.plane, args.units, picture)?;
    emit(args.output.as_ref(), &bytes)
}

/// The contact sheet of `keys` (file frames) as `picture`'s bytes, over the
/// frames from the first key to the last (the range of a ranged report).
pub(super) fn sheet(
    clip: &Clip,
    keys: Keys<'_>,
    interp: Interpolation,
    view: View,
    units: UnitChoice,
    picture: Picture,
) -> Result<Vec<u8>> {
    let frames = keys.frames();
    let (start, end) = (frames[0], frames[frames.len() - 1]);
    let how = Sheet {
        interp,
        view,
        units: Units::resolve(units, &clip.skeleton, clip.unit),
        first_frame: start,
    };
    let whole = start == 0 && end + 1 == clip.motion.frames();
    let range = (!whole).then(|| clip.with_motion(clip.motion.between(start, end)));
    let drawn = range.as_ref().unwrap_or(clip);
    let svg = match keys {
        Keys::Poses(keys) => {
            let local: Vec<usize> = keys.iter().map(|k| k - start).collect();
            gwo_keys::export::plot::keyframe_sheet(drawn, &local, &how)?
        }
        Keys::Channels(ck) => {
            gwo_keys::export::plot::channel_sheet(drawn, &ck.relative_to(start), &how)?
        }
    };
    picture.encode(svg)
}
