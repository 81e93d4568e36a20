//! Keyframe selection methods behind one trait, so that `extract` and
//! `compare` treat them alike.
//!
//! A method sees a [`Problem`]: the clip's motion and skeleton and the
//! [`Objective`](crate::cost::objective::Objective) (segment costs and weight). It returns sorted key indices
//! that include the first and last frame. The optimizers (GWO, PSO, GA, QPSO) and
//! the exact solver minimise the fitness; the classic methods and `optimal
//! --count` are driven by a key count.
//!
//! This file is also the registry: one line per method, in the order tables
//! list them, gives its module, its [`MethodKind`], its name for `--method`
//! and reports, whether it is a population search, how it is built from the
//! settings, and its line of `--help`. A new method is its own file plus
//! its line there; the enum, the table and the count follow from the lines.

pub mod curves;
pub(crate) mod features;
pub mod search;
mod selector;

pub(crate) use crate::solve::trivial_keys;
pub use selector::{Problem, Selection, Selector, resolve_count};
pub(crate) use selector::{count_params, lock_in, with_ends};

use crate::error::{Error, Result};
use gwo::Variant;
use search::SearchSettings;

/// Builds a method from the settings and an optional key count.
type Build = fn(&MethodSettings, Option<usize>) -> Box<dyn Selector>;

/// What the registry knows of one method.
struct Entry {
    kind: MethodKind,
    name: &'static str,
    summary: &'static str,
    /// A population search: seeded, and it chooses its own count.
    optimizer: bool,
    build: Build,
}

/// The registry's lines become the method modules, [`MethodKind`] (each
/// variant documented by its summary), [`MethodKind::ALL`] and the table.
macro_rules! registry {
    ($($module:ident: $kind:ident, $name:literal, optimizer: $optimizer:literal, $build:expr, $summary:literal;)+) => {
        $(pub mod $module;)+

        /// A selection method.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum MethodKind {
            $(#[doc = $summary] $kind,)+
        }

        /// How many methods there are.
        const COUNT: usize = [$($name),+].len();

        const ENTRIES: [Entry; COUNT] = [
            $(Entry {
                kind: MethodKind::$kind,
                name: $name,
                summary: $summary,
                optimizer: $optimizer,
                build: $build,
            },)+
        ];

        impl MethodKind {
            /// Every method, in the order tables list them.
            pub const ALL: [MethodKind; COUNT] = [$(MethodKind::$kind),+];
        }
    };
}

registry! {
    gwo: Gwo, "gwo", optimizer: true, |s, _| Box::new(s.gwo()), "Binary Grey Wolf Optimizer (the paper's method)";
    pso: Pso, "pso", optimizer: true, |s, _| Box::new(s.pso()), "Binary particle swarm optimisation, same fitness";
    ga: Ga, "ga", optimizer: true, |s, _| Box::new(s.ga()), "Binary genetic algorithm, same fitness";
    qpso: Qpso, "qpso", optimizer: true, |s, _| Box::new(s.qpso()), "Binary quantum-behaved particle swarm (Sun et al. 2004), same fitness";
    uniform: Uniform, "uniform", optimizer: false, |_, count| Box::new(uniform::Uniform { count }), "K evenly spaced keys";
    motion_saliency: Saliency, "saliency", optimizer: false, |_, count| Box::new(motion_saliency::Saliency { count }), "Multiscale motion saliency (Halit and Capin 2011), K keys";
    quaternion: Quaternion, "quaternion", optimizer: false, |_, count| Box::new(quaternion::Quaternion { count }), "Quaternion pose-distance threshold walk (Li et al. 2015), K keys";
    distance_curve: DistanceCurve, "distance-curve", optimizer: false, |_, count| Box::new(distance_curve::DistanceCurve { count }), "Most prominent extrema of the distance-to-first-frame curve, K keys";
    simplify: Simplify, "simplify", optimizer: false, |_, count| Box::new(simplify::Simplify { count }), "Ramer-Douglas-Peucker curve simplification (Lim and Thalmann 2001), K keys";
    cluster: Cluster, "cluster", optimizer: false, |_, count| Box::new(cluster::Cluster { count }), "k-means of poses, the frame nearest each centre, K keys";
    decimate: Decimate, "decimate", optimizer: false, |_, count| Box::new(decimate::Decimate { count }), "Greedy removal of the key adding least error (after Liu et al.), K keys";
    salient_poses: Salient, "salient", optimizer: false, |_, count| Box::new(salient_poses::Salient { count }), "Exact least largest distance from the chords (Salient Poses, Roberts et al. 2019), K keys";
    optimal: Optimal, "optimal", optimizer: false, |_, count| Box::new(optimal::Optimal { count }), "The exact minimum of the same fitness (or of the error, with a count)";
}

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
    pub fn gwo(&self) -> gwo::Gwo {
        gwo::Gwo {
            search: self.search.clone(),
            variant: self.variant,
        }
    }

    /// PSO with these settings.
    pub fn pso(&self) -> pso::Pso {
        pso::Pso {
            search: self.search.clone(),
            coefficients: self.pso.clone(),
        }
    }

    /// QPSO with these settings.
    pub fn qpso(&self) -> qpso::Qpso {
        qpso::Qpso {
            search: self.search.clone(),
            contraction: self.qpso.clone(),
        }
    }

    /// GA with these settings.
    pub fn ga(&self) -> ga::Ga {
        ga::Ga {
            search: self.search.clone(),
            operators: self.ga.clone(),
        }
    }
}

impl MethodKind {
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
        (self.entry().build)(settings, count)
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
