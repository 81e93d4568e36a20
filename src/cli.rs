//! Command-line interface: clap definitions, turned into validated configs.
//!
//! Nothing below [`run`] sees a clap type. Output goes to stdout or, with
//! `-o`, to a file written atomically; errors are returned for `main` to print
//! as one line.

use std::io::Write;
use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

use crate::batch;
use crate::bvh::{self, Clip};
use crate::compare::{self, CompareConfig};
use crate::error::{Error, Result};
use crate::extract::{ExtractConfig, Method, Target, extract};
use crate::interpolate::{Interpolation, reconstruct_with};
use crate::method::distance_curve::DistanceCurve;
use crate::method::ga::{Crossover, Ga};
use crate::method::gwo::{Gwo, InitDensity, Refine, Variant};
use crate::method::optimal::Optimal;
use crate::method::pso::Pso;
use crate::method::quaternion::Quaternion;
use crate::method::saliency::Saliency;
use crate::method::simplify::Simplify;
use crate::method::uniform::Uniform;
use crate::motion::Motion;
use crate::objective::Metric;
use crate::output::write_atomic;
use crate::prepare::Preparation;
use crate::table;

/// Keyframe extraction for BVH motion capture (binary Grey Wolf Optimizer and the exact optimum).
#[derive(Debug, Parser)]
#[command(name = "gwo-keys", version, about, long_about = None)]
pub struct Cli {
    /// Worker threads for scoring (0 = one per core). Results do not depend on it.
    #[arg(long, global = true, default_value_t = 0, value_name = "N")]
    pub threads: usize,

    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Extract keyframes from BVH files: one file gives a JSON object, several (or -r folders) JSON Lines.
    Extract(ExtractArgs),
    /// Show a BVH file's joints, channels, frames, frame time and warnings.
    Info(InfoArgs),
    /// Run every method on BVH files and print the paper's Tables 1 and 2 and an optimizer fitness table.
    Compare(CompareArgs),
    /// Rebuild a full-length BVH from a clip and its keys (as written by extract).
    Reconstruct(ReconstructArgs),
    /// Draw the key poses as stick figures above a timeline of error and speed, as SVG.
    Plot(PlotArgs),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum ViewArg {
    /// The side, front or top plane, whichever holds the most joint motion.
    Auto,
    /// Looking along X (Z right, Y up).
    Side,
    /// Looking along Z (X right, Y up).
    Front,
    /// Looking down Y (X right, Z up).
    Top,
}

impl ViewArg {
    fn view(self) -> crate::plot::View {
        match self {
            ViewArg::Auto => crate::plot::View::Auto,
            ViewArg::Side => crate::plot::View::Side,
            ViewArg::Front => crate::plot::View::Front,
            ViewArg::Top => crate::plot::View::Top,
        }
    }
}

#[derive(Debug, Args)]
struct PlotArgs {
    /// BVH file the keys belong to.
    input: PathBuf,

    /// Keys: a JSON report from extract (its `keyframes`) or a JSON array of frame indices.
    #[arg(long, value_name = "FILE")]
    keys: PathBuf,

    /// Write the SVG here (atomically) instead of stdout.
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,

    /// Plane of the stick figures.
    #[arg(long, value_enum, default_value_t = ViewArg::Auto)]
    view: ViewArg,

    /// How frames between keys are rebuilt for the error curve.
    #[arg(long, value_enum, default_value_t = InterpArg::Linear)]
    interp: InterpArg,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum MetricArg {
    /// Squared channel-space interpolation error (the paper's E).
    Channels,
    /// Squared joint-position error, world space, file units.
    Positions,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum InterpArg {
    /// Every channel linearly (the paper).
    Linear,
    /// Positions linearly, joint rotations by quaternion slerp on the shorter arc.
    Slerp,
}

impl InterpArg {
    fn interpolation(self) -> Interpolation {
        match self {
            InterpArg::Linear => Interpolation::Linear,
            InterpArg::Slerp => Interpolation::Slerp,
        }
    }
}

#[derive(Debug, Args)]
struct ReconstructArgs {
    /// BVH file the keys were extracted from.
    input: PathBuf,

    /// Keys: a JSON report from extract (its `keyframes`) or a JSON array of frame indices.
    #[arg(long, value_name = "FILE")]
    keys: PathBuf,

    /// Write the BVH here (atomically) instead of stdout.
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,

    /// How frames between keys are rebuilt.
    #[arg(long, value_enum, default_value_t = InterpArg::Linear)]
    interp: InterpArg,
}

/// Selection method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum MethodArg {
    /// Binary Grey Wolf Optimizer (the paper's method).
    Gwo,
    /// Binary particle swarm optimisation, same fitness.
    Pso,
    /// Binary genetic algorithm, same fitness.
    Ga,
    /// K evenly spaced keys.
    Uniform,
    /// Multiscale motion saliency (Halit and Capin 2011), K keys.
    Saliency,
    /// Quaternion pose-distance threshold walk (Li et al. 2015), K keys.
    Quaternion,
    /// Most prominent extrema of the distance-to-first-frame curve, K keys.
    DistanceCurve,
    /// Ramer-Douglas-Peucker curve simplification (Lim and Thalmann 2001), K keys.
    Simplify,
    /// The exact minimum of the same fitness (or of the error, with --count).
    Optimal,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum CrossoverArg {
    /// Each differing key from either parent with probability 1/2.
    Uniform,
    /// One random cut.
    OnePoint,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum FormatArg {
    /// Markdown tables.
    Markdown,
    /// One CSV row per file and method.
    Csv,
    /// Every number, as JSON.
    Json,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum VariantArg {
    /// Sigmoid of the averaged position (Emary et al. bGWO2).
    Bgwo2,
    /// Per-leader sigmoid step, then stochastic crossover (Emary et al. bGWO1).
    Bgwo1,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum RefineArg {
    /// Refine every new alpha during the run, and the final one.
    Alpha,
    /// Refine only the final alpha.
    Final,
    /// No refinement (the paper).
    None,
}

#[derive(Debug, Args)]
struct ExtractArgs {
    /// BVH files or, with -r, folders. One file prints one JSON object; more give JSON Lines.
    #[arg(required = true)]
    inputs: Vec<PathBuf>,

    /// Extract every .bvh below the folders given.
    #[arg(short, long)]
    recursive: bool,

    /// Write one <name>.keys.json per clip below this folder, mirroring the input tree.
    #[arg(long, value_name = "DIR", conflicts_with = "output")]
    out_dir: Option<PathBuf>,

    /// Skip clips already recorded in the output (-o file, or --out-dir files).
    #[arg(long)]
    resume: bool,

    /// Only shard I of N of the sorted clip list (every N-th clip from the I-th), for cluster array jobs.
    #[arg(long, value_name = "I/N")]
    shard: Option<String>,

    /// Clips processed in parallel (0 = one per core).
    #[arg(long, default_value_t = 0, value_name = "N")]
    jobs: usize,

    /// No progress bar or summary; only errors on stderr.
    #[arg(short, long)]
    quiet: bool,

    /// Write the JSON (Lines) here, atomically, instead of stdout.
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,

    /// Selection method.
    #[arg(long, value_enum, default_value_t = MethodArg::Gwo)]
    method: MethodArg,

    /// Weight l of the error term in f = l*E/Emax + (1-l)*keys/N.
    #[arg(long, default_value_t = 0.3, value_name = "L")]
    weight: f64,

    /// Exactly K keys, for every method (optimal: the exact least error with K keys; GWO, PSO
    /// and GA: their result brought to K keys). Without it, count-driven methods use the exact
    /// optimum's count.
    #[arg(long, value_name = "K")]
    count: Option<usize>,

    /// round(R x frames) keys, as --count.
    #[arg(long, value_name = "R")]
    ratio: Option<f64>,

    /// The fewest keys whose largest per-frame error is at most T (channel error vector length,
    /// or joint displacement with --metric positions): exact with --method optimal, else the
    /// smallest count found by bisection at which the method stays within T.
    #[arg(long, value_name = "T")]
    tolerance: Option<f64>,

    /// Extract only from frames START to END (both included; either may be left out, as in
    /// 120: or :300). Indices in the output stay the file's.
    #[arg(long, value_name = "START:END")]
    range: Option<String>,

    /// Frames that must be keys, comma-separated (file indices).
    #[arg(long, value_delimiter = ',', value_name = "F,F,...")]
    lock: Vec<usize>,

    /// Unwrap rotation channels along time (add multiples of 360 so neighbouring frames differ
    /// by at most 180) before interpolating and scoring; poses are unchanged.
    #[arg(long)]
    unwrap: bool,

    /// Leave out a T-pose lead-in frame 0 (all rotations zero, a sharp jump into frame 1).
    #[arg(long)]
    skip_tpose: bool,

    /// Also report the exact least error for every key count from 2 to MAX (default 50), and
    /// the knee of that curve.
    #[arg(long, value_name = "MAX", num_args = 0..=1, default_missing_value = "50")]
    levels: Option<usize>,

    #[command(flatten)]
    search: SearchArgs,

    /// Also compute the exact optimum and report optimal_fitness and optimality_gap (O(N^2) extra).
    #[arg(long)]
    gap: bool,

    /// How frames between keys are rebuilt: for position_rmse/position_max, and for --metric positions.
    #[arg(long, value_enum, default_value_t = InterpArg::Linear)]
    interp: InterpArg,

    /// Error to minimise: channel space (the paper's E) or joint positions after forward kinematics.
    #[arg(long, value_enum, default_value_t = MetricArg::Channels)]
    metric: MetricArg,

    /// Longest allowed distance between consecutive keys, in frames; every method and the exact
    /// solver work within it. Channels: no limit by default (the exact solver is O(N x G), and
    /// above 20000 frames needs it). Positions: the exact solver has no limit by default (above
    /// 5000 frames it needs one); the other methods, --count and --levels search 64 frames
    /// (cost grows as N x G^2).
    #[arg(long, value_name = "G")]
    max_gap: Option<usize>,

    /// Also write a BVH holding only the key poses, in order (frame indices are in the JSON).
    #[arg(long, value_name = "FILE")]
    write_keys: Option<PathBuf>,

    /// Also draw the key poses and a timeline to this SVG file (as `gwo-keys plot`).
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,

    /// With --plot: plane of the stick figures.
    #[arg(long, value_enum, default_value_t = ViewArg::Auto)]
    view: ViewArg,
}

/// Knobs of the optimizers (GWO, and PSO/GA where they apply).
#[derive(Debug, Args)]
struct SearchArgs {
    /// GWO/PSO/GA: pack, swarm or population size.
    #[arg(long, default_value_t = 30, value_name = "K")]
    wolves: usize,

    /// GWO/PSO/GA: iterations or generations M (GWO: a falls linearly from 2 to 0 over them).
    #[arg(long, default_value_t = 100, value_name = "M")]
    iterations: usize,

    /// GWO/PSO/GA: seed of the ChaCha8 random generator.
    #[arg(long, default_value_t = 0)]
    seed: u64,

    /// GWO: binary form of the position update.
    #[arg(long, value_enum, default_value_t = VariantArg::Bgwo2)]
    variant: VariantArg,

    /// GWO/PSO/GA: key density of the initial population, in (0, 1], or 'auto' (wolves spread from 1/2 to 1/64).
    #[arg(long, default_value = "auto", value_name = "D|auto")]
    init_density: String,

    /// GWO/PSO/GA: local refinement of the best key set.
    #[arg(long, value_enum, default_value_t = RefineArg::Alpha)]
    refine: RefineArg,

    /// GWO/PSO/GA: segments per window of the final exact re-solve of the best (0 or 1: single-key moves only).
    #[arg(long, default_value_t = 4, value_name = "W")]
    refine_window: usize,

    /// PSO: inertia w.
    #[arg(long, default_value_t = 0.9)]
    inertia: f64,

    /// PSO: cognitive coefficient c1.
    #[arg(long, default_value_t = 2.0)]
    c1: f64,

    /// PSO: social coefficient c2.
    #[arg(long, default_value_t = 2.0)]
    c2: f64,

    /// PSO: velocity clamp vmax.
    #[arg(long, default_value_t = 6.0)]
    vmax: f64,

    /// GA: crossover operator.
    #[arg(long, value_enum, default_value_t = CrossoverArg::Uniform)]
    crossover: CrossoverArg,

    /// GA: probability that a child is a crossover rather than a copy.
    #[arg(long, default_value_t = 0.9)]
    crossover_rate: f64,

    /// GA: per-frame bit-flip probability (default 1/N).
    #[arg(long)]
    mutation_rate: Option<f64>,

    /// GA: tournament size.
    #[arg(long, default_value_t = 2)]
    tournament: usize,

    /// GA: individuals copied unchanged into the next generation.
    #[arg(long, default_value_t = 2)]
    elitism: usize,
}

#[derive(Debug, Args)]
struct CompareArgs {
    /// BVH files to compare on.
    #[arg(required = true)]
    inputs: Vec<PathBuf>,

    /// Write the tables here (atomically) instead of stdout.
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,

    /// Output format.
    #[arg(long, value_enum, default_value_t = FormatArg::Markdown)]
    format: FormatArg,

    /// Methods to run, comma-separated, in column order.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "gwo,pso,ga,uniform,saliency,quaternion,distance-curve,simplify,optimal"
    )]
    methods: Vec<String>,

    /// Seeds 0..N for the stochastic methods.
    #[arg(long, default_value_t = 3, value_name = "N")]
    seeds: u64,

    /// Weight l of the error term.
    #[arg(long, default_value_t = 0.3, value_name = "L")]
    weight: f64,

    /// Run GWO, PSO and GA as published: half-keyed start, no refinement.
    #[arg(long)]
    plain: bool,

    /// Also draw every method's keys on one timeline per file, to this SVG file.
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,

    #[command(flatten)]
    search: SearchArgs,
}

#[derive(Debug, Args)]
struct InfoArgs {
    /// BVH file to read.
    input: PathBuf,

    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,

    /// With --json: also give the world position of every joint and End Site at this frame.
    #[arg(long, value_name = "N")]
    frame: Option<usize>,
}

/// Exit status when some clips of a batch failed.
pub const EXIT_SOME_FAILED: u8 = 3;
/// Exit status when a batch was stopped by SIGINT or SIGTERM.
pub const EXIT_INTERRUPTED: u8 = 130;

/// Runs a parsed command line; returns the exit status of a run that did not fail outright.
pub fn run(cli: Cli) -> Result<u8> {
    let threads = match &cli.command {
        Command::Extract(args) if args.jobs > 0 => args.jobs,
        _ => cli.threads,
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::Config(format!("--threads/--jobs: {e}")))?;
    pool.install(|| match cli.command {
        Command::Extract(args) => run_extract(args),
        Command::Info(args) => run_info(args).map(|()| 0),
        Command::Compare(args) => run_compare(args).map(|()| 0),
        Command::Reconstruct(args) => run_reconstruct(args).map(|()| 0),
        Command::Plot(args) => run_plot(args).map(|()| 0),
    })
}

fn init_density(text: &str) -> Result<InitDensity> {
    if text == "auto" {
        return Ok(InitDensity::Auto);
    }
    text.parse().map(InitDensity::Fixed).map_err(|_| {
        Error::Config(format!(
            "--init-density must be a number in (0, 1] or 'auto', got '{text}'"
        ))
    })
}

impl SearchArgs {
    fn gwo(&self, weight: f64) -> Result<Gwo> {
        Ok(Gwo {
            wolves: self.wolves,
            iterations: self.iterations,
            weight,
            seed: self.seed,
            variant: match self.variant {
                VariantArg::Bgwo1 => Variant::Bgwo1,
                VariantArg::Bgwo2 => Variant::Bgwo2,
            },
            init_density: init_density(&self.init_density)?,
            refine: match self.refine {
                RefineArg::Alpha => Refine::Alpha,
                RefineArg::Final => Refine::Final,
                RefineArg::None => Refine::None,
            },
            refine_window: self.refine_window,
        })
    }

    fn pso(&self, weight: f64) -> Result<Pso> {
        Ok(Pso {
            inertia: self.inertia,
            c1: self.c1,
            c2: self.c2,
            vmax: self.vmax,
            ..Pso::like(&self.gwo(weight)?)
        })
    }

    fn ga(&self, weight: f64) -> Result<Ga> {
        let g = self.gwo(weight)?;
        if !(0.0..=1.0).contains(&self.crossover_rate) {
            return Err(Error::Config(format!(
                "--crossover-rate must be between 0 and 1, got {}",
                self.crossover_rate
            )));
        }
        if let Some(m) = self.mutation_rate
            && !(m > 0.0 && m <= 0.5)
        {
            return Err(Error::Config(format!(
                "--mutation-rate must be in (0, 0.5], got {m}"
            )));
        }
        Ok(Ga {
            crossover: match self.crossover {
                CrossoverArg::Uniform => Crossover::Uniform,
                CrossoverArg::OnePoint => Crossover::OnePoint,
            },
            crossover_rate: self.crossover_rate,
            mutation_rate: self.mutation_rate,
            tournament: self.tournament,
            elitism: self.elitism,
            ..Ga::like(&g)
        })
    }
}

fn extract_config(args: &ExtractArgs) -> Result<ExtractConfig> {
    let weight = args.weight;
    // Counts reach the methods through the target (see `Method::with_count`).
    let count = None;
    let method = match args.method {
        MethodArg::Gwo => Method::Gwo(args.search.gwo(weight)?),
        MethodArg::Pso => Method::Pso(args.search.pso(weight)?),
        MethodArg::Ga => Method::Ga(args.search.ga(weight)?),
        MethodArg::Uniform => Method::Uniform(Uniform { count }),
        MethodArg::Saliency => Method::Saliency(Saliency { count }),
        MethodArg::Quaternion => Method::Quaternion(Quaternion { count }),
        MethodArg::DistanceCurve => Method::DistanceCurve(DistanceCurve { count }),
        MethodArg::Simplify => Method::Simplify(Simplify { count }),
        MethodArg::Optimal => Method::Optimal(Optimal { weight, count }),
    };
    let target = match (args.count, args.ratio, args.tolerance) {
        (Some(k), None, None) => Target::Count(k),
        (None, Some(r), None) => {
            if !(r > 0.0 && r <= 1.0) {
                return Err(Error::Config(format!("--ratio must be in (0, 1], got {r}")));
            }
            Target::Ratio(r)
        }
        (None, None, Some(t)) => {
            if !(t >= 0.0 && t.is_finite()) {
                return Err(Error::Config(format!(
                    "--tolerance must be a finite number of at least 0, got {t}"
                )));
            }
            Target::Tolerance(t)
        }
        (None, None, None) => Target::Fitness,
        _ => {
            return Err(Error::Config(
                "give at most one of --count, --ratio and --tolerance".into(),
            ));
        }
    };
    let prepare = Preparation {
        range: match &args.range {
            Some(text) => crate::prepare::parse_range(text)?,
            None => (None, None),
        },
        skip_tpose: args.skip_tpose,
        unwrap: args.unwrap,
    };
    if let Some(levels) = args.levels
        && levels < 2
    {
        return Err(Error::Config(format!(
            "--levels must be at least 2, got {levels}"
        )));
    }
    if let Some(gap) = args.max_gap
        && gap < 2
    {
        return Err(Error::Config(format!(
            "--max-gap must be at least 2, got {gap}"
        )));
    }
    let config = ExtractConfig {
        method,
        weight,
        gap: args.gap,
        interp: args.interp.interpolation(),
        metric: match args.metric {
            MetricArg::Channels => Metric::Channels,
            MetricArg::Positions => {
                if let Some(gap) = args.max_gap
                    && gap > 100_000
                {
                    return Err(Error::Config(format!(
                        "--max-gap must be at most 100000, got {gap}"
                    )));
                }
                Metric::Positions {
                    max_gap: args.max_gap,
                }
            }
        },
        max_gap: args.max_gap,
        prepare,
        locks: args.lock.clone(),
        target,
        levels: args.levels,
    };
    config.validate()?;
    Ok(config)
}

fn run_compare(args: CompareArgs) -> Result<()> {
    for m in &args.methods {
        if !compare::METHODS.contains(&m.as_str()) {
            return Err(Error::Config(format!(
                "--methods: unknown method '{m}' (choose from {})",
                compare::METHODS.join(", ")
            )));
        }
    }
    if !(0.0..=1.0).contains(&args.weight) {
        return Err(Error::Config(format!(
            "--weight must be between 0 and 1, got {}",
            args.weight
        )));
    }
    if args.seeds == 0 {
        return Err(Error::Config("--seeds must be at least 1".into()));
    }
    let mut gwo = args.search.gwo(args.weight)?;
    if args.plain {
        gwo = Gwo {
            wolves: gwo.wolves,
            iterations: gwo.iterations,
            variant: gwo.variant,
            weight: gwo.weight,
            ..Gwo::paper()
        };
    }
    gwo.validate()?;
    args.search.pso(args.weight)?.validate()?;
    args.search.ga(args.weight)?.validate()?;
    let config = CompareConfig {
        methods: args.methods.clone(),
        seeds: args.seeds,
        weight: args.weight,
        gwo,
    };
    let clips = args
        .inputs
        .iter()
        .map(|p| bvh::load(p))
        .collect::<Result<Vec<Clip>>>()?;
    let comparison = compare::compare(&clips, &config)?;
    if let Some(path) = &args.plot {
        let mut svg = String::new();
        for file in &comparison.files {
            let rows: Vec<(String, Vec<usize>)> = file
                .methods
                .iter()
                .map(|m| (m.method.clone(), m.runs[0].keyframes.clone()))
                .collect();
            let title = format!("{}: keys of every method (seed 0)", file.file);
            svg.push_str(&crate::plot::methods_timeline(&title, file.frames, &rows)?);
        }
        if comparison.files.len() > 1 {
            return Err(Error::Config(
                "compare --plot takes a single input file".into(),
            ));
        }
        write_atomic(path, svg.as_bytes())?;
    }
    let text = match args.format {
        FormatArg::Markdown => table::markdown(&comparison),
        FormatArg::Csv => table::csv(&comparison),
        FormatArg::Json => {
            let mut s = serde_json::to_string(&comparison).expect("comparisons serialise");
            s.push('\n');
            s
        }
    };
    emit(args.output.as_ref(), text.as_bytes())
}

/// The rows of `keys`, in order, as a motion of their own.
fn key_poses(clip: &Clip, keys: &[usize]) -> Motion {
    let values: Vec<f64> = keys
        .iter()
        .flat_map(|&k| clip.motion.frame(k).iter().copied())
        .collect();
    Motion::from_rows(keys.len(), clip.motion.channels(), values)
}

/// Reads keys from an extract report (its `keyframes`) or a bare JSON array,
/// checked against the clip (increasing, within it).
fn read_keys(path: &std::path::Path, frames: usize) -> Result<Vec<usize>> {
    let bad = |message: String| Error::Format {
        path: path.to_path_buf(),
        line: None,
        message,
    };
    let text = std::fs::read(path).map_err(|e| Error::read(path, &e))?;
    let value: serde_json::Value =
        serde_json::from_slice(&text).map_err(|e| bad(format!("not JSON: {e}")))?;
    let list = value.get("keyframes").unwrap_or(&value);
    let keys: Vec<usize> = serde_json::from_value(list.clone()).map_err(|_| {
        bad("expected a JSON array of frame indices or an object with 'keyframes'".into())
    })?;
    let sorted = keys.windows(2).all(|w| w[0] < w[1]);
    if keys.is_empty() || keys.last() >= Some(&frames) || !sorted {
        return Err(bad(format!(
            "keyframes must be increasing frame indices from 0 to {} (the clip's last frame)",
            frames.saturating_sub(1)
        )));
    }
    Ok(keys)
}

/// [`read_keys`] for rebuilding the whole clip: keys of a range (`extract
/// --range`) leave the frames outside it as they are.
fn read_keys_spanning(path: &std::path::Path, frames: usize) -> Result<Vec<usize>> {
    let keys = read_keys(path, frames)?;
    let (first, last) = (keys[0], keys[keys.len() - 1]);
    Ok((0..first).chain(keys).chain(last + 1..frames).collect())
}

/// The contact sheet of `keys`, over the frames from the first key to the
/// last (the range of a ranged report).
fn sheet(
    clip: &Clip,
    keys: &[usize],
    interp: crate::interpolate::Interpolation,
    view: crate::plot::View,
) -> Result<String> {
    let (start, end) = (keys[0], keys[keys.len() - 1]);
    if start == 0 && end + 1 == clip.motion.frames() {
        return crate::plot::keyframe_sheet(clip, keys, interp, view);
    }
    let local: Vec<usize> = keys.iter().map(|k| k - start).collect();
    let range = clip.with_motion(clip.motion.between(start, end));
    crate::plot::keyframe_sheet(&range, &local, interp, view)
}

fn run_plot(args: PlotArgs) -> Result<()> {
    let clip = bvh::load(&args.input)?;
    let keys = read_keys(&args.keys, clip.motion.frames())?;
    let svg = sheet(&clip, &keys, args.interp.interpolation(), args.view.view())?;
    emit(args.output.as_ref(), svg.as_bytes())
}

fn run_reconstruct(args: ReconstructArgs) -> Result<()> {
    let clip = bvh::load(&args.input)?;
    let keys = read_keys_spanning(&args.keys, clip.motion.frames())?;
    let rebuilt = reconstruct_with(
        &clip.motion,
        &clip.skeleton,
        &keys,
        args.interp.interpolation(),
    );
    let text = bvh::to_bvh_string(&clip.skeleton, &rebuilt, clip.frame_time);
    emit(args.output.as_ref(), text.as_bytes())
}

/// Shows a progress bar on a terminal.
struct Bar {
    bar: indicatif::ProgressBar,
    frames: std::sync::atomic::AtomicUsize,
    start: std::time::Instant,
}

impl batch::Progress for Bar {
    fn start(&self, clips: usize) {
        self.bar.set_length(clips as u64);
    }

    fn clip_done(&self, frames: usize, failed: usize) {
        let total = self
            .frames
            .fetch_add(frames, std::sync::atomic::Ordering::SeqCst)
            + frames;
        let rate = total as f64 / self.start.elapsed().as_secs_f64().max(1e-9);
        self.bar
            .set_message(format!("{rate:.0} frames/s, {failed} failed"));
        self.bar.inc(1);
    }
}

fn run_batch(args: ExtractArgs) -> Result<u8> {
    use std::io::IsTerminal;
    let config = extract_config(&args)?;
    if args.write_keys.is_some() {
        return Err(Error::Config(
            "--write-keys takes a single input file".into(),
        ));
    }
    let mut inputs = batch::discover(&args.inputs, args.recursive)?;
    if let Some(text) = &args.shard {
        let (i, n) = batch::parse_shard(text)?;
        inputs = batch::shard(inputs, i, n);
    }
    let destination = match (&args.output, &args.out_dir) {
        (Some(file), _) => {
            let target = std::fs::canonicalize(file).ok();
            let partial = std::fs::canonicalize(batch::partial_path(file)).ok();
            for input in &inputs {
                let canon = std::fs::canonicalize(&input.path).ok();
                if canon.is_some() && (canon == target || canon == partial) {
                    return Err(Error::Config(format!(
                        "-o {} is one of the inputs; refusing to overwrite it",
                        file.display()
                    )));
                }
            }
            batch::Destination::JsonLines(file.clone())
        }
        (None, Some(dir)) => batch::Destination::Folder(dir.clone()),
        (None, None) => batch::Destination::Stdout,
    };
    static STOP: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);
    // A second handler cannot be installed in one process; the first one stays.
    let _ = ctrlc::set_handler(|| STOP.store(true, std::sync::atomic::Ordering::SeqCst));
    let terminal = std::io::stderr().is_terminal() && !args.quiet;
    let bar = Bar {
        bar: if terminal {
            let b = indicatif::ProgressBar::new(inputs.len() as u64);
            b.set_style(
                indicatif::ProgressStyle::with_template(
                    "{bar:30} {pos}/{len} clips, {msg}, ETA {eta}",
                )
                .expect("valid template"),
            );
            b
        } else {
            indicatif::ProgressBar::hidden()
        },
        frames: Default::default(),
        start: std::time::Instant::now(),
    };
    let summary = batch::run(&inputs, &config, &destination, args.resume, &STOP, &bar)?;
    bar.bar.finish_and_clear();
    for e in &summary.write_errors {
        eprintln!("error: {e}");
    }
    if summary.interrupted {
        eprintln!(
            "gwo-keys: interrupted after {} clips; finished records are kept, rerun with --resume",
            summary.ok + summary.failed
        );
        return Ok(EXIT_INTERRUPTED);
    }
    if terminal || (summary.failed > 0 && !args.quiet) {
        eprintln!(
            "gwo-keys: {} clips ok, {} failed, {} skipped, {} frames in {:.2} s ({:.0} frames/s)",
            summary.ok,
            summary.failed,
            summary.skipped,
            summary.frames,
            summary.seconds,
            summary.frames as f64 / summary.seconds.max(1e-9)
        );
    }
    Ok(if summary.failed > 0 {
        EXIT_SOME_FAILED
    } else {
        0
    })
}

fn run_extract(args: ExtractArgs) -> Result<u8> {
    let single = args.inputs.len() == 1
        && !args.inputs[0].is_dir()
        && !args.recursive
        && args.out_dir.is_none()
        && !args.resume
        && args.shard.is_none();
    if !single {
        return run_batch(args);
    }
    let config = extract_config(&args)?;
    let input = &args.inputs[0];
    for out in args.output.iter().chain(&args.write_keys) {
        if std::fs::canonicalize(out)
            .ok()
            .is_some_and(|o| std::fs::canonicalize(input).ok() == Some(o))
        {
            return Err(Error::Config(format!(
                "{} is the input; refusing to overwrite it",
                out.display()
            )));
        }
    }
    let clip = bvh::load(input)?;
    let report = extract(&clip, &config)?;
    if let Some(path) = &args.plot {
        let svg = sheet(&clip, &report.keyframes, config.interp, args.view.view())?;
        write_atomic(path, svg.as_bytes())?;
    }
    if let Some(path) = &args.write_keys {
        let poses = key_poses(&clip, &report.keyframes);
        write_atomic(
            path,
            bvh::to_bvh_string(&clip.skeleton, &poses, clip.frame_time).as_bytes(),
        )?;
    }
    let mut json = serde_json::to_string(&report).expect("reports serialise");
    json.push('\n');
    emit(args.output.as_ref(), json.as_bytes()).map(|()| 0)
}

fn run_info(args: InfoArgs) -> Result<()> {
    let clip = bvh::load(&args.input)?;
    let text = if args.json {
        let mut v = info_json(&clip);
        if let Some(frame) = args.frame {
            if frame >= clip.motion.frames() {
                return Err(Error::Config(format!(
                    "--frame must be below {} (the clip's frame count), got {frame}",
                    clip.motion.frames()
                )));
            }
            let pose = crate::kinematics::pose(&clip.skeleton, clip.motion.frame(frame));
            let names = crate::kinematics::point_names(&clip.skeleton);
            let points: serde_json::Map<String, serde_json::Value> = names
                .into_iter()
                .zip(pose)
                .map(|(n, p)| (n, serde_json::json!([p.x, p.y, p.z])))
                .collect();
            v["frame"] = serde_json::json!(frame);
            v["positions"] = serde_json::Value::Object(points);
        }
        let mut s = serde_json::to_string(&v).expect("info serialises");
        s.push('\n');
        s
    } else {
        info_text(&clip)
    };
    emit(None, text.as_bytes())
}

/// Writes to `path` atomically, or to stdout.
fn emit(path: Option<&PathBuf>, bytes: &[u8]) -> Result<()> {
    match path {
        Some(path) => write_atomic(path, bytes),
        None => {
            let mut out = std::io::stdout().lock();
            out.write_all(bytes)
                .and_then(|()| out.flush())
                .map_err(|e| Error::write(std::path::Path::new("<stdout>"), &e))
        }
    }
}

fn rotation_orders(clip: &Clip) -> Vec<(String, usize)> {
    let mut orders: std::collections::BTreeMap<String, usize> = Default::default();
    for j in 0..clip.skeleton.joints.len() {
        let order = clip.skeleton.rotation_order(j);
        if !order.is_empty() {
            *orders.entry(order).or_default() += 1;
        }
    }
    orders.into_iter().collect()
}

fn info_json(clip: &Clip) -> serde_json::Value {
    let joints: Vec<serde_json::Value> = clip
        .skeleton
        .joints
        .iter()
        .enumerate()
        .map(|(j, joint)| {
            serde_json::json!({
                "name": joint.name,
                "parent": joint.parent.map(|p| clip.skeleton.joints[p].name.clone()),
                "channels": joint.channels.iter().map(|c| c.name()).collect::<Vec<_>>(),
                "rotation_order": clip.skeleton.rotation_order(j),
                "end_site": joint.end_site.is_some(),
            })
        })
        .collect();
    serde_json::json!({
        "file": clip.path.display().to_string(),
        "joints": clip.skeleton.joints.len(),
        "end_sites": clip.skeleton.end_site_count(),
        "channels": clip.motion.channels(),
        "frames": clip.motion.frames(),
        "header_frames": clip.header_frames,
        "frame_time": clip.frame_time,
        "duration_s": clip.frame_time * clip.motion.frames() as f64,
        "rotation_orders": rotation_orders(clip).into_iter().map(|(o, n)| (o, serde_json::json!(n))).collect::<serde_json::Map<_, _>>(),
        "joint_list": joints,
        "warnings": clip.warnings,
        "version": crate::VERSION,
    })
}

fn info_text(clip: &Clip) -> String {
    let s = &clip.skeleton;
    let roots: Vec<&str> = s.roots().map(|j| j.name.as_str()).collect();
    let orders: Vec<String> = rotation_orders(clip)
        .into_iter()
        .map(|(o, n)| format!("{o} x{n}"))
        .collect();
    let mut out = String::new();
    let frames = clip.motion.frames();
    out.push_str(&format!("file:        {}\n", clip.path.display()));
    out.push_str(&format!(
        "joints:      {} ({} with End Site), root {}\n",
        s.joints.len(),
        s.end_site_count(),
        roots.join(", ")
    ));
    out.push_str(&format!("channels:    {}\n", clip.motion.channels()));
    out.push_str(&format!("rotations:   {}\n", orders.join(", ")));
    out.push_str(&format!("frames:      {frames}"));
    if clip.header_frames != frames as u64 {
        out.push_str(&format!(" (header says {})", clip.header_frames));
    }
    out.push('\n');
    out.push_str(&format!(
        "frame time:  {} s ({:.3} fps), duration {:.3} s\n",
        clip.frame_time,
        1.0 / clip.frame_time,
        clip.frame_time * frames as f64
    ));
    if clip.warnings.is_empty() {
        out.push_str("warnings:    none\n");
    } else {
        for w in &clip.warnings {
            out.push_str(&format!("warning:     {w}\n"));
        }
    }
    out
}
