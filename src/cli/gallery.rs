//! `gwo-keys gallery`: every clip of a folder extracted (as a batch), with
//! one viewer page each and an index of cards, into a site folder.

use std::io::IsTerminal;
use std::path::PathBuf;

use clap::Args;

use super::select::SelectArgs;
use super::{EXIT_INTERRUPTED, EXIT_SOME_FAILED};
use gwo_keys::Result;
use gwo_keys::batch;
use gwo_keys::batch::gallery;
use gwo_keys::pipeline::ExtractConfig;

#[derive(Debug, Args)]
pub(crate) struct GalleryArgs {
    /// Clips (BVH, AMC, glTF) or, with -r, folders.
    #[arg(required = true)]
    inputs: Vec<PathBuf>,

    #[command(flatten)]
    pub(super) read: super::args::ReadArgs,

    /// Take every .bvh, .amc, .glb and .gltf below the folders given.
    #[arg(short, long)]
    recursive: bool,

    /// The site folder: index.html, one page per clip, thumbnails, records.jsonl.
    #[arg(short, long, value_name = "DIR")]
    output: PathBuf,

    /// Skip clips already recorded in the site's records.jsonl; failed clips are retried.
    #[arg(long)]
    resume: bool,

    /// Clips processed in parallel (0 = one per core).
    #[arg(long, default_value_t = 0, value_name = "N")]
    pub(super) jobs: usize,

    /// No progress bar or summary; only errors on stderr.
    #[arg(short, long)]
    quiet: bool,

    #[command(flatten)]
    select: SelectArgs,

    #[command(flatten)]
    search: super::args::SearchArgs,
}

pub(crate) fn run(args: GalleryArgs) -> Result<u8> {
    let config = ExtractConfig {
        read: args.read.options()?,
        ..args.select.config(&args.search)?
    };
    let inputs = batch::discover(&args.inputs, args.recursive)?;
    if inputs.is_empty() {
        return Ok(super::batch::no_clips(&args.inputs));
    }
    let stop = super::batch::stop_on_signal();
    let terminal = std::io::stderr().is_terminal() && !args.quiet;
    let bar = super::batch::Bar::new(terminal, inputs.len());
    let built = gallery::build(&inputs, &args.output, &config, args.resume, stop, &bar)?;
    bar.finish();
    let s = &built.batch;
    if s.interrupted {
        eprintln!("gwo-keys: interrupted; finished records are kept, rerun with --resume");
        return Ok(EXIT_INTERRUPTED);
    }
    if !args.quiet {
        super::say(&format!(
            "gwo-keys: {} clips ok, {} failed, {} skipped; {} pages, index {}",
            s.ok,
            s.failed,
            s.skipped,
            built.pages,
            built.index.display()
        ));
        if let Some(line) = &built.summary {
            super::say(&format!("gwo-keys: {line}"));
        }
    }
    Ok(if s.failed > 0 { EXIT_SOME_FAILED } else { 0 })
}
