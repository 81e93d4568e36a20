//! `compare`: every method on every file, as the paper's Tables 1 and 2 and a
//! fitness table for the optimizers, with the exact optimum as the yardstick.
//!
//! Per file: GWO runs once per seed and its median key count is K. Table 1
//! gives frames, K and K/N. Table 2 gives each method's error E: count-driven
//! methods run at K; the optimizers (GWO, PSO, GA, QPSO) choose their own counts, so
//! each run's excess is measured against the exact minimum error at that
//! run's own count. The fitness table compares the optimizers with the exact
//! minimum fitness. Stochastic methods report mean and standard deviation
//! over seeds; everything is deterministic for fixed seeds.

use rayon::prelude::*;
use serde::Serialize;

use crate::clip::Clip;
use crate::clip::prepare::Preparation;
use crate::clip::units::UnitChoice;
use crate::error::Result;
use crate::method::{MethodKind, MethodSettings, Selector};
use crate::pipeline::config::ExtractConfig;
use crate::pipeline::plan::Plan;
use crate::report::Report;
use crate::solve::optimal;
use crate::vocabulary::Interpolation;
use crate::vocabulary::Metric;
use crate::vocabulary::Target;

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
    /// The error measured and minimised (the paper's: channels).
    pub metric: Metric,
    /// How frames between keys are rebuilt.
    pub interp: Interpolation,
    /// How clips are prepared (angles, T-pose lead-in).
    pub prepare: Preparation,
    /// The clips' unit of length, for the joint errors in centimetres.
    pub units: UnitChoice,
}

impl CompareConfig {
    /// Every method with the default settings, 3 seeds, l = 0.3.
    pub fn new() -> Self {
        CompareConfig {
            methods: MethodKind::ALL.to_vec(),
            seeds: 3,
            weight: 0.3,
            settings: MethodSettings::default(),
            metric: Metric::Positions,
            interp: Interpolation::Linear,
            prepare: Preparation::default(),
            units: UnitChoice::Auto,
        }
    }

    /// The extract config of one run of `method` with `settings` and `target`.
    fn run_config(
        &self,
        method: MethodKind,
        settings: MethodSettings,
        target: Target,
    ) -> ExtractConfig {
        ExtractConfig {
            method,
            settings,
            weight: self.weight,
            interp: self.interp,
            metric: self.metric,
            prepare: self.prepare.clone(),
            units: self.units,
            target,
            ..ExtractConfig::new(method)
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
    /// RMS joint displacement of the rebuild, cm.
    pub position_rmse_cm: f64,
    /// The largest joint displacement, cm.
    pub position_max_cm: f64,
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
    /// RMS joint displacement over runs, cm.
    pub position_rmse_cm: Stat,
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
    /// Frames N extracted from (the file's, less a T-pose lead-in).
    pub frames: usize,
    /// The clip's unit of length (the joint errors are in cm).
    pub units: String,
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
    /// The error measured: `channels` or `positions`.
    pub metric: String,
    /// GWO settings (PSO, GA and QPSO share size, iterations and refinement).
    pub gwo: serde_json::Map<String, serde_json::Value>,
    /// One entry per file, in input order.
    pub files: Vec<FileComparison>,
    /// Consistency of key phases across the clips' gait cycles, when asked
    /// for (`compare --consistency`, [`crate::study::consistency::across_cycles`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub consistency: Option<Consistency>,
    /// The fastest third of the one clip and every method's keys in it, when
    /// asked for (`compare --plot`, [`crate::study::speed::fastest_third`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fastest_third: Option<FastStretch>,
    /// gwo-keys version.
    pub version: String,
}

/// One run through the extract pipeline: plan, select, report.
fn run_once(clip: &Clip, config: &ExtractConfig, seed: u64) -> Result<(Run, Report)> {
    let plan = Plan::resolve(clip, config)?;
    let outcome = crate::pipeline::select::select(&plan)?;
    let report = Report::new(&crate::pipeline::measure::measure(&plan, &outcome));
    let run = Run {
        seed,
        count: report.count,
        keyframes: report.key_indices(),
        error: report.error,
        fitness: report.fitness,
        optimal_error_at_count: f64::NAN,
        excess_percent: f64::NAN,
        position_rmse_cm: report.position_rmse_cm,
        position_max_cm: report.position_max.distance_cm,
        evaluations: outcome.selection.evaluations,
        elapsed_ms: (outcome.elapsed_ms * 1e3).round() / 1e3,
        notes: outcome.selection.notes.clone(),
    };
    Ok((run, report))
}

/// Compares the configured methods on one clip.
pub fn compare_clip(clip: &Clip, config: &CompareConfig) -> Result<FileComparison> {
    config.validate()?;
    let mut results: Vec<(MethodKind, Vec<Run>)> = Vec::new();
    let seeds: Vec<u64> = (0..config.seeds.max(1)).collect();
    for &kind in config.methods.iter().filter(|m| m.is_optimizer()) {
        let runs = seeds
            .iter()
            .map(|&seed| {
                let settings = config.settings.with_seed(seed);
                let run = config.run_config(kind, settings, Target::Fitness);
                run_once(clip, &run, seed).map(|r| r.0)
            })
            .collect::<Result<Vec<Run>>>()?;
        results.push((kind, runs));
    }
    // The exact optimum of the fitness, and the frames every method sees.
    let exact = config.run_config(
        MethodKind::Optimal,
        config.settings.clone(),
        Target::Fitness,
    );
    let (best_run, best_report) = run_once(clip, &exact, 0)?;
    let optimal_fitness = best_report.fitness;
    let n = best_report.range_frames;
    let count = match results.iter().find(|r| r.0 == MethodKind::Gwo) {
        Some((_, runs)) => {
            let mut counts: Vec<usize> = runs.iter().map(|r| r.count).collect();
            counts.sort_unstable();
            counts[(counts.len() - 1) / 2]
        }
        None => best_run.count,
    };
    let counted: Vec<MethodKind> = config
        .methods
        .iter()
        .copied()
        .filter(|m| !m.is_optimizer())
        .collect();
    let counted_runs: Vec<Result<Run>> = counted
        .par_iter()
        .map(|&kind| {
            let run = config.run_config(kind, config.settings.clone(), Target::Count(count));
            match run_once(clip, &run, 0) {
                Ok((run, _)) => Ok(run),
                // The exact count with the joint-position metric searches a
                // band of gaps that K keys may not fit in: no run, said why.
                Err(crate::Error::Config(why)) if kind == MethodKind::Optimal => Ok(Run {
                    seed: 0,
                    keyframes: Vec::new(),
                    count,
                    error: f64::NAN,
                    fitness: f64::NAN,
                    optimal_error_at_count: f64::NAN,
                    excess_percent: f64::NAN,
                    position_rmse_cm: f64::NAN,
                    position_max_cm: f64::NAN,
                    evaluations: 0,
                    elapsed_ms: 0.0,
                    notes: vec![why],
                }),
                Err(e) => Err(e),
            }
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
    let floor = least_errors(clip, config, max_count)?;
    // Counts the exact solver could not reach (a band too narrow for them) have no floor.
    let floor_at = |k: usize| {
        if n <= 2 {
            0.0
        } else {
            floor
                .get(k)
                .copied()
                .filter(|e| e.is_finite())
                .unwrap_or(f64::NAN)
        }
    };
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
            position_rmse_cm: Stat::of(runs.iter().map(|r| r.position_rmse_cm)),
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
        units: best_report.units.clone(),
        channels: clip.motion.channels(),
        count,
        compression: count as f64 / n as f64,
        optimal_error_at_count: floor_at(count),
        optimal_fitness,
        optimal_count: best_run.count,
        warnings: best_report.warnings.clone(),
        methods,
    })
}

/// The least E with every count up to `max_count` (index = count): the
/// exact solver's `--levels` table (within its named band with the
/// joint-position metric).
fn least_errors(clip: &Clip, config: &CompareConfig, max_count: usize) -> Result<Vec<f64>> {
    let mut levels = config.run_config(
        MethodKind::Optimal,
        config.settings.clone(),
        Target::Fitness,
    );
    levels.levels = Some(max_count.max(2));
    let plan = Plan::resolve(clip, &levels)?;
    let Some((max, objective)) = &plan.levels else {
        return Ok(Vec::new());
    };
    objective.costs().check_exact_size()?;
    Ok(optimal::minimum_errors_up_to(objective, *max))
}

/// value / floor - 1 in percent; 0 when both are (numerically) zero.
fn excess(value: f64, floor: f64) -> f64 {
    if floor.is_nan() || value.is_nan() {
        f64::NAN
    } else if floor > 0.0 {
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
        metric: config.metric.name().to_string(),
        gwo: config.settings.gwo().params(),
        files,
        consistency: None,
        fastest_third: None,
        version: crate::VERSION.to_string(),
    })
}

// What the studies of a comparison add to it, kept here beside the
// comparison that holds them: computed by [`crate::study::consistency::across_cycles`]
// and [`crate::study::speed::fastest_third`].

/// The gait found in one clip of a comparison.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ClipGait {
    /// Input path as given.
    pub file: String,
    /// The reference foot's End Site, when a gait was found.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub foot: Option<String>,
    /// Heel strikes of the reference foot within the range.
    pub strikes: usize,
    /// Gait cycles within the range.
    pub cycles: usize,
    /// Mean cycle length, frames (0 without a cycle).
    pub mean_cycle_frames: f64,
    /// Why the clip has no gait (it is then left out of the measure).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub no_gait: Option<String>,
}

/// One method's spread of key phases across the clips with a gait.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct MethodSpread {
    /// Method name (or [`crate::study::consistency::RANDOM`]).
    pub method: String,
    /// Key phases per run, summed over clips (mean over runs).
    pub phased_keys: f64,
    /// Mean over ordered clip pairs of D(a, b), in cycles (mean over runs).
    pub spread: f64,
    /// The same, each D(a, b) over what chance gives (1 = no consistency).
    pub vs_chance: f64,
}

/// The consistency of every method on a comparison's clips.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Consistency {
    /// Every clip, in input order.
    pub clips: Vec<ClipGait>,
    /// Every method in column order, then the random baseline; empty when
    /// fewer than two clips have a gait.
    pub methods: Vec<MethodSpread>,
}

/// One method's keys in the fastest stretch.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct KeysInStretch {
    /// Method name.
    pub method: String,
    /// Keys per run (mean over runs).
    pub keys: f64,
    /// Keys inside the stretch per run (mean over runs).
    pub inside: f64,
    /// Keys inside over all keys, per run (mean over runs).
    pub share: f64,
    /// Keys per frame inside over keys per frame outside, per run (mean over
    /// runs): 1 for keys spread evenly, above 1 where they gather in the stretch.
    pub density_ratio: f64,
}

/// The fastest third of one clip and every method's keys in it.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct FastStretch {
    /// Input path as given.
    pub file: String,
    /// The stretch's first file frame.
    pub first: usize,
    /// The stretch's last file frame.
    pub last: usize,
    /// The stretch's share of the frames compared.
    pub frame_share: f64,
    /// The stretch's share of the clip's summed pose speed.
    pub speed_share: f64,
    /// Every method, in column order.
    pub methods: Vec<KeysInStretch>,
    /// The pose speed of every frame compared, from `offset` on (for pictures).
    #[serde(skip)]
    pub speed: Vec<f64>,
    /// The file frame of `speed[0]`.
    #[serde(skip)]
    pub offset: usize,
}
