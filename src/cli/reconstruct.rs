//! `gwo-keys reconstruct`: a full-length BVH rebuilt from a clip and its keys.

use std::path::PathBuf;

use clap::Args;

use super::args::choice;
use super::{check_paths, emit};
use gwo_keys::Result;
use gwo_keys::cost::per_channel::rebuild_stored;
use gwo_keys::report::stored::StoredKeys;
use gwo_keys::vocabulary::Interpolation;

#[derive(Debug, Args)]
pub(crate) struct ReconstructArgs {
    /// Clip the keys were extracted from (BVH, ASF/AMC, glTF; - reads standard input).
    input: PathBuf,

    #[command(flatten)]
    pub(super) read: super::args::ReadArgs,

    /// Keys: a JSON report from extract (its `keyframes`, or with --per-channel its
    /// `channel_keys`) or a JSON array of frame indices.
    #[arg(long, value_name = "FILE")]
    keys: PathBuf,

    /// Write the BVH here (atomically) instead of stdout.
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,

    /// How frames between keys are rebuilt.
    #[arg(long, value_parser = choice::<Interpolation>(), default_value = "linear")]
    interp: Interpolation,

    /// Rebuild from the file's Euler angles as written, instead of continuous ones (which
    /// give the same poses without 179 to -179 jumps, so players show no spins).
    #[arg(long)]
    raw_angles: bool,
}

pub(crate) fn run(args: ReconstructArgs) -> Result<()> {
    check_paths(
        &args
            .read
            .with_skeleton(&[("the input clip", &args.input), ("--keys", &args.keys)]),
        &[("-o", args.output.as_deref())],
    )?;
    let file = gwo_keys::io::load_clip(&args.input, &args.read.options()?)?;
    let clip = if args.raw_angles {
        std::borrow::Cow::Borrowed(&file)
    } else {
        gwo_keys::clip::euler::continuous_clip(&file)
    };
    let stored = StoredKeys::read(&args.keys, &clip)?;
    warn_outside(&stored, &args.keys.display().to_string());
    // Per-channel keys are rebuilt group by group; frames outside the keys' span are kept.
    let rebuilt = rebuild_stored(
        &clip.motion,
        &clip.skeleton,
        &stored.keys,
        stored.channels.as_ref(),
        args.interp,
    );
    let text = gwo_keys::io::bvh::to_bvh_string(&clip.skeleton, &rebuilt, clip.frame_time);
    emit(args.output.as_ref(), text.as_bytes())
}

/// Says which frames keys that do not span the clip leave as they are.
pub(super) fn warn_outside(stored: &StoredKeys, name: &str) {
    let parts: Vec<String> = stored
        .outside()
        .iter()
        .map(|(a, b)| {
            if a == b {
                format!("{a}")
            } else {
                format!("{a}..={b}")
            }
        })
        .collect();
    if !parts.is_empty() {
        super::say(&format!(
            "warning: {name}: the keys cover frames {}..={} of {}; frames {} are copied unchanged",
            stored.keys[0],
            stored.keys[stored.keys.len() - 1],
            stored.frames,
            parts.join(" and ")
        ));
    }
}
