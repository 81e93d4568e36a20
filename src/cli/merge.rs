//! `gwo-keys merge`: the JSON Lines parts of a sharded batch as one file in
//! input order, checked for clips recorded twice and, with `--inputs`, for
//! clips no part records.

use std::path::PathBuf;

use clap::Args;

use super::{EXIT_SOME_FAILED, check_paths, emit};
use gwo_keys::batch;
use gwo_keys::{Error, Result};

#[derive(Debug, Args)]
pub(crate) struct MergeArgs {
    /// JSON Lines files written by `extract -o` (e.g. one per --shard).
    #[arg(required = true)]
    parts: Vec<PathBuf>,

    /// Write the merged records here, atomically, instead of stdout.
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,

    /// Check against the clips of these files or folders (repeatable): every one recorded once, no other.
    #[arg(long, value_name = "PATH")]
    inputs: Vec<PathBuf>,

    /// With --inputs: every .bvh, .amc, .glb and .gltf below the folders given, as `extract -r` finds them.
    #[arg(short, long)]
    recursive: bool,

    /// No summary; only errors on stderr.
    #[arg(short, long)]
    quiet: bool,
}

pub(crate) fn run(args: MergeArgs) -> Result<u8> {
    let parts: Vec<(&str, &std::path::Path)> = args
        .parts
        .iter()
        .map(|p| ("the part", p.as_path()))
        .collect();
    check_paths(&parts, &[("-o", args.output.as_deref())])?;
    if args.recursive && args.inputs.is_empty() {
        return Err(Error::Config("-r needs --inputs PATH".into()));
    }
    let inputs = if args.inputs.is_empty() {
        None
    } else {
        Some(batch::discover(&args.inputs, args.recursive)?)
    };
    let merged = batch::merge(&args.parts, inputs.as_deref())?;
    emit(args.output.as_ref(), &merged.text)?;
    if !args.quiet {
        let checked = match &inputs {
            Some(i) => format!(", every one of the {} input clips once", i.len()),
            None => String::new(),
        };
        eprintln!(
            "gwo-keys: merged {} records from {} parts{checked}; {} failed",
            merged.records,
            args.parts.len(),
            merged.failed
        );
    }
    Ok(if merged.failed > 0 {
        EXIT_SOME_FAILED
    } else {
        0
    })
}
