//! The report: the JSON an extraction is written down as (its schema is
//! docs/report.md), built from the pipeline's typed
//! [`crate::pipeline::measure::Extraction`], with its optional
//! parts (a glTF file written) composed in. Stored keys are read back from
//! it by [`stored`]; [`score`] measures them again.
//!
//! Field order is the struct's; optional fields are omitted when absent.
//! Every name and unit a person reads is spelled here: the pipeline's
//! result is typed.

pub mod advice;
pub mod score;
pub mod stored;

use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

use crate::clip::Clip;
use crate::clip::prepare::FileFrame;
use crate::cost::per_channel::ChannelKeys;
use crate::error::Result;
use crate::pipeline::config::ExtractConfig;
use crate::pipeline::measure::Extraction;
use crate::pipeline::outcome::Chooser;
pub use crate::pipeline::outcome::Level;
use crate::vocabulary::{Interpolation, Metric};

/// The version of the report's schema. 1: the fields of docs/report.md.
pub const SCHEMA: u32 = 1;

/// The schema of a report that names none.
fn first_schema() -> u32 {
    1
}

/// Runs the extraction of `clip` as `config` says and writes it down.
///
/// The clip is first prepared (range, T-pose lead-in, unwrapping; see
/// [`crate::clip::prepare`]); the method works on that sub-clip, and the
/// report's frame indices are the file's.
pub fn extract(clip: &Clip, config: &ExtractConfig) -> Result<Report> {
    Ok(Report::new(&crate::pipeline::run(clip, config)?))
}

/// One file's keyframes and their quality.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Report {
    /// Input path as given; a path that is not UTF-8 percent-escaped, with
    /// `file_escaped` set (see [`crate::io::escape::path_text`]).
    pub file: String,
    /// True when `file` is the percent-escaped form of a path that is not
    /// UTF-8; omitted (false) for every other path.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub file_escaped: bool,
    /// Frames in the file (data rows).
    pub frames: usize,
    /// Frames extracted from: `range`'s length, or `frames` for the whole clip.
    pub range_frames: usize,
    /// Channels per frame.
    pub channels: usize,
    /// Seconds per frame.
    pub frame_time: f64,
    /// Method name (`gwo`, `optimal`).
    pub method: String,
    /// Every knob of the method.
    pub params: Map<String, Value>,
    /// Sorted 0-based key frame indices (the file's).
    pub keyframes: Vec<FileFrame>,
    /// Number of keys.
    pub count: usize,
    /// count / range_frames (eq. 10, over the frames extracted from); with
    /// `--per-channel`, key_points / (range_frames x channels).
    pub compression: f64,
    /// Values stored: one per key and channel (count x channels for whole-pose keys).
    pub key_points: usize,
    /// With `--per-channel`: the keys of every group of channels (file frames);
    /// `keyframes` is then their union.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub channel_keys: Option<ChannelKeys>,
    /// With `--per-channel`, the channel metric, straight lines and a count
    /// of points: a lower bound on E for any key set of that many points (E
    /// itself when the answer is exact).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error_bound: Option<f64>,
    /// E (eq. 12).
    pub error: f64,
    /// Emax (eq. 11).
    pub error_max: f64,
    /// f (eq. 9).
    pub fitness: f64,
    /// The weight `l` of eq. (9).
    pub weight: f64,
    /// The error E measures: `channels` (the paper) or `positions`.
    pub metric: String,
    /// The longest allowed distance between consecutive keys, when limited (`--max-gap`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_gap: Option<usize>,
    /// How frames between keys are rebuilt for the position figures (and the positions metric).
    pub interp: String,
    /// The clip's unit of length (`m`, `cm`, `mm`, `in`, `cmu`), from `--units`.
    pub units: String,
    /// Metres in one file unit.
    pub metres_per_unit: f64,
    /// Whether the unit was guessed from the skeleton's standing height (`--units auto`).
    pub units_guessed: bool,
    /// The skeleton's standing height (its rest pose's longest span), metres.
    pub height_m: f64,
    /// RMS joint displacement over all frames and points (joints and End Sites), file units.
    pub position_rmse: f64,
    /// `position_rmse` in centimetres.
    pub position_rmse_cm: f64,
    /// The largest single joint displacement.
    pub position_max: PositionMax,
    /// Fitness evaluations of whole key sets by the method (the pack's;
    /// refinement moves are not counted).
    pub evaluations: u64,
    /// Exact minimum fitness, with `--gap`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub optimal_fitness: Option<f64>,
    /// fitness / optimal_fitness - 1, with `--gap`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub optimality_gap: Option<f64>,
    /// First and last file frame extracted from (`--range`, `--skip-tpose`), when not the whole clip.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub range: Option<[FileFrame; 2]>,
    /// `continuous` (the default: wraps and flips repaired) or `raw` (`--raw-angles`).
    pub angles: String,
    /// Frames where continuous angles repaired a wrap or a gimbal flip.
    pub euler_fixes: usize,
    /// Euler-angle wraps (steps over 180 degrees) in the file's rotation channels extracted from.
    pub wraps: usize,
    /// Frames that had to be keys (`--lock`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub locks: Option<Vec<FileFrame>>,
    /// The largest per-frame error allowed (`--tolerance`), file units.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<f64>,
    /// With the positions metric: `tolerance` in centimetres.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tolerance_cm: Option<f64>,
    /// The largest per-frame error of these keys: the channel error vector's
    /// length, or with `--metric positions` the largest joint displacement.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_error: Option<f64>,
    /// With the positions metric: `max_error` in centimetres.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_error_cm: Option<f64>,
    /// Frame of `max_error`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_error_frame: Option<FileFrame>,
    /// With `--levels`: the exact least E for every key count.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub levels: Option<Vec<Level>>,
    /// With `--levels`: the suggested count, at the knee of the error curve.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub knee: Option<usize>,
    /// Loader and method warnings.
    pub warnings: Vec<String>,
    /// Wall time of building the search objective and selecting, in
    /// milliseconds (not loading, `--gap` or `--levels`); left out with `--stable`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub elapsed_ms: Option<f64>,
    /// gwo-keys version.
    pub version: String,
    /// The version of this schema ([`SCHEMA`]), after `version` so that
    /// every field before it reads as before; reports written before the
    /// field existed have none, and read as version 1.
    #[serde(default = "first_schema")]
    pub schema: u32,
    /// The glTF file written with `--gltf`, when one was.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gltf: Option<GltfWritten>,
}

/// Where the reconstruction strays furthest from the original.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct PositionMax {
    /// Displacement, file units.
    pub distance: f64,
    /// Displacement, centimetres.
    pub distance_cm: f64,
    /// Frame where it happens.
    pub frame: FileFrame,
    /// Joint (or `<joint> End Site`) that moves furthest.
    pub joint: String,
}

impl Report {
    /// The report of `extraction`, with no optional part written.
    pub fn new(x: &Extraction) -> Report {
        let units = &x.units;
        let positions = x.metric == Metric::Positions;
        let (file, file_escaped) = crate::io::escape::path_text(x.path.as_os_str());
        let (largest, at) = x.largest;
        Report {
            file: file.into_owned(),
            file_escaped,
            frames: x.frames,
            range_frames: x.span.frames(),
            channels: x.channels,
            frame_time: x.frame_time,
            method: match x.chooser {
                Chooser::Method(m) => m.name(),
                Chooser::PerChannel => "per-channel",
                Chooser::Stored => "stored",
            }
            .to_string(),
            params: x.params.clone(),
            keyframes: x.keys.clone(),
            count: x.keys.len(),
            compression: x.compression,
            key_points: x.key_points,
            channel_keys: x.channel_keys.clone(),
            error_bound: x.error_bound,
            error: x.quality.error,
            error_max: x.quality.error_max,
            fitness: x.quality.fitness,
            weight: x.weight,
            metric: x.metric.name().to_string(),
            max_gap: x.max_gap,
            interp: x.interp.name().to_string(),
            units: units.unit.name().to_string(),
            metres_per_unit: units.metres_per_unit(),
            units_guessed: units.guessed,
            height_m: units.height_m(),
            position_rmse: x.positions.rmse,
            position_rmse_cm: units.cm(x.positions.rmse),
            position_max: PositionMax {
                distance: x.positions.max,
                distance_cm: units.cm(x.positions.max),
                frame: x.span.to_file(x.positions.max_frame),
                joint: x.positions.max_point.clone(),
            },
            evaluations: x.evaluations,
            optimal_fitness: x.optimum,
            optimality_gap: x.optimum.map(|best| {
                if best > 0.0 {
                    x.quality.fitness / best - 1.0
                } else {
                    0.0
                }
            }),
            range: (!x.span.is_whole(x.frames)).then_some([x.span.start, x.span.end]),
            angles: if x.raw_angles {
                RAW_ANGLES
            } else {
                "continuous"
            }
            .to_string(),
            euler_fixes: x.euler_fixes,
            wraps: x.wraps,
            locks: (!x.locks.is_empty()).then(|| x.locks.clone()),
            tolerance: x.tolerance,
            tolerance_cm: x.tolerance.filter(|_| positions).map(|t| units.cm(t)),
            max_error: Some(largest),
            max_error_cm: positions.then(|| units.cm(largest)),
            max_error_frame: Some(at),
            levels: x.levels.clone(),
            knee: x.knee,
            warnings: x.warnings.clone(),
            elapsed_ms: x.elapsed_ms.map(|ms| (ms * 1e3).round() / 1e3),
            version: crate::VERSION.to_string(),
            schema: SCHEMA,
            gltf: None,
        }
    }

    /// This report with the glTF file written beside it, when one was.
    pub fn with_gltf(self, written: Option<GltfWritten>) -> Report {
        Report {
            gltf: written,
            ..self
        }
    }

    /// The key frames as plain indices.
    pub fn key_indices(&self) -> Vec<usize> {
        self.keyframes.iter().map(|f| f.0).collect()
    }

    /// The interpolation the report names (linear for a name this version
    /// does not know).
    pub fn interpolation(&self) -> Interpolation {
        Interpolation::parse(&self.interp).unwrap_or(Interpolation::Linear)
    }

    /// Whether the keys were measured on the file's angles as written.
    pub fn raw_angles(&self) -> bool {
        self.angles == RAW_ANGLES
    }
}

/// The `angles` of a report whose angles were kept as written.
const RAW_ANGLES: &str = "raw";

/// A glTF file written, as reports tell it.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct GltfWritten {
    /// Where it was written.
    pub path: String,
    /// Its size.
    pub bytes: u64,
    /// Frames it holds poses of.
    pub frames: usize,
    /// The unit its lengths were taken to be in (`m`, `cm`, `mm`, `in`, `cmu`).
    pub units: String,
    /// The scale applied to every length: metres in one file unit.
    pub metres_per_unit: f64,
    /// Whether the file holds every frame of the rebuild instead of the key
    /// poses (a cubic or per-channel rebuild, which glTF's LINEAR between
    /// key poses would not play; see `gltf::playback`).
    pub resampled: bool,
    /// Whether each sampler holds its own keys: per-channel keys whose
    /// groups are glTF tracks (with slerp); omitted (false) otherwise.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub per_track: bool,
    /// With `per_track`: the keys stored over every sampler.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sampler_keys: Option<usize>,
}
