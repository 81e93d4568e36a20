//! `qpso`: binary quantum-behaved particle swarm optimisation on the same
//! fitness and budget as GWO, after Sun, Feng and Xu (2004), with a binary
//! move of this crate's own.
//!
//! QPSO has no velocities. Particle i's attractor p mixes its own best and
//! the swarm's best frame by frame (each bit from one of the two, drawn
//! evenly), and the mean best m is the share of particles whose best keys a
//! frame. A continuous QPSO moves to p +- beta |m - x| ln(1/u); here the bit
//! lands on the other side of the attractor, flipped, when that move is
//! longer than half a unit, i.e. with probability exp(-1 / (2 beta |m - x|)).
//! Where the swarm agrees nothing flips, which is how the swarm converges.
//! The contraction-expansion coefficient beta falls linearly from
//! `beta_start` to `beta_end` over the iterations, as Sun et al. recommend.
//!
//! Particles start as GWO's wolves and PSO's particles do (the same
//! densities and streams), each iteration scores every particle once, and the
//! shared driver refines the best as for GWO: with the same settings the same
//! number of evaluations. Particle p draws from stream p + 1 of
//! `ChaCha8Rng::seed_from_u64(seed)`, so the run does not depend on threads.

use rayon::prelude::*;
use serde_json::{Map, Value, json};

use super::search::{SearchSettings, Step, drive, key_bits};
use super::{Problem, Selection, Selector, lock_in, trivial_keys};
use crate::cost::objective::Objective;
use crate::error::{Error, Result};
use crate::random::Uniforms;

/// The contraction-expansion schedule.
#[derive(Debug, Clone, PartialEq)]
pub struct Contraction {
    /// beta at the first iteration.
    pub beta_start: f64,
    /// beta at the last iteration.
    pub beta_end: f64,
}

impl Default for Contraction {
    fn default() -> Self {
        Contraction {
            beta_start: 1.0,
            beta_end: 0.5,
        }
    }
}

/// Settings of one QPSO run.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Qpso {
    /// Swarm size (`population`), iterations, seed, start and refinement,
    /// shared with GWO.
    pub search: SearchSettings,
    /// The contraction-expansion schedule.
    pub contraction: Contraction,
}

impl Qpso {
    /// This method with its shared settings changed by `change`.
    pub fn with_search(mut self, change: impl FnOnce(&mut SearchSettings)) -> Self {
        change(&mut self.search);
        self
    }

    /// Checks ranges; messages name the setting.
    pub fn validate(&self) -> Result<()> {
        self.search.validate(1, "particles")?;
        for (name, b) in [
            ("beta_start", self.contraction.beta_start),
            ("beta_end", self.contraction.beta_end),
        ] {
            if !(b.is_finite() && b > 0.0) {
                return Err(Error::Config(format!(
                    "qpso {name} must be a positive number, got {b}"
                )));
            }
        }
        Ok(())
    }

    /// Runs the swarm.
    pub fn run(&self, objective: &Objective) -> Selection {
        if let Some(keys) = trivial_keys(objective.frames()) {
            return Selection::direct(keys);
        }
        let mut state = Swarm::new(self, objective);
        drive(&mut state, &self.search, objective, &mut |_, _| {})
    }
}

/// The swarm between iterations.
struct Swarm {
    particles: Vec<Particle>,
    best: (f64, Vec<usize>),
    evaluations: u64,
    /// beta for each iteration still to come.
    betas: Vec<f64>,
    iteration: usize,
}

struct Particle {
    bits: Vec<u8>,
    best_bits: Vec<u8>,
    keys: Vec<usize>,
    fitness: f64,
    best_fitness: f64,
    random: Uniforms,
}

impl Swarm {
    fn new(config: &Qpso, objective: &Objective) -> Self {
        let n = objective.frames();
        let size = config.search.population;
        let mut particles: Vec<Particle> = (0..size)
            .map(|p| {
                let mut random = Uniforms::stream(config.search.seed, p as u64 + 1);
                let density = config.search.init_density.for_member(p, size);
                let keys = random.key_set(n, density);
                Particle {
                    bits: Vec::new(),
                    best_bits: Vec::new(),
                    keys,
                    fitness: f64::INFINITY,
                    best_fitness: f64::INFINITY,
                    random,
                }
            })
            .collect();
        particles.par_iter_mut().for_each(|p| {
            lock_in(objective, &mut p.keys);
            p.bits = key_bits(n, &p.keys);
            p.best_bits = p.bits.clone();
            p.fitness = objective.fitness(&p.keys);
        });
        let iterations = config.search.iterations;
        let Contraction {
            beta_start,
            beta_end,
        } = config.contraction;
        let betas = (0..iterations)
            .map(|t| {
                let s = if iterations > 1 {
                    t as f64 / (iterations - 1) as f64
                } else {
                    0.0
                };
                beta_start + (beta_end - beta_start) * s
            })
            .collect();
        let mut swarm = Swarm {
            evaluations: particles.len() as u64,
            particles,
            best: (f64::INFINITY, Vec::new()),
            betas,
            iteration: 0,
        };
        swarm.absorb();
        swarm
    }

    /// Updates personal bests and the global best, in swarm order.
    fn absorb(&mut self) {
        for p in &mut self.particles {
            if p.fitness < p.best_fitness {
                p.best_fitness = p.fitness;
                p.best_bits.clone_from(&p.bits);
            }
            if p.fitness < self.best.0 {
                self.best = (p.fitness, p.keys.clone());
            }
        }
    }

    /// The mean best: for each frame, the share of personal bests keying it.
    fn mean_best(&self, n: usize) -> Vec<f64> {
        let mut share = vec![0.0; n];
        for p in &self.particles {
            for (s, &b) in share.iter_mut().zip(&p.best_bits) {
                *s += f64::from(b);
            }
        }
        let size = self.particles.len().max(1) as f64;
        share.iter_mut().for_each(|s| *s /= size);
        share
    }
}

impl Step for Swarm {
    fn step(&mut self, objective: &Objective) {
        let n = objective.frames();
        let global = key_bits(n, &self.best.1);
        let mean = self.mean_best(n);
        let beta = self
            .betas
            .get(self.iteration)
            .or(self.betas.last())
            .copied()
            .unwrap_or(1.0);
        self.iteration += 1;
        self.particles.par_iter_mut().for_each(|p| {
            let Particle {
                bits,
                best_bits,
                keys,
                random,
                fitness,
                ..
            } = p;
            keys.clear();
            let lanes = bits
                .iter_mut()
                .zip(best_bits.iter().zip(&global).zip(&mean));
            for (d, (bit, ((&own, &all), &m))) in lanes.enumerate() {
                let r = random.fractions::<2>();
                let attractor = if r[0] < 0.5 { own } else { all };
                let spread = beta * (m - f64::from(*bit)).abs();
                // ln(1/u) > 1 / (2 spread): the move crosses to the other bit.
                let flip = spread > 0.0 && -r[1].ln() * 2.0 * spread > 1.0;
                let on = d == 0 || d == n - 1 || ((attractor == 1) != flip);
                *bit = u8::from(on);
                if on {
                    keys.push(d);
                }
            }
            lock_in(objective, keys);
            // The bits follow the keys scored, locked frames included.
            for &k in keys.iter() {
                bits[k] = 1;
            }
            *fitness = objective.fitness(keys);
        });
        self.evaluations += self.particles.len() as u64;
        self.absorb();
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

impl Selector for Qpso {
    fn name(&self) -> &'static str {
        "qpso"
    }

    fn params(&self) -> Map<String, Value> {
        let mut p = Map::new();
        self.search.record(&mut p, "particles", "iterations");
        p.insert("beta_start".into(), json!(self.contraction.beta_start));
        p.insert("beta_end".into(), json!(self.contraction.beta_end));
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
    use crate::clip::motion::Motion;

    #[test]
    fn the_swarm_spends_the_budget_gwo_spends() {
        let values: Vec<f64> = (0..40).map(|n| ((n as f64) * 0.4).sin() * 10.0).collect();
        let m = Motion::from_rows(40, 1, values);
        let obj = Objective::new(&m, 0.3);
        let search = SearchSettings {
            population: 8,
            iterations: 12,
            ..SearchSettings::paper()
        };
        let q = Qpso {
            search: search.clone(),
            ..Qpso::default()
        }
        .run(&obj);
        let g = crate::method::gwo::Gwo {
            search,
            ..crate::method::gwo::Gwo::default()
        }
        .select(&Problem::new(&m, &obj))
        .unwrap();
        assert_eq!(q.evaluations, g.evaluations);
        assert_eq!(q.iterations, 12);
        assert_eq!(q.keys.first(), Some(&0));
        assert_eq!(q.keys.last(), Some(&39));
    }
}
