//! The JSON result of one extraction (schema documented in README.md).
//!
//! Field order is the struct's; optional fields are omitted when absent. The
//! error, error_max and fitness come from the direct reconstruction in
//! [`crate::interpolate`], not from the prefix sums the search used.

use serde::Serialize;
use serde_json::{Map, Value};

use crate::bvh::Clip;
use crate::interpolate::{Interpolation, keyed_position_error, squared_error};
use crate::method::Selection;
use crate::objective::{Measure, Objective};

/// One file's keyframes and their quality.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Report {
    /// Input path as given.
    pub file: String,
    /// Number of frames N (data rows).
    pub frames: usize,
    /// Channels per frame.
    pub channels: usize,
    /// Seconds per frame.
    pub frame_time: f64,
    /// Method name (`gwo`, `optimal`).
    pub method: String,
    /// Every knob of the method.
    pub params: Map<String, Value>,
    /// Sorted 0-based key frame indices.
    pub keyframes: Vec<usize>,
    /// Number of keys.
    pub count: usize,
    /// count / frames (eq. 10).
    pub compression: f64,
    /// E (eq. 12).
    pub error: f64,
    /// Emax (eq. 11).
    pub error_max: f64,
    /// f (eq. 9).
    pub fitness: f64,
    /// The error E measures: `channels` (the paper) or `positions`.
    pub metric: String,
    /// The longest allowed distance between consecutive keys, when limited (`--max-gap`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_gap: Option<usize>,
    /// How frames between keys are rebuilt for the position figures (and the positions metric).
    pub interp: String,
    /// RMS joint displacement over all frames and points (joints and End Sites), file units.
    pub position_rmse: f64,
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
    pub range: Option<[usize; 2]>,
    /// Whether rotation channels were unwrapped (`--unwrap`).
    pub unwrap: bool,
    /// Euler-angle wraps (steps over 180 degrees) in the rotation channels extracted from.
    pub wraps: usize,
    /// Frames that had to be keys (`--lock`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub locks: Option<Vec<usize>>,
    /// The largest per-frame error allowed (`--tolerance`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<f64>,
    /// The largest per-frame error of these keys: the channel error vector's
    /// length, or with `--metric positions` the largest joint displacement.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_error: Option<f64>,
    /// Frame of `max_error`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_error_frame: Option<usize>,
    /// With `--levels`: the exact least E for every key count.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub levels: Option<Vec<Level>>,
    /// With `--levels`: the suggested count, at the knee of the error curve.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub knee: Option<usize>,
    /// Loader and method warnings.
    pub warnings: Vec<String>,
    /// Wall time of the method, in milliseconds (not loading, not `--gap`).
    pub elapsed_ms: f64,
    /// gwo-keys version.
    pub version: String,
}

/// One row of `--levels`.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Level {
    /// Number of keys.
    pub count: usize,
    /// The least E with that many keys (exact).
    pub error: f64,
    /// f of eq. (9) for that count and error.
    pub fitness: f64,
}

/// Where the reconstruction strays furthest from the original.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct PositionMax {
    /// Displacement, file units.
    pub distance: f64,
    /// Frame where it happens.
    pub frame: usize,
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

/// Measures `keys` on the clip's motion by direct interpolation, in the
/// objective's metric (channels, or joint positions rebuilt as it rebuilds them).
pub fn measure(clip: &Clip, objective: &Objective, keys: &[usize]) -> Measured {
    let motion = &clip.motion;
    let n = motion.frames();
    let summed = |keys: &[usize]| match objective.costs().measure() {
        Measure::Channels(_) => squared_error(motion, keys),
        Measure::Positions(p) => {
            keyed_position_error(motion, &clip.skeleton, keys, p.interp()).mean_sum_sq * n as f64
        }
    };
    let error = summed(keys) / n as f64;
    let error_max = if n >= 2 {
        summed(&[0, n - 1]) / n as f64
    } else {
        0.0
    };
    // The same rule as the objective: a (numerically) zero Emax drops the error term.
    let normalised = if objective.is_linear() {
        0.0
    } else {
        error / error_max
    };
    let weight = objective.weight();
    Measured {
        error,
        error_max,
        fitness: weight * normalised + (1.0 - weight) * keys.len() as f64 / n as f64,
    }
}

impl Report {
    /// Assembles the report for `selection` on `clip`.
    pub fn new(
        clip: &Clip,
        objective: &Objective,
        method: &str,
        params: Map<String, Value>,
        selection: &Selection,
        elapsed_ms: f64,
        interp: Interpolation,
    ) -> Self {
        let m = measure(clip, objective, &selection.keys);
        let pos = keyed_position_error(&clip.motion, &clip.skeleton, &selection.keys, interp);
        let frames = clip.motion.frames();
        Report {
            file: clip.path.display().to_string(),
            frames,
            channels: clip.motion.channels(),
            frame_time: clip.frame_time,
            method: method.to_string(),
            params,
            keyframes: selection.keys.clone(),
            count: selection.keys.len(),
            compression: selection.keys.len() as f64 / frames as f64,
            error: m.error,
            error_max: m.error_max,
            fitness: m.fitness,
            metric: objective.costs().metric().to_string(),
            max_gap: Some(objective.costs().max_gap()).filter(|&g| g != usize::MAX),
            interp: interp.name().to_string(),
            position_rmse: pos.rmse,
            position_max: PositionMax {
                distance: pos.max,
                frame: pos.max_frame,
                joint: pos.max_point,
            },
            evaluations: selection.evaluations,
            optimal_fitness: None,
            optimality_gap: None,
            range: None,
            unwrap: false,
            wraps: 0,
            locks: None,
            tolerance: None,
            max_error: None,
            max_error_frame: None,
            levels: None,
            knee: None,
            warnings: clip.warnings.clone(),
            elapsed_ms: (elapsed_ms * 1e3).round() / 1e3,
            version: crate::VERSION.to_string(),
        }
    }

    /// Records the exact optimum's fitness and this result's gap to it.
    pub fn set_optimum(&mut self, optimal_fitness: f64) {
        self.optimal_fitness = Some(optimal_fitness);
        self.optimality_gap = Some(if optimal_fitness > 0.0 {
            self.fitness / optimal_fitness - 1.0
        } else {
            0.0
        });
    }
}
