//! What to tell a person whose keys hold the motion loosely: when the worst
//! joint of a report is off by more than [`LOOSE_SHARE`] of the figure's
//! standing height, the `--tolerance` of [`SUGGESTED_SHARE`] of the height
//! (rounded to whole centimetres) that would bound it, and at most how many
//! keys that costs, from a greedy key set within it
//! ([`crate::solve::tolerance::greedy_keys_within`]): a true upper bound on
//! the fewest keys `--method optimal --tolerance` finds, at a fraction of
//! its cost.

use crate::clip::Clip;
use crate::clip::prepare::{FileFrame, Prepared};
use crate::cost::objective::Objective;
use crate::error::Result;
use crate::pipeline::ExtractConfig;
use crate::report::Report;
use crate::vocabulary::{Interpolation, Metric, Storage};

/// A worst joint error above this share of the standing height is loose.
pub const LOOSE_SHARE: f64 = 0.10;
/// The share of the standing height the suggested tolerance is (rounded to whole cm).
pub const SUGGESTED_SHARE: f64 = 0.03;

/// The suggestion for loosely held keys.
#[derive(Debug, Clone, PartialEq)]
pub struct Advice {
    /// The worst joint error as a share of the standing height.
    pub worst_share: f64,
    /// The suggested `--tolerance`, centimetres (a whole number, at least 1).
    pub tolerance_cm: f64,
    /// At most this many whole-pose keys keep every joint within it
    /// (`None` where the bound does not apply: per-channel keys, cubic).
    pub keys_at_most: Option<usize>,
}

/// The advice for `report`, extracted from `clip` with `config`, or `None`
/// when its worst joint is within [`LOOSE_SHARE`] of the height (or the
/// clip's height or unit is unknown).
pub fn advise(clip: &Clip, config: &ExtractConfig, report: &Report) -> Result<Option<Advice>> {
    let height_cm = report.height_m * 100.0;
    if !height_cm.is_finite() || height_cm <= 0.0 {
        return Ok(None);
    }
    let worst_share = report.position_max.distance_cm / height_cm;
    if worst_share <= LOOSE_SHARE {
        return Ok(None);
    }
    let tolerance_cm = (SUGGESTED_SHARE * height_cm).round().max(1.0);
    let whole_pose = config.storage == Storage::Poses && config.interp != Interpolation::Cubic;
    let keys_at_most = if whole_pose {
        let prepared = Prepared::new(clip, &config.prepare)?;
        let locks: Vec<usize> = config
            .locks
            .iter()
            .filter_map(|&f| prepared.span.to_local(FileFrame(f)))
            .collect();
        let work = &prepared.clip;
        let objective = Objective::build(
            &work.motion,
            &work.skeleton,
            config.weight,
            Metric::Positions,
            config.interp,
            config.max_gap,
        )
        .with_locks(&locks);
        let tolerance = tolerance_cm / 100.0 / report.metres_per_unit;
        Some(crate::solve::tolerance::greedy_keys_within(&objective, tolerance).len())
    } else {
        None
    };
    Ok(Some(Advice {
        worst_share,
        tolerance_cm,
        keys_at_most,
    }))
}
