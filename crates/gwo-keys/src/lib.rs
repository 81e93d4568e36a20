//! gwo-keys: keyframe extraction for motion capture after Zhang, Li and Zhang,
//! "Motion Key frame Extraction Based on Grey Wolf Optimization Algorithm".
//!
//! The pipeline is: [`bvh::load`] a clip into a [`motion::Motion`] matrix,
//! build an [`objective::Objective`] (eqs. 9-12, with O(channels) segment
//! costs from [`segment`]), run a [`method::Selector`] (the binary GWO or the
//! exact solver), and turn the keys into a [`report::Report`]; [`extract`]
//! runs those stages for one clip and [`batch`] for many. The `gwo-keys`
//! command (the `gwo-keys-cli` package at the repository root) is a thin
//! layer over this library. The output formats are features, all on by
//! default: `svg` ([`plot`]), `gltf` and `pages` (`view`, the viewer page and
//! gallery).
#![deny(missing_docs)]

pub mod batch;
pub mod bvh;
pub mod compare;
pub mod config;
pub mod consistency;
pub mod costs;
pub mod cpu;
pub mod cubic;
pub mod error;
pub mod escape;
pub mod euler;
pub mod extract;
pub mod figure;
pub mod gait;
#[cfg(feature = "gltf")]
pub mod gltf;
pub mod input;
pub mod interpolate;
pub mod keyfile;
pub mod kinematics;
pub mod locks;
pub mod method;
pub mod motion;
pub mod objective;
pub mod outcome;
pub mod output;
pub mod per_channel;
pub mod plan;
#[cfg(feature = "svg")]
pub mod plot;
pub mod positions;
pub mod prepare;
pub mod report;
pub mod score;
pub mod segment;
pub mod skeleton;
pub mod speed;
pub mod table;
pub mod units;
#[cfg(feature = "pages")]
pub mod view;
pub mod vocabulary;

pub use error::{Error, Result};

/// The crate version, recorded in every report.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
