//! `ga`: a binary genetic algorithm on the same fitness as GWO.
//!
//! Tournament selection, uniform or one-point crossover, bit-flip mutation
//! (sampled with geometric skips, as keys are sparse) and elitism. Key sets
//! stay sorted frame lists; the first and last frame are always keys. Child
//! slot i draws from stream i + 1 of `ChaCha8Rng::seed_from_u64(seed)`, so
//! children are bred in parallel without depending on the thread count. The
//! same refinement switches as GWO apply to the best individual.

use rayon::prelude::*;
use serde_json::{Map, Value, json};

use super::gwo::{Gwo, InitDensity, Refine};
use super::random::Uniforms;
use super::{Problem, Selection, Selector, lock_in, refine, search_params, trivial_keys};
use crate::error::{Error, Result};
use crate::objective::Objective;

/// Crossover operator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Crossover {
    /// Each differing bit from either parent with probability 1/2.
    Uniform,
    /// Frames before a random cut from one parent, the rest from the other.
    OnePoint,
}

impl Crossover {
    /// Name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Crossover::Uniform => "uniform",
            Crossover::OnePoint => "one-point",
        }
    }
}

/// Settings of one GA run.
#[derive(Debug, Clone, PartialEq)]
pub struct Ga {
    /// Population size.
    pub population: usize,
    /// Generations.
    pub generations: usize,
    /// The weight `l` of the objective (recorded in the report).
    pub weight: f64,
    /// Seed of the ChaCha8 generator.
    pub seed: u64,
    /// Crossover operator.
    pub crossover: Crossover,
    /// Probability that a child is a crossover rather than a copy of one parent.
    pub crossover_rate: f64,
    /// Per-bit flip probability; `None` is 1/N.
    pub mutation_rate: Option<f64>,
    /// Tournament size.
    pub tournament: usize,
    /// Best individuals copied unchanged into the next generation.
    pub elitism: usize,
    /// Initial key density.
    pub init_density: InitDensity,
    /// When to refine the best individual.
    pub refine: Refine,
    /// Segments per window of the final refinement.
    pub refine_window: usize,
}

impl Default for Ga {
    fn default() -> Self {
        Ga {
            population: 30,
            generations: 100,
            weight: 0.3,
            seed: 0,
            crossover: Crossover::Uniform,
            crossover_rate: 0.9,
            mutation_rate: None,
            tournament: 2,
            elitism: 2,
            init_density: InitDensity::Auto,
            refine: Refine::Alpha,
            refine_window: 4,
        }
    }
}

impl Ga {
    /// A plain GA: half the frames keyed at start, no refinement.
    pub fn paper() -> Self {
        Ga {
            init_density: InitDensity::Fixed(0.5),
            refine: Refine::None,
            refine_window: 0,
            ..Ga::default()
        }
    }

    /// A population the size of `gwo`'s pack, with its iterations (as
    /// generations), seed, weight and improvements, and this module's
    /// defaults for the rest.
    pub fn like(gwo: &Gwo) -> Self {
        Ga {
            population: gwo.wolves,
            generations: gwo.iterations,
            weight: gwo.weight,
            seed: gwo.seed,
            init_density: gwo.init_density,
            refine: gwo.refine,
            refine_window: gwo.refine_window,
            ..Ga::default()
        }
    }

    /// Checks ranges; messages name the flag.
    pub fn validate(&self) -> Result<()> {
        if self.population < 2 || self.elitism >= self.population || self.tournament < 1 {
            return Err(Error::Config(format!(
                "--wolves (population) must exceed the {} elites and be at least 2, got {}",
                self.elitism, self.population
            )));
        }
        Ok(())
    }

    /// Runs the GA.
    pub fn run(&self, objective: &Objective) -> Selection {
        let n = objective.frames();
        if let Some(keys) = trivial_keys(n) {
            return Selection::direct(keys);
        }
        let mut streams: Vec<Uniforms> = (0..self.population)
            .map(|i| Uniforms::stream(self.seed, i as u64 + 1))
            .collect();
        let mut pop: Vec<(f64, Vec<usize>)> = streams
            .iter_mut()
            .enumerate()
            .map(|(i, r)| {
                (
                    f64::INFINITY,
                    r.key_set(n, self.init_density.for_wolf(i, self.population)),
                )
            })
            .collect();
        pop.par_iter_mut()
            .for_each(|(f, k)| *f = objective.fitness(k));
        let mut evaluations = pop.len() as u64;
        let mut best = best_of(&pop);
        if self.refine == Refine::Alpha {
            refine::improve_best(objective, &mut best, 0);
        }
        let rate = self
            .mutation_rate
            .unwrap_or(1.0 / n as f64)
            .clamp(1e-12, 0.5);
        let log_q = (1.0 - rate).ln();
        for _ in 0..self.generations {
            let mut order: Vec<usize> = (0..pop.len()).collect();
            order.sort_by(|&a, &b| pop[a].0.total_cmp(&pop[b].0).then(a.cmp(&b)));
            let elites: Vec<(f64, Vec<usize>)> = order[..self.elitism]
                .iter()
                .map(|&i| pop[i].clone())
                .collect();
            let parents = &pop;
            let children: Vec<(f64, Vec<usize>)> = streams[self.elitism..]
                .par_iter_mut()
                .map(|random| {
                    let a = self.pick(parents, random);
                    let b = self.pick(parents, random);
                    let mut child = if random.fraction() < self.crossover_rate {
                        match self.crossover {
                            Crossover::Uniform => {
                                uniform_cross(&parents[a].1, &parents[b].1, random)
                            }
                            Crossover::OnePoint => {
                                one_point(&parents[a].1, &parents[b].1, n, random)
                            }
                        }
                    } else {
                        parents[a].1.clone()
                    };
                    mutate(&mut child, n, log_q, random);
                    lock_in(objective, &mut child);
                    (objective.fitness(&child), child)
                })
                .collect();
            evaluations += children.len() as u64;
            pop = elites.into_iter().chain(children).collect();
            let candidate = best_of(&pop);
            if candidate.0 < best.0 {
                best = candidate;
                if self.refine == Refine::Alpha {
                    refine::improve_best(objective, &mut best, 0);
                }
            }
        }
        if self.refine != Refine::None {
            refine::improve_best(objective, &mut best, self.refine_window);
        }
        Selection {
            keys: best.1,
            evaluations,
            iterations: self.generations as u64,
            notes: Vec::new(),
        }
    }

    /// Tournament selection: the fittest of `tournament` random individuals.
    fn pick(&self, pop: &[(f64, Vec<usize>)], random: &mut Uniforms) -> usize {
        let mut winner = random.index(pop.len());
        for _ in 1..self.tournament {
            let other = random.index(pop.len());
            if pop[other].0 < pop[winner].0 {
                winner = other;
            }
        }
        winner
    }
}

/// The fittest individual (first among equals).
fn best_of(pop: &[(f64, Vec<usize>)]) -> (f64, Vec<usize>) {
    pop.iter()
        .fold(None::<&(f64, Vec<usize>)>, |b, x| match b {
            Some(b) if b.0 <= x.0 => Some(b),
            _ => Some(x),
        })
        .expect("population is not empty")
        .clone()
}

/// Keys of both parents kept; keys of one kept with probability 1/2.
fn uniform_cross(a: &[usize], b: &[usize], random: &mut Uniforms) -> Vec<usize> {
    let (mut i, mut j) = (0, 0);
    let mut out = Vec::with_capacity(a.len().max(b.len()));
    while i < a.len() || j < b.len() {
        let (x, y) = (
            a.get(i).copied().unwrap_or(usize::MAX),
            b.get(j).copied().unwrap_or(usize::MAX),
        );
        let frame = x.min(y);
        let both = x == y;
        i += usize::from(x == frame);
        j += usize::from(y == frame);
        if both || random.fraction() < 0.5 {
            out.push(frame);
        }
    }
    out
}

/// Frames before a random cut from `a`, the rest from `b`.
fn one_point(a: &[usize], b: &[usize], n: usize, random: &mut Uniforms) -> Vec<usize> {
    let cut = 1 + random.index(n - 1);
    a.iter()
        .copied()
        .filter(|&k| k < cut)
        .chain(b.iter().copied().filter(|&k| k >= cut))
        .collect()
}

/// Flips each interior bit with the mutation rate; keeps both ends.
fn mutate(keys: &mut Vec<usize>, n: usize, log_q: f64, random: &mut Uniforms) {
    let mut flips = Vec::new();
    let mut p = 1usize;
    loop {
        p = p.saturating_add(random.geometric(log_q));
        if p >= n - 1 {
            break;
        }
        flips.push(p);
        p += 1;
    }
    if !flips.is_empty() {
        let mut merged = Vec::with_capacity(keys.len() + flips.len());
        let (mut i, mut j) = (0, 0);
        while i < keys.len() || j < flips.len() {
            let (x, y) = (
                keys.get(i).copied().unwrap_or(usize::MAX),
                flips.get(j).copied().unwrap_or(usize::MAX),
            );
            if x == y {
                i += 1;
                j += 1;
            } else if x < y {
                merged.push(x);
                i += 1;
            } else {
                merged.push(y);
                j += 1;
            }
        }
        *keys = merged;
    }
    if keys.first() != Some(&0) {
        keys.insert(0, 0);
    }
    if keys.last() != Some(&(n - 1)) {
        keys.push(n - 1);
    }
}

impl Selector for Ga {
    fn name(&self) -> &'static str {
        "ga"
    }

    fn params(&self) -> Map<String, Value> {
        let mut p = Map::new();
        p.insert("population".into(), json!(self.population));
        p.insert("generations".into(), json!(self.generations));
        p.insert("crossover".into(), json!(self.crossover.name()));
        p.insert("crossover_rate".into(), json!(self.crossover_rate));
        p.insert("mutation_rate".into(), json!(self.mutation_rate));
        p.insert("tournament".into(), json!(self.tournament));
        p.insert("elitism".into(), json!(self.elitism));
        search_params(
            &mut p,
            self.seed,
            self.weight,
            self.init_density,
            self.refine,
            self.refine_window,
        );
        p
    }

    fn select(&self, problem: &Problem<'_>) -> Result<Selection> {
        self.validate()?;
        Ok(self.run(problem.objective))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mutation_keeps_ends_and_order() {
        let mut r = Uniforms::new(4);
        for _ in 0..100 {
            let mut keys = vec![0, 10, 20, 49];
            mutate(&mut keys, 50, (1.0f64 - 0.2).ln(), &mut r);
            assert_eq!((keys[0], *keys.last().unwrap()), (0, 49));
            assert!(keys.windows(2).all(|w| w[0] < w[1]), "{keys:?}");
        }
    }

    #[test]
    fn uniform_crossover_keeps_shared_keys() {
        let mut r = Uniforms::new(5);
        for _ in 0..50 {
            let c = uniform_cross(&[0, 3, 7, 9], &[0, 5, 7, 9], &mut r);
            assert!(c.contains(&0) && c.contains(&7) && c.contains(&9));
            assert!(c.windows(2).all(|w| w[0] < w[1]));
        }
    }
}
