//! Scoring stored keys on a clip (`gwo-keys score`): the same report as
//! `extract` gives, for keys chosen earlier or elsewhere, and thresholds a
//! CI job can hold them to.

use crate::bvh::Clip;
use crate::error::Result;
use crate::extract::{ExtractConfig, Outcome};
use crate::keyfile::StoredKeys;
use crate::method::Selection;
use crate::plan::Plan;
use crate::report::Report;

/// Limits a score must stay within; `None` leaves a figure free.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Thresholds {
    /// The largest RMS joint displacement (`position_rmse`), file units.
    pub rmse: Option<f64>,
    /// The largest single joint displacement (`position_max`), file units.
    pub max_error: Option<f64>,
}

impl Thresholds {
    /// Checks the limits; errors name the flag.
    pub fn validate(&self) -> Result<()> {
        for (flag, limit) in [("--max-rmse", self.rmse), ("--max-error", self.max_error)] {
            if let Some(v) = limit
                && !(v >= 0.0 && v.is_finite())
            {
                return Err(crate::Error::Config(format!(
                    "{flag} must be a finite number of at least 0, got {v}"
                )));
            }
        }
        Ok(())
    }

    /// Why `report` breaks these limits, in one line, or `None` when it keeps them.
    pub fn broken(&self, report: &Report) -> Option<String> {
        let mut why = Vec::new();
        if let Some(limit) = self.rmse
            && report.position_rmse > limit
        {
            why.push(format!(
                "joint RMSE {:.6} is above --max-rmse {limit}",
                report.position_rmse
            ));
        }
        if let Some(limit) = self.max_error
            && report.position_max.distance > limit
        {
            why.push(format!(
                "worst joint displacement {:.6} (frame {}, {}) is above --max-error {limit}",
                report.position_max.distance, report.position_max.frame, report.position_max.joint
            ));
        }
        (!why.is_empty()).then(|| format!("{}: {}", report.file, why.join("; ")))
    }
}

/// The report of `keys` on `clip`, measured as `config` says (its method
/// and target are not used). Keys that do not span the clip are scored over
/// the frames from the first key to the last, as a range.
pub fn score(clip: &Clip, keys: &StoredKeys, config: &ExtractConfig) -> Result<Report> {
    let (first, last) = (keys.keys[0], keys.keys[keys.keys.len() - 1]);
    let mut config = config.clone();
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
        selection: Selection::direct(local),
        optimum: None,
        levels: None,
        elapsed_ms: 0.0,
    };
    let mut report = Report::assemble(&plan, &outcome);
    report.method = "stored".into();
    report.params = Default::default();
    report.elapsed_ms = None;
    Ok(report)
}
