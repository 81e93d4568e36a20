//! Command-line interface: clap definitions, turned into the library's
//! validated configs, one file per subcommand.
//!
//! Nothing below a subcommand's `run` sees a clap type. Output goes to
//! stdout or, with `-o`, to a file written atomically; errors are returned
//! for `main` to print as one line.

mod args;
mod batch;
mod compare;
mod export;
mod extract;
mod gallery;
mod info;
mod merge;
mod plot;
mod reconstruct;
mod reduce;
mod score;
mod select;
mod summary;
mod view;

use std::path::{Path, PathBuf};

use clap::{Parser, Subcommand};

use gwo_keys::io::output::{Staged, Target};
use gwo_keys::{Error, Result};

/// Exit status of a run that could not finish for reasons not the input's
/// (e.g. the output file cannot be written).
pub const EXIT_FAILURE: u8 = 1;
/// Exit status for bad input: an unreadable or malformed file, or a bad flag.
pub const EXIT_BAD_INPUT: u8 = 2;
/// Exit status when some clips of a batch failed.
pub const EXIT_SOME_FAILED: u8 = 3;
/// Exit status when `score` finds keys over a threshold.
pub const EXIT_OVER_THRESHOLD: u8 = 4;
/// Exit status when a batch's folders hold no clip (nothing is written).
pub const EXIT_NO_CLIPS: u8 = 5;
/// Most threads per core a run starts, whatever `--threads` or `--jobs` ask.
const MAX_THREADS_PER_CORE: usize = 4;
/// Exit status when a run was stopped by SIGINT or SIGTERM.
pub const EXIT_INTERRUPTED: u8 = 130;

/// Keyframe extraction for motion capture, from BVH, ASF/AMC or glTF (binary Grey Wolf Optimizer and the exact optimum).
#[derive(Debug, Parser)]
#[command(name = "gwo-keys", version, about, long_about = None)]
pub struct Cli {
    /// Worker threads for scoring (0 = one per core). Results do not depend on it.
    #[arg(long, global = true, default_value_t = 0, value_name = "N")]
    threads: usize,

    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Extract keyframes from clips (BVH, ASF/AMC, glTF): one file gives a JSON object, several (or -r folders) JSON Lines.
    Extract(extract::ExtractArgs),
    /// Merge the JSON Lines parts of a sharded batch into one file in input order; refuses duplicates, names missing clips.
    Merge(merge::MergeArgs),
    /// Score stored keys on a clip (the extract report's figures); exit 4 when over a threshold.
    Score(score::ScoreArgs),
    /// Show a clip's joints, channels, frames, frame time and warnings (and a glTF file's animations).
    Info(info::InfoArgs),
    /// Run every method on clips and print the paper's Tables 1 and 2 and an optimizer fitness table.
    Compare(compare::CompareArgs),
    /// Write a clip's key poses (or every frame) as a glTF 2.0 animation (.glb or .gltf).
    Export(export::ExportArgs),
    /// Rebuild a full-length BVH from a clip and its keys (as written by extract).
    Reconstruct(reconstruct::ReconstructArgs),
    /// Key-reduce every animation of a glTF file per track, keeping the rest of the file (or a folder of them).
    Reduce(reduce::ReduceArgs),
    /// Draw the key poses as stick figures above a timeline of error and speed, as SVG.
    Plot(plot::PlotArgs),
    /// One HTML page that plays a clip in 3D with its rebuild from the keys as a ghost, offline.
    View(view::ViewArgs),
    /// Extract a folder and write a site: an index of cards and one viewer page per clip.
    Gallery(gallery::GalleryArgs),
}

/// Runs a parsed command line; returns the exit status of a run that did not fail outright.
pub fn run(cli: Cli) -> Result<u8> {
    let threads = match &cli.command {
        Command::Extract(args) => args.jobs().unwrap_or(cli.threads),
        Command::Gallery(args) if args.jobs > 0 => args.jobs,
        _ => cli.threads,
    };
    let threads = capped_threads(threads);
    let batch = match &cli.command {
        Command::Extract(args) => !args.single(),
        Command::Gallery(_) => true,
        _ => false,
    };
    if !batch {
        stop_cleanly_on_signal();
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::Config(format!("--threads/--jobs: {e}")))?;
    pool.install(|| match cli.command {
        Command::Extract(args) if args.single() => extract::run(args),
        Command::Extract(args) => batch::run(&args),
        Command::Merge(args) => merge::run(args),
        Command::Score(args) => score::run(args),
        Command::Info(args) => info::run(args).map(|()| 0),
        Command::Compare(args) => compare::run(args).map(|()| 0),
        Command::Export(args) => export::run(args).map(|()| 0),
        Command::Reconstruct(args) => reconstruct::run(args).map(|()| 0),
        Command::Reduce(args) => reduce::run(args),
        Command::Plot(args) => plot::run(args).map(|()| 0),
        Command::View(args) => view::run(args).map(|()| 0),
        Command::Gallery(args) => gallery::run(args),
    })
}

/// Writes `bytes` to `path` (atomically for a file, in place for a device
/// or pipe, standard output for `-` or no path).
fn emit(path: Option<&PathBuf>, bytes: &[u8]) -> Result<()> {
    let mut staged = Staged::new();
    staged.add(path.map(PathBuf::as_path), bytes.to_vec())?;
    staged.commit()
}

/// Checks a run's paths before any work: no output is one of the inputs
/// or another output, and every output can be written where it leads
/// (its folder exists). The first output is `-o`, and `None` there is
/// standard output; any other `None` was not asked for.
fn check_paths(inputs: &[(&str, &Path)], outputs: &[(&str, Option<&Path>)]) -> Result<()> {
    let mut outputs = outputs.to_vec();
    if let Some(first) = outputs.first_mut() {
        first.1 = first.1.or(Some(Path::new("-")));
    }
    gwo_keys::io::output::check_distinct(inputs, &outputs)?;
    for &(flag, path) in &outputs {
        let Some(path) = path else { continue };
        if let Target::File(at) = Target::of(path)? {
            let dir = gwo_keys::io::output::folder_of(&at);
            if !dir.is_dir() {
                return Err(Error::Write {
                    path: path.to_path_buf(),
                    message: format!(
                        "{flag}: the folder {} does not exist; nothing was run",
                        dir.display()
                    ),
                    closed: false,
                });
            }
        }
    }
    Ok(())
}

/// The inputs of a command that reads a clip and, maybe, a keys file, as
/// [`check_paths`] names them.
fn clip_and_keys<'a>(clip: &'a Path, keys: Option<&'a Path>) -> Vec<(&'static str, &'a Path)> {
    std::iter::once(("the input clip", clip))
        .chain(keys.map(|k| ("--keys", k)))
        .collect()
}

/// Makes Ctrl-C and SIGTERM end a single-clip command cleanly: temporary
/// files are removed, nothing is half written, and the exit status is
/// [`EXIT_INTERRUPTED`], as for a batch.
fn stop_cleanly_on_signal() {
    // A second handler cannot be installed in one process; the first one stays.
    let _ = ctrlc::set_handler(|| {
        gwo_keys::io::output::remove_live_temporaries();
        eprintln!("gwo-keys: interrupted; no output was written");
        std::process::exit(i32::from(EXIT_INTERRUPTED));
    });
}

/// Threads or jobs asked for, at most [`MAX_THREADS_PER_CORE`] per core
/// (more only slows the work: the results never depend on the count), with
/// a warning when the request was cut.
fn capped_threads(asked: usize) -> usize {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let cap = cores * MAX_THREADS_PER_CORE;
    if asked > cap {
        eprintln!(
            "warning: --threads/--jobs {asked}: this machine has {cores} cores; using {cap} threads"
        );
        return cap;
    }
    asked
}

/// Prints `line` on stderr with its control characters shown escaped
/// ([`gwo_keys::io::escape::terminal`]): messages quote file and joint names,
/// which must not reach a terminal raw.
pub(crate) fn say(line: &str) {
    eprintln!("{}", gwo_keys::io::escape::terminal(line));
}

/// A one-line JSON document.
fn json_line(value: &impl serde::Serialize) -> String {
    let mut s = serde_json::to_string(value).expect("reports serialise");
    s.push('\n');
    s
}

/// The kind of picture a file name asks for (.svg or .png; `-` is SVG);
/// any other name is refused in one line.
fn picture_path(flag: &str, path: &Path) -> Result<gwo_keys::export::plot::Picture> {
    gwo_keys::export::plot::Picture::of(path, flag)
}

/// Refuses a picture file whose name says it is not SVG.
fn svg_path(flag: &str, path: &Path) -> Result<()> {
    let svg = path.as_os_str() == "-"
        || path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("svg"));
    if !svg {
        return Err(Error::Config(format!(
            "{flag} {}: the picture is SVG; give the file a .svg name",
            path.display()
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    /// Every subcommand's flags pass clap's own checks (short forms,
    /// groups, conflicts, defaults), made once here rather than when a
    /// user first reaches the broken flag.
    #[test]
    fn the_command_line_is_consistent() {
        use clap::CommandFactory;
        super::Cli::command().debug_assert();
    }
}
