//! `gwo-keys compare`: every method on every file, as the paper's tables.

use std::path::PathBuf;

use clap::{Args, ValueEnum};

use super::args::{ClipArgs, SearchArgs};
use super::{check_paths, svg_path};
use gwo_keys::clip::Clip;
use gwo_keys::io::output::Staged;
use gwo_keys::method::MethodKind;
use gwo_keys::study::compare::{self, CompareConfig};
use gwo_keys::study::{consistency, speed, table};
use gwo_keys::{Error, Result};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Format {
    /// Markdown tables.
    Markdown,
    /// One CSV row per file and method.
    Csv,
    /// Every number, as JSON.
    Json,
}

#[derive(Debug, Args)]
pub(crate) struct CompareArgs {
    /// Clips to compare on (BVH, AMC with its ASF beside it, glTF).
    #[arg(required = true)]
    inputs: Vec<PathBuf>,

    #[command(flatten)]
    pub(super) read: super::args::FileReadArgs,

    /// Write the tables here (atomically) instead of stdout.
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,

    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Markdown)]
    format: Format,

    /// Methods to run, comma-separated, in column order [default: all].
    #[arg(long, value_delimiter = ',', value_name = "M,M,...")]
    methods: Vec<String>,

    /// Seeds 0..N for the stochastic methods.
    #[arg(long, default_value_t = 3, value_name = "N")]
    seeds: u64,

    /// Weight l of the error term.
    #[arg(
        long,
        default_value_t = 0.3,
        value_name = "L",
        allow_negative_numbers = true
    )]
    weight: f64,

    /// Run GWO, PSO, GA and QPSO as published: half-keyed start, no refinement.
    #[arg(long)]
    plain: bool,

    /// Leave timings out (Markdown: the evaluation and ms columns; JSON and CSV: zero), so
    /// runs compare byte for byte.
    #[arg(long)]
    stable: bool,

    /// Also draw every method's keys on one timeline, to this SVG file (one input file),
    /// with the fastest third of the clip shaded, and count each method's keys there.
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,

    /// Also measure whether similar motions get keys at the same phases of
    /// their gait cycles (walks; Markdown and JSON).
    #[arg(long)]
    consistency: bool,

    #[command(flatten)]
    clip: ClipArgs,

    #[command(flatten)]
    search: SearchArgs,
}

pub(crate) fn run(args: CompareArgs) -> Result<()> {
    let methods = if args.methods.is_empty() {
        MethodKind::ALL.to_vec()
    } else {
        args.methods
            .iter()
            .map(|m| MethodKind::parse(m).map_err(|e| Error::Config(format!("--methods: {e}"))))
            .collect::<Result<Vec<_>>>()?
    };
    let config = CompareConfig {
        methods,
        seeds: args.seeds,
        weight: args.weight,
        settings: args.search.settings(args.plain)?,
        metric: args.clip.metric(),
        interp: args.clip.interp(),
        prepare: args.clip.preparation((None, None)),
        units: args.clip.units,
    };
    config.validate()?;
    if let Some(path) = &args.plot {
        svg_path("--plot", path)?;
        if args.inputs.len() > 1 {
            return Err(Error::Config(
                "compare --plot takes a single input file".into(),
            ));
        }
    }
    if args.consistency && args.format == Format::Csv {
        return Err(Error::Config(
            "compare --consistency is shown in Markdown and JSON, not CSV".into(),
        ));
    }
    let inputs: Vec<(&str, &std::path::Path)> = args
        .inputs
        .iter()
        .map(|p| ("the input clip", p.as_path()))
        .collect();
    check_paths(
        &inputs,
        &[
            ("-o", args.output.as_deref()),
            ("--plot", args.plot.as_deref()),
        ],
    )?;
    let read = args.read.options()?;
    let clips = args
        .inputs
        .iter()
        .map(|p| gwo_keys::io::load_clip(p, &read))
        .collect::<Result<Vec<Clip>>>()?;
    let mut comparison = compare::compare(&clips, &config)?;
    if args.stable {
        comparison.leave_out_timings();
    }
    if args.consistency {
        comparison.consistency = Some(consistency::across_cycles(
            &clips,
            &comparison,
            &config.prepare,
        )?);
    }
    let mut plot = None;
    if let Some(path) = &args.plot {
        let fast = speed::fastest_third(&clips[0], &comparison.files[0], &config.prepare)?;
        let file = &comparison.files[0];
        let rows: Vec<(String, Vec<usize>)> = file
            .methods
            .iter()
            .map(|m| (m.method.clone(), m.runs[0].keyframes.clone()))
            .collect();
        let title = format!(
            "{}: keys of every method (seed 0); grey: pose speed; shaded: its fastest third, frames {}-{}",
            file.file, fast.first, fast.last
        );
        let svg = gwo_keys::export::plot::methods_timeline(
            &title,
            fast.offset,
            file.frames,
            &rows,
            Some(&fast),
        )?;
        plot = Some((path, svg));
        comparison.fastest_third = Some(fast);
    }
    let text = match args.format {
        Format::Markdown => table::markdown_with(&comparison, !args.stable),
        Format::Csv => table::csv(&comparison),
        Format::Json => super::json_line(&comparison),
    };
    let mut staged = Staged::new();
    if let Some((path, svg)) = plot {
        staged.add(Some(path), svg.into_bytes())?;
    }
    staged.add(args.output.as_deref(), text.into_bytes())?;
    staged.commit()
}
