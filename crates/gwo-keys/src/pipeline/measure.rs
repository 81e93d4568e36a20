//! The measuring stage: every figure of the chosen keys, measured directly
//! on the sub-clip (not from the prefix sums the search used), gathered into
//! the typed [`Extraction`] that [`crate::report`] writes down.

use std::path::PathBuf;

use serde_json::{Map, Value};

use crate::clip::Clip;
use crate::clip::prepare::{FileFrame, Span};
use crate::clip::units::Units;
use crate::cost::Backend;
use crate::cost::interpolate::{
    PositionError, keyed_position_error, largest_frame_error, position_error, squared_error,
};
use crate::cost::objective::Objective;
use crate::cost::per_channel::ChannelKeys;
use crate::pipeline::outcome::{Chooser, Level, Outcome};
use crate::pipeline::plan::{Goal, Plan};
use crate::vocabulary::{Interpolation, Metric};

/// The quality figures of a key set, measured directly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quality {
    /// E.
    pub error: f64,
    /// Emax.
    pub error_max: f64,
    /// f.
    pub fitness: f64,
}

impl Quality {
    /// E and Emax with the fitness they give (eq. 9) when `stored` of `of`
    /// are kept (keys of frames, or key points of values). A (numerically)
    /// zero Emax drops the error term, as in the objective.
    fn new(objective: &Objective, error: f64, error_max: f64, stored: f64, of: f64) -> Quality {
        let normalised = if objective.is_linear() {
            0.0
        } else {
            error / error_max
        };
        let weight = objective.weight();
        Quality {
            error,
            error_max,
            fitness: weight * normalised + (1.0 - weight) * stored / of,
        }
    }
}

/// Measures whole-pose `keys` on the clip's motion by direct interpolation,
/// in the objective's metric: channels (rebuilt linearly, or by the cubic
/// with `interp` cubic), or joint positions rebuilt with `interp`.
pub fn measure_keys(
    clip: &Clip,
    objective: &Objective,
    interp: Interpolation,
    keys: &[usize],
) -> Quality {
    let motion = &clip.motion;
    let n = motion.frames();
    let summed = |keys: &[usize]| match objective.costs().backend() {
        Backend::Channels(_) if interp == Interpolation::Cubic => {
            crate::cost::cubic::CubicCosts::channels(motion).total(keys)
        }
        Backend::Channels(_) => squared_error(motion, keys),
        // A surrogate measures as the true costs it stands in for.
        Backend::Positions(_) | Backend::Chord(_) => {
            keyed_position_error(motion, &clip.skeleton, keys, interp).mean_sum_sq * n as f64
        }
    };
    let error = summed(keys) / n as f64;
    let error_max = if n >= 2 {
        summed(&[0, n - 1]) / n as f64
    } else {
        0.0
    };
    Quality::new(objective, error, error_max, keys.len() as f64, n as f64)
}

/// One extraction, measured: what was asked, what was chosen and how good
/// it is, typed. Frame indices are the file's.
#[derive(Debug, Clone)]
pub struct Extraction {
    /// The clip's file, as given.
    pub path: PathBuf,
    /// Frames in the file.
    pub frames: usize,
    /// The frames extracted from.
    pub span: Span,
    /// Channels per frame.
    pub channels: usize,
    /// Seconds per frame.
    pub frame_time: f64,
    /// Who chose the keys.
    pub chooser: Chooser,
    /// Every knob of the method that chose them (none for the others).
    pub params: Map<String, Value>,
    /// The key frames, sorted.
    pub keys: Vec<FileFrame>,
    /// Per-channel keys, by group (their union is `keys`).
    pub channel_keys: Option<ChannelKeys>,
    /// Values stored: one per key and channel.
    pub key_points: usize,
    /// What was stored, as a share of what the frames extracted from hold.
    pub compression: f64,
    /// With per-channel keys on straight lines and the channel metric: a
    /// lower bound on E for any key set of that many points.
    pub error_bound: Option<f64>,
    /// E, Emax and f.
    pub quality: Quality,
    /// The weight `l` of eq. (9).
    pub weight: f64,
    /// The error E measures.
    pub metric: Metric,
    /// The gap limit of the measuring objective, when it has one.
    pub max_gap: Option<usize>,
    /// How frames between keys are rebuilt.
    pub interp: Interpolation,
    /// The clip's unit of length.
    pub units: Units,
    /// The joint-position error of the rebuild (its frame a sub-clip index).
    pub positions: PositionError,
    /// Fitness evaluations by the method.
    pub evaluations: u64,
    /// The exact optimum's fitness (`--gap`).
    pub optimum: Option<f64>,
    /// Whether the file's angles were kept as written (`--raw-angles`).
    pub raw_angles: bool,
    /// Frames where continuous angles repaired a wrap or a gimbal flip.
    pub euler_fixes: usize,
    /// Euler-angle wraps in the rotation channels extracted from.
    pub wraps: usize,
    /// Frames that had to be keys.
    pub locks: Vec<FileFrame>,
    /// The largest per-frame error allowed (`--tolerance`), file units.
    pub tolerance: Option<f64>,
    /// The largest per-frame error of the keys, and where.
    pub largest: (f64, FileFrame),
    /// The `--levels` rows (with centimetres in the positions metric).
    pub levels: Option<Vec<Level>>,
    /// The suggested count of `--levels`.
    pub knee: Option<usize>,
    /// Loader, preparation, method and measuring warnings, in that order.
    pub warnings: Vec<String>,
    /// Wall time of building the search objective and selecting (none with
    /// `--stable`, or for stored keys), ms.
    pub elapsed_ms: Option<f64>,
}

/// The figures of `outcome` on `plan`, measured directly on the sub-clip.
pub fn measure(plan: &Plan<'_>, outcome: &Outcome) -> Extraction {
    let clip = plan.sub_clip();
    let span = plan.span();
    let objective = &plan.objective;
    let keys = &outcome.selection.keys;
    let channels = clip.motion.channels();
    let range_frames = span.frames();
    let (quality, positions, (largest, at), key_points, compression) = match &outcome.channel_keys {
        Some(ck) => {
            let (quality, positions, largest) = measure_per_channel(plan, ck);
            let points = ck.key_points();
            let share = points as f64 / (range_frames * channels) as f64;
            (quality, positions, largest, points, share)
        }
        None => {
            let positions = keyed_position_error(&clip.motion, &clip.skeleton, keys, plan.interp);
            let largest = match plan.interp {
                Interpolation::Cubic if plan.metric == Metric::Positions => {
                    (positions.max, positions.max_frame)
                }
                Interpolation::Cubic => {
                    crate::cost::cubic::CubicCosts::channels(&clip.motion).worst(keys)
                }
                _ => objective.costs().largest_frame_error(keys),
            };
            let quality = measure_keys(clip, objective, plan.interp, keys);
            let share = keys.len() as f64 / range_frames as f64;
            (quality, positions, largest, keys.len() * channels, share)
        }
    };
    let mut warnings = plan.warnings.clone();
    warnings.extend(outcome.selection.notes.iter().cloned());
    warnings.extend(gap_warning(plan, keys));
    let points = crate::clip::kinematics::point_names(&clip.skeleton)
        .len()
        .max(1) as f64;
    let (levels, knee) = match &outcome.levels {
        Some(l) => {
            warnings.extend(l.notes.iter().cloned());
            let rows = l
                .rows
                .iter()
                .map(|r| Level {
                    rmse_cm: (plan.metric == Metric::Positions)
                        .then(|| plan.units.cm((r.error / points).sqrt())),
                    ..r.clone()
                })
                .collect();
            (Some(rows), l.knee)
        }
        None => (None, None),
    };
    let params = match outcome.chooser {
        Chooser::Method(method) => method.build(&plan.settings, plan.count()).params(),
        Chooser::PerChannel | Chooser::Stored => Map::new(),
    };
    let elapsed_ms = match outcome.chooser {
        _ if plan.stable => None,
        Chooser::Stored => None,
        Chooser::Method(_) | Chooser::PerChannel => Some(outcome.elapsed_ms),
    };
    Extraction {
        path: plan.clip.path.clone(),
        frames: plan.clip.motion.frames(),
        span,
        channels,
        frame_time: clip.frame_time,
        chooser: outcome.chooser,
        params,
        keys: keys.iter().map(|&k| span.to_file(k)).collect(),
        channel_keys: outcome
            .channel_keys
            .as_ref()
            .map(|ck| ck.shifted(span.start.0)),
        key_points,
        compression,
        error_bound: outcome.error_bound,
        quality,
        weight: objective.weight(),
        metric: plan.metric,
        max_gap: limit(objective),
        interp: plan.interp,
        units: plan.units.clone(),
        positions,
        evaluations: outcome.selection.evaluations,
        optimum: outcome.optimum,
        raw_angles: plan.prepared.raw_angles,
        euler_fixes: plan.prepared.euler_fixes,
        wraps: plan.prepared.wraps,
        locks: plan.locks.clone(),
        tolerance: match plan.goal {
            Goal::Tolerance(t) => Some(t),
            _ => None,
        },
        largest: (largest, span.to_file(at)),
        levels,
        knee,
        warnings,
        elapsed_ms,
    }
}

impl Extraction {
    /// The key frames as plain indices.
    pub fn key_indices(&self) -> Vec<usize> {
        self.keys.iter().map(|f| f.0).collect()
    }
}

/// E, Emax and f, the joint-position error and the largest frame error of
/// per-channel keys, measured on their rebuild (f counts key points over
/// frames x channels).
fn measure_per_channel(
    plan: &Plan<'_>,
    keys: &ChannelKeys,
) -> (Quality, PositionError, (f64, usize)) {
    let clip = plan.sub_clip();
    let (motion, skeleton) = (&clip.motion, &clip.skeleton);
    let n = motion.frames();
    let objective = &plan.objective;
    let rebuilt = keys.rebuild(motion, skeleton, plan.interp);
    let pos = position_error(motion, &rebuilt, skeleton);
    let error = match plan.metric {
        Metric::Positions => pos.mean_sum_sq,
        Metric::Channels => {
            motion
                .values()
                .iter()
                .zip(rebuilt.values())
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                / n as f64
        }
    };
    let error_max = if n >= 2 {
        measure_keys(clip, objective, plan.interp, &[0, n - 1]).error
    } else {
        0.0
    };
    // The joint-position figures already hold the largest displacement.
    let largest = match plan.metric {
        Metric::Positions => (pos.max, pos.max_frame),
        Metric::Channels => largest_frame_error(motion, &rebuilt, skeleton, Metric::Channels),
    };
    (
        Quality::new(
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
