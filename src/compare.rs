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
use crate::method::optimal;
use crate::method::{MethodKind, MethodSettings};
use crate::method::{Problem, Selector};
use crate::objective::Objective;
use crate::report::measure;

/// Settings of a comparison (validated).
#[derive(Debug, Clone, PartialEq)]
pub struct CompareConfig {
    /// The methods, in column order.
    pub methods: Vec<MethodKind>,
    /// Seeds 0..seeds for the stochastic methods.
    pub seeds: u64,
    /// The weight `l`.
    pub weight: f64,
    /// The methods' settings (the optimizers share size, iterations and refinement).
    pub settings: MethodSettings,
}

impl CompareConfig {
    /// Every method with the default settings, 3 seeds, l = 0.3.
    pub fn new() -> Self {
        CompareConfig {
            methods: MethodKind::ALL.to_vec(),
            seeds: 3,
            weight: 0.3,
            settings: MethodSettings::default(),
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
        if self.seeds == 0 {
            return Err(crate::Error::Config("--seeds must be at least 1".into()));
        }
        if self.methods.is_empty() {
            return Err(crate::Error::Config("--methods names no method".into()));
        }
        for &m in &self.methods {
            self.settings.validate(m)?;
        }
        Ok(())
    }
}

impl Default for CompareConfig {
    fn default() -> Self {
        CompareConfig::new()
    }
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
    config.validate()?;
    let objective = Objective::new(&clip.motion, config.weight);
    let problem = Problem::with_skeleton(&clip.motion, &clip.skeleton, &objective);
    let n = clip.motion.frames();
    let best_keys = optimal::minimum_fitness_keys(&objective);
    let optimal_fitness = measure(clip, &objective, &best_keys).fitness;

    let mut results: Vec<(MethodKind, Vec<Run>)> = Vec::new();
    let seeds: Vec<u64> = (0..config.seeds.max(1)).collect();
    for &kind in config.methods.iter().filter(|m| m.is_optimizer()) {
        let runs = seeds
            .iter()
            .map(|&seed| {
                let method = kind.build(&config.settings.with_seed(seed), None);
                run_once(clip, &problem, method.as_ref(), seed)
            })
            .collect::<Result<Vec<Run>>>()?;
        results.push((kind, runs));
    }
    let count = match results.iter().find(|r| r.0 == MethodKind::Gwo) {
        Some((_, runs)) => {
            let mut counts: Vec<usize> = runs.iter().map(|r| r.count).collect();
            counts.sort_unstable();
            counts[(counts.len() - 1) / 2]
        }
        None => best_keys.len(),
    };
    let counted: Vec<MethodKind> = config
        .methods
        .iter()
        .copied()
        .filter(|m| !m.is_optimizer())
        .collect();
    let counted_runs: Vec<Result<Run>> = counted
        .par_iter()
        .map(|kind| {
            let method = kind.build(&config.settings, Some(count));
            run_once(clip, &problem, method.as_ref(), 0)
        })
        .collect();
    for (kind, run) in counted.into_iter().zip(counted_runs) {
        results.push((kind, vec![run?]));
    }

    // The exact minimum error at every count any run used.
    let max_count = results
        .iter()
        .flat_map(|r| r.1.iter().map(|run| run.count))
        .chain([count])
        .max()
        .unwrap_or(count);
    let floor = optimal::minimum_errors_up_to(&objective, max_count);
    let floor_at = |k: usize| if n <= 2 { 0.0 } else { floor[k] };
    let mut methods = Vec::new();
    for (kind, mut runs) in results {
        for run in &mut runs {
            run.optimal_error_at_count = floor_at(run.count);
            run.excess_percent = excess(run.error, run.optimal_error_at_count);
        }
        methods.push(MethodResult {
            method: kind.name().to_string(),
            chooses_count: kind.is_optimizer(),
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
    methods.sort_by_key(|m| config.methods.iter().position(|c| c.name() == m.method));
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

impl Comparison {
    /// Sets every wall time to 0, so comparisons of one kind of machine are byte-comparable.
    pub fn leave_out_timings(&mut self) {
        for f in &mut self.files {
            for m in &mut f.methods {
                m.elapsed_ms = 0.0;
                for r in &mut m.runs {
                    r.elapsed_ms = 0.0;
                }
            }
        }
    }
}

/// Compares the configured methods on every clip, in order.
pub fn compare(clips: &[Clip], config: &CompareConfig) -> Result<Comparison> {
    let files = clips
        .iter()
        .map(|c| compare_clip(c, config))
        .collect::<Result<Vec<_>>>()?;
    Ok(Comparison {
        methods: config
            .methods
            .iter()
            .map(|m| m.name().to_string())
            .collect(),
        seeds: config.seeds.max(1),
        weight: config.weight,
        gwo: config.settings.gwo().params(),
        files,
        version: crate::VERSION.to_string(),
    })
}
