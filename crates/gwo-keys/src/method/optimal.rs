//! `optimal`: the exact optimum of the same fitness, or with a count the
//! key set of least error, as a method ([`crate::solve::optimal`] solves it).

use serde_json::{Map, Value};

use super::{Problem, Selection, Selector, count_params};
use crate::error::Result;
use crate::solve::optimal::{minimum_error_keys, minimum_fitness_keys};

/// The exact solver: minimum fitness, or minimum error with exactly `count` keys.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Optimal {
    /// Exactly this many keys, minimising E; `None` minimises the fitness.
    pub count: Option<usize>,
}

impl Selector for Optimal {
    fn name(&self) -> &'static str {
        "optimal"
    }

    fn params(&self) -> Map<String, Value> {
        count_params(self.count)
    }

    fn select(&self, problem: &Problem<'_>) -> Result<Selection> {
        problem.objective.costs().check_exact_size()?;
        let keys = match self.count {
            None => minimum_fitness_keys(problem.objective),
            Some(count) => minimum_error_keys(problem.objective, count)?,
        };
        Ok(Selection::direct(keys))
    }
}
