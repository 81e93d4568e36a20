//! Command-line interface: clap definitions, turned into validated configs.
//!
//! Nothing below [`run`] sees a clap type. Output goes to stdout or, with
//! `-o`, to a file written atomically; errors are returned for `main` to print
//! as one line.

use std::io::Write;
use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

use crate::bvh::{self, Clip};
use crate::error::{Error, Result};
use crate::extract::{ExtractConfig, Method, extract};
use crate::method::gwo::{Gwo, InitDensity, Refine, Variant};
use crate::method::optimal::Optimal;
use crate::output::write_atomic;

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
    /// Extract keyframes from a BVH file and print them as JSON.
    Extract(ExtractArgs),
    /// Show a BVH file's joints, channels, frames, frame time and warnings.
    Info(InfoArgs),
}

/// Selection method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum MethodArg {
    /// Binary Grey Wolf Optimizer (the paper's method).
    Gwo,
    /// The exact minimum of the same fitness (or of the error, with --count).
    Optimal,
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
    /// BVH file to read.
    input: PathBuf,

    /// Write the JSON here (atomically) instead of stdout.
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,

    /// Selection method.
    #[arg(long, value_enum, default_value_t = MethodArg::Gwo)]
    method: MethodArg,

    /// Weight l of the error term in f = l*E/Emax + (1-l)*keys/N.
    #[arg(long, default_value_t = 0.3, value_name = "L")]
    weight: f64,

    /// Exactly K keys, minimising the error (optimal only).
    #[arg(long, value_name = "K")]
    count: Option<usize>,

    /// GWO: number of wolves K.
    #[arg(long, default_value_t = 30, value_name = "K")]
    wolves: usize,

    /// GWO: number of iterations M (a falls linearly from 2 to 0 over them).
    #[arg(long, default_value_t = 100, value_name = "M")]
    iterations: usize,

    /// GWO: seed of the ChaCha8 random generator.
    #[arg(long, default_value_t = 0)]
    seed: u64,

    /// GWO: binary form of the position update.
    #[arg(long, value_enum, default_value_t = VariantArg::Bgwo2)]
    variant: VariantArg,

    /// GWO: key density of the initial pack, in (0, 1], or 'auto' (wolves spread from 1/2 to 1/64).
    #[arg(long, default_value = "auto", value_name = "D|auto")]
    init_density: String,

    /// GWO: local refinement of the best key set.
    #[arg(long, value_enum, default_value_t = RefineArg::Alpha)]
    refine: RefineArg,

    /// GWO: segments per window of the final exact re-solve of alpha (0 or 1: single-key moves only).
    #[arg(long, default_value_t = 4, value_name = "W")]
    refine_window: usize,

    /// Also compute the exact optimum and report optimal_fitness and optimality_gap.
    #[arg(long)]
    gap: bool,
}

#[derive(Debug, Args)]
struct InfoArgs {
    /// BVH file to read.
    input: PathBuf,

    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> Result<()> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(cli.threads)
        .build()
        .map_err(|e| Error::Config(format!("--threads: {e}")))?;
    pool.install(|| match cli.command {
        Command::Extract(args) => run_extract(args),
        Command::Info(args) => run_info(args),
    })
}

fn extract_config(args: &ExtractArgs) -> Result<ExtractConfig> {
    let init_density = if args.init_density == "auto" {
        InitDensity::Auto
    } else {
        let d: f64 = args.init_density.parse().map_err(|_| {
            Error::Config(format!(
                "--init-density must be a number in (0, 1] or 'auto', got '{}'",
                args.init_density
            ))
        })?;
        InitDensity::Fixed(d)
    };
    let method = match args.method {
        MethodArg::Gwo => {
            if args.count.is_some() {
                return Err(Error::Config(
                    "--count is supported by --method optimal only".into(),
                ));
            }
            Method::Gwo(Gwo {
                wolves: args.wolves,
                iterations: args.iterations,
                weight: args.weight,
                seed: args.seed,
                variant: match args.variant {
                    VariantArg::Bgwo1 => Variant::Bgwo1,
                    VariantArg::Bgwo2 => Variant::Bgwo2,
                },
                init_density,
                refine: match args.refine {
                    RefineArg::Alpha => Refine::Alpha,
                    RefineArg::Final => Refine::Final,
                    RefineArg::None => Refine::None,
                },
                refine_window: args.refine_window,
            })
        }
        MethodArg::Optimal => Method::Optimal(Optimal {
            weight: args.weight,
            count: args.count,
        }),
    };
    let config = ExtractConfig {
        method,
        weight: args.weight,
        gap: args.gap,
    };
    config.validate()?;
    Ok(config)
}

fn run_extract(args: ExtractArgs) -> Result<()> {
    let config = extract_config(&args)?;
    let clip = bvh::load(&args.input)?;
    let report = extract(&clip, &config)?;
    let mut json = serde_json::to_string(&report).expect("reports serialise");
    json.push('\n');
    emit(args.output.as_ref(), json.as_bytes())
}

fn run_info(args: InfoArgs) -> Result<()> {
    let clip = bvh::load(&args.input)?;
    let text = if args.json {
        let mut s = serde_json::to_string(&info_json(&clip)).expect("info serialises");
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
