//! The extraction pipeline for one clip: [`plan`] resolves everything from
//! the clip and the [`config`], selection runs the plan's method (or the
//! per-channel selector) and the exact figures it asks for, and the
//! [`outcome`] is what selection produced; [`crate::report`] writes it down.

pub mod config;
pub mod extract;
pub mod outcome;
pub(crate) mod per_channel;
pub mod plan;
