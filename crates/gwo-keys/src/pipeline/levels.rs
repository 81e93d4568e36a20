//! `--levels`: the exact least error for every key count, and the knee of
//! that curve, the count it suggests.

use crate::cost::objective::Objective;
use crate::pipeline::outcome::{Level, Levels};

/// A new key lowering the least error by less than this share of the least
/// two-key error is past the knee.
pub const KNEE_GAIN: f64 = 0.01;

/// The rows of `--levels`: the least E for every count from 2 (or the locked
/// minimum) to `max`, from the exact solver, and the [`knee`].
pub fn table(objective: &Objective, max: usize) -> Levels {
    let errors = crate::solve::optimal::minimum_errors_up_to(objective, max);
    let rows: Vec<Level> = errors
        .iter()
        .enumerate()
        .filter(|(_, e)| e.is_finite())
        .map(|(count, &error)| Level {
            count,
            error,
            fitness: objective.fitness_of(count, error),
            rmse_cm: None,
        })
        .collect();
    let mut notes = Vec::new();
    let n = objective.frames();
    if let Some(first) = rows.first()
        && first.count > 2.min(n)
    {
        notes.push(format!(
            "--levels: counts below {} cannot keep every gap within the gap limit or every locked frame a key; left out",
            first.count
        ));
    } else if rows.is_empty() {
        notes.push(format!(
            "--levels: no count up to {max} keeps every gap within the gap limit; give a larger MAX or --max-gap"
        ));
    }
    let knee = knee(&rows);
    if knee.is_none() && rows.len() >= 2 && rows[0].error > 0.0 {
        notes.push(format!(
            "--levels: every key up to {} still lowers the error by more than {}% of the \
             two-key error; give a larger MAX to find the knee",
            rows[rows.len() - 1].count,
            KNEE_GAIN * 100.0
        ));
    }
    Levels { rows, knee, notes }
}

/// The knee of the least-error curve: the smallest count after which one
/// more key lowers the least error by less than [`KNEE_GAIN`] of the error
/// of the fewest keys. It depends on the curve alone, not on how far the
/// table goes (`None` when the table ends before it).
pub fn knee(rows: &[Level]) -> Option<usize> {
    let first = rows.first()?;
    if first.error <= 0.0 {
        return Some(first.count);
    }
    rows.windows(2)
        .find(|w| w[0].error - w[1].error < KNEE_GAIN * first.error)
        .map(|w| w[0].count)
}
