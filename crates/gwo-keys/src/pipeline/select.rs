//! The selection stage: the keys for a plan, chosen by the selector of its
//! storage (whole poses: the plan's method; per channel: the per-channel
//! selector), finished for its interpolation, with the exact figures of
//! `--gap` and `--levels`.

use std::time::Instant;

use crate::error::Result;
use crate::method::MethodKind;
use crate::method::{Problem, Selection};
use crate::pipeline::measure::measure_keys;
use crate::pipeline::outcome::{Chooser, Outcome};
use crate::pipeline::plan::{Goal, Plan};
use crate::pipeline::{finish, levels, per_channel};
use crate::solve::{refine, tolerance};
use crate::vocabulary::Storage;

/// Selects keys as `plan` says, and solves exactly for `--gap` and `--levels`.
pub fn select(plan: &Plan<'_>) -> Result<Outcome> {
    let start = Instant::now();
    match plan.storage {
        Storage::Poses => whole_poses(plan, start),
        Storage::PerChannel => per_channel::select(plan, start),
    }
}

/// Whole-pose keys: the plan's method on the search objective, brought to
/// the plan's goal and finished for its interpolation.
fn whole_poses(plan: &Plan<'_>, start: Instant) -> Result<Outcome> {
    let clip = plan.sub_clip();
    let problem = Problem::with_skeleton(&clip.motion, &clip.skeleton, plan.search_objective());
    let selection = match plan.goal {
        Goal::Tolerance(t) => within_tolerance(plan, &problem, t)?,
        Goal::Count(k) => select_counted(plan, &problem, Some(k))?,
        Goal::Fitness => select_counted(plan, &problem, None)?,
    };
    let selection = finish::finish(plan, selection);
    let elapsed_ms = plan.build_ms + start.elapsed().as_secs_f64() * 1e3;
    let optimum = match &plan.exact {
        None => None,
        Some(exact) if plan.selection_is_optimal() => {
            Some(measure_keys(clip, exact, plan.interp, &selection.keys).fitness)
        }
        Some(exact) => {
            exact.costs().check_exact_size()?;
            let best = crate::solve::optimal::minimum_fitness_keys(exact);
            Some(measure_keys(clip, exact, plan.interp, &best).fitness)
        }
    };
    let levels = match &plan.levels {
        None => None,
        Some((max, objective)) => {
            objective.costs().check_exact_size()?;
            Some(levels::table(objective, *max))
        }
    };
    Ok(Outcome {
        chooser: Chooser::Method(plan.method),
        selection,
        optimum,
        levels,
        elapsed_ms,
        channel_keys: None,
        error_bound: None,
    })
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
