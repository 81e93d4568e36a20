//! `gwo-keys export`: a clip's key poses (or every frame) as a glTF 2.0
//! animation, `.glb` or `.gltf` by the output's extension, with a one-line
//! JSON summary of the sizes and the scale on stdout.

use std::path::PathBuf;

use clap::Args;
use serde::Serialize;

use super::args::choice;
use super::{check_paths, clip_and_keys, json_line};
use gwo_keys::Result;
use gwo_keys::clip::units::{UnitChoice, Units};
use gwo_keys::export::gltf::{self, Format};
use gwo_keys::report::stored::StoredKeys;
use gwo_keys::vocabulary::Interpolation;

#[derive(Debug, Args)]
#[command(group(clap::ArgGroup::new("frames").required(true).args(["keys", "all_frames"])))]
pub(crate) struct ExportArgs {
    /// Clip to export (BVH, ASF/AMC, glTF; - reads standard input).
    input: PathBuf,

    #[command(flatten)]
    pub(super) read: super::args::ReadArgs,

    /// Keys to export: a JSON report from extract (its `keyframes`) or a JSON array of frame
    /// indices. A report with `--interp cubic` or `--per-channel` keys is exported as every
    /// frame of its rebuild (glTF's LINEAR between key poses could not play it).
    #[arg(long, value_name = "FILE")]
    keys: Option<PathBuf>,

    /// Export every frame instead of keys (for comparison).
    #[arg(long)]
    all_frames: bool,

    /// The glTF file to write: .glb (binary) or .gltf (JSON with the buffer embedded).
    #[arg(short, long, value_name = "FILE")]
    output: PathBuf,

    /// The file's unit of length; glTF is in metres, so lengths are scaled by its metres per unit.
    #[arg(long, value_parser = choice::<UnitChoice>(), default_value = "auto")]
    units: UnitChoice,

    /// Take the file's Euler angles as written instead of continuous ones (the poses, and so the
    /// rotations exported, are the same; accepted for symmetry with extract).
    #[arg(long)]
    raw_angles: bool,
}

/// What `export` prints.
#[derive(Debug, Serialize)]
struct Summary {
    file: String,
    output: String,
    /// `glb` or `gltf`.
    format: &'static str,
    /// Frames whose poses the file holds.
    frames: usize,
    /// Whether those are every frame of a cubic or per-channel rebuild
    /// instead of the key poses.
    resampled: bool,
    /// Whether each sampler holds its own keys (per-channel slerp keys).
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    per_track: bool,
    /// With `per_track`: the keys stored over every sampler.
    #[serde(skip_serializing_if = "Option::is_none")]
    sampler_keys: Option<usize>,
    /// Frames in the clip.
    clip_frames: usize,
    /// Seconds the animation plays.
    duration_s: f64,
    units: &'static str,
    units_guessed: bool,
    metres_per_unit: f64,
    /// Size of the file written.
    bytes: u64,
    /// Sizes to compare: the keys as .glb, every frame as .glb, the clip file.
    sizes: Sizes,
}

#[derive(Debug, Serialize)]
struct Sizes {
    #[serde(skip_serializing_if = "Option::is_none")]
    keys_glb: Option<u64>,
    all_frames_glb: u64,
    bvh: u64,
}

pub(crate) fn run(args: ExportArgs) -> Result<()> {
    let format = Format::of(&args.output, "-o")?;
    check_paths(
        &args
            .read
            .with_skeleton(&clip_and_keys(&args.input, args.keys.as_deref())),
        &[("-o", Some(&args.output))],
    )?;
    let clip_bytes = gwo_keys::io::read_clip_bytes(&args.input)?;
    let file = gwo_keys::io::parse_clip(&clip_bytes, &args.input, &args.read.options()?)?;
    let clip = if args.raw_angles {
        std::borrow::Cow::Borrowed(&file)
    } else {
        gwo_keys::clip::euler::continuous_clip(&file)
    };
    let n = clip.motion.frames();
    let units = Units::resolve(args.units, &clip.skeleton, clip.unit);
    if let Some(doubt) = &units.doubt {
        super::say(&format!("warning: {}: {doubt}", args.input.display()));
    }
    let scale = units.metres_per_unit();
    let all: Vec<usize> = (0..n).collect();
    let stored = match &args.keys {
        Some(path) => {
            let stored = StoredKeys::read(path, &clip)?;
            Some(stored)
        }
        None => None,
    };
    // Whole-pose keys play as the key poses, per-channel slerp keys track by
    // track, and any other cubic or per-channel report as every frame of its rebuild.
    let played = match &stored {
        Some(s) => gltf::playback(
            &clip,
            &s.keys,
            s.channels.as_ref(),
            s.interp.unwrap_or(Interpolation::Slerp),
        ),
        None => gltf::playback(&clip, &all, None, Interpolation::Slerp),
    };
    let frames = played.frames();
    let resampled = stored.is_some() && played.form == gltf::Form::Resampled;
    let per_track = played.form == gltf::Form::PerTrack;
    let doc = gltf::build_playback(&played, scale)?;
    let bytes = gltf::write(&doc, &args.output, "-o")?;
    let glb_len = |d: &gltf::Document| gltf::glb(d).len() as u64;
    let (keys_glb, all_frames_glb) = if args.keys.is_some() {
        (
            Some(glb_len(&doc)),
            glb_len(&gltf::build(&clip, &all, scale)?),
        )
    } else {
        (None, glb_len(&doc))
    };
    // The clip file's size, as read (standard input has no file to stat).
    let bvh_bytes = clip_bytes.len() as u64;
    let summary = Summary {
        file: args.input.display().to_string(),
        output: args.output.display().to_string(),
        format: match format {
            Format::Glb => "glb",
            Format::Gltf => "gltf",
        },
        frames: frames.len(),
        resampled,
        per_track,
        sampler_keys: per_track.then(|| doc.sampler_keys()),
        clip_frames: n,
        duration_s: (frames[frames.len() - 1] - frames[0]) as f64 * clip.frame_time,
        units: units.unit.name(),
        units_guessed: units.guessed,
        metres_per_unit: scale,
        bytes,
        sizes: Sizes {
            keys_glb,
            all_frames_glb,
            bvh: bvh_bytes,
        },
    };
    print!("{}", json_line(&summary));
    Ok(())
}
