//! Keyframe selection methods behind one trait, so that `extract` and
//! `compare` treat them alike.
//!
//! A method sees a [`Problem`]: the clip's motion and skeleton and the
//! [`Objective`](crate::cost::objective::Objective) (segment costs and weight). It returns sorted key indices
//! that include the first and last frame. The optimizers (GWO, PSO, GA, QPSO) and
//! the exact solver minimise the fitness; the classic methods and `optimal
//! --count` are driven by a key count.
//!
//! This file is also the registry: [`MethodKind`] names every method, says
//! whether it chooses its own key count, and builds it from the settings. A
//! new method is its own file plus its entry here.

pub mod cluster;
pub mod curves;
pub mod decimate;
pub mod distance_curve;
pub(crate) mod features;
pub mod ga;
pub mod gwo;
pub mod motion_saliency;
pub mod optimal;
pub mod pso;
pub mod qpso;
pub mod quaternion;
pub mod salient_poses;
pub mod search;
mod selector;
pub mod simplify;
pub mod uniform;

pub(crate) use crate::solve::trivial_keys;
pub use selector::{Problem, Selection, Selector, resolve_count};
pub(crate) use selector::{count_params, lock_in, with_ends};

use crate::error::{Error, Result};
use cluster::Cluster;
use decimate::Decimate;
use distance_curve::DistanceCurve;
use ga::Ga;
use gwo::{Gwo, Variant};
use motion_saliency::Saliency;
use optimal::Optimal;
use pso::Pso;
use qpso::Qpso;
use quaternion::Quaternion;
use salient_poses::Salient;
use search::SearchSettings;
use simplify::Simplify;
use uniform::Uniform;

/// A selection method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum MethodKind {
    /// The binary Grey Wolf Optimizer (the paper's method).
    Gwo,
    /// Binary particle swarm optimisation.
    Pso,
    /// A binary genetic algorithm.
    Ga,
    /// Binary quantum-behaved particle swarm optimisation.
    Qpso,
    /// Evenly spaced keys.
    Uniform,
    /// Multiscale motion saliency.
    Saliency,
    /// Quaternion pose-distance threshold walk.
    Quaternion,
    /// Extrema of the distance-to-first-frame curve.
    DistanceCurve,
    /// Ramer-Douglas-Peucker curve simplification.
    Simplify,
    /// k-means of poses, a key per cluster.
    Cluster,
    /// Greedy removal of the key that adds least error.
    Decimate,
    /// The exact minimax selection (Salient Poses).
    Salient,
    /// The exact optimum of the same fitness.
    Optimal,
}

/// What the registry knows of one method.
struct Entry {
    kind: MethodKind,
    name: &'static str,
    summary: &'static str,
    /// A population search: seeded, and it chooses its own count.
    optimizer: bool,
}

const ENTRIES: [Entry; 13] = [
    Entry {
        kind: MethodKind::Gwo,
        name: "gwo",
        summary: "Binary Grey Wolf Optimizer (the paper's method)",
        optimizer: true,
    },
    Entry {
        kind: MethodKind::Pso,
        name: "pso",
        summary: "Binary particle swarm optimisation, same fitness",
        optimizer: true,
    },
    Entry {
        kind: MethodKind::Ga,
        name: "ga",
        summary: "Binary genetic algorithm, same fitness",
        optimizer: true,
    },
    Entry {
        kind: MethodKind::Qpso,
        name: "qpso",
        summary: "Binary quantum-behaved particle swarm (Sun et al. 2004), same fitness",
        optimizer: true,
    },
    Entry {
        kind: MethodKind::Uniform,
        name: "uniform",
        summary: "K evenly spaced keys",
        optimizer: false,
    },
    Entry {
        kind: MethodKind::Saliency,
        name: "saliency",
        summary: "Multiscale motion saliency (Halit and Capin 2011), K keys",
        optimizer: false,
    },
    Entry {
        kind: MethodKind::Quaternion,
        name: "quaternion",
        summary: "Quaternion pose-distance threshold walk (Li et al. 2015), K keys",
        optimizer: false,
    },
    Entry {
        kind: MethodKind::DistanceCurve,
        name: "distance-curve",
        summary: "Most prominent extrema of the distance-to-first-frame curve, K keys",
        optimizer: false,
    },
    Entry {
        kind: MethodKind::Simplify,
        name: "simplify",
        summary: "Ramer-Douglas-Peucker curve simplification (Lim and Thalmann 2001), K keys",
        optimizer: false,
    },
    Entry {
        kind: MethodKind::Cluster,
        name: "cluster",
        summary: "k-means of poses, the frame nearest each centre, K keys",
        optimizer: false,
    },
    Entry {
        kind: MethodKind::Decimate,
        name: "decimate",
        summary: "Greedy removal of the key adding least error (after Liu et al.), K keys",
        optimizer: false,
    },
    Entry {
        kind: MethodKind::Salient,
        name: "salient",
        summary: "Exact least largest distance from the chords (Salient Poses, Roberts et al. 2019), K keys",
        optimizer: false,
    },
    Entry {
        kind: MethodKind::Optimal,
        name: "optimal",
        summary: "The exact minimum of the same fitness (or of the error, with a count)",
        optimizer: false,
    },
];

/// The settings every method may draw on; each takes what it needs.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MethodSettings {
    /// What GWO, PSO, GA and QPSO share: size, iterations, seed, start, refinement.
    pub search: SearchSettings,
    /// GWO's binary position update.
    pub variant: Variant,
    /// PSO's velocity update.
    pub pso: pso::Coefficients,
    /// GA's operators.
    pub ga: ga::Operators,
    /// QPSO's contraction-expansion schedule.
    pub qpso: qpso::Contraction,
}

impl MethodSettings {
    /// The optimizers as published: half the frames keyed at start, no refinement.
    pub fn paper() -> Self {
        MethodSettings {
            search: SearchSettings::paper(),
            ..MethodSettings::default()
        }
    }

    /// These settings with another seed.
    pub fn with_seed(&self, seed: u64) -> Self {
        MethodSettings {
            search: self.search.with_seed(seed),
            ..self.clone()
        }
    }

    /// Checks the settings `kind` uses; messages name the flag.
    pub fn validate(&self, kind: MethodKind) -> Result<()> {
        match kind {
            MethodKind::Gwo => self.gwo().validate(),
            MethodKind::Pso => self.pso().validate(),
            MethodKind::Ga => self.ga().validate(),
            MethodKind::Qpso => self.qpso().validate(),
            _ => Ok(()),
        }
    }

    /// GWO with these settings.
    pub fn gwo(&self) -> Gwo {
        Gwo {
            search: self.search.clone(),
            variant: self.variant,
        }
    }

    /// PSO with these settings.
    pub fn pso(&self) -> Pso {
        Pso {
            search: self.search.clone(),
            coefficients: self.pso.clone(),
        }
    }

    /// QPSO with these settings.
    pub fn qpso(&self) -> Qpso {
        Qpso {
            search: self.search.clone(),
            contraction: self.qpso.clone(),
        }
    }

    /// GA with these settings.
    pub fn ga(&self) -> Ga {
        Ga {
            search: self.search.clone(),
            operators: self.ga.clone(),
        }
    }
}

impl MethodKind {
    /// Every method, in the order tables list them.
    pub const ALL: [MethodKind; 13] = [
        MethodKind::Gwo,
        MethodKind::Pso,
        MethodKind::Ga,
        MethodKind::Qpso,
        MethodKind::Uniform,
        MethodKind::Saliency,
        MethodKind::Quaternion,
        MethodKind::DistanceCurve,
        MethodKind::Simplify,
        MethodKind::Cluster,
        MethodKind::Decimate,
        MethodKind::Salient,
        MethodKind::Optimal,
    ];

    fn entry(self) -> &'static Entry {
        ENTRIES
            .iter()
            .find(|e| e.kind == self)
            .expect("every method has an entry")
    }

    /// The name used by `--method` and in reports.
    pub fn name(self) -> &'static str {
        self.entry().name
    }

    /// One line for `--help`.
    pub fn summary(self) -> &'static str {
        self.entry().summary
    }

    /// A population search (GWO, PSO, GA, QPSO): it draws on a seed, and chooses
    /// its own key count by the fitness.
    pub fn is_optimizer(self) -> bool {
        self.entry().optimizer
    }

    /// Whether, without a count, the method chooses its own (by the
    /// fitness); the others then use the exact optimum's count.
    pub fn chooses_count(self) -> bool {
        self.is_optimizer() || self == MethodKind::Optimal
    }

    /// The method named `name`; the error lists the choices.
    pub fn parse(name: &str) -> Result<MethodKind> {
        ENTRIES
            .iter()
            .find(|e| e.name == name)
            .map(|e| e.kind)
            .ok_or_else(|| {
                Error::Config(format!(
                    "unknown method '{name}' (choose from {})",
                    Self::names().join(", ")
                ))
            })
    }

    /// Every method's name, in table order.
    pub fn names() -> Vec<&'static str> {
        Self::ALL.iter().map(|m| m.name()).collect()
    }

    /// The method, ready to run: with `count`, count-driven methods (and the
    /// exact solver) keep exactly that many keys; the optimizers ignore it
    /// (their result is brought to the count afterwards).
    pub fn build(self, settings: &MethodSettings, count: Option<usize>) -> Box<dyn Selector> {
        match self {
            MethodKind::Gwo => Box::new(settings.gwo()),
            MethodKind::Pso => Box::new(settings.pso()),
            MethodKind::Ga => Box::new(settings.ga()),
            MethodKind::Qpso => Box::new(settings.qpso()),
            MethodKind::Uniform => Box::new(Uniform { count }),
            MethodKind::Saliency => Box::new(Saliency { count }),
            MethodKind::Quaternion => Box::new(Quaternion { count }),
            MethodKind::DistanceCurve => Box::new(DistanceCurve { count }),
            MethodKind::Simplify => Box::new(Simplify { count }),
            MethodKind::Cluster => Box::new(Cluster { count }),
            MethodKind::Decimate => Box::new(Decimate { count }),
            MethodKind::Salient => Box::new(Salient { count }),
            MethodKind::Optimal => Box::new(Optimal { count }),
        }
    }
}

impl std::fmt::Display for MethodKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_method_is_listed_once_and_builds_under_its_name() {
        assert_eq!(ENTRIES.len(), MethodKind::ALL.len());
        for (kind, entry) in MethodKind::ALL.iter().zip(&ENTRIES) {
            assert_eq!(*kind, entry.kind, "table order");
            assert_eq!(MethodKind::parse(kind.name()).unwrap(), *kind);
            let built = kind.build(&MethodSettings::default(), Some(3));
            assert_eq!(built.name(), kind.name());
        }
        assert_eq!(
            MethodKind::parse("wolf").unwrap_err().to_string(),
            "unknown method 'wolf' (choose from gwo, pso, ga, qpso, uniform, saliency, quaternion, \
             distance-curve, simplify, cluster, decimate, salient, optimal)"
        );
    }
}
