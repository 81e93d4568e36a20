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

use super::search::{SearchSettings, Step, drive};
use super::{Problem, Selection, Selector, lock_in, trivial_keys};
use crate::cost::objective::Objective;
use crate::error::{Error, Result};
use crate::random::Uniforms;

/// Crossover operator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Crossover {
    /// Each differing bit from either parent with probability 1/2.
    Uniform,
    /// Frames before a random cut from one parent, the rest from the other.
    OnePoint,
}

impl Crossover {
    /// Every operator, in the order `--help` lists them.
    pub const ALL: [Crossover; 2] = [Crossover::Uniform, Crossover::OnePoint];

    /// Name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Crossover::Uniform => "uniform",
            Crossover::OnePoint => "one-point",
        }
    }
}

/// The breeding operators.
#[derive(Debug, Clone, PartialEq)]
pub struct Operators {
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
}

impl Default for Operators {
    fn default() -> Self {
        Operators {
            crossover: Crossover::Uniform,
            crossover_rate: 0.9,
            mutation_rate: None,
            tournament: 2,
            elitism: 2,
        }
    }
}

/// Settings of one GA run.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Ga {
    /// Population size, generations (`iterations`), seed, start and refinement.
    pub search: SearchSettings,
    /// Selection, crossover and mutation.
    pub operators: Operators,
}

impl Ga {
    /// A plain GA: half the frames keyed at start, no refinement.
    pub fn paper() -> Self {
        Ga {
            search: SearchSettings::paper(),
            ..Ga::default()
        }
    }

    /// This method with its shared settings changed by `change`.
    pub fn with_search(mut self, change: impl FnOnce(&mut SearchSettings)) -> Self {
        change(&mut self.search);
        self
    }

    /// Checks ranges; messages name the flag.
    pub fn validate(&self) -> Result<()> {
        let o = &self.operators;
        self.search.validate(2, "a population to breed")?;
        if o.elitism >= self.search.population {
            return Err(Error::Config(format!(
                "--elitism must be below --wolves (the population), got {} of {}",
                o.elitism, self.search.population
            )));
        }
        if o.tournament < 1 {
            return Err(Error::Config(
                "--tournament must be at least 1, got 0".into(),
            ));
        }
        if !(0.0..=1.0).contains(&o.crossover_rate) {
            return Err(Error::Config(format!(
                "--crossover-rate must be between 0 and 1, got {}",
                o.crossover_rate
            )));
        }
        if let Some(m) = o.mutation_rate
            && !(m > 0.0 && m <= 0.5)
        {
            return Err(Error::Config(format!(
                "--mutation-rate must be in (0, 0.5], got {m}"
            )));
        }
        Ok(())
    }

    /// Runs the GA.
    pub fn run(&self, objective: &Objective) -> Selection {
        if let Some(keys) = trivial_keys(objective.frames()) {
            return Selection::direct(keys);
        }
        let mut state = Population::new(self, objective);
        drive(&mut state, &self.search, objective, &mut |_, _| {})
    }
}

/// The population between generations.
struct Population {
    operators: Operators,
    streams: Vec<Uniforms>,
    members: Vec<(f64, Vec<usize>)>,
    best: (f64, Vec<usize>),
    log_q: f64,
    evaluations: u64,
}

impl Population {
    fn new(config: &Ga, objective: &Objective) -> Self {
        let n = objective.frames();
        let size = config.search.population;
        let mut streams: Vec<Uniforms> = (0..size)
            .map(|i| Uniforms::stream(config.search.seed, i as u64 + 1))
            .collect();
        let mut members: Vec<(f64, Vec<usize>)> = streams
            .iter_mut()
            .enumerate()
            .map(|(i, r)| {
                let density = config.search.init_density.for_member(i, size);
                (f64::INFINITY, r.key_set(n, density))
            })
            .collect();
        members.par_iter_mut().for_each(|(f, k)| {
            lock_in(objective, k);
            *f = objective.fitness(k);
        });
        let rate = config
            .operators
            .mutation_rate
            .unwrap_or(1.0 / n as f64)
            .clamp(1e-12, 0.5);
        Population {
            operators: config.operators.clone(),
            streams,
            evaluations: members.len() as u64,
            best: best_of(&members),
            members,
            log_q: (1.0 - rate).ln(),
        }
    }

    /// Tournament selection: the fittest of `tournament` random individuals.
    fn pick(tournament: usize, pop: &[(f64, Vec<usize>)], random: &mut Uniforms) -> usize {
        let mut winner = random.index(pop.len());
        for _ in 1..tournament {
            let other = random.index(pop.len());
            if pop[other].0 < pop[winner].0 {
                winner = other;
            }
        }
        winner
    }
}

impl Step for Population {
    fn step(&mut self, objective: &Objective) {
        let n = objective.frames();
        let o = &self.operators;
        let pop = &self.members;
        let mut order: Vec<usize> = (0..pop.len()).collect();
        order.sort_by(|&a, &b| pop[a].0.total_cmp(&pop[b].0).then(a.cmp(&b)));
        let elites: Vec<(f64, Vec<usize>)> =
            order[..o.elitism].iter().map(|&i| pop[i].clone()).collect();
        let log_q = self.log_q;
        let children: Vec<(f64, Vec<usize>)> = self.streams[o.elitism..]
            .par_iter_mut()
            .map(|random| {
                let a = Self::pick(o.tournament, pop, random);
                let b = Self::pick(o.tournament, pop, random);
                let mut child = if random.fraction() < o.crossover_rate {
                    match o.crossover {
                        Crossover::Uniform => uniform_cross(&pop[a].1, &pop[b].1, random),
                        Crossover::OnePoint => one_point(&pop[a].1, &pop[b].1, n, random),
                    }
                } else {
                    pop[a].1.clone()
                };
                mutate(&mut child, n, log_q, random);
                lock_in(objective, &mut child);
                (objective.fitness(&child), child)
            })
            .collect();
        self.evaluations += children.len() as u64;
        self.members = elites.into_iter().chain(children).collect();
        let candidate = best_of(&self.members);
        if candidate.0 < self.best.0 {
            self.best = candidate;
        }
    }

    fn best(&self) -> (f64, &[usize]) {
        (self.best.0, &self.best.1)
    }

    fn offer(&mut self, keys: Vec<usize>, fitness: f64) {
        if fitness < self.best.0 {
            self.best = (fitness, keys);
        }
    }

    fn evaluations(&self) -> u64 {
        self.evaluations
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
        self.search.record(&mut p, "population", "generations");
        let o = &self.operators;
        p.insert("crossover".into(), json!(o.crossover.name()));
        p.insert("crossover_rate".into(), json!(o.crossover_rate));
        p.insert("mutation_rate".into(), json!(o.mutation_rate));
        p.insert("tournament".into(), json!(o.tournament));
        p.insert("elitism".into(), json!(o.elitism));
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
