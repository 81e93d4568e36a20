//! The extraction pipeline for one clip, in stages that only flow down:
//! [`plan`] resolves everything from the clip and the [`config`];
//! [`select`] chooses the keys with the selector of the plan's storage (a
//! method on whole poses, or [`per_channel`]'s selector), finished for its
//! interpolation ([`finish`]), with the exact figures of `--gap` and
//! [`levels`]; [`measure`] measures them into the typed
//! [`measure::Extraction`], which [`crate::report`] writes down.

pub mod config;
pub mod finish;
pub mod levels;
pub mod measure;
pub mod outcome;
pub mod per_channel;
pub mod plan;
pub mod select;

use crate::clip::Clip;
use crate::error::Result;
pub use config::ExtractConfig;
use measure::Extraction;
use plan::Plan;

/// The three stages in a row: resolve, select, measure.
pub fn run(clip: &Clip, config: &ExtractConfig) -> Result<Extraction> {
    let plan = Plan::resolve(clip, config)?;
    let outcome = select::select(&plan)?;
    Ok(measure::measure(&plan, &outcome))
}
