//! What the four population searches (GWO, PSO, GA, QPSO) share: their settings
//! and the loop that drives them.
//!
//! Each search is a step function over its population ([`Step`]); [`drive`]
//! runs the iterations, refines the best key set when it improves (the
//! memetic switch) and once more at the end, and tells an observer the best
//! fitness after every iteration. The weight `l` is not here: it belongs to
//! the [`Objective`] the search scores against.

use std::fmt;

use serde_json::{Map, Value, json};

use super::Selection;
use crate::cost::objective::Objective;
use crate::error::{Error, Result};
use crate::solve::refine;

/// Density of keys in the initial population.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum InitDensity {
    /// Every interior frame is a key with this probability (the paper: 0.5).
    Fixed(f64),
    /// Member w of K gets density 2^(-1 - 5w/(K-1)): from 1/2 down to 1/64, so
    /// the population spans dense to sparse key sets.
    Auto,
}

impl InitDensity {
    /// The density of member `member` of a population of `size`.
    pub(crate) fn for_member(self, member: usize, size: usize) -> f64 {
        match self {
            InitDensity::Fixed(d) => d,
            InitDensity::Auto => {
                let t = if size > 1 {
                    member as f64 / (size - 1) as f64
                } else {
                    0.0
                };
                0.5f64.powf(1.0 + 5.0 * t)
            }
        }
    }

    /// Parses `--init-density`: a number in (0, 1] or `auto`.
    pub fn parse(text: &str) -> Result<Self> {
        if text == "auto" {
            return Ok(InitDensity::Auto);
        }
        let bad = || {
            Error::Config(format!(
                "--init-density must be a number in (0, 1] or 'auto', got '{text}'"
            ))
        };
        let d: f64 = text.parse().map_err(|_| bad())?;
        if !(d > 0.0 && d <= 1.0) {
            return Err(bad());
        }
        Ok(InitDensity::Fixed(d))
    }
}

impl fmt::Display for InitDensity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            InitDensity::Fixed(d) => write!(f, "{d}"),
            InitDensity::Auto => f.write_str("auto"),
        }
    }
}

/// When to apply the local refinement.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refine {
    /// Never (the paper).
    None,
    /// Once, to the final best.
    Final,
    /// To every new best during the run (a memetic search), and the final one.
    Alpha,
}

impl Refine {
    /// Every value, in the order `--help` lists them.
    pub const ALL: [Refine; 3] = [Refine::Alpha, Refine::Final, Refine::None];

    /// Name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Refine::None => "none",
            Refine::Final => "final",
            Refine::Alpha => "alpha",
        }
    }
}

/// The settings GWO, PSO, GA and QPSO share.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchSettings {
    /// Pack, swarm or population size (`--wolves`).
    pub population: usize,
    /// Iterations or generations M.
    pub iterations: usize,
    /// Seed of the ChaCha8 generator.
    pub seed: u64,
    /// Initial key density.
    pub init_density: InitDensity,
    /// When to refine the best key set.
    pub refine: Refine,
    /// Segments per window of the final refinement (below 2: single-key moves only).
    pub refine_window: usize,
}

impl Default for SearchSettings {
    /// The tool's default: 30 members, 100 iterations, a sparse initial
    /// population, refined bests and a final window refinement over 4 segments.
    fn default() -> Self {
        SearchSettings {
            population: 30,
            iterations: 100,
            seed: 0,
            init_density: InitDensity::Auto,
            refine: Refine::Alpha,
            refine_window: 4,
        }
    }
}

impl SearchSettings {
    /// As published: half the frames keyed at start, no refinement.
    pub fn paper() -> Self {
        SearchSettings {
            init_density: InitDensity::Fixed(0.5),
            refine: Refine::None,
            refine_window: 0,
            ..SearchSettings::default()
        }
    }

    /// These settings with another seed.
    pub fn with_seed(&self, seed: u64) -> Self {
        SearchSettings {
            seed,
            ..self.clone()
        }
    }

    /// Checks ranges; messages name the flag. `least` is the smallest
    /// population the search works with.
    pub fn validate(&self, least: usize, why: &str) -> Result<()> {
        if self.population < least {
            return Err(Error::Config(format!(
                "--wolves must be at least {least} ({why}), got {}",
                self.population
            )));
        }
        if let InitDensity::Fixed(d) = self.init_density
            && !(d > 0.0 && d <= 1.0)
        {
            return Err(Error::Config(format!(
                "--init-density must be in (0, 1] or 'auto', got {d}"
            )));
        }
        Ok(())
    }

    /// Records the settings under `params` (`size` names the population:
    /// wolves, particles or population; `rounds` the iterations).
    pub(crate) fn record(&self, params: &mut Map<String, Value>, size: &str, rounds: &str) {
        params.insert(size.into(), json!(self.population));
        params.insert(rounds.into(), json!(self.iterations));
        params.insert("seed".into(), json!(self.seed));
        params.insert("init_density".into(), json!(self.init_density.to_string()));
        params.insert("refine".into(), json!(self.refine.name()));
        params.insert("refine_window".into(), json!(self.refine_window));
    }
}

/// A key set as one bit per frame (1 for a key), the form the swarms move.
pub(crate) fn key_bits(n: usize, keys: &[usize]) -> Vec<u8> {
    let mut bits = vec![0u8; n];
    for &k in keys {
        bits[k] = 1;
    }
    bits
}

/// One population search between iterations.
pub trait Step {
    /// One iteration: move and score the population, update the best.
    fn step(&mut self, objective: &Objective);
    /// The best key set found so far and its fitness.
    fn best(&self) -> (f64, &[usize]);
    /// Offers a key set found outside the population (a refinement); kept
    /// when it is better than the best.
    fn offer(&mut self, keys: Vec<usize>, fitness: f64);
    /// Fitness evaluations of whole key sets so far.
    fn evaluations(&self) -> u64;
}

/// Runs `state` for the configured iterations, refining as `settings` says,
/// and tells `observer` the best fitness after each iteration.
pub fn drive(
    state: &mut impl Step,
    settings: &SearchSettings,
    objective: &Objective,
    observer: &mut dyn FnMut(usize, f64),
) -> Selection {
    let refine_best = |state: &mut dyn Step, window: usize| {
        let keys = refine::polish(objective, state.best().1, window);
        let f = objective.fitness(&keys);
        state.offer(keys, f);
    };
    if settings.refine == Refine::Alpha {
        refine_best(state, 0);
    }
    for t in 0..settings.iterations {
        let before = state.best().0;
        state.step(objective);
        if settings.refine == Refine::Alpha && state.best().0 < before {
            refine_best(state, 0);
        }
        observer(t, state.best().0);
    }
    if settings.refine != Refine::None {
        refine_best(state, settings.refine_window);
    }
    Selection {
        keys: state.best().1.to_vec(),
        evaluations: state.evaluations(),
        iterations: settings.iterations as u64,
        notes: Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn densities_span_dense_to_sparse() {
        assert_eq!(InitDensity::Auto.for_member(0, 30), 0.5);
        assert_eq!(InitDensity::Auto.for_member(29, 30), 1.0 / 64.0);
        assert_eq!(InitDensity::Fixed(0.3).for_member(7, 30), 0.3);
        assert_eq!(InitDensity::parse("auto").unwrap(), InitDensity::Auto);
        assert_eq!(
            InitDensity::parse("0.25").unwrap(),
            InitDensity::Fixed(0.25)
        );
        assert_eq!(
            InitDensity::parse("0").unwrap_err().to_string(),
            "--init-density must be a number in (0, 1] or 'auto', got '0'"
        );
    }
}
