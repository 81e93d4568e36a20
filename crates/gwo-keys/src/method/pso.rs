//! `pso`: binary particle swarm optimisation (Kennedy and Eberhart 1997) on
//! the same fitness as GWO.
//!
//! Each particle has a real velocity per frame; the bit is 1 with probability
//! sigmoid(v): v <- w v + c1 r1 (pbest - x) + c2 r2 (gbest - x), clamped to
//! [-vmax, vmax]. Initial velocities are logit(initial density), so the swarm
//! starts as sparse as the GWO pack does. Particle p draws from stream p + 1 of
//! `ChaCha8Rng::seed_from_u64(seed)`, so the run does not depend on threads.
//! The same refinement switches as GWO apply to the global best.

use rayon::prelude::*;
use serde_json::{Map, Value, json};

use super::search::{SearchSettings, Step, drive, key_bits};
use super::{Problem, Selection, Selector, lock_in, trivial_keys};
use crate::cost::objective::Objective;
use crate::error::{Error, Result};
use crate::random::Uniforms;

/// The coefficients of the velocity update.
#[derive(Debug, Clone, PartialEq)]
pub struct Coefficients {
    /// Inertia w.
    pub inertia: f64,
    /// Cognitive coefficient c1.
    pub c1: f64,
    /// Social coefficient c2.
    pub c2: f64,
    /// Velocity clamp vmax.
    pub vmax: f64,
}

impl Default for Coefficients {
    fn default() -> Self {
        Coefficients {
            inertia: 0.9,
            c1: 2.0,
            c2: 2.0,
            vmax: 6.0,
        }
    }
}

/// Settings of one PSO run.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Pso {
    /// Swarm size (`population`), iterations, seed, start and refinement;
    /// with GWO's settings, the same number of evaluations.
    pub search: SearchSettings,
    /// The velocity update.
    pub coefficients: Coefficients,
}

impl Pso {
    /// Binary PSO as published: half the frames keyed at start, no refinement.
    pub fn paper() -> Self {
        Pso {
            search: SearchSettings::paper(),
            ..Pso::default()
        }
    }

    /// This method with its shared settings changed by `change`.
    pub fn with_search(mut self, change: impl FnOnce(&mut SearchSettings)) -> Self {
        change(&mut self.search);
        self
    }

    /// Checks ranges; messages name the flag.
    pub fn validate(&self) -> Result<()> {
        self.search.validate(1, "particles")?;
        let vmax = self.coefficients.vmax;
        if vmax.is_nan() || vmax <= 0.0 {
            return Err(Error::Config(format!(
                "--vmax must be positive, got {vmax}"
            )));
        }
        for (flag, v) in [
            ("--inertia", self.coefficients.inertia),
            ("--c1", self.coefficients.c1),
            ("--c2", self.coefficients.c2),
        ] {
            if !v.is_finite() {
                return Err(Error::Config(format!(
                    "{flag} must be a finite number, got {v}"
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
    coefficients: Coefficients,
    particles: Vec<Particle>,
    best: (f64, Vec<usize>),
    evaluations: u64,
}

impl Swarm {
    fn new(config: &Pso, objective: &Objective) -> Self {
        let n = objective.frames();
        let size = config.search.population;
        let vmax = config.coefficients.vmax;
        let mut particles: Vec<Particle> = (0..size)
            .map(|p| {
                let mut random = Uniforms::stream(config.search.seed, p as u64 + 1);
                let density = config.search.init_density.for_member(p, size);
                let keys = random.key_set(n, density);
                let v0 = (density / (1.0 - density).max(1e-12))
                    .ln()
                    .clamp(-vmax, vmax);
                let bits = key_bits(n, &keys);
                Particle {
                    velocity: vec![v0; n],
                    best_bits: bits.clone(),
                    bits,
                    fitness: f64::INFINITY,
                    best_fitness: f64::INFINITY,
                    keys,
                    random,
                }
            })
            .collect();
        particles.par_iter_mut().for_each(|p| {
            lock_in(objective, &mut p.keys);
            p.fitness = objective.fitness(&p.keys);
        });
        let mut swarm = Swarm {
            coefficients: config.coefficients.clone(),
            evaluations: particles.len() as u64,
            particles,
            best: (f64::INFINITY, Vec::new()),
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
}

impl Step for Swarm {
    fn step(&mut self, objective: &Objective) {
        let n = objective.frames();
        let global = key_bits(n, &self.best.1);
        let Coefficients {
            inertia: w,
            c1,
            c2,
            vmax,
        } = self.coefficients;
        self.particles.par_iter_mut().for_each(|p| {
            let Particle {
                bits,
                velocity,
                best_bits,
                keys,
                random,
                fitness,
                ..
            } = p;
            keys.clear();
            let lanes = bits
                .iter_mut()
                .zip(velocity.iter_mut())
                .zip(best_bits.iter().zip(&global));
            for (d, ((bit, vel), (&own, &all))) in lanes.enumerate() {
                let r = random.fractions::<3>();
                let x = f64::from(*bit);
                let v =
                    w * *vel + c1 * r[0] * (f64::from(own) - x) + c2 * r[1] * (f64::from(all) - x);
                let v = v.clamp(-vmax, vmax);
                *vel = v;
                let on = d == 0 || d == n - 1 || (r[2] as f32) * (1.0 + (-v as f32).exp()) < 1.0;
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

struct Particle {
    bits: Vec<u8>,
    velocity: Vec<f64>,
    best_bits: Vec<u8>,
    keys: Vec<usize>,
    fitness: f64,
    best_fitness: f64,
    random: Uniforms,
}

impl Selector for Pso {
    fn name(&self) -> &'static str {
        "pso"
    }

    fn params(&self) -> Map<String, Value> {
        let mut p = Map::new();
        self.search.record(&mut p, "particles", "iterations");
        let c = &self.coefficients;
        p.insert("inertia".into(), json!(c.inertia));
        p.insert("c1".into(), json!(c.c1));
        p.insert("c2".into(), json!(c.c2));
        p.insert("vmax".into(), json!(c.vmax));
        p
    }

    fn select(&self, problem: &Problem<'_>) -> Result<Selection> {
        self.validate()?;
        Ok(self.run(problem.objective))
    }
}
