//! What one extraction is asked for besides the clip: the method and its
//! settings, the metric and interpolation, the target (fitness, count, ratio
//! or tolerance), the preparation and the extras, validated as the command
//! line validates them.

use crate::clip::prepare::Preparation;
use crate::clip::units::UnitChoice;
use crate::error::{Error, Result};
use crate::io::ReadOptions;
use crate::method::{MethodKind, MethodSettings};
use crate::vocabulary::{Interpolation, Metric, Storage, Target};

/// Largest gap `--max-gap` accepts with the positions metric.
const LARGEST_POSITIONS_GAP: usize = 100_000;

/// Everything `extract` needs besides the clip.
#[derive(Debug, Clone, PartialEq)]
pub struct ExtractConfig {
    /// The method.
    pub method: MethodKind,
    /// The settings of every method (each takes what it needs).
    pub settings: MethodSettings,
    /// The weight `l` of eq. (9).
    pub weight: f64,
    /// Also compute the exact optimum and the gap to it.
    pub gap: bool,
    /// How frames between keys are rebuilt for the position figures (and the positions metric).
    pub interp: Interpolation,
    /// The error the methods minimise.
    pub metric: Metric,
    /// Longest allowed distance between keys (`None`: no limit the user set).
    pub max_gap: Option<usize>,
    /// Range, T-pose lead-in and unwrapping.
    pub prepare: Preparation,
    /// File frames that must be keys.
    pub locks: Vec<usize>,
    /// What decides the key count.
    pub target: Target,
    /// Also tabulate the exact least error for every count up to this (`--levels`).
    pub levels: Option<usize>,
    /// Leave timings out of the report, so runs compare byte for byte (`--stable`).
    pub stable: bool,
    /// The clip's unit of length (`--units`).
    pub units: UnitChoice,
    /// Whole poses, or each group of channels its own keys under one budget
    /// of key points (`--per-channel`).
    pub storage: Storage,
    /// How clips are read (format, ASF skeleton, frame rate): a batch loads
    /// each of its clips with these.
    pub read: ReadOptions,
}

impl ExtractConfig {
    /// `method` with every other setting at its command-line default (the
    /// joint-position metric, continuous angles, no T-pose lead-in).
    pub fn new(method: MethodKind) -> Self {
        ExtractConfig {
            method,
            settings: MethodSettings::default(),
            weight: 0.3,
            gap: false,
            interp: Interpolation::Linear,
            metric: Metric::Positions,
            max_gap: None,
            prepare: Preparation::default(),
            locks: Vec::new(),
            target: Target::Fitness,
            levels: None,
            stable: false,
            units: UnitChoice::Auto,
            storage: Storage::Poses,
            read: ReadOptions::default(),
        }
    }

    /// `method` in the paper's form: the channel error of the file's Euler
    /// angles as written (`--metric channels --raw-angles`; a T-pose lead-in
    /// is still left out, as the paper's clips have none), everything else
    /// at its default.
    pub fn paper(method: MethodKind) -> Self {
        ExtractConfig {
            metric: Metric::Channels,
            prepare: Preparation::paper(),
            ..ExtractConfig::new(method)
        }
    }

    /// Checks every setting that does not depend on the clip; errors name the flag.
    pub fn validate(&self) -> Result<()> {
        if !(0.0..=1.0).contains(&self.weight) {
            return Err(Error::Config(format!(
                "--weight must be between 0 and 1, got {}",
                self.weight
            )));
        }
        self.settings.validate(self.method)?;
        if self.storage == Storage::PerChannel {
            let refuse = |flag: &str| {
                Err(Error::Config(format!(
                    "--per-channel chooses each curve's keys itself (shortest paths under one \
                     price per key point); {flag} does not apply"
                )))
            };
            if self.method != MethodKind::Gwo {
                return refuse(&format!("--method {}", self.method.name()));
            }
            if self.levels.is_some() {
                return refuse("--levels");
            }
            if self.gap {
                return refuse("--gap");
            }
        }
        match self.target {
            Target::Ratio(r) if !(r > 0.0 && r <= 1.0) => {
                return Err(Error::Config(format!("--ratio must be in (0, 1], got {r}")));
            }
            Target::Tolerance(t) if t.is_physical() && self.metric == Metric::Channels => {
                return Err(Error::Config(
                    "--tolerance in a unit of length needs --metric positions (the channel error \
                     mixes degrees and file units): give a plain number, or drop --metric channels"
                        .into(),
                ));
            }
            _ => {}
        }
        if let Some(levels) = self.levels
            && levels < 2
        {
            return Err(Error::Config(format!(
                "--levels must be at least 2, got {levels}"
            )));
        }
        if let Some(gap) = self.max_gap {
            if gap < 2 {
                return Err(Error::Config(format!(
                    "--max-gap must be at least 2, got {gap}"
                )));
            }
            if self.metric == Metric::Positions && gap > LARGEST_POSITIONS_GAP {
                return Err(Error::Config(format!(
                    "--max-gap must be at most {LARGEST_POSITIONS_GAP} with --metric positions, got {gap}"
                )));
            }
        }
        if let (Some(a), Some(b)) = self.prepare.range
            && a > b
        {
            return Err(Error::Config(format!(
                "--range starts at frame {a}, after its end {b}"
            )));
        }
        Ok(())
    }
}
