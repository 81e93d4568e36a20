//! The JSON result of one extraction (its schema is docs/report.md), assembled
//! once from the plan and the outcome of selection.
//!
//! Field order is the struct's; optional fields are omitted when absent. The
//! error, error_max and fitness come from the direct reconstruction in
//! [`crate::cost::interpolate`], not from the prefix sums the search used.

pub mod score;
pub mod stored;

use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

use crate::clip::Clip;
use crate::clip::prepare::FileFrame;
use crate::cost::Measure;
use crate::cost::interpolate::{keyed_position_error, squared_error};
use crate::cost::objective::Objective;
use crate::cost::per_channel::ChannelKeys;
pub use crate::pipeline::outcome::Level;
use crate::pipeline::outcome::Outcome;
use crate::pipeline::plan::{Goal, Plan};
use crate::vocabulary::Interpolation;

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

/// The quality figures of a key set, measured directly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measured {
    /// E.
    pub error: f64,
    /// Emax.
    pub error_max: f64,
    /// f.
    pub fitness: f64,
}

impl Measured {
    /// E and Emax with the fitness they give (eq. 9) when `stored` of `of`
    /// are kept (keys of frames, or key points of values). A (numerically)
    /// zero Emax drops the error term, as in the objective.
    fn new(objective: &Objective, error: f64, error_max: f64, stored: f64, of: f64) -> Measured {
        let normalised = if objective.is_linear() {
            0.0
        } else {
            error / error_max
        };
        let weight = objective.weight();
        Measured {
            error,
            error_max,
            fitness: weight * normalised + (1.0 - weight) * stored / of,
        }
    }
}

/// Measures `keys` on the clip's motion by direct interpolation, in the
/// objective's metric: channels (rebuilt linearly, or by the cubic with
/// `interp` cubic), or joint positions rebuilt with `interp`.
pub fn measure(
    clip: &Clip,
    objective: &Objective,
    interp: Interpolation,
    keys: &[usize],
) -> Measured {
    let motion = &clip.motion;
    let n = motion.frames();
    let summed = |keys: &[usize]| match objective.costs().measure() {
        Measure::Channels(_) if interp == Interpolation::Cubic => {
            crate::cost::cubic::CubicCosts::channels(motion).total(keys)
        }
        Measure::Channels(_) => squared_error(motion, keys),
        // A surrogate measures as the true costs it stands in for.
        Measure::Positions(_) | Measure::Chord(_) => {
            keyed_position_error(motion, &clip.skeleton, keys, interp).mean_sum_sq * n as f64
        }
    };
    let error = summed(keys) / n as f64;
    let error_max = if n >= 2 {
        summed(&[0, n - 1]) / n as f64
    } else {
        0.0
    };
    Measured::new(objective, error, error_max, keys.len() as f64, n as f64)
}

/// E, Emax and f, the joint-position error and the largest frame error of
/// per-channel keys, measured on their rebuild (f counts key points over
/// frames x channels).
fn measure_per_channel(
    plan: &Plan<'_>,
    keys: &ChannelKeys,
) -> (
    Measured,
    crate::cost::interpolate::PositionError,
    (f64, usize),
) {
    let work = plan.work();
    let (motion, skeleton) = (&work.motion, &work.skeleton);
    let n = motion.frames();
    let objective = &plan.objective;
    let positions = objective.costs().metric() == "positions";
    let rebuilt = keys.rebuild(motion, skeleton, plan.interp);
    let pos = crate::cost::interpolate::position_error(motion, &rebuilt, skeleton);
    let error = if positions {
        pos.mean_sum_sq
    } else {
        motion
            .values()
            .iter()
            .zip(rebuilt.values())
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>()
            / n as f64
    };
    let error_max = if n >= 2 {
        measure(work, objective, plan.interp, &[0, n - 1]).error
    } else {
        0.0
    };
    // The joint-position figures already hold the largest displacement.
    let largest = if positions {
        (pos.max, pos.max_frame)
    } else {
        crate::pipeline::per_channel::largest_frame_error(motion, &rebuilt, skeleton, false)
    };
    (
        Measured::new(
            objective,
            error,
            error_max,
            keys.key_points() as f64,
            (n * motion.channels()) as f64,
        ),
        pos,
        largest,
    )
}

impl Report {
    /// The report of `outcome` on `plan`: every figure measured directly on
    /// the sub-clip (see [`measure`]), every frame index the file's.
    pub fn assemble(plan: &Plan<'_>, outcome: &Outcome) -> Report {
        let work = plan.work();
        let span = plan.span();
        let objective = &plan.objective;
        let keys = &outcome.selection.keys;
        let channels = work.motion.channels();
        let range_frames = span.frames();
        let (m, pos, (largest, at), key_points) = match &outcome.channel_keys {
            Some(ck) => {
                let per = measure_per_channel(plan, ck);
                (per.0, per.1, per.2, ck.key_points())
            }
            None => {
                let pos = keyed_position_error(&work.motion, &work.skeleton, keys, plan.interp);
                let largest = match plan.interp {
                    Interpolation::Cubic if objective.costs().metric() == "positions" => {
                        (pos.max, pos.max_frame)
                    }
                    Interpolation::Cubic => {
                        crate::cost::cubic::CubicCosts::channels(&work.motion).worst(keys)
                    }
                    _ => objective.costs().largest_frame_error(keys),
                };
                (
                    measure(work, objective, plan.interp, keys),
                    pos,
                    largest,
                    keys.len() * channels,
                )
            }
        };
        let mut warnings = plan.warnings.clone();
        warnings.extend(outcome.selection.notes.iter().cloned());
        warnings.extend(gap_warning(plan, keys));
        let units = &plan.units;
        let positions = objective.costs().metric() == "positions";
        let points = crate::clip::kinematics::point_names(&work.skeleton)
            .len()
            .max(1) as f64;
        let (levels, knee) = match &outcome.levels {
            Some(l) => {
                warnings.extend(l.notes.iter().cloned());
                let rows = l
                    .rows
                    .iter()
                    .map(|r| Level {
                        rmse_cm: positions.then(|| units.cm((r.error / points).sqrt())),
                        ..r.clone()
                    })
                    .collect();
                (Some(rows), l.knee)
            }
            None => (None, None),
        };
        let params = if plan.per_channel {
            Map::new()
        } else {
            plan.method.build(&plan.settings, plan.count()).params()
        };
        let (file, file_escaped) = crate::io::escape::path_text(plan.clip.path.as_os_str());
        Report {
            file: file.into_owned(),
            file_escaped,
            frames: plan.clip.motion.frames(),
            range_frames,
            channels: work.motion.channels(),
            frame_time: work.frame_time,
            method: if plan.per_channel {
                "per-channel".to_string()
            } else {
                plan.method.name().to_string()
            },
            params,
            keyframes: keys.iter().map(|&k| span.to_file(k)).collect(),
            count: keys.len(),
            compression: if outcome.channel_keys.is_some() {
                key_points as f64 / (range_frames * channels) as f64
            } else {
                keys.len() as f64 / range_frames as f64
            },
            key_points,
            channel_keys: outcome
                .channel_keys
                .as_ref()
                .map(|ck| ck.shifted(span.start.0)),
            error_bound: outcome.error_bound,
            error: m.error,
            error_max: m.error_max,
            fitness: m.fitness,
            weight: objective.weight(),
            metric: objective.costs().metric().to_string(),
            max_gap: limit(objective),
            interp: plan.interp.name().to_string(),
            units: units.unit.name().to_string(),
            metres_per_unit: units.metres_per_unit(),
            units_guessed: units.guessed,
            height_m: units.height_m(),
            position_rmse: pos.rmse,
            position_rmse_cm: units.cm(pos.rmse),
            position_max: PositionMax {
                distance: pos.max,
                distance_cm: units.cm(pos.max),
                frame: span.to_file(pos.max_frame),
                joint: pos.max_point,
            },
            evaluations: outcome.selection.evaluations,
            optimal_fitness: outcome.optimum,
            optimality_gap: outcome.optimum.map(|best| {
                if best > 0.0 {
                    m.fitness / best - 1.0
                } else {
                    0.0
                }
            }),
            range: (!span.is_whole(plan.clip.motion.frames())).then_some([span.start, span.end]),
            angles: if plan.prepared.raw_angles {
                "raw"
            } else {
                "continuous"
            }
            .to_string(),
            euler_fixes: plan.prepared.euler_fixes,
            wraps: plan.prepared.wraps,
            locks: (!plan.locks.is_empty()).then(|| plan.locks.clone()),
            tolerance: match plan.goal {
                Goal::Tolerance(t) => Some(t),
                _ => None,
            },
            tolerance_cm: match plan.goal {
                Goal::Tolerance(t) if positions => Some(units.cm(t)),
                _ => None,
            },
            max_error: Some(largest),
            max_error_cm: positions.then(|| units.cm(largest)),
            max_error_frame: Some(span.to_file(at)),
            levels,
            knee,
            warnings,
            elapsed_ms: (!plan.stable).then(|| (outcome.elapsed_ms * 1e3).round() / 1e3),
            version: crate::VERSION.to_string(),
            gltf: None,
        }
    }

    /// The key frames as plain indices.
    pub fn key_indices(&self) -> Vec<usize> {
        self.keyframes.iter().map(|f| f.0).collect()
    }
}

/// The objective's gap limit, when it has one.
fn limit(objective: &Objective) -> Option<usize> {
    Some(objective.costs().max_gap()).filter(|&g| g != usize::MAX)
}

/// A warning when the keys' widest gap reaches or passes the search limit.
fn gap_warning(plan: &Plan<'_>, keys: &[usize]) -> Option<String> {
    let limit = limit(&plan.objective)?;
    let widest = keys.windows(2).map(|w| w[1] - w[0]).max().unwrap_or(0);
    if widest > limit {
        Some(format!(
            "keys are {widest} frames apart, more than --max-gap {limit} allows; the method found no key set within it"
        ))
    } else if widest == limit && plan.gaps.from_user {
        Some(format!(
            "a gap between keys reached --max-gap {limit}; a larger gap may fit better"
        ))
    } else if widest == limit {
        Some(format!(
            "a gap between keys reached {limit} frames, the longest this method searches \
             with --metric positions; --max-gap G raises it (--method optimal needs no limit)"
        ))
    } else {
        None
    }
}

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
}
