//! The per-channel selector (`--per-channel`), run on a plan: the weights of its metric, the budget
//! its goal sets (a price, a count of points, or a tolerance), and the
//! largest frame error of a rebuild.

use std::time::Instant;

use crate::cost::interpolate::largest_frame_error;
use crate::cost::per_channel::{Budget, ChannelKeys, choose, ends_error, weights};
use crate::error::Result;
use crate::pipeline::outcome::{Chooser, Outcome};
use crate::pipeline::plan::{Goal, Plan};
use crate::vocabulary::Interpolation;
use crate::vocabulary::Metric;

/// `--per-channel`: every group's keys for the plan's goal ([`crate::cost::per_channel`]).
pub fn select(plan: &Plan<'_>, start: Instant) -> Result<Outcome> {
    let clip = plan.sub_clip();
    let (motion, skeleton) = (&clip.motion, &clip.skeleton);
    let objective = &plan.objective;
    let metric = plan.metric;
    let weights = weights(motion, skeleton, metric);
    let locks = objective.costs().locks();
    let max_gap = if plan.gaps.from_user {
        objective.costs().max_gap()
    } else {
        usize::MAX
    };
    let n = motion.frames();
    let channels = motion.channels();
    let cubic = plan.interp == Interpolation::Cubic;
    // The weighted error of the two end keys alone (every group keyed at
    // its ends). An infinite price is no way to ask for it: the shortest
    // path compares infinities and keeps every frame.
    let ends_error = || ends_error(motion, skeleton, plan.interp, &weights);
    // The keys for one price or budget, polished per group for the cubic.
    let keys_for = |budget: Budget| -> (ChannelKeys, Option<f64>) {
        let chosen = choose(
            motion,
            skeleton,
            plan.interp,
            &weights,
            budget,
            locks,
            max_gap,
        );
        let mut keys = chosen.keys;
        if cubic {
            for g in &mut keys.groups {
                let w: Vec<f64> = g.columns.iter().map(|&c| weights[c]).collect();
                let costs = crate::cost::cubic::CubicCosts::columns(motion, g.columns.clone(), w);
                let goal = crate::solve::cubic::Goal {
                    key_price: chosen.price * g.columns.len() as f64,
                    locks,
                    max_gap,
                    change_count: matches!(budget, Budget::Price(_)),
                };
                g.keys = crate::solve::cubic::polish(&costs, &g.keys, &goal);
            }
        }
        let bound = (!cubic && metric == Metric::Channels && plan.interp == Interpolation::Linear)
            .then_some(chosen.error_bound)
            .flatten()
            .map(|b| b / n as f64);
        (keys, bound)
    };
    let mut notes = Vec::new();
    let (keys, bound) = match plan.goal {
        Goal::Count(points) => {
            let (keys, bound) = keys_for(Budget::Points(points));
            if keys.key_points() != points {
                notes.push(format!(
                    "--per-channel: {} key points, not {points}: no key could be added without passing it",
                    keys.key_points()
                ));
            }
            (keys, bound)
        }
        Goal::Fitness => {
            // f = l E / Emax + (1 - l) points / (N C): one price per point in error units.
            let ends = ends_error();
            let l = objective.weight();
            let price = if l > 0.0 && ends > 0.0 {
                (1.0 - l) * ends / (l * channels as f64)
            } else {
                f64::INFINITY
            };
            let (keys, _) = keys_for(Budget::Price(price));
            (keys, None)
        }
        Goal::Tolerance(t) => {
            // The highest price (fewest points) whose rebuild keeps every frame within t.
            let worst = |keys: &ChannelKeys| {
                let rebuilt = keys.rebuild(motion, skeleton, plan.interp);
                largest_frame_error(motion, &rebuilt, skeleton, metric).0
            };
            let scale = ends_error().max(1e-300);
            let (mut lo, mut hi) = (scale * 1e-18, scale * 10.0);
            let (mut best, _) = keys_for(Budget::Price(lo));
            if worst(&best) > t {
                notes.push("--tolerance: even the densest keys found are over it".into());
            }
            for _ in 0..50 {
                let mid = (lo * hi).sqrt();
                let (k, _) = keys_for(Budget::Price(mid));
                if worst(&k) <= t {
                    (lo, best) = (mid, k);
                } else {
                    hi = mid;
                }
                // Prices within 0.1% gave the same keys as within 1e-6 on the dance
                // clip and the quaternius robot, in two thirds of the passes.
                if hi / lo < 1.0 + 1e-3 {
                    break;
                }
            }
            (best, None)
        }
    };
    let mut selection = crate::method::Selection::direct(keys.union());
    selection.notes = notes;
    Ok(Outcome {
        chooser: Chooser::PerChannel,
        selection,
        optimum: None,
        levels: None,
        elapsed_ms: plan.build_ms + start.elapsed().as_secs_f64() * 1e3,
        channel_keys: Some(keys),
        error_bound: bound,
    })
}
