//! The extract job for one clip: build the objective, run the chosen method,
//! optionally solve exactly for the gap, and assemble the report.

use std::time::Instant;

use crate::bvh::Clip;
use crate::error::Result;
use crate::interpolate::Interpolation;
use crate::locks::Locks;
use crate::method::distance_curve::DistanceCurve;
use crate::method::ga::Ga;
use crate::method::gwo::Gwo;
use crate::method::optimal::{self, Optimal};
use crate::method::pso::Pso;
use crate::method::quaternion::Quaternion;
use crate::method::refine;
use crate::method::saliency::Saliency;
use crate::method::simplify::Simplify;
use crate::method::uniform::Uniform;
use crate::method::{Problem, Selection, Selector};
use crate::objective::{Metric, Objective};
use crate::positions::DEFAULT_SEARCH_GAP;
use crate::prepare::{Preparation, Prepared};
use crate::report::{Level, Report, measure};

/// The widest positions band a fixed count may ask for without `--max-gap`.
const WIDEST_COUNT_BAND: usize = 256;

/// A validated method choice.
#[derive(Debug, Clone, PartialEq)]
pub enum Method {
    /// The binary Grey Wolf Optimizer.
    Gwo(Gwo),
    /// Binary particle swarm optimisation.
    Pso(Pso),
    /// A binary genetic algorithm.
    Ga(Ga),
    /// Evenly spaced keys.
    Uniform(Uniform),
    /// Multiscale motion saliency.
    Saliency(Saliency),
    /// Quaternion pose-distance threshold walk.
    Quaternion(Quaternion),
    /// Extrema of the distance-to-first-frame curve.
    DistanceCurve(DistanceCurve),
    /// Ramer-Douglas-Peucker curve simplification.
    Simplify(Simplify),
    /// The exact solver.
    Optimal(Optimal),
}

impl Method {
    /// The method with `count` keys when it is count-driven (the exact
    /// solver takes it as its fixed count); optimizers are unchanged (their
    /// result is brought to the count afterwards).
    pub fn with_count(&self, count: Option<usize>) -> Method {
        let Some(k) = count else {
            return self.clone();
        };
        let count = Some(k);
        match self {
            Method::Uniform(_) => Method::Uniform(Uniform { count }),
            Method::Saliency(_) => Method::Saliency(Saliency { count }),
            Method::Quaternion(_) => Method::Quaternion(Quaternion { count }),
            Method::DistanceCurve(_) => Method::DistanceCurve(DistanceCurve { count }),
            Method::Simplify(_) => Method::Simplify(Simplify { count }),
            Method::Optimal(o) => Method::Optimal(Optimal { count, ..o.clone() }),
            other => other.clone(),
        }
    }

    /// The method as a [`Selector`].
    pub fn selector(&self) -> &dyn Selector {
        match self {
            Method::Gwo(m) => m,
            Method::Pso(m) => m,
            Method::Ga(m) => m,
            Method::Uniform(m) => m,
            Method::Saliency(m) => m,
            Method::Quaternion(m) => m,
            Method::DistanceCurve(m) => m,
            Method::Simplify(m) => m,
            Method::Optimal(m) => m,
        }
    }
}

/// Everything `extract` needs besides the clip.
#[derive(Debug, Clone, PartialEq)]
pub struct ExtractConfig {
    /// The method and its knobs.
    pub method: Method,
    /// The weight `l` of eq. (9).
    pub weight: f64,
    /// Also compute the exact optimum and the gap to it.
    pub gap: bool,
    /// How frames between keys are rebuilt for the position figures (and the positions metric).
    pub interp: Interpolation,
    /// The error the methods minimise.
    pub metric: Metric,
    /// With the channel metric: longest allowed distance between keys (`None`: no limit).
    pub max_gap: Option<usize>,
    /// Range, T-pose lead-in and unwrapping.
    pub prepare: Preparation,
    /// File frames that must be keys.
    pub locks: Vec<usize>,
    /// What decides the key count.
    pub target: Target,
    /// Also tabulate the exact least error for every count up to this (`--levels`).
    pub levels: Option<usize>,
}

/// What decides how many keys a method keeps.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Target {
    /// The fitness of eq. (9) (optimizers, exact solver); count-driven
    /// methods use the exact optimum's count.
    #[default]
    Fitness,
    /// Exactly this many keys (`--count`).
    Count(usize),
    /// round(R x frames) keys (`--ratio`).
    Ratio(f64),
    /// The fewest keys whose largest per-frame error is at most T (`--tolerance`).
    Tolerance(f64),
}

impl ExtractConfig {
    /// `method` with every other setting at its command-line default.
    pub fn new(method: Method) -> Self {
        ExtractConfig {
            method,
            weight: 0.3,
            gap: false,
            interp: Interpolation::Linear,
            metric: Metric::Channels,
            max_gap: None,
            prepare: Preparation::default(),
            locks: Vec::new(),
            target: Target::Fitness,
            levels: None,
        }
    }

    /// The metric the method searches: with `--metric positions` and no
    /// `--max-gap`, only the exact solver of the fitness goes unlimited; the
    /// others search gaps of up to [`DEFAULT_SEARCH_GAP`] frames.
    pub fn search_metric(&self) -> Metric {
        self.search_metric_for(&self.method)
    }

    /// [`Self::search_metric`] for `method` (the configured one with its count resolved).
    fn search_metric_for(&self, method: &Method) -> Metric {
        match (self.metric, method) {
            (Metric::Positions { max_gap: None }, Method::Optimal(Optimal { count: None, .. })) => {
                self.metric
            }
            (Metric::Positions { max_gap: None }, _) => Metric::Positions {
                max_gap: Some(DEFAULT_SEARCH_GAP),
            },
            (metric, _) => metric,
        }
    }

    /// Checks the settings; errors name the flag.
    pub fn validate(&self) -> Result<()> {
        if !(0.0..=1.0).contains(&self.weight) {
            return Err(crate::Error::Config(format!(
                "--weight must be between 0 and 1, got {}",
                self.weight
            )));
        }
        match &self.method {
            Method::Gwo(g) => g.validate()?,
            Method::Pso(p) => p.validate()?,
            Method::Ga(g) => g.validate()?,
            _ => {}
        }
        Ok(())
    }
}

/// Runs the configured method on `clip` and reports the keys.
///
/// The clip is first prepared (range, T-pose lead-in, unwrapping; see
/// [`crate::prepare`]); the method works on that sub-clip, and the report's
/// frame indices are the file's.
pub fn extract(clip: &Clip, config: &ExtractConfig) -> Result<Report> {
    config.validate()?;
    let prepared = Prepared::new(clip, &config.prepare)?;
    let work: &Clip = &prepared.clip;
    let n = work.motion.frames();
    let mut locks = Vec::with_capacity(config.locks.len());
    for &f in &config.locks {
        match prepared.local_frame(f) {
            Some(k) => locks.push(k),
            None => {
                return Err(crate::Error::Config(format!(
                    "--lock {f} is outside the frames extracted ({}..={})",
                    prepared.start, prepared.end
                )));
            }
        }
    }
    let count = match config.target {
        Target::Count(k) => Some(k),
        Target::Ratio(r) => Some(((r * n as f64).round() as usize).clamp(n.min(2), n)),
        _ => None,
    };
    let fixed = Locks::new(&locks, n)
        .merge(&[0, n.saturating_sub(1)])
        .0
        .len()
        .min(n);
    if let Some(k) = count
        && (k < fixed || k > n)
    {
        let flag = match config.target {
            Target::Ratio(r) => format!("--ratio {r} gives {k} keys, but the count"),
            _ => "--count".to_string(),
        };
        let clip_part = if prepared.is_whole(clip.motion.frames()) {
            format!("for a clip of {n} frames")
        } else {
            format!("for the {n} frames extracted")
        };
        let locked = if locks.is_empty() {
            String::new()
        } else {
            " (the first, last and locked frames are keys)".to_string()
        };
        return Err(crate::Error::Config(format!(
            "{flag} must be between {fixed} and {n} {clip_part}{locked}, got {k}"
        )));
    }
    let method = config.method.with_count(count);
    let mut metric = config.search_metric_for(&method);
    // A fixed count needs a search band wide enough to hold it: twice the
    // even spacing of that many keys, up to WIDEST_COUNT_BAND (the table
    // costs N x G^2 / 2 rebuilt frames).
    if let (Some(k), Metric::Positions { max_gap: None }, Metric::Positions { max_gap: Some(g) }) =
        (count, config.metric, metric)
        && k >= 2
    {
        let spacing = (n.saturating_sub(1)).div_ceil(k - 1);
        metric = Metric::Positions {
            max_gap: Some(
                g.max((2 * spacing).min(WIDEST_COUNT_BAND))
                    .min(n.saturating_sub(1).max(1)),
            ),
        };
    }
    if let Metric::Positions {
        max_gap: Some(max_gap),
    } = metric
        && n.saturating_mul(max_gap.min(n.saturating_sub(1))) > crate::positions::TABLE_LIMIT
    {
        return Err(crate::Error::Config(format!(
            "--max-gap {max_gap} on {n} frames needs more than 1 GiB for the positions table; use a smaller gap"
        )));
    }
    // Every objective of this run: the prepared clip, its locks and the gap limit.
    let build = |metric: Metric| {
        let objective = Objective::build(
            &work.motion,
            &work.skeleton,
            config.weight,
            metric,
            config.interp,
        )
        .with_locks(&locks);
        match (metric, config.max_gap) {
            (Metric::Channels, Some(gap)) => objective.with_max_gap(gap),
            _ => objective,
        }
    };
    let objective = build(metric);
    let selector = method.selector();
    let start = Instant::now();
    let problem = Problem::with_skeleton(&work.motion, &work.skeleton, &objective);
    let selection = match config.target {
        Target::Tolerance(t) => within_tolerance(&method, &problem, work, config, t, fixed)?,
        _ => select_counted(&method, &problem, count)?,
    };
    let elapsed_ms = start.elapsed().as_secs_f64() * 1e3;
    let mut report = Report::new(
        work,
        &objective,
        selector.name(),
        selector.params(),
        &selection,
        elapsed_ms,
        config.interp,
    );
    report.warnings = clip.warnings.clone();
    report.warnings.extend(prepared.warnings.iter().cloned());
    report.warnings.extend(selection.notes.iter().cloned());
    let max_gap = objective.costs().max_gap();
    if max_gap != usize::MAX {
        let widest = selection
            .keys
            .windows(2)
            .map(|w| w[1] - w[0])
            .max()
            .unwrap_or(0);
        if widest > max_gap {
            report.warnings.push(format!(
                "keys are {widest} frames apart, more than --max-gap {max_gap} allows; the method found no key set within it"
            ));
        } else if widest == max_gap && config.max_gap.is_some() {
            report.warnings.push(format!(
                "a gap between keys reached --max-gap {max_gap}; a larger gap may fit better"
            ));
        } else if widest == max_gap {
            report.warnings.push(format!(
                "a gap between keys reached {max_gap} frames, the longest this method searches \
                 with --metric positions; --max-gap G raises it (--method optimal needs no limit)"
            ));
        }
    }
    if config.gap {
        let optimum = match &method {
            // Already the optimum: no need to solve again.
            Method::Optimal(Optimal { count: None, .. })
                if !matches!(config.target, Target::Tolerance(_)) =>
            {
                report.fitness
            }
            _ => {
                // The optimum without the heuristics' search limit, unless the user set one.
                let unlimited;
                let exact = match (config.metric, metric) {
                    (
                        Metric::Positions { max_gap: None },
                        Metric::Positions { max_gap: Some(_) },
                    ) => {
                        unlimited = build(config.metric);
                        &unlimited
                    }
                    _ => &objective,
                };
                optimal::check_size(exact)?;
                let best = optimal::minimum_fitness_keys(exact);
                measure(work, exact, &best).fitness
            }
        };
        report.set_optimum(optimum);
    }
    if let Target::Tolerance(t) = config.target {
        report.tolerance = Some(t);
    }
    // With the positions metric the report's largest displacement is that error.
    let (largest, at) = match objective.costs().positions() {
        Some(_) => (report.position_max.distance, report.position_max.frame),
        None => crate::interpolate::largest_channel_error(&work.motion, &selection.keys),
    };
    report.max_error = Some(largest);
    report.max_error_frame = Some(prepared.file_frame(at));
    if let Some(levels) = config.levels {
        // The layered solver tabulates segments: with the positions metric it
        // needs the band the heuristics search.
        let banded;
        let table_objective = match metric {
            Metric::Positions { max_gap: None } => {
                banded = build(Metric::Positions {
                    max_gap: Some(DEFAULT_SEARCH_GAP),
                });
                &banded
            }
            _ => &objective,
        };
        let max = levels.min(n);
        optimal::check_size(table_objective)?;
        let (table, knee) = levels_table(table_objective, max);
        if let Some(first) = table.first()
            && first.count > 2.min(n)
        {
            report.warnings.push(format!(
                "--levels: counts below {} cannot keep every gap within the gap limit or every locked frame a key; left out",
                first.count
            ));
        } else if table.is_empty() {
            report.warnings.push(format!(
                "--levels: no count up to {max} keeps every gap within the gap limit; give a larger MAX or --max-gap"
            ));
        }
        report.levels = Some(table);
        report.knee = knee;
    }
    // Back to the file's frame indices.
    report.file = clip.path.display().to_string();
    report.frames = clip.motion.frames();
    for k in &mut report.keyframes {
        *k = prepared.file_frame(*k);
    }
    report.position_max.frame = prepared.file_frame(report.position_max.frame);
    if !prepared.is_whole(clip.motion.frames()) {
        report.range = Some([prepared.start, prepared.end]);
    }
    report.unwrap = config.prepare.unwrap;
    report.wraps = prepared.wraps;
    if !config.locks.is_empty() {
        let mut l = config.locks.clone();
        l.sort_unstable();
        l.dedup();
        report.locks = Some(l);
    }
    Ok(report)
}

/// Runs `method`, adds the locked frames it left out, and brings the result
/// to `count` keys when it has another count (best effort, said in a note).
fn select_counted(
    method: &Method,
    problem: &Problem<'_>,
    count: Option<usize>,
) -> Result<Selection> {
    let selector = method.selector();
    let costs = problem.objective.costs();
    let mut sel = selector.select(problem)?;
    if let Some(l) = costs.locks() {
        let (keys, added) = l.merge(&sel.keys);
        if added > 0 {
            sel.keys = keys;
            sel.notes
                .push(format!("added {added} locked frames the method left out"));
        }
    }
    if let Some(k) = count
        && sel.keys.len() != k
    {
        let chosen = sel.keys.len();
        sel.keys = refine::to_count(costs, &sel.keys, k);
        sel.notes.push(if sel.keys.len() == k {
            format!(
                "--method {} chose {chosen} keys; brought to {k} by greedy removal or \
                 insertion, then moves between neighbours (best effort, not exact)",
                selector.name()
            )
        } else {
            format!(
                "--method {} chose {chosen} keys; only {} could be kept: fewer cannot \
                 keep every gap within the gap limit and every locked frame a key",
                selector.name(),
                sel.keys.len()
            )
        });
    }
    Ok(sel)
}

/// The largest per-frame error of `keys` and its frame (sub-clip index): the
/// channel error vector's length, or with the positions metric the largest
/// joint displacement (rebuilt with `interp`).
fn largest_frame_error(
    clip: &Clip,
    objective: &Objective,
    keys: &[usize],
    interp: Interpolation,
) -> (f64, usize) {
    match objective.costs().positions() {
        Some(_) => {
            let e = crate::interpolate::keyed_position_error(
                &clip.motion,
                &clip.skeleton,
                keys,
                interp,
            );
            (e.max, e.max_frame)
        }
        None => crate::interpolate::largest_channel_error(&clip.motion, keys),
    }
}

/// The fewest keys within `tolerance`: exact for `optimal`, else the smallest
/// count (found by bisection) at which the method's keys stay within it.
/// `fixed` is the fewest keys allowed (the range's ends and the locks).
fn within_tolerance(
    method: &Method,
    problem: &Problem<'_>,
    clip: &Clip,
    config: &ExtractConfig,
    tolerance: f64,
    fixed: usize,
) -> Result<Selection> {
    let objective = problem.objective;
    if let Method::Optimal(_) = method {
        optimal::check_size(objective)?;
        let keys = crate::method::tolerance::fewest_keys_within(objective, &clip.motion, tolerance);
        return Ok(Selection::direct(keys));
    }
    let n = problem.frames();
    let run = |k: usize| select_counted(&method.with_count(Some(k)), problem, Some(k));
    let floor = crate::method::tolerance::noise_floor(objective, &clip.motion);
    let within = |sel: &Selection| {
        largest_frame_error(clip, objective, &sel.keys, config.interp).0 <= tolerance + floor
    };
    // Every frame a key is always within; bisect the smallest count that is.
    let (mut lo, mut hi) = (fixed, n);
    let mut best = Selection::direct((0..n).collect());
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        let sel = run(mid)?;
        if within(&sel) {
            hi = mid;
            best = sel;
        } else {
            lo = mid + 1;
        }
    }
    if best.keys.len() != lo {
        let sel = run(lo)?;
        if within(&sel) {
            best = sel;
        }
    }
    best.notes.push(format!(
        "--tolerance with --method {} is best effort: the smallest count at which its keys stay within {tolerance} (bisection)",
        method.selector().name()
    ));
    Ok(best)
}

/// Rows of `--levels`: the least E for every count from 2 (or the locked
/// minimum) to `max`, from the exact solver, and the knee of that curve: the
/// count furthest below the chord from the first to the last row (both axes
/// scaled to [0, 1]).
fn levels_table(objective: &Objective, max: usize) -> (Vec<Level>, Option<usize>) {
    let errors = optimal::minimum_errors_up_to(objective, max);
    let rows: Vec<Level> = errors
        .iter()
        .enumerate()
        .filter(|(_, e)| e.is_finite())
        .map(|(count, &error)| Level {
            count,
            error,
            fitness: objective.fitness_of(count, error),
        })
        .collect();
    let knee = match (rows.first(), rows.last()) {
        (Some(a), Some(b)) if b.count > a.count && a.error > b.error => rows
            .iter()
            .map(|r| {
                let x = (r.count - a.count) as f64 / (b.count - a.count) as f64;
                let y = (r.error - b.error) / (a.error - b.error);
                (1.0 - x - y, r.count)
            })
            .max_by(|p, q| p.0.total_cmp(&q.0).then(q.1.cmp(&p.1)))
            .map(|(_, c)| c),
        _ => None,
    };
    (rows, knee)
}
