//! The extract job for one clip, in three stages: [`Plan::resolve`] decides
//! everything from the clip and the config, [`run`] selects the keys on the
//! plan, and [`Report::assemble`] writes down what was chosen and how good
//! it is. [`extract`] is the three in a row.

use std::time::Instant;

use crate::clip::Clip;
use crate::error::Result;
use crate::method::MethodKind;
use crate::method::{Problem, Selection};
use crate::pipeline::plan::{Goal, Plan};
use crate::report::{Level, Report, measure};
use crate::solve::{refine, tolerance};
use crate::vocabulary::Interpolation;

pub use crate::pipeline::config::{ExtractConfig, Target};
pub use crate::pipeline::outcome::{Levels, Outcome};

/// Runs the configured method on `clip` and reports the keys.
///
/// The clip is first prepared (range, T-pose lead-in, unwrapping; see
/// [`crate::clip::prepare`]); the method works on that sub-clip, and the report's
/// frame indices are the file's.
pub fn extract(clip: &Clip, config: &ExtractConfig) -> Result<Report> {
    let plan = Plan::resolve(clip, config)?;
    let outcome = run(&plan)?;
    Ok(Report::assemble(&plan, &outcome))
}

/// Selects keys as `plan` says, and solves exactly for `--gap` and `--levels`.
pub fn run(plan: &Plan<'_>) -> Result<Outcome> {
    let start = Instant::now();
    if plan.per_channel {
        return crate::pipeline::per_channel::run(plan, start);
    }
    let work = plan.work();
    let problem = Problem::with_skeleton(&work.motion, &work.skeleton, plan.search_objective());
    let mut selection = match plan.goal {
        Goal::Tolerance(t) => within_tolerance(plan, &problem, t)?,
        Goal::Count(k) => select_counted(plan, &problem, Some(k))?,
        Goal::Fitness => select_counted(plan, &problem, None)?,
    };
    if plan.interp == Interpolation::Cubic {
        selection = for_cubic(plan, selection);
    }
    let elapsed_ms = plan.build_ms + start.elapsed().as_secs_f64() * 1e3;
    let optimum = match &plan.exact {
        None => None,
        // The exact optimum is over straight lines; there is none to compare under the cubic.
        Some(_) if plan.interp == Interpolation::Cubic => None,
        Some(exact) if plan.selection_is_optimal() => {
            Some(measure(work, exact, plan.interp, &selection.keys).fitness)
        }
        Some(exact) => {
            exact.costs().check_exact_size()?;
            let best = crate::solve::optimal::minimum_fitness_keys(exact);
            Some(measure(work, exact, plan.interp, &best).fitness)
        }
    };
    let levels = match &plan.levels {
        None => None,
        Some((max, objective)) => {
            objective.costs().check_exact_size()?;
            Some(levels_table(objective, *max))
        }
    };
    Ok(Outcome {
        selection,
        optimum,
        levels,
        elapsed_ms,
        channel_keys: None,
        error_bound: None,
    })
}

/// The keys of `selection` (chosen on the straight-line objective) polished
/// for the cubic rebuild ([`crate::cost::cubic`]), in the plan's metric, for its
/// goal: the fitness, a fixed count, or the fewest keys within the tolerance.
fn for_cubic(plan: &Plan<'_>, mut selection: Selection) -> Selection {
    use crate::cost::cubic::CubicCosts;
    use crate::solve::cubic;
    let work = plan.work();
    let objective = &plan.objective;
    let costs = if objective.costs().metric() == "positions" {
        CubicCosts::positions(&work.motion, &work.skeleton)
    } else {
        CubicCosts::channels(&work.motion)
    };
    let locks = objective.costs().locks();
    let before = selection.keys.len();
    selection.keys = match plan.goal {
        Goal::Tolerance(t) => cubic::fewest_within(&costs, &selection.keys, t, locks),
        goal => {
            let sw = objective.segment_weight();
            let goal = cubic::Goal {
                // A static clip (no error term) only drops keys.
                key_price: if sw > 0.0 {
                    objective.key_weight() / sw
                } else {
                    f64::INFINITY
                },
                locks,
                max_gap: objective.costs().max_gap(),
                change_count: goal == Goal::Fitness && sw > 0.0,
            };
            if plan.method.is_optimizer() {
                // The search methods' refinement: kicks and polishes, as many as the keys.
                let seed = plan.settings.search.seed;
                cubic::search(
                    &costs,
                    &selection.keys,
                    &goal,
                    seed,
                    selection.keys.len().max(8),
                )
            } else {
                cubic::polish(&costs, &selection.keys, &goal)
            }
        }
    };
    selection.notes.push(format!(
        "--interp cubic: {} chose {before} keys on straight lines; polished for the cubic to {} (moves, removals, insertions measured exactly; not a proven optimum)",
        plan.method.name(),
        selection.keys.len()
    ));
    selection
}

/// Runs the plan's method, adds the locked frames it left out, and brings
/// the result to `count` keys when it has another count (best effort for the
/// optimizers, said in a note), within the gap limit.
fn select_counted(
    plan: &Plan<'_>,
    problem: &Problem<'_>,
    count: Option<usize>,
) -> Result<Selection> {
    let costs = problem.objective.costs();
    let mut sel = plan.method.build(&plan.settings, count).select(problem)?;
    if let Some(l) = costs.locks() {
        let (keys, added) = l.merge(&sel.keys);
        if added > 0 {
            sel.keys = keys;
            sel.notes
                .push(format!("added {added} locked frames the method left out"));
        }
    }
    let allowed = sel
        .keys
        .windows(2)
        .all(|w| costs.cost(w[0], w[1]).is_finite());
    let target = count.unwrap_or(sel.keys.len());
    if sel.keys.len() != target || !allowed {
        let chosen = sel.keys.len();
        let name = plan.method.name();
        sel.keys = refine::to_count(costs, &sel.keys, target);
        if sel.keys.len() != target {
            // Greedy moves got stuck; the exact solver knows a way (the plan
            // checked that `target` keys can keep every gap and lock).
            sel.keys = crate::solve::optimal::minimum_error_keys(problem.objective, target)?;
        }
        sel.notes.push(if !allowed {
            format!(
                "--method {name} left a gap longer than the gap limit or jumped a locked frame; \
                 repaired to {target} keys by splitting it, then greedy removal and moves \
                 between neighbours"
            )
        } else {
            format!(
                "--method {name} chose {chosen} keys; brought to {target} by greedy removal or \
                 insertion, then moves between neighbours (best effort, not exact)"
            )
        });
    }
    // Found on the chord surrogate: polished on the true joint-position costs.
    if let Some(surrogate) = &plan.surrogate
        && count.is_none()
        && plan.method.is_optimizer()
    {
        sel.keys = crate::solve::polish::polish(&plan.objective, surrogate, &sel.keys);
    }
    Ok(sel)
}

/// The fewest keys within `tolerance`. For the methods that choose their
/// own count (the optimizers and `optimal`) the answer is the exact one: the
/// fewest keys within a tolerance is a shortest path, which the exact solver
/// finds directly (the optimizers' fitness is not the question asked). The
/// count-driven methods take the smallest count (found by bisection) at
/// which their keys stay within it.
fn within_tolerance(plan: &Plan<'_>, problem: &Problem<'_>, tolerance: f64) -> Result<Selection> {
    if plan.method.chooses_count() {
        let exact = &plan.objective;
        exact.costs().check_exact_size()?;
        let mut sel = Selection::direct(tolerance::fewest_keys_within(exact, tolerance));
        if plan.method != MethodKind::Optimal {
            sel.notes.push(format!(
                "--tolerance: the fewest keys within it found exactly (a shortest path), for \
                 --method {} as for --method optimal",
                plan.method.name()
            ));
        }
        return Ok(sel);
    }
    let objective = problem.objective;
    let costs = objective.costs();
    let n = problem.frames();
    let floor = costs.noise_floor();
    let within = |sel: &Selection| costs.largest_frame_error(&sel.keys).0 <= tolerance + floor;
    // Every frame a key is always within; bisect the smallest count that is.
    let (mut lo, mut hi) = (plan.fewest_keys, n);
    let mut best = Selection::direct((0..n).collect());
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        let sel = select_counted(plan, problem, Some(mid))?;
        if within(&sel) {
            hi = mid;
            best = sel;
        } else {
            lo = mid + 1;
        }
    }
    if best.keys.len() != lo {
        let sel = select_counted(plan, problem, Some(lo))?;
        if within(&sel) {
            best = sel;
        }
    }
    // The count notes of the trials are about counts the user never asked for.
    best.notes.clear();
    best.notes.push(format!(
        "--tolerance with --method {} is best effort: the smallest count at which its keys stay within {tolerance} (bisection)",
        plan.method.name()
    ));
    Ok(best)
}

/// A new key lowering the least error by less than this share of the least
/// two-key error is past the knee.
pub const KNEE_GAIN: f64 = 0.01;

/// Rows of `--levels`: the least E for every count from 2 (or the locked
/// minimum) to `max`, from the exact solver, and the [`knee`].
fn levels_table(objective: &crate::cost::objective::Objective, max: usize) -> Levels {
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
