//! `gwo-keys extract`: one clip to a JSON report, or many (see [`super::batch`]).

use std::path::PathBuf;

use clap::Args;

use super::args::{ClipArgs, SearchArgs, choice};
use super::{emit, json_line, refuse_overwrite, svg_path};
use gwo_keys::bvh;
use gwo_keys::extract::{ExtractConfig, Target, extract};
use gwo_keys::method::MethodKind;
use gwo_keys::motion::Motion;
use gwo_keys::objective::Metric;
use gwo_keys::output::write_atomic;
use gwo_keys::plot::View;
use gwo_keys::prepare;
use gwo_keys::units::Length;
use gwo_keys::{Error, Result};

#[derive(Debug, Args)]
pub(crate) struct ExtractArgs {
    /// BVH files or, with -r, folders. One file prints one JSON object; more give JSON Lines.
    #[arg(required = true)]
    pub(super) inputs: Vec<PathBuf>,

    /// Extract every .bvh below the folders given.
    #[arg(short, long)]
    pub(super) recursive: bool,

    /// Write one <name>.keys.json per clip below this folder, mirroring the input tree.
    #[arg(long, value_name = "DIR", conflicts_with = "output")]
    pub(super) out_dir: Option<PathBuf>,

    /// Skip clips already recorded in the output (-o file, or --out-dir files); failed clips are retried.
    #[arg(long)]
    pub(super) resume: bool,

    /// Only shard I of N of the sorted clip list (every N-th clip from the I-th), for cluster array jobs.
    #[arg(long, value_name = "I/N")]
    pub(super) shard: Option<String>,

    /// Clips processed in parallel (0 = one per core).
    #[arg(long, default_value_t = 0, value_name = "N")]
    jobs: usize,

    /// No progress bar or summary; only errors on stderr.
    #[arg(short, long)]
    pub(super) quiet: bool,

    /// Write the JSON (Lines) here, atomically, instead of stdout.
    #[arg(short, long, value_name = "FILE")]
    pub(super) output: Option<PathBuf>,

    /// Selection method.
    #[arg(long, value_parser = choice::<MethodKind>(), default_value = "gwo")]
    method: MethodKind,

    /// Weight l of the error term in f = l*E/Emax + (1-l)*keys/N.
    #[arg(
        long,
        default_value_t = 0.3,
        value_name = "L",
        allow_negative_numbers = true
    )]
    weight: f64,

    /// Exactly K keys, for every method (optimal: the exact least error with K keys; GWO, PSO
    /// and GA: their result brought to K keys). Without it, count-driven methods use the exact
    /// optimum's count.
    #[arg(long, value_name = "K")]
    count: Option<usize>,

    /// round(R x frames) keys, as --count.
    #[arg(long, value_name = "R", allow_negative_numbers = true)]
    ratio: Option<f64>,

    /// The fewest keys whose largest per-frame error is at most T: a joint displacement such as
    /// 1cm, 5mm, 0.02m or 0.5% (of the standing height) with --metric positions, or a plain
    /// number in file units (with --metric channels, the channel error vector's length). Exact
    /// with --method optimal, else the smallest count (by bisection) at which the method stays
    /// within T.
    #[arg(long, value_name = "T", allow_negative_numbers = true)]
    tolerance: Option<String>,

    /// Extract only from frames START to END (both included; either may be left out, as in
    /// 120: or :300). Indices in the output stay the file's.
    #[arg(long, value_name = "START:END")]
    range: Option<String>,

    /// Frames that must be keys, comma-separated (file indices).
    #[arg(long, value_delimiter = ',', value_name = "F,F,...")]
    lock: Vec<usize>,

    /// Also report the exact least error for every key count from 2 to MAX, and the knee of
    /// that curve. MAX is 50 unless given as --levels=MAX.
    #[arg(
        long,
        value_name = "MAX",
        num_args = 0..=1,
        require_equals = true,
        default_missing_value = "50"
    )]
    levels: Option<usize>,

    #[command(flatten)]
    search: SearchArgs,

    /// Also compute the exact optimum and report optimal_fitness and optimality_gap (O(N^2) extra).
    #[arg(long)]
    gap: bool,

    #[command(flatten)]
    clip: ClipArgs,

    /// Longest allowed distance between consecutive keys, in frames; every method and the exact
    /// solver work within it. Channels: no limit by default (the exact solver is O(N x G), and
    /// above 20000 frames needs it). Positions: the exact solver has no limit by default (above
    /// 5000 frames it needs one); the other methods, --count and --levels search 64 frames
    /// (cost grows as N x G^2).
    #[arg(long, value_name = "G")]
    max_gap: Option<usize>,

    /// Leave timings out of the report, so runs on machines of one kind compare byte for byte.
    #[arg(long)]
    pub(super) stable: bool,

    /// Also write a BVH holding only the key poses, in order (frame indices are in the JSON).
    #[arg(long, value_name = "FILE")]
    write_keys: Option<PathBuf>,

    /// Also draw the key poses and a timeline to this SVG file (as `gwo-keys plot`).
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,

    /// With --plot: plane of the stick figures.
    #[arg(long, value_parser = choice::<View>(), default_value = "auto")]
    view: View,
}

impl ExtractArgs {
    /// The worker threads `--jobs` asks for, if it does.
    pub(crate) fn jobs(&self) -> Option<usize> {
        (self.jobs > 0).then_some(self.jobs)
    }

    /// The library config these flags give, validated.
    pub(super) fn config(&self) -> Result<ExtractConfig> {
        let target = match (self.count, self.ratio, self.tolerance.as_deref()) {
            (Some(k), None, None) => Target::Count(k),
            (None, Some(r), None) => Target::Ratio(r),
            (None, None, Some(t)) => Target::Tolerance(Length::parse(t, "--tolerance")?),
            (None, None, None) => Target::Fitness,
            _ => {
                return Err(Error::Config(
                    "give at most one of --count, --ratio and --tolerance".into(),
                ));
            }
        };
        let config = ExtractConfig {
            method: self.method,
            settings: self.search.settings(false)?,
            weight: self.weight,
            gap: self.gap,
            interp: self.clip.interp,
            metric: self.clip.metric_or(Metric::Positions),
            max_gap: self.max_gap,
            prepare: self.clip.preparation(match &self.range {
                Some(text) => prepare::parse_range(text)?,
                None => (None, None),
            }),
            locks: self.lock.clone(),
            target,
            levels: self.levels,
            stable: self.stable,
            units: self.clip.units,
        };
        config.validate()?;
        Ok(config)
    }

    /// Whether these flags name one clip to extract (not a batch).
    fn single(&self) -> bool {
        self.inputs.len() == 1
            && !self.inputs[0].is_dir()
            && !self.recursive
            && self.out_dir.is_none()
            && !self.resume
            && self.shard.is_none()
    }
}

pub(crate) fn run(args: ExtractArgs) -> Result<u8> {
    if let Some(path) = &args.plot {
        svg_path("--plot", path)?;
    }
    if !args.single() {
        for (flag, given) in [
            ("--write-keys", args.write_keys.is_some()),
            ("--plot", args.plot.is_some()),
        ] {
            if given {
                return Err(Error::Config(format!("{flag} takes a single input file")));
            }
        }
        return super::batch::run(&args);
    }
    let config = args.config()?;
    let input = &args.inputs[0];
    let outputs: Vec<&PathBuf> = args.output.iter().chain(&args.write_keys).collect();
    refuse_overwrite(input, &outputs)?;
    let clip = bvh::load(input)?;
    let report = extract(&clip, &config)?;
    let keys = report.key_indices();
    if let Some(path) = &args.plot {
        let angles = if config.prepare.raw_angles {
            std::borrow::Cow::Borrowed(&clip)
        } else {
            gwo_keys::euler::continuous_clip(&clip)
        };
        let svg = super::plot::sheet(&angles, &keys, config.interp, args.view, config.units)?;
        write_atomic(path, svg.as_bytes())?;
    }
    if let Some(path) = &args.write_keys {
        // The key poses with the angles the report measured.
        let angles = if config.prepare.raw_angles {
            std::borrow::Cow::Borrowed(&clip)
        } else {
            gwo_keys::euler::continuous_clip(&clip)
        };
        let poses = key_poses(&angles.motion, &keys);
        let text = bvh::to_bvh_string(&clip.skeleton, &poses, clip.frame_time);
        write_atomic(path, text.as_bytes())?;
    }
    emit(args.output.as_ref(), json_line(&report).as_bytes()).map(|()| 0)
}

/// The rows of `keys`, in order, as a motion of their own.
fn key_poses(motion: &Motion, keys: &[usize]) -> Motion {
    let values: Vec<f64> = keys
        .iter()
        .flat_map(|&k| motion.frame(k).iter().copied())
        .collect();
    Motion::from_rows(keys.len(), motion.channels(), values)
}
