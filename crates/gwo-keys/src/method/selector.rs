//! What every selection method implements and sees: the [`Selector`]
//! trait, the [`Problem`] it is given and the [`Selection`] it returns, and
//! small helpers the methods share.

use serde_json::{Map, Value, json};

use crate::clip::motion::Motion;
use crate::clip::skeleton::Skeleton;
use crate::cost::objective::Objective;
use crate::error::{Error, Result};
use crate::solve::optimal;

/// Everything a method may look at.
#[derive(Debug, Clone, Copy)]
pub struct Problem<'a> {
    /// One row of channel values per frame.
    pub motion: &'a Motion,
    /// The joint hierarchy, when the motion came from a BVH file.
    pub skeleton: Option<&'a Skeleton>,
    /// The fitness and its segment costs.
    pub objective: &'a Objective,
}

impl<'a> Problem<'a> {
    /// A problem without a skeleton (channel-space methods only).
    pub fn new(motion: &'a Motion, objective: &'a Objective) -> Self {
        Problem {
            motion,
            skeleton: None,
            objective,
        }
    }

    /// A problem with the clip's skeleton.
    pub fn with_skeleton(
        motion: &'a Motion,
        skeleton: &'a Skeleton,
        objective: &'a Objective,
    ) -> Self {
        Problem {
            motion,
            skeleton: Some(skeleton),
            objective,
        }
    }

    /// Number of frames N.
    pub fn frames(&self) -> usize {
        self.motion.frames()
    }
}

/// Adds the objective's locked frames (`--lock`) to a candidate key set, so
/// that the population-based methods only ever score sets that honour them.
pub(crate) fn lock_in(objective: &Objective, keys: &mut Vec<usize>) {
    if let Some(locks) = objective.costs().locks() {
        let (merged, added) = locks.merge(keys);
        if added > 0 {
            *keys = merged;
        }
    }
}

/// What a method returns besides the keys.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Selection {
    /// Sorted 0-based frame indices, first and last frame included.
    pub keys: Vec<usize>,
    /// Number of fitness evaluations spent (0 for direct methods).
    pub evaluations: u64,
    /// Iterations run (0 for direct methods).
    pub iterations: u64,
    /// Things the user should know about this result (e.g. a count not hit exactly).
    pub notes: Vec<String>,
}

impl Selection {
    /// A selection of `keys` with no search statistics.
    pub fn direct(keys: Vec<usize>) -> Self {
        Selection {
            keys,
            ..Selection::default()
        }
    }
}

/// A keyframe selection method.
pub trait Selector: Sync {
    /// The name used by `--method` and in reports.
    fn name(&self) -> &'static str;

    /// Every knob of the method, as recorded under `params` in the report.
    fn params(&self) -> serde_json::Map<String, serde_json::Value>;

    /// Chooses keys for `problem`.
    fn select(&self, problem: &Problem<'_>) -> Result<Selection>;
}

/// The key count a count-driven method uses: `count` when given (checked
/// against the clip), else the count of the exact fitness optimum.
pub fn resolve_count(problem: &Problem<'_>, count: Option<usize>) -> Result<usize> {
    let n = problem.frames();
    match count {
        Some(k) => {
            let lowest = n.min(2);
            if k < lowest || k > n {
                return Err(Error::Config(format!(
                    "--count must be between {lowest} and {n} for a clip of {n} frames, got {k}"
                )));
            }
            Ok(k)
        }
        None => Ok(optimal::minimum_fitness_keys(problem.objective).len()),
    }
}

/// Turns chosen interior frames into a sorted key list with both ends.
pub(crate) fn with_ends(frames: usize, mut inner: Vec<usize>) -> Vec<usize> {
    if frames == 0 {
        return Vec::new();
    }
    inner.push(0);
    inner.push(frames - 1);
    inner.sort_unstable();
    inner.dedup();
    inner
}

/// The `params` of a method driven by a key count: the count asked for
/// (`null` when it takes the exact optimum's).
pub(crate) fn count_params(count: Option<usize>) -> Map<String, Value> {
    let mut params = Map::new();
    params.insert("count".into(), json!(count));
    params
}
