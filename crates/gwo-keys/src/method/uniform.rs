//! `uniform`: K keys evenly spaced over the clip, the baseline every
//! keyframe method should beat.

use serde_json::{Map, Value};

use super::{Problem, Selection, Selector, count_params, resolve_count};
use crate::error::Result;

/// Evenly spaced keys.
#[derive(Debug, Clone, PartialEq)]
pub struct Uniform {
    /// Number of keys; `None` uses the exact optimum's count.
    pub count: Option<usize>,
}

/// K evenly spaced frames of N, first and last included (K <= N).
pub fn evenly_spaced(frames: usize, count: usize) -> Vec<usize> {
    match (frames, count) {
        (0, _) => Vec::new(),
        (_, 0 | 1) => vec![0],
        _ => (0..count)
            .map(|i| ((i * (frames - 1)) as f64 / (count - 1) as f64).round() as usize)
            .collect(),
    }
}

impl Selector for Uniform {
    fn name(&self) -> &'static str {
        "uniform"
    }

    fn params(&self) -> Map<String, Value> {
        count_params(self.count)
    }

    fn select(&self, problem: &Problem<'_>) -> Result<Selection> {
        let k = resolve_count(problem, self.count)?;
        Ok(Selection::direct(evenly_spaced(problem.frames(), k)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spacing_is_even_and_distinct() {
        assert_eq!(evenly_spaced(11, 3), vec![0, 5, 10]);
        assert_eq!(evenly_spaced(10, 4), vec![0, 3, 6, 9]);
        let all = evenly_spaced(7, 7);
        assert_eq!(all, (0..7).collect::<Vec<_>>());
        assert_eq!(evenly_spaced(1, 1), vec![0]);
    }
}
