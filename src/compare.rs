//! `compare`: every method on every file, as the paper's Tables 1 and 2 and a
//! fitness table for the optimizers, with the exact optimum as the yardstick.
//!
//! Per file: GWO runs once per seed and its median key count is K. Table 1
//! gives frames, K and K/N. Table 2 gives each method's error E: count-driven
//! methods run at K; the optimizers (GWO, PSO, GA) choose their own counts, so
//! each run's excess is measured against the exact minimum error at that
//! run's own count. The fitness table compares the optimizers with the exact
//! minimum fitness. Stochastic methods report mean and standard deviation
//! over seeds; everything is deterministic for fixed seeds.

use std::time::Instant;

use rayon::prelude::*;
use serde::Serialize;

use crate::bvh::Clip;
use crate::error::Result;
use crate::extract::Method;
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
use crate::objective::Objective;
use crate::report::measure;

/// The methods `compare` can run, in table order.
pub const METHODS: [&str; 9] = [
    "gwo",
    "pso",
    "ga",
    "uniform",
    "saliency",
    "quaternion",
    "distance-curve",
    "simplify",
    "optimal",
];

/// Settings of a comparison (validated).
#[derive(Debug, Clone, PartialEq)]
pub struct CompareConfig {
    /// Method names from [`METHODS`], in the order given.
    pub methods: Vec<String>,
    /// Seeds 0..seeds for the stochastic methods.
    pub seeds: u64,
    /// The weight `l`.
    pub weight: f64,
    /// The GWO settings; PSO and GA use the same size, iterations and refinement.
    pub gwo: Gwo,
}

/// One run of one method.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Run {
    /// Seed (0 for deterministic methods).
    pub seed: u64,
    /// Keys chosen.
    pub keyframes: Vec<usize>,
    /// Number of keys.
    pub count: usize,
    /// E (eq. 12).
    pub error: f64,
    /// f (eq. 9).
    pub fitness: f64,
    /// Exact minimum E with `count` keys.
    pub optimal_error_at_count: f64,
    /// error / optimal_error_at_count - 1, in percent.
    pub excess_percent: f64,
    /// Fitness evaluations.
    pub evaluations: u64,
    /// Wall time in milliseconds.
    pub elapsed_ms: f64,
    /// Notes from the method (e.g. a count not hit exactly).
    pub notes: Vec<String>,
}

/// Mean and sample standard deviation.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct Stat {
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (0 for one value).
    pub sd: f64,
}

impl Stat {
    fn of(values: impl Iterator<Item = f64>) -> Stat {
        let v: Vec<f64> = values.collect();
        let n = v.len() as f64;
        let mean = v.iter().sum::<f64>() / n;
        let sd = if v.len() > 1 {
            (v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0)).sqrt()
        } else {
            0.0
        };
        Stat { mean, sd }
    }
}

/// One method on one file.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct MethodResult {
    /// Method name.
    pub method: String,
    /// True for the optimizers (own key count), false for count-driven methods (run at K).
    pub chooses_count: bool,
    /// Key count over runs.
    pub count: Stat,
    /// E over runs.
    pub error: Stat,
    /// Excess over the exact minimum error at each run's count, percent.
    pub excess_percent: Stat,
    /// Fitness over runs.
    pub fitness: Stat,
    /// fitness / optimal_fitness - 1 over runs, percent.
    pub gap_percent: Stat,
    /// Fitness evaluations per run (mean).
    pub evaluations: f64,
    /// Wall time per run (mean), ms.
    pub elapsed_ms: f64,
    /// Every run.
    pub runs: Vec<Run>,
}

/// All methods on one file.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct FileComparison {
    /// Input path as given.
    pub file: String,
    /// Frames N.
    pub frames: usize,
    /// Channels.
    pub channels: usize,
    /// K: the median of GWO's key counts over seeds (the exact optimum's count without GWO).
    pub count: usize,
    /// K / N.
    pub compression: f64,
    /// Exact minimum E with K keys.
    pub optimal_error_at_count: f64,
    /// Exact minimum fitness.
    pub optimal_fitness: f64,
    /// Key count of the exact minimum fitness.
    pub optimal_count: usize,
    /// Loader warnings.
    pub warnings: Vec<String>,
    /// Each method, in the configured order.
    pub methods: Vec<MethodResult>,
}

/// A whole comparison.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Comparison {
    /// Method names in column order.
    pub methods: Vec<String>,
    /// Seeds used for stochastic methods (0..seeds).
    pub seeds: u64,
    /// The weight `l`.
    pub weight: f64,
    /// GWO settings (PSO and GA share size, iterations and refinement).
    pub gwo: serde_json::Map<String, serde_json::Value>,
    /// One entry per file, in input order.
    pub files: Vec<FileComparison>,
    /// gwo-keys version.
    pub version: String,
}

impl CompareConfig {
    fn optimizer(&self, name: &str, seed: u64) -> Option<Method> {
        let g = Gwo {
            seed,
            weight: self.weight,
            ..self.gwo.clone()
        };
        Some(match name {
            "pso" => Method::Pso(Pso::like(&g)),
            "ga" => Method::Ga(Ga::like(&g)),
            "gwo" => Method::Gwo(g),
            _ => return None,
        })
    }

    fn counted(&self, name: &str, count: usize) -> Method {
        let count = Some(count);
        match name {
            "uniform" => Method::Uniform(Uniform { count }),
            "saliency" => Method::Saliency(Saliency { count }),
            "quaternion" => Method::Quaternion(Quaternion { count }),
            "distance-curve" => Method::DistanceCurve(DistanceCurve { count }),
            "simplify" => Method::Simplify(Simplify { count }),
            _ => Method::Optimal(Optimal {
                weight: self.weight,
                count,
            }),
        }
    }
}

fn run_once(clip: &Clip, problem: &Problem<'_>, selector: &dyn Selector, seed: u64) -> Result<Run> {
    let start = Instant::now();
    let sel = selector.select(problem)?;
    let elapsed_ms = start.elapsed().as_secs_f64() * 1e3;
    let m = measure(clip, problem.objective, &sel.keys);
    Ok(Run {
        seed,
        count: sel.keys.len(),
        keyframes: sel.keys,
        error: m.error,
        fitness: m.fitness,
        optimal_error_at_count: f64::NAN,
        excess_percent: f64::NAN,
        evaluations: sel.evaluations,
        elapsed_ms: (elapsed_ms * 1e3).round() / 1e3,
        notes: sel.notes,
    })
}

/// Compares the configured methods on one clip.
pub fn compare_clip(clip: &Clip, config: &CompareConfig) -> Result<FileComparison> {
    let objective = Objective::new(&clip.motion, config.weight);
    let problem = Problem::with_skeleton(&clip.motion, &clip.skeleton, &objective);
    let n = clip.motion.frames();
    let best_keys = optimal::minimum_fitness_keys(&objective);
    let optimal_fitness = measure(clip, &objective, &best_keys).fitness;

    let mut results: Vec<(String, bool, Vec<Run>)> = Vec::new();
    let seeds: Vec<u64> = (0..config.seeds.max(1)).collect();
    for name in config
        .methods
        .iter()
        .filter(|m| matches!(m.as_str(), "gwo" | "pso" | "ga"))
    {
        let runs = seeds
            .iter()
            .map(|&seed| {
                let method = config.optimizer(name, seed).expect("an optimizer name");
                run_once(clip, &problem, method.selector(), seed)
            })
            .collect::<Result<Vec<Run>>>()?;
        results.push((name.clone(), true, runs));
    }
    let count = match results.iter().find(|r| r.0 == "gwo") {
        Some((_, _, runs)) => {
            let mut counts: Vec<usize> = runs.iter().map(|r| r.count).collect();
            counts.sort_unstable();
            counts[(counts.len() - 1) / 2]
        }
        None => best_keys.len(),
    };
    let counted: Vec<&String> = config
        .methods
        .iter()
        .filter(|m| !matches!(m.as_str(), "gwo" | "pso" | "ga"))
        .collect();
    let counted_runs: Vec<Result<Run>> = counted
        .par_iter()
        .map(|name| run_once(clip, &problem, config.counted(name, count).selector(), 0))
        .collect();
    for (name, run) in counted.into_iter().zip(counted_runs) {
        results.push((name.clone(), false, vec![run?]));
    }

    // The exact minimum error at every count any run used.
    let max_count = results
        .iter()
        .flat_map(|r| r.2.iter().map(|run| run.count))
        .chain([count])
        .max()
        .unwrap_or(count);
    let floor = optimal::minimum_errors_up_to(&objective, max_count);
    let floor_at = |k: usize| if n <= 2 { 0.0 } else { floor[k] };
    let mut methods = Vec::new();
    for (name, chooses_count, mut runs) in results {
        for run in &mut runs {
            run.optimal_error_at_count = floor_at(run.count);
            run.excess_percent = excess(run.error, run.optimal_error_at_count);
        }
        methods.push(MethodResult {
            method: name,
            chooses_count,
            count: Stat::of(runs.iter().map(|r| r.count as f64)),
            error: Stat::of(runs.iter().map(|r| r.error)),
            excess_percent: Stat::of(runs.iter().map(|r| r.excess_percent)),
            fitness: Stat::of(runs.iter().map(|r| r.fitness)),
            gap_percent: Stat::of(runs.iter().map(|r| excess(r.fitness, optimal_fitness))),
            evaluations: runs.iter().map(|r| r.evaluations as f64).sum::<f64>() / runs.len() as f64,
            elapsed_ms: runs.iter().map(|r| r.elapsed_ms).sum::<f64>() / runs.len() as f64,
            runs,
        });
    }
    // Methods in the configured order.
    methods.sort_by_key(|m| config.methods.iter().position(|c| *c == m.method));
    Ok(FileComparison {
        file: clip.path.display().to_string(),
        frames: n,
        channels: clip.motion.channels(),
        count,
        compression: count as f64 / n as f64,
        optimal_error_at_count: floor_at(count),
        optimal_fitness,
        optimal_count: best_keys.len(),
        warnings: clip.warnings.clone(),
        methods,
    })
}

/// value / floor - 1 in percent; 0 when both are (numerically) zero.
fn excess(value: f64, floor: f64) -> f64 {
    if floor > 0.0 {
        (value / floor - 1.0) * 100.0
    } else if value <= 1e-12 {
        0.0
    } else {
        f64::INFINITY
    }
}

/// Compares the configured methods on every clip, in order.
pub fn compare(clips: &[Clip], config: &CompareConfig) -> Result<Comparison> {
    let files = clips
        .iter()
        .map(|c| compare_clip(c, config))
        .collect::<Result<Vec<_>>>()?;
    Ok(Comparison {
        methods: config.methods.clone(),
        seeds: config.seeds.max(1),
        weight: config.weight,
        gwo: config.gwo.params(),
        files,
        version: crate::VERSION.to_string(),
    })
}
