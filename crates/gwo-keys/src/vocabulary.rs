//! The words every stage shares, as types: which error is measured
//! ([`Metric`]) and how frames between keys are rebuilt ([`Interpolation`]).
//! Both sit below every stage that uses them, so the costs, the solvers and
//! the per-channel keys share them without importing one another.

/// Which error the objective measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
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
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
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

    /// The interpolation a report or a page names (`linear` for anything unknown).
    pub fn from_name(name: &str) -> Interpolation {
        Self::parse(name).unwrap_or(Interpolation::Linear)
    }

    /// The interpolation named `name`, if it is one.
    pub fn parse(name: &str) -> Option<Interpolation> {
        match name {
            "linear" => Some(Interpolation::Linear),
            "slerp" => Some(Interpolation::Slerp),
            "cubic" => Some(Interpolation::Cubic),
            _ => None,
        }
    }
}
