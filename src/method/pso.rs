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

use super::gwo::{Gwo, InitDensity, Refine};
use super::random::Uniforms;
use super::{Problem, Selection, Selector, lock_in, refine, search_params, trivial_keys};
use crate::error::{Error, Result};
use crate::objective::Objective;

/// Settings of one PSO run.
#[derive(Debug, Clone, PartialEq)]
pub struct Pso {
    /// Swarm size.
    pub particles: usize,
    /// Iterations; with `particles` equal to GWO's wolves, the same number of evaluations.
    pub iterations: usize,
    /// The weight `l` of the objective (recorded in the report).
    pub weight: f64,
    /// Seed of the ChaCha8 generator.
    pub seed: u64,
    /// Inertia w.
    pub inertia: f64,
    /// Cognitive coefficient c1.
    pub c1: f64,
    /// Social coefficient c2.
    pub c2: f64,
    /// Velocity clamp vmax.
    pub vmax: f64,
    /// Initial key density.
    pub init_density: InitDensity,
    /// When to refine the global best.
    pub refine: Refine,
    /// Segments per window of the final refinement.
    pub refine_window: usize,
}

impl Default for Pso {
    fn default() -> Self {
        Pso {
            particles: 30,
            iterations: 100,
            weight: 0.3,
            seed: 0,
            inertia: 0.9,
            c1: 2.0,
            c2: 2.0,
            vmax: 6.0,
            init_density: InitDensity::Auto,
            refine: Refine::Alpha,
            refine_window: 4,
        }
    }
}

impl Pso {
    /// Binary PSO as published: half the frames keyed at start, no refinement.
    pub fn paper() -> Self {
        Pso {
            init_density: InitDensity::Fixed(0.5),
            refine: Refine::None,
            refine_window: 0,
            ..Pso::default()
        }
    }

    /// A swarm the size of `gwo`'s pack, with its iterations, seed, weight
    /// and improvements, and this module's defaults for the rest.
    pub fn like(gwo: &Gwo) -> Self {
        Pso {
            particles: gwo.wolves,
            iterations: gwo.iterations,
            weight: gwo.weight,
            seed: gwo.seed,
            init_density: gwo.init_density,
            refine: gwo.refine,
            refine_window: gwo.refine_window,
            ..Pso::default()
        }
    }

    /// Checks ranges; messages name the flag.
    pub fn validate(&self) -> Result<()> {
        if self.particles < 1 {
            return Err(Error::Config(
                "--wolves (particles) must be at least 1".into(),
            ));
        }
        if self.vmax.is_nan() || self.vmax <= 0.0 {
            return Err(Error::Config(format!(
                "--vmax must be positive, got {}",
                self.vmax
            )));
        }
        Ok(())
    }

    /// Runs the swarm.
    pub fn run(&self, objective: &Objective) -> Selection {
        let n = objective.frames();
        if let Some(keys) = trivial_keys(n) {
            return Selection::direct(keys);
        }
        let mut swarm: Vec<Particle> = (0..self.particles)
            .map(|p| {
                let mut random = Uniforms::stream(self.seed, p as u64 + 1);
                let density = self.init_density.for_wolf(p, self.particles);
                let keys = random.key_set(n, density);
                let v0 = (density / (1.0 - density).max(1e-12))
                    .ln()
                    .clamp(-self.vmax, self.vmax);
                let bits = to_bits(n, &keys);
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
        swarm.par_iter_mut().for_each(|p| {
            lock_in(objective, &mut p.keys);
            p.fitness = objective.fitness(&p.keys);
        });
        let mut evaluations = swarm.len() as u64;
        let mut best = (f64::INFINITY, Vec::new());
        self.absorb(&mut swarm, &mut best);
        if self.refine == Refine::Alpha {
            refine::improve_best(objective, &mut best, 0);
        }
        for _ in 0..self.iterations {
            let global = to_bits(n, &best.1);
            let (w, c1, c2, vmax) = (self.inertia, self.c1, self.c2, self.vmax);
            swarm.par_iter_mut().for_each(|p| {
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
                    let v = w * *vel
                        + c1 * r[0] * (f64::from(own) - x)
                        + c2 * r[1] * (f64::from(all) - x);
                    let v = v.clamp(-vmax, vmax);
                    *vel = v;
                    let on =
                        d == 0 || d == n - 1 || (r[2] as f32) * (1.0 + (-v as f32).exp()) < 1.0;
                    *bit = u8::from(on);
                    if on {
                        keys.push(d);
                    }
                }
                lock_in(objective, keys);
                *fitness = objective.fitness(keys);
            });
            evaluations += swarm.len() as u64;
            let before = best.0;
            self.absorb(&mut swarm, &mut best);
            if self.refine == Refine::Alpha && best.0 < before {
                refine::improve_best(objective, &mut best, 0);
            }
        }
        if self.refine != Refine::None {
            refine::improve_best(objective, &mut best, self.refine_window);
        }
        Selection {
            keys: best.1,
            evaluations,
            iterations: self.iterations as u64,
            notes: Vec::new(),
        }
    }

    /// Updates personal bests and the global best, in swarm order.
    fn absorb(&self, swarm: &mut [Particle], best: &mut (f64, Vec<usize>)) {
        for p in swarm {
            if p.fitness < p.best_fitness {
                p.best_fitness = p.fitness;
                p.best_bits.clone_from(&p.bits);
            }
            if p.fitness < best.0 {
                *best = (p.fitness, p.keys.clone());
            }
        }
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

fn to_bits(n: usize, keys: &[usize]) -> Vec<u8> {
    let mut bits = vec![0u8; n];
    for &k in keys {
        bits[k] = 1;
    }
    bits
}

impl Selector for Pso {
    fn name(&self) -> &'static str {
        "pso"
    }

    fn params(&self) -> Map<String, Value> {
        let mut p = Map::new();
        p.insert("particles".into(), json!(self.particles));
        p.insert("iterations".into(), json!(self.iterations));
        p.insert("inertia".into(), json!(self.inertia));
        p.insert("c1".into(), json!(self.c1));
        p.insert("c2".into(), json!(self.c2));
        p.insert("vmax".into(), json!(self.vmax));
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
