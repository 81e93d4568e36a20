//! The extract job for one clip: build the objective, run the chosen method,
//! optionally solve exactly for the gap, and assemble the report.

use std::time::Instant;

use crate::bvh::Clip;
use crate::error::Result;
use crate::interpolate::Interpolation;
use crate::method::distance_curve::DistanceCurve;
use crate::method::ga::Ga;
use crate::method::gwo::Gwo;
use crate::method::optimal::{self, Optimal};
use crate::method::pso::Pso;
use crate::method::quaternion::Quaternion;
use crate::method::saliency::Saliency;
use crate::method::simplify::Simplify;
use crate::method::uniform::Uniform;
use crate::method::{Problem, Selector};
use crate::objective::{Metric, Objective};
use crate::positions::DEFAULT_SEARCH_GAP;
use crate::report::{Report, measure};

/// A validated method choice.
#[derive(Debug, Clone, PartialEq)]
pub enum Method {
    /// The binary Grey Wolf Optimizer.
    Gwo(Gwo),
    /// Binary particle swarm optimisation.
    Pso(Pso),
    /// A binary genetic algorithm.
    Ga(Ga),
    /// Evenly spaced keys.
    Uniform(Uniform),
    /// Multiscale motion saliency.
    Saliency(Saliency),
    /// Quaternion pose-distance threshold walk.
    Quaternion(Quaternion),
    /// Extrema of the distance-to-first-frame curve.
    DistanceCurve(DistanceCurve),
    /// Ramer-Douglas-Peucker curve simplification.
    Simplify(Simplify),
    /// The exact solver.
    Optimal(Optimal),
}

impl Method {
    /// The method as a [`Selector`].
    pub fn selector(&self) -> &dyn Selector {
        match self {
            Method::Gwo(m) => m,
            Method::Pso(m) => m,
            Method::Ga(m) => m,
            Method::Uniform(m) => m,
            Method::Saliency(m) => m,
            Method::Quaternion(m) => m,
            Method::DistanceCurve(m) => m,
            Method::Simplify(m) => m,
            Method::Optimal(m) => m,
        }
    }
}

/// Everything `extract` needs besides the clip.
#[derive(Debug, Clone, PartialEq)]
pub struct ExtractConfig {
    /// The method and its knobs.
    pub method: Method,
    /// The weight `l` of eq. (9).
    pub weight: f64,
    /// Also compute the exact optimum and the gap to it.
    pub gap: bool,
    /// How frames between keys are rebuilt for the position figures (and the positions metric).
    pub interp: Interpolation,
    /// The error the methods minimise.
    pub metric: Metric,
    /// With the channel metric: longest allowed distance between keys (`None`: no limit).
    pub max_gap: Option<usize>,
}

impl ExtractConfig {
    /// The metric the method searches: with `--metric positions` and no
    /// `--max-gap`, only the exact solver of the fitness goes unlimited; the
    /// others search gaps of up to [`DEFAULT_SEARCH_GAP`] frames.
    pub fn search_metric(&self) -> Metric {
        match (self.metric, &self.method) {
            (Metric::Positions { max_gap: None }, Method::Optimal(Optimal { count: None, .. })) => {
                self.metric
            }
            (Metric::Positions { max_gap: None }, _) => Metric::Positions {
                max_gap: Some(DEFAULT_SEARCH_GAP),
            },
            (metric, _) => metric,
        }
    }

    /// Checks the settings; errors name the flag.
    pub fn validate(&self) -> Result<()> {
        if !(0.0..=1.0).contains(&self.weight) {
            return Err(crate::Error::Config(format!(
                "--weight must be between 0 and 1, got {}",
                self.weight
            )));
        }
        match &self.method {
            Method::Gwo(g) => g.validate()?,
            Method::Pso(p) => p.validate()?,
            Method::Ga(g) => g.validate()?,
            _ => {}
        }
        Ok(())
    }
}

/// Runs the configured method on `clip` and reports the keys.
pub fn extract(clip: &Clip, config: &ExtractConfig) -> Result<Report> {
    config.validate()?;
    let metric = config.search_metric();
    if let Metric::Positions {
        max_gap: Some(max_gap),
    } = metric
        && clip.motion.frames().saturating_mul(max_gap) > crate::positions::TABLE_LIMIT
    {
        return Err(crate::Error::Config(format!(
            "--max-gap {max_gap} on {} frames needs more than 1 GiB for the positions table; use a smaller gap",
            clip.motion.frames()
        )));
    }
    let mut objective = Objective::build(
        &clip.motion,
        &clip.skeleton,
        config.weight,
        metric,
        config.interp,
    );
    if let (Metric::Channels, Some(gap)) = (config.metric, config.max_gap) {
        objective = objective.with_max_gap(gap);
    }
    let selector = config.method.selector();
    let start = Instant::now();
    let problem = Problem::with_skeleton(&clip.motion, &clip.skeleton, &objective);
    let selection = selector.select(&problem)?;
    let elapsed_ms = start.elapsed().as_secs_f64() * 1e3;
    let mut report = Report::new(
        clip,
        &objective,
        selector.name(),
        selector.params(),
        &selection,
        elapsed_ms,
        config.interp,
    );
    report.warnings.extend(selection.notes.iter().cloned());
    let max_gap = objective.costs().max_gap();
    if max_gap != usize::MAX {
        let widest = selection
            .keys
            .windows(2)
            .map(|w| w[1] - w[0])
            .max()
            .unwrap_or(0);
        if widest > max_gap {
            report.warnings.push(format!(
                "keys are {widest} frames apart, more than --max-gap {max_gap} allows; the method found no key set within it"
            ));
        } else if widest == max_gap && config.max_gap.is_some() {
            report.warnings.push(format!(
                "a gap between keys reached --max-gap {max_gap}; a larger gap may fit better"
            ));
        } else if widest == max_gap {
            report.warnings.push(format!(
                "a gap between keys reached {max_gap} frames, the longest this method searches \
                 with --metric positions; --max-gap G raises it (--method optimal needs no limit)"
            ));
        }
    }

    if config.gap {
        let optimum = match &config.method {
            // Already the optimum: no need to solve again.
            Method::Optimal(Optimal { count: None, .. }) => report.fitness,
            _ => {
                // The optimum without the heuristics' search limit, unless the user set one.
                let unlimited;
                let exact = match (config.metric, metric) {
                    (
                        Metric::Positions { max_gap: None },
                        Metric::Positions { max_gap: Some(_) },
                    ) => {
                        unlimited = Objective::build(
                            &clip.motion,
                            &clip.skeleton,
                            config.weight,
                            config.metric,
                            config.interp,
                        );
                        &unlimited
                    }
                    _ => &objective,
                };
                optimal::check_size(exact)?;
                let best = optimal::minimum_fitness_keys(exact);
                measure(clip, exact, &best).fitness
            }
        };
        report.set_optimum(optimum);
    }
    Ok(report)
}
