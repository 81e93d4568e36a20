//! The finishing pass of an interpolation: what the keys chosen on the
//! straight-line objective get before they are measured. Linear and slerp
//! rebuilds keep them as chosen; the cubic rebuild polishes them on its own
//! costs ([`crate::solve::cubic`]). This is the one place that asks.

use crate::cost::cubic::CubicCosts;
use crate::method::Selection;
use crate::pipeline::plan::{Goal, Plan};
use crate::solve::cubic;
use crate::vocabulary::{Interpolation, Metric};

/// `selection` finished for the plan's interpolation.
pub fn finish(plan: &Plan<'_>, selection: Selection) -> Selection {
    match plan.interp {
        Interpolation::Linear | Interpolation::Slerp => selection,
        Interpolation::Cubic => for_cubic(plan, selection),
    }
}

/// The keys of `selection` (chosen on the straight-line objective) polished
/// for the cubic rebuild ([`crate::cost::cubic`]), in the plan's metric, for its
/// goal: the fitness, a fixed count, or the fewest keys within the tolerance.
fn for_cubic(plan: &Plan<'_>, mut selection: Selection) -> Selection {
    let clip = plan.sub_clip();
    let objective = &plan.objective;
    let costs = if plan.metric == Metric::Positions {
        CubicCosts::positions(&clip.motion, &clip.skeleton)
    } else {
        CubicCosts::channels(&clip.motion)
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
