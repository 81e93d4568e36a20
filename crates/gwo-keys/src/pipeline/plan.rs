//! Resolving an extraction: everything decided once, from the clip and the
//! config, before any key is chosen.
//!
//! A [`Plan`] holds the prepared sub-clip and its span in the file, the
//! locked frames in the sub-clip's indices, the goal (the fitness, an exact
//! count, or a tolerance), the gap limits of every objective it needs, and
//! those objectives: the one the method searches, the exact one for `--gap`,
//! and the one for `--levels`. Every check against the clip happens here, so
//! a plan that resolves runs to the end.

use std::time::Instant;

use crate::clip::Clip;
use crate::clip::prepare::{FileFrame, Prepared, Span};
use crate::clip::units::Units;
use crate::cost::objective::Objective;
use crate::cost::positions::{DEFAULT_SEARCH_GAP, TABLE_LIMIT};
use crate::error::{Error, Result};
use crate::method::{MethodKind, MethodSettings};
use crate::pipeline::config::ExtractConfig;
use crate::vocabulary::{Interpolation, Metric, Storage, Target};

/// The widest positions band a fixed count may ask for without `--max-gap`.
const WIDEST_COUNT_BAND: usize = 256;

/// What decides the key count, resolved against the clip.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Goal {
    /// The fitness of eq. (9) chooses (count-driven methods: the optimum's count).
    Fitness,
    /// Exactly this many keys (`--count`, or `--ratio` times the range's frames).
    Count(usize),
    /// The fewest keys within this per-frame error (`--tolerance`), file units.
    Tolerance(f64),
}

/// The longest gap between keys each objective allows (`None`: any).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GapLimits {
    /// What the method searches within.
    pub search: Option<usize>,
    /// The exact optimum of `--gap`.
    pub exact: Option<usize>,
    /// The table of `--levels`.
    pub levels: Option<usize>,
    /// Whether the user set the limit (`--max-gap`), rather than the tool.
    pub from_user: bool,
}

/// One extraction, decided.
pub struct Plan<'a> {
    /// The file's clip.
    pub clip: &'a Clip,
    /// The sub-clip the method sees, and its span in the file.
    pub prepared: Prepared<'a>,
    /// The method.
    pub method: MethodKind,
    /// Its settings.
    pub settings: MethodSettings,
    /// What decides the key count.
    pub goal: Goal,
    /// How frames between keys are rebuilt.
    pub interp: Interpolation,
    /// The locked frames, as file frames (sorted, distinct).
    pub locks: Vec<FileFrame>,
    /// The fewest keys any key set may have: the range's ends, the locks,
    /// and enough to keep every gap within the search limit.
    pub fewest_keys: usize,
    /// The gap limit of each objective.
    pub gaps: GapLimits,
    /// The objective the keys are measured by (and the exact solver solves).
    pub objective: Objective,
    /// What the heuristics search instead, when measuring is costly: the
    /// chord surrogate of the joint-position costs (their result is then
    /// polished on `objective`).
    pub surrogate: Option<Objective>,
    /// The exact objective of `--gap` (the search one when they agree).
    pub exact: Option<Objective>,
    /// `--levels`: the largest count and the objective to tabulate.
    pub levels: Option<(usize, Objective)>,
    /// The config's `--stable`.
    pub stable: bool,
    /// The error the keys are measured by.
    pub metric: Metric,
    /// Whole poses, or each group of channels keyed on its own
    /// (`--per-channel`; a count goal is then a number of key points).
    pub storage: Storage,
    /// The clip's unit of length.
    pub units: Units,
    /// Warnings of the loader and the preparation.
    pub warnings: Vec<String>,
    /// Wall time of building the search objective, ms.
    pub build_ms: f64,
}

impl<'a> Plan<'a> {
    /// Validates `config`, prepares `clip` and builds the objectives; errors name the flag.
    pub fn resolve(clip: &'a Clip, config: &ExtractConfig) -> Result<Plan<'a>> {
        config.validate()?;
        let prepared = Prepared::new(clip, &config.prepare)?;
        let units = Units::resolve(config.units, &clip.skeleton, clip.unit);
        let span = prepared.span;
        let n = span.frames();
        let mut locks: Vec<FileFrame> = config.locks.iter().map(|&f| FileFrame(f)).collect();
        locks.sort_unstable();
        locks.dedup();
        let mut local = Vec::with_capacity(locks.len());
        for &f in &locks {
            match span.to_local(f) {
                Some(k) => local.push(k),
                None => {
                    return Err(Error::Config(format!(
                        "--lock {f} is outside the frames extracted ({}..={})",
                        span.start, span.end
                    )));
                }
            }
        }
        let whole_pose = |r: f64| ((r * n as f64).round() as usize).clamp(n.min(2), n);
        let channels = prepared.clip.motion.channels();
        let per_channel = config.storage == Storage::PerChannel;
        let goal = match config.target {
            Target::Fitness => Goal::Fitness,
            Target::Count(k) => Goal::Count(k),
            // Per channel: the key points of that many whole-pose keys.
            Target::Ratio(r) if per_channel => Goal::Count(whole_pose(r) * channels),
            Target::Ratio(r) => Goal::Count(whole_pose(r)),
            Target::Tolerance(t) => Goal::Tolerance(t.in_file_units(&units)),
        };
        if per_channel && let Goal::Count(points) = goal {
            let fewest = crate::cost::per_channel::fewest_points(
                &prepared.clip.skeleton,
                config.interp,
                n,
                local.iter().filter(|&&k| k > 0 && k + 1 < n).count(),
            );
            if points < fewest || points > n * channels {
                return Err(Error::Config(format!(
                    "--per-channel: {points} key points; this clip takes {fewest} to {} \
                     (every group keyed at both ends{}, up to every frame of every channel)",
                    n * channels,
                    if local.is_empty() {
                        ""
                    } else {
                        " and the locked frames"
                    }
                )));
            }
        }
        let count = match goal {
            Goal::Count(k) if !per_channel => Some(k),
            _ => None,
        };
        let gaps = gap_limits(config, count, n);
        for gap in [gaps.search, gaps.levels].into_iter().flatten() {
            check_table(config.metric, gap, n)?;
        }
        let fewest_keys = fewest_keys(n, gaps.search, &local);
        if let Some(k) = count {
            // One rule for every method: a fixed count with joint positions is
            // reached (or polished) by the exact solver within its band.
            let fewest = fewest_count(config, n, &local);
            if k < fewest || k > n {
                return Err(count_error(config, &prepared, clip, k, fewest));
            }
        }
        let work = &prepared.clip;
        let build = |gap: Option<usize>| {
            Objective::build(
                &work.motion,
                &work.skeleton,
                config.weight,
                config.metric,
                config.interp,
                gap,
            )
            .with_locks(&local)
        };
        let start = Instant::now();
        let objective = build(gaps.search);
        // The exact solver and per-channel keys search no surrogate.
        let surrogate = if config.method == MethodKind::Optimal || per_channel {
            None
        } else {
            // An optimizer's count is reached by greedy moves on the surrogate,
            // which misjudges segments far longer than the count's spacing (on
            // a 2752-frame jump-and-turn, 275 keys kept 9 cm of joint error
            // unlimited, 0.47 cm within the band): keep them to the band.
            let band = match (count, config.max_gap) {
                (Some(k), None) if config.method.is_optimizer() && k >= 2 => Some(count_band(k, n)),
                _ => None,
            };
            objective.surrogate().map(|s| match band {
                Some(g) => s.with_max_gap(g),
                None => s,
            })
        };
        let build_ms = start.elapsed().as_secs_f64() * 1e3;
        // The exact optimum is over straight lines; there is none to compare under the cubic.
        let exact = (config.gap && config.interp != Interpolation::Cubic).then(|| {
            if gaps.exact == gaps.search {
                objective.clone()
            } else {
                build(gaps.exact)
            }
        });
        // The exact solver reads most short segments: their table is filled
        // at once, in parallel, rather than row by row as it scans.
        if config.method == MethodKind::Optimal {
            objective.costs().tabulate();
        }
        if let Some(e) = &exact {
            e.costs().tabulate();
        }
        let levels = config.levels.map(|max| {
            let table = if gaps.levels == gaps.search {
                objective.clone()
            } else {
                build(gaps.levels)
            };
            table.costs().tabulate();
            (max.min(n), table)
        });
        let mut warnings = clip.warnings.clone();
        warnings.extend(prepared.warnings.iter().cloned());
        warnings.extend(units.doubt.clone());
        Ok(Plan {
            clip,
            prepared,
            method: config.method,
            settings: config.settings.clone(),
            goal,
            interp: config.interp,
            locks,
            fewest_keys,
            gaps,
            objective,
            surrogate,
            exact,
            levels,
            stable: config.stable,
            metric: config.metric,
            storage: config.storage,
            units,
            warnings,
            build_ms,
        })
    }

    /// The objective the method searches: the surrogate, when there is one.
    pub fn search_objective(&self) -> &Objective {
        self.surrogate.as_ref().unwrap_or(&self.objective)
    }

    /// The sub-clip the method sees.
    pub fn sub_clip(&self) -> &Clip {
        &self.prepared.clip
    }

    /// The frames extracted from.
    pub fn span(&self) -> Span {
        self.prepared.span
    }

    /// The exact key count asked for, if any.
    pub fn count(&self) -> Option<usize> {
        match self.goal {
            Goal::Count(k) => Some(k),
            _ => None,
        }
    }

    /// Whether the selection is by construction the exact optimum of the
    /// `--gap` objective (so there is nothing more to solve).
    pub fn selection_is_optimal(&self) -> bool {
        self.method == MethodKind::Optimal
            && self.goal == Goal::Fitness
            && self.gaps.search == self.gaps.exact
    }
}

/// The gap limits of a run, in one place.
///
/// A limit the user sets (`--max-gap`) holds for every objective. Without
/// one, the channel metric has none, and neither do the positions metric's
/// exact solver of the fitness, `--gap` and the heuristics (which search the
/// chord surrogate). The exact solver with a fixed count and `--levels`
/// tabulate segments, so they search [`DEFAULT_SEARCH_GAP`] frames (a count
/// widens it to twice its even spacing, up to [`WIDEST_COUNT_BAND`]), and
/// the report names that limit.
fn gap_limits(config: &ExtractConfig, count: Option<usize>, n: usize) -> GapLimits {
    if let Some(g) = config.max_gap {
        return GapLimits {
            search: Some(g),
            exact: Some(g),
            levels: Some(g),
            from_user: true,
        };
    }
    if config.metric == Metric::Channels {
        return GapLimits {
            search: None,
            exact: None,
            levels: None,
            from_user: false,
        };
    }
    let band = match count {
        Some(k) if k >= 2 => count_band(k, n),
        _ => DEFAULT_SEARCH_GAP.min(n.saturating_sub(1).max(1)),
    };
    // The exact solver's fixed count tabulates segments: it needs the band.
    // Every other search is unlimited (the heuristics search the chord
    // surrogate, whose costs are lookups).
    let banded = config.method == MethodKind::Optimal && count.is_some();
    let search = banded.then_some(band);
    GapLimits {
        search,
        exact: None,
        levels: Some(search.unwrap_or(band)),
        from_user: false,
    }
}

/// The band a count of `k` keys on `n` frames searches with joint positions:
/// twice the keys' even spacing, at least [`DEFAULT_SEARCH_GAP`] and at most
/// [`WIDEST_COUNT_BAND`] frames (and no longer than the clip).
fn count_band(k: usize, n: usize) -> usize {
    let spacing = n.saturating_sub(1).div_ceil(k - 1);
    DEFAULT_SEARCH_GAP
        .max((2 * spacing).min(WIDEST_COUNT_BAND))
        .min(n.saturating_sub(1).max(1))
}

/// Refuses a positions table over [`TABLE_LIMIT`] entries.
fn check_table(metric: Metric, gap: usize, n: usize) -> Result<()> {
    if metric == Metric::Positions && n.saturating_mul(gap.min(n.saturating_sub(1))) > TABLE_LIMIT {
        return Err(Error::Config(format!(
            "--max-gap {gap} on {n} frames needs more than 1 GiB for the positions table; use a smaller gap"
        )));
    }
    Ok(())
}

/// The fewest keys of `n` frames with every gap within `gap` and every
/// locked frame (range indices) a key.
fn fewest_keys(n: usize, gap: Option<usize>, locks: &[usize]) -> usize {
    if n <= 2 {
        return n;
    }
    let gap = gap.unwrap_or(usize::MAX).max(1);
    let mut stops: Vec<usize> = locks
        .iter()
        .copied()
        .filter(|&l| l > 0 && l < n - 1)
        .collect();
    stops.push(n - 1);
    let (mut keys, mut at) = (1, 0);
    for stop in stops {
        keys += (stop - at).div_ceil(gap);
        at = stop;
    }
    keys
}

/// The fewest keys a fixed count may ask for: the ends and locks are keys,
/// and every gap keeps within the limit the count is searched under. That
/// is `--max-gap` when given, and none with the channel metric or for the
/// count-driven methods, whose keys are their own. With joint positions the
/// exact solver and the optimizers (whose count is reached on the chord
/// surrogate, then by the exact solver) search within [`count_band`], so
/// the count must keep every gap within its own band.
fn fewest_count(config: &ExtractConfig, n: usize, locks: &[usize]) -> usize {
    match (config.metric, config.max_gap) {
        (_, Some(g)) => fewest_keys(n, Some(g), locks),
        (Metric::Channels, None) => fewest_keys(n, None, locks),
        (Metric::Positions, None)
            if config.method != MethodKind::Optimal && !config.method.is_optimizer() =>
        {
            fewest_keys(n, None, locks)
        }
        (Metric::Positions, None) => {
            // No band is wider than WIDEST_COUNT_BAND: start from the fewest
            // keys within it, then take the first count its own band admits
            // (every count from the fewest keys within the narrowest band on).
            let widest = WIDEST_COUNT_BAND.min(n.saturating_sub(1).max(1));
            let mut k = fewest_keys(n, Some(widest), locks).max(n.min(2));
            while k < n && fewest_keys(n, Some(count_band(k, n)), locks) > k {
                k += 1;
            }
            k
        }
    }
}

/// The error for a count no key set can have, naming what limits it.
fn count_error(
    config: &ExtractConfig,
    prepared: &Prepared<'_>,
    clip: &Clip,
    k: usize,
    fewest: usize,
) -> Error {
    let n = prepared.span.frames();
    let flag = match config.target {
        Target::Ratio(r) => format!("--ratio {r} gives {k} keys, but the count"),
        _ => "--count".to_string(),
    };
    let clip_part = if prepared.span.is_whole(clip.motion.frames()) {
        format!("for a clip of {n} frames")
    } else {
        format!("for the {n} frames extracted")
    };
    let mut why = Vec::new();
    if !config.locks.is_empty() {
        why.push("the first, last and locked frames are keys".to_string());
    }
    let local: Vec<usize> = config
        .locks
        .iter()
        .filter_map(|&f| prepared.span.to_local(FileFrame(f)))
        .collect();
    if fewest > fewest_keys(n, None, &local) {
        why.push(match config.max_gap {
            Some(g) => format!("no gap may exceed --max-gap {g}"),
            None => format!(
                "with --metric positions, --method {} searches a fixed count's keys at most \
                 twice their even spacing apart, within {DEFAULT_SEARCH_GAP} to \
                 {WIDEST_COUNT_BAND} frames; --max-gap G allows wider gaps",
                config.method.name()
            ),
        });
    }
    let because = if why.is_empty() {
        String::new()
    } else {
        format!(" ({})", why.join("; "))
    };
    Error::Config(format!(
        "{flag} must be between {fewest} and {n} {clip_part}{because}, got {k}"
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fewest_keys_respects_gaps_and_locks() {
        assert_eq!(fewest_keys(10, None, &[]), 2);
        assert_eq!(fewest_keys(10, Some(3), &[]), 4);
        assert_eq!(fewest_keys(10, None, &[4, 4]), 3);
        assert_eq!(fewest_keys(10, Some(3), &[4]), 5);
        assert_eq!(fewest_keys(1, None, &[]), 1);
        assert_eq!(fewest_keys(2, Some(5), &[]), 2);
    }
}
