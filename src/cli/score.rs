//! `gwo-keys score`: the report of stored keys on a clip, held to thresholds
//! (for CI: exit 4 with a one-line reason when a figure is over its limit).

use std::path::PathBuf;

use clap::Args;

use super::args::choice;
use super::{EXIT_OVER_THRESHOLD, emit, json_line};
use gwo_keys::Result;
use gwo_keys::bvh;
use gwo_keys::extract::ExtractConfig;
use gwo_keys::interpolate::Interpolation;
use gwo_keys::keyfile::StoredKeys;
use gwo_keys::method::MethodKind;
use gwo_keys::objective::Metric;
use gwo_keys::score::{Thresholds, score};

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

    /// Error E of the report: channel space (the paper's) or joint positions.
    #[arg(long, value_parser = choice::<Metric>(), default_value = "channels")]
    metric: Metric,

    /// How frames between keys are rebuilt.
    #[arg(long, value_parser = choice::<Interpolation>(), default_value = "linear")]
    interp: Interpolation,

    /// Weight l of the fitness reported.
    #[arg(
        long,
        default_value_t = 0.3,
        value_name = "L",
        allow_negative_numbers = true
    )]
    weight: f64,

    /// Fail (exit 4) when the RMS joint displacement is above this (file units).
    #[arg(long, value_name = "D", allow_negative_numbers = true)]
    max_rmse: Option<f64>,

    /// Fail (exit 4) when the worst single joint displacement is above this (file units).
    #[arg(long, value_name = "D", allow_negative_numbers = true)]
    max_error: Option<f64>,
}

pub(crate) fn run(args: ScoreArgs) -> Result<u8> {
    let limits = Thresholds {
        rmse: args.max_rmse,
        max_error: args.max_error,
    };
    limits.validate()?;
    let clip = bvh::load(&args.input)?;
    let stored = StoredKeys::read(&args.keys, clip.motion.frames())?;
    let config = ExtractConfig {
        metric: args.metric,
        interp: args.interp,
        weight: args.weight,
        stable: true,
        ..ExtractConfig::new(MethodKind::Optimal)
    };
    let report = score(&clip, &stored, &config)?;
    emit(args.output.as_ref(), json_line(&report).as_bytes())?;
    Ok(match limits.broken(&report) {
        Some(why) => {
            eprintln!("gwo-keys: over threshold: {why}");
            EXIT_OVER_THRESHOLD
        }
        None => 0,
    })
}
