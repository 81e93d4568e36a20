//! The words every stage shares, as types: which error is measured
//! ([`Metric`]), how frames between keys are rebuilt ([`Interpolation`]),
//! what is stored ([`Storage`]) and what decides the key count
//! ([`Target`]). They sit below every stage that uses them, so the costs,
//! the solvers and the pipeline share them without importing one another.
//! Their names are spelled here and nowhere else: the command line and the
//! report's JSON are the only places they are strings.

use crate::clip::units::Length;

/// Which error the objective measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Metric {
    /// Channel space, the paper's E.
    Channels,
    /// Joint positions after forward kinematics.
    Positions,
}

impl Metric {
    /// Name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Metric::Channels => "channels",
            Metric::Positions => "positions",
        }
    }
}

/// How frames between keys are rebuilt.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Interpolation {
    /// Every channel linearly (the paper).
    Linear,
    /// Positions linearly; joint rotations by quaternion slerp.
    Slerp,
    /// Every channel by a Catmull-Rom cubic through the keys ([`crate::cost::cubic`]).
    Cubic,
}

impl Interpolation {
    /// Name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Interpolation::Linear => "linear",
            Interpolation::Slerp => "slerp",
            Interpolation::Cubic => "cubic",
        }
    }

    /// The interpolation named `name`, if it is one.
    pub fn parse(name: &str) -> Option<Interpolation> {
        [
            Interpolation::Linear,
            Interpolation::Slerp,
            Interpolation::Cubic,
        ]
        .into_iter()
        .find(|i| i.name() == name)
    }
}

/// What a key set stores.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Storage {
    /// Whole poses: every channel keyed on the same frames (the paper).
    #[default]
    Poses,
    /// Each group of channels keyed on its own frames, under one budget of
    /// key points (`--per-channel`, [`crate::cost::per_channel`]).
    PerChannel,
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
    /// The fewest keys whose largest per-frame error is at most T (`--tolerance`):
    /// a joint displacement (any length) with the positions metric, the
    /// channel error vector's length (file units only) with the channel metric.
    Tolerance(Length),
}
