//! The flags that choose keys, shared by `extract`, `view` and `gallery`:
//! the method and its knobs, the target, the range and locks, and how the
//! clip is prepared and measured.

use clap::Args;

use super::args::{ClipArgs, SearchArgs, choice, heading};
use gwo_keys::clip::prepare;
use gwo_keys::clip::units::Length;
use gwo_keys::method::MethodKind;
use gwo_keys::pipeline::ExtractConfig;
use gwo_keys::vocabulary::{Storage, Target};
use gwo_keys::{Error, Result};

#[derive(Debug, Args)]
pub(crate) struct SelectArgs {
    /// Exactly K keys, for every method (optimal: the exact least error with K keys; GWO, PSO
    /// and GA: their result brought to K keys) [default: the fitness chooses; count-driven
    /// methods use the exact optimum's count].
    #[arg(long, value_name = "K", help_heading = heading::TARGET)]
    count: Option<usize>,

    /// round(R x frames) keys, as --count.
    #[arg(long, value_name = "R", allow_negative_numbers = true, help_heading = heading::TARGET)]
    ratio: Option<f64>,

    /// The fewest keys whose largest per-frame error is at most T: a joint displacement such as
    /// 1cm, 5mm, 0.02m or 0.5% (of the standing height) with --metric positions, or a plain
    /// number in file units (with --metric channels, the channel error vector's length). Exact
    /// with --method optimal, else the smallest count (by bisection) at which the method stays
    /// within T.
    #[arg(long, value_name = "T", allow_negative_numbers = true, help_heading = heading::TARGET)]
    tolerance: Option<String>,

    /// Weight l of the error term in the fitness f = l*E/Emax + (1-l)*keys/N, which chooses
    /// the count when no --count, --ratio or --tolerance is given.
    #[arg(
        long,
        default_value_t = 0.3,
        value_name = "L",
        allow_negative_numbers = true,
        help_heading = heading::TARGET
    )]
    weight: f64,

    /// Selection method.
    #[arg(long, value_parser = choice::<MethodKind>(), default_value = "gwo", help_heading = heading::METHOD)]
    method: MethodKind,

    /// Key each curve on its own frames under one budget of key points: a joint's position
    /// channels share keys, each rotation channel has its own (with slerp, a joint's rotations
    /// share). --count is then total key points, --ratio R the points of round(R x frames)
    /// whole-pose keys; exact shortest paths under one price per point (joint positions: each
    /// channel weighted by how far it moves the joints it carries).
    #[arg(long, help_heading = heading::METHOD)]
    per_channel: bool,

    #[command(flatten)]
    clip: ClipArgs,

    /// Longest allowed distance between consecutive keys, in frames; every method and the exact
    /// solver work within it. Channels: no limit by default (the exact solver is O(N x G), and
    /// above 20000 frames needs it). Positions: the exact solver has no limit by default (above
    /// 5000 frames it needs one); a fixed count searches twice its keys' even spacing, 64 to
    /// 256 frames, and --levels 64 frames (cost grows as N x G^2).
    #[arg(long, value_name = "G", help_heading = heading::METHOD)]
    max_gap: Option<usize>,

    /// Also compute the exact optimum and report optimal_fitness and optimality_gap (O(N^2) extra).
    #[arg(long, help_heading = heading::METHOD)]
    gap: bool,

    /// Also report the exact least error for every key count from 2 to MAX, and the knee of
    /// that curve. MAX is 50 unless given as --levels=MAX.
    #[arg(
        long,
        value_name = "MAX",
        num_args = 0..=1,
        require_equals = true,
        default_missing_value = "50",
        help_heading = heading::METHOD
    )]
    levels: Option<usize>,

    /// Extract only from frames START to END (both included; either may be left out, as in
    /// 120: or :300). Indices in the output stay the file's [default: every frame but a T-pose
    /// lead-in].
    #[arg(long, value_name = "START:END", help_heading = heading::CLIP)]
    range: Option<String>,

    /// Frames that must be keys, comma-separated (file indices).
    #[arg(long, value_delimiter = ',', value_name = "F,F,...", help_heading = heading::CLIP)]
    lock: Vec<usize>,

    /// Leave timings out of the report, so runs on machines of one kind compare byte for byte.
    #[arg(long, help_heading = heading::OUTPUT)]
    pub(crate) stable: bool,
}

impl SelectArgs {
    /// The library config these flags give, validated.
    pub(crate) fn config(&self, search: &SearchArgs) -> Result<ExtractConfig> {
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
            settings: search.settings(false)?,
            weight: self.weight,
            gap: self.gap,
            interp: self.clip.interp(),
            metric: self.clip.metric(),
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
            read: Default::default(),
            storage: if self.per_channel {
                Storage::PerChannel
            } else {
                Storage::Poses
            },
        };
        config.validate()?;
        Ok(config)
    }
}
