//! Keyframe selection methods behind one trait, so that a report (and later
//! `compare`) treats them alike.
//!
//! A method sees only the [`Objective`] (the clip's segment costs and the
//! weight) and returns sorted key indices that include the first and last
//! frame.

pub mod gwo;
pub mod optimal;

use crate::error::Result;
use crate::objective::Objective;

/// What a method returns besides the keys.
#[derive(Debug, Clone, PartialEq)]
pub struct Selection {
    /// Sorted 0-based frame indices, first and last frame included.
    pub keys: Vec<usize>,
    /// Number of fitness evaluations spent (0 for direct methods).
    pub evaluations: u64,
    /// Iterations run (0 for direct methods).
    pub iterations: u64,
}

/// A keyframe selection method.
pub trait Selector {
    /// The name used by `--method` and in reports.
    fn name(&self) -> &'static str;

    /// Every knob of the method, as recorded under `params` in the report.
    fn params(&self) -> serde_json::Map<String, serde_json::Value>;

    /// Chooses keys for the clip described by `objective`.
    fn select(&self, objective: &Objective) -> Result<Selection>;
}

/// The trivial answers every method shares: N = 1 gives [0], N = 2 gives [0, 1].
pub(crate) fn trivial_keys(frames: usize) -> Option<Vec<usize>> {
    match frames {
        0 => Some(Vec::new()),
        1 => Some(vec![0]),
        2 => Some(vec![0, 1]),
        _ => None,
    }
}
