//! `gwo-keys view`: one self-contained HTML page of a clip and its keys
//! (extracted with the flags given, or stored in a --keys file), that plays
//! offline from file://. Written to a file, it says on stderr where, and
//! the page's summary (keys, joint RMSE and worst in cm); written to
//! standard output it says nothing, so a pipe gets the page alone.

use std::path::PathBuf;

use clap::Args;

use super::select::SelectArgs;
use super::{check_paths, clip_and_keys, emit};
use gwo_keys::export::view::{Assets, page, summary};
use gwo_keys::report::extract;
use gwo_keys::report::score::score;
use gwo_keys::report::stored::StoredKeys;
use gwo_keys::{Error, Result};

#[derive(Debug, Args)]
pub(crate) struct ViewArgs {
    /// Clip to show (BVH, ASF/AMC, glTF; - reads standard input).
    input: PathBuf,

    #[command(flatten)]
    pub(super) read: super::args::ReadArgs,

    /// Keys to show: a JSON report from extract or a JSON array of frame indices. Without it,
    /// the keys are extracted with the flags given (as extract would).
    #[arg(long, value_name = "FILE")]
    keys: Option<PathBuf>,

    /// Write the page here (atomically) instead of stdout.
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,

    /// Say nothing on success (errors and warnings still go to stderr).
    #[arg(short, long)]
    quiet: bool,

    #[command(flatten)]
    select: SelectArgs,

    #[command(flatten)]
    search: super::args::SearchArgs,
}

pub(crate) fn run(args: ViewArgs) -> Result<()> {
    if let Some(path) = &args.output
        && path.as_os_str() != "-"
        && !path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("html") || e.eq_ignore_ascii_case("htm"))
    {
        return Err(Error::Config(format!(
            "-o {}: the page is HTML; give the file an .html name",
            path.display()
        )));
    }
    check_paths(
        &args
            .read
            .with_skeleton(&clip_and_keys(&args.input, args.keys.as_deref())),
        &[("-o", args.output.as_deref())],
    )?;
    let config = args.select.config(&args.search)?;
    let clip = gwo_keys::io::load_clip(&args.input, &args.read.options()?)?;
    let report = match &args.keys {
        Some(path) => {
            let stored = StoredKeys::read(path, &clip)?;
            score(&clip, &stored, &config)?
        }
        None => extract(&clip, &config)?,
    };
    let text = page(&clip, &report, &Assets::Inline)?;
    emit(args.output.as_ref(), text.as_bytes())?;
    // Standard output carries the page itself; then stderr stays quiet too.
    if let Some(path) = args.output.as_ref().filter(|p| p.as_os_str() != "-")
        && !args.quiet
    {
        super::say(&format!(
            "gwo-keys: wrote {} ({:.2} MB): {}",
            path.display(),
            text.len() as f64 / 1e6,
            summary(&report)
        ));
    }
    Ok(())
}
