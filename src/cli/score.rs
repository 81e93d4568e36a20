//! `gwo-keys score`: the report of stored keys on a clip, held to thresholds
//! (for CI: exit 4 with a one-line reason when a figure is over its limit).

use std::path::PathBuf;

use clap::Args;

use super::args::ClipArgs;
use super::{EXIT_OVER_THRESHOLD, emit, json_line};
use gwo_keys::Result;
use gwo_keys::bvh;
use gwo_keys::extract::ExtractConfig;
use gwo_keys::keyfile::StoredKeys;
use gwo_keys::method::MethodKind;
use gwo_keys::objective::Metric;
use gwo_keys::score::{Thresholds, score};
use gwo_keys::units::Length;

#[derive(Debug, Args)]
pub(crate) struct ScoreArgs {
    /// BVH file the keys belong to.
    input: PathBuf,

    /// Keys: a JSON report from extract (its `keyframes`) or a JSON array of frame indices.
    #[arg(long, value_name = "FILE")]
    keys: PathBuf,

    /// Write the JSON report here (atomically) instead of stdout.
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,

    #[command(flatten)]
    clip: ClipArgs,

    /// Weight l of the fitness reported.
    #[arg(
        long,
        default_value_t = 0.3,
        value_name = "L",
        allow_negative_numbers = true
    )]
    weight: f64,

    /// Fail (exit 4) when the RMS joint displacement is above this length: 1cm, 5mm, 0.5%
    /// (of the standing height), or a plain number in file units.
    #[arg(long, value_name = "D", allow_negative_numbers = true)]
    max_rmse: Option<String>,

    /// Accepted as extract takes it; score reports never carry timings.
    #[arg(long)]
    stable: bool,

    /// Fail (exit 4) when the worst single joint displacement is above this length.
    #[arg(long, value_name = "D", allow_negative_numbers = true)]
    max_error: Option<String>,
}

pub(crate) fn run(args: ScoreArgs) -> Result<u8> {
    let length =
        |text: &Option<String>, flag| text.as_deref().map(|t| Length::parse(t, flag)).transpose();
    let limits = Thresholds {
        rmse: length(&args.max_rmse, "--max-rmse")?,
        max_error: length(&args.max_error, "--max-error")?,
    };
    let clip = bvh::load(&args.input)?;
    let stored = StoredKeys::read(&args.keys, clip.motion.frames())?;
    stored.check_columns(&args.keys, clip.motion.channels())?;
    let config = ExtractConfig {
        metric: args.clip.metric_or(Metric::Positions),
        interp: args.clip.interp,
        units: args.clip.units,
        prepare: args.clip.preparation((None, None)),
        weight: args.weight,
        stable: true,
        ..ExtractConfig::new(MethodKind::Optimal)
    };
    let report = score(&clip, &stored, &config)?;
    emit(args.output.as_ref(), json_line(&report).as_bytes())?;
    let units = gwo_keys::units::Units::resolve(config.units, &clip.skeleton);
    Ok(match limits.broken(&report, &units) {
        Some(why) => {
            super::say(&format!("gwo-keys: over threshold: {why}"));
            EXIT_OVER_THRESHOLD
        }
        None => 0,
    })
}
