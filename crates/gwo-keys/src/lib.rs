//! gwo-keys: keyframe extraction for motion capture after Zhang, Li and Zhang,
//! "Motion Key frame Extraction Based on Grey Wolf Optimization Algorithm".
//!
//! The folders are layers, each importing only the ones listed before it:
//!
//! - [`clip`]: the format-neutral clip (skeleton, motion, kinematics, Euler
//!   angles, units, preparation);
//! - [`io`]: clip formats ([`io::bvh`]), the one reader and the one writer;
//! - [`cost`]: what a segment between keys costs (channels, joint
//!   positions, cubic, per-channel groups) and the fitness of eqs. 9-12;
//! - [`solve`]: exact optimum, tolerance, refinement and polish;
//! - [`method`]: the selection methods behind one trait, and their registry;
//! - [`pipeline`]: one clip's extraction (resolve, select, outcome);
//! - [`report`]: the JSON report built from it, and stored keys read back;
//! - [`study`]: the paper's comparisons over many clips and methods;
//! - [`export`]: glTF, SVG and pages, each behind a cargo feature (`gltf`,
//!   `svg`, `pages`, all on by default);
//! - [`batch`]: many clips, resumable, and the gallery of a batch;
//! - [`reduce`]: a glTF file's animations key-reduced per track, the rest
//!   of the file kept (feature `gltf`).
//!
//! [`vocabulary`] holds the typed words every layer shares, [`error`] the
//! one error type. The `gwo-keys` command (the `gwo-keys-cli` package at the
//! repository root) is a thin layer over this library.
#![deny(missing_docs)]

pub mod clip;
pub mod cpu;
pub mod error;
pub mod io;
pub(crate) mod random;
pub mod vocabulary;

pub mod cost;
pub mod solve;

pub mod method;

pub mod pipeline;
pub mod report;
pub mod study;

pub mod export;

pub mod batch;

#[cfg(feature = "gltf")]
pub mod reduce;

pub use error::{Error, Result};

/// The crate version, recorded in every report.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
