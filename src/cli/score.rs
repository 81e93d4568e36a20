//! `gwo-keys score`: the report of stored keys on a clip, held to thresholds
//! (for CI: exit 4 with a one-line reason when a figure is over its limit).

use std::path::PathBuf;

use clap::Args;

use super::args::ClipArgs;
use super::{EXIT_OVER_THRESHOLD, check_paths, emit, json_line};
use gwo_keys::clip::units::Length;
use gwo_keys::method::MethodKind;
use gwo_keys::pipeline::ExtractConfig;
use gwo_keys::report::score::{Thresholds, score};
use gwo_keys::report::stored::StoredKeys;
use gwo_keys::vocabulary::Interpolation;
use gwo_keys::{Error, Result};

#[derive(Debug, Args)]
pub(crate) struct ScoreArgs {
    /// Clip the keys belong to (BVH, ASF/AMC, glTF; - reads standard input).
    input: PathBuf,

    #[command(flatten)]
    pub(super) read: super::args::ReadArgs,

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

    /// Frames START:END the keys must cover (either end may be left out, as in 120: or :300);
    /// by default a report's own range, else the whole clip but a T-pose lead-in.
    #[arg(long, value_name = "START:END")]
    range: Option<String>,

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
    check_paths(
        &args
            .read
            .with_skeleton(&[("the input clip", &args.input), ("--keys", &args.keys)]),
        &[("-o", args.output.as_deref())],
    )?;
    let clip = gwo_keys::io::load_clip(&args.input, &args.read.options()?)?;
    let stored = StoredKeys::read(&args.keys, &clip)?;
    let interp = match (args.clip.interp, stored.interp) {
        (Some(asked), Some(made)) if asked != made => {
            return Err(Error::Config(format!(
                "--interp {}: {} was made with --interp {}, and score measures keys as they were made",
                asked.name(),
                args.keys.display(),
                made.name()
            )));
        }
        (asked, made) => asked.or(made).unwrap_or(Interpolation::Linear),
    };
    // What the gate must measure: --range, else the report's own range,
    // else the clip as extract takes it (a T-pose lead-in left out).
    let range = match &args.range {
        Some(text) => gwo_keys::clip::prepare::parse_range(text)?,
        None => stored
            .range
            .map_or((None, None), |(a, b)| (Some(a), Some(b))),
    };
    let how = gwo_keys::clip::prepare::Preparation {
        raw_angles: true,
        ..args.clip.preparation(range)
    };
    let span = gwo_keys::clip::prepare::Prepared::new(&clip, &how)?.span;
    stored.check_span(&args.keys, span.start.0, span.end.0)?;
    let config = ExtractConfig {
        metric: args.clip.metric(),
        interp,
        units: args.clip.units,
        prepare: args.clip.preparation((None, None)),
        weight: args.weight,
        stable: true,
        ..ExtractConfig::new(MethodKind::Optimal)
    };
    let report = score(&clip, &stored, &config)?;
    emit(args.output.as_ref(), json_line(&report).as_bytes())?;
    let units = gwo_keys::clip::units::Units::resolve(config.units, &clip.skeleton, clip.unit);
    Ok(match limits.broken(&report, &units) {
        Some(why) => {
            super::say(&format!("gwo-keys: over threshold: {why}"));
            EXIT_OVER_THRESHOLD
        }
        None => 0,
    })
}
