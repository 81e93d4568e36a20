//! Scoring stored keys on a clip (`gwo-keys score`): the same report as
//! `extract` gives, for keys chosen earlier or elsewhere, and thresholds a
//! CI job can hold them to.

use crate::clip::Clip;
use crate::clip::units::Length;
use crate::error::Result;
use crate::method::Selection;
use crate::pipeline::config::ExtractConfig;
use crate::pipeline::outcome::{Chooser, Outcome};
use crate::pipeline::plan::Plan;
use crate::report::Report;
use crate::report::stored::StoredKeys;

/// Limits a score must stay within; `None` leaves a figure free.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Thresholds {
    /// The largest RMS joint displacement (`position_rmse`).
    pub rmse: Option<Length>,
    /// The largest single joint displacement (`position_max`).
    pub max_error: Option<Length>,
}

impl Thresholds {
    /// Why `report` breaks these limits, in one line, or `None` when it
    /// keeps them. Lengths are compared in file units (`units` converts).
    pub fn broken(&self, report: &Report, units: &crate::clip::units::Units) -> Option<String> {
        let mut why = Vec::new();
        let cm = |v: f64| units.cm(v);
        if let Some(limit) = self.rmse
            && report.position_rmse > limit.in_file_units(units)
        {
            why.push(format!(
                "joint RMSE {:.3} cm is above --max-rmse {:.3} cm",
                report.position_rmse_cm,
                cm(limit.in_file_units(units))
            ));
        }
        if let Some(limit) = self.max_error
            && report.position_max.distance > limit.in_file_units(units)
        {
            why.push(format!(
                "worst joint displacement {:.3} cm (frame {}, {}) is above --max-error {:.3} cm",
                report.position_max.distance_cm,
                report.position_max.frame,
                report.position_max.joint,
                cm(limit.in_file_units(units))
            ));
        }
        (!why.is_empty()).then(|| {
            format!(
                "{}: {} (units: {}{})",
                report.file,
                why.join("; "),
                units.unit.name(),
                if units.guessed { ", guessed" } else { "" }
            )
        })
    }
}

/// The report of `keys` on `clip`, measured as `config` says (its method
/// and target are not used). Keys that do not span the clip are scored over
/// the frames from the first key to the last, as a range.
pub fn score(clip: &Clip, keys: &StoredKeys, config: &ExtractConfig) -> Result<Report> {
    let (first, last) = (keys.keys[0], keys.keys[keys.keys.len() - 1]);
    let columns = clip.motion.channels();
    if let Some(ck) = &keys.channels
        && ck.group_past(columns).is_some()
    {
        return Err(crate::error::Error::Config(format!(
            "channel_keys name a column past the clip's {columns} channels"
        )));
    }
    let mut config = config.clone();
    // Keys are measured as they were made.
    if let Some(interp) = keys.interp {
        config.interp = interp;
    }
    config.prepare.range = (Some(first), Some(last));
    // The keys' span is the range: nothing more is left out.
    config.prepare.keep_tpose = true;
    config.target = Default::default();
    config.gap = false;
    config.levels = None;
    config.locks.clear();
    let plan = Plan::resolve(clip, &config)?;
    let local: Vec<usize> = keys.keys.iter().map(|k| k - first).collect();
    let outcome = Outcome {
        chooser: Chooser::Stored,
        selection: Selection::direct(local),
        optimum: None,
        levels: None,
        elapsed_ms: 0.0,
        channel_keys: keys.channels.as_ref().map(|ck| ck.relative_to(first)),
        error_bound: None,
    };
    Ok(Report::new(&crate::pipeline::measure::measure(
        &plan, &outcome,
    )))
}
