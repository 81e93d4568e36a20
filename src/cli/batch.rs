//! `gwo-keys extract` over many clips: a progress bar on a terminal, Ctrl-C
//! and SIGTERM as a clean stop (a second one as an immediate one), and a
//! summary that names the failed clips.

use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

use super::extract::ExtractArgs;
use super::{EXIT_INTERRUPTED, EXIT_NO_CLIPS, EXIT_SOME_FAILED};
use gwo_keys::Result;
use gwo_keys::batch::{self, Destination};
use gwo_keys::io::output::{Target, check_distinct};

/// Failed clips named in the summary; the rest are counted.
const NAMED_FAILURES: usize = 10;

/// Shows a progress bar on a terminal: `0/31 clips` until a clip is done,
/// then `3/31 clips, 1905 frames/s, 0 failed, ETA 9s`.
pub(super) struct Bar {
    bar: indicatif::ProgressBar,
    frames: AtomicUsize,
    done: AtomicUsize,
    start: Instant,
}

impl Bar {
    /// A bar over `clips` clips, drawn only on a terminal.
    pub(super) fn new(terminal: bool, clips: usize) -> Bar {
        Bar {
            bar: if terminal {
                let b = indicatif::ProgressBar::new(clips as u64);
                // The text is all in the message, so that one draw changes
                // all of it: the count, then the rate and ETA once known.
                b.set_style(
                    indicatif::ProgressStyle::with_template("{bar:30} {msg}")
                        .expect("valid template"),
                );
                b.set_message(format!("0/{clips} clips"));
                b
            } else {
                indicatif::ProgressBar::hidden()
            },
            frames: AtomicUsize::new(0),
            done: AtomicUsize::new(0),
            start: Instant::now(),
        }
    }

    /// Clears the bar.
    pub(super) fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

impl batch::Progress for Bar {
    fn start(&self, clips: usize) {
        self.bar.set_length(clips as u64);
        self.bar.set_message(format!("0/{clips} clips"));
    }

    fn clip_done(&self, frames: usize, failed: usize) {
        let total = self.frames.fetch_add(frames, Ordering::SeqCst) + frames;
        let done = self.done.fetch_add(1, Ordering::SeqCst) + 1;
        let elapsed = self.start.elapsed().as_secs_f64().max(1e-9);
        let rate = total as f64 / elapsed;
        let clips = self.bar.length().unwrap_or(0);
        let left = clips.saturating_sub(done as u64);
        let eta = elapsed / done as f64 * left as f64;
        self.bar.set_message(format!(
            "{done}/{clips} clips, {rate:.0} frames/s, {failed} failed, ETA {}",
            duration_text(eta, left > 0)
        ));
        self.bar.inc(1);
    }
}

/// `seconds` as `9s`, `4m 05s` or `2h 03m`; rounded up when `more` clips are
/// left, so that an ETA never reads 0s before the end.
fn duration_text(seconds: f64, more: bool) -> String {
    let s = if more {
        seconds.ceil().max(1.0)
    } else {
        seconds.round()
    } as u64;
    match s {
        0..60 => format!("{s}s"),
        60..3600 => format!("{}m {:02}s", s / 60, s % 60),
        _ => format!("{}h {:02}m", s / 3600, s % 3600 / 60),
    }
}

/// The flag that Ctrl-C or SIGTERM sets: the batch stops after the clips in
/// flight. A second signal ends the process at once (a clip in flight may
/// take long); every record written so far is a whole line, so the output
/// is as resumable as after a first signal.
pub(super) fn stop_on_signal() -> &'static AtomicBool {
    static STOP: AtomicBool = AtomicBool::new(false);
    // A second handler cannot be installed in one process; the first one stays.
    let _ = ctrlc::set_handler(|| {
        if STOP.swap(true, Ordering::SeqCst) {
            eprintln!("gwo-keys: stopped at once; finished records are kept, rerun with --resume");
            std::process::exit(i32::from(EXIT_INTERRUPTED));
        }
    });
    &STOP
}

/// Says that the folders `inputs` hold no clip and gives the exit status
/// for it. Only folders can hold none (a named file is an input); said even
/// with --quiet, as it is why the run exits non-zero.
pub(crate) fn no_clips(inputs: &[std::path::PathBuf]) -> u8 {
    let folders: Vec<String> = inputs.iter().map(|p| p.display().to_string()).collect();
    let kinds: Vec<String> = batch::CLIP_EXTENSIONS
        .iter()
        .map(|e| format!(".{e}"))
        .collect();
    super::say(&format!(
        "warning: {}: no clips ({}) found; nothing was written",
        folders.join(", "),
        kinds.join(", ")
    ));
    EXIT_NO_CLIPS
}

pub(crate) fn run(args: &ExtractArgs) -> Result<u8> {
    args.refuse_single_clip_outputs()?;
    let config = args.config()?;
    let mut inputs = batch::discover(&args.inputs, args.recursive)?;
    if inputs.is_empty() {
        return Ok(no_clips(&args.inputs));
    }
    if let Some(text) = &args.shard {
        let (i, n) = batch::parse_shard(text)?;
        inputs = batch::shard(inputs, i, n);
    }
    let destination = match (&args.output, &args.out_dir) {
        (Some(file), _) => {
            let sources: Vec<(&str, &std::path::Path)> = inputs
                .iter()
                .map(|i| ("the input clip", i.path.as_path()))
                .collect();
            match Target::of(file)? {
                Target::Stdout => Destination::Stdout,
                Target::Stream(at) => Destination::Stream(at),
                Target::File(at) => {
                    let partial = batch::partial_path(&at);
                    check_distinct(
                        &sources,
                        &[("-o", Some(file)), ("-o's .partial", Some(&partial))],
                    )?;
                    Destination::JsonLines(at)
                }
            }
        }
        (None, Some(dir)) => Destination::Folder(dir.clone()),
        (None, None) => Destination::Stdout,
    };
    let stop = stop_on_signal();
    let terminal = std::io::stderr().is_terminal() && !args.quiet;
    let bar = Bar::new(terminal, inputs.len());
    let summary = batch::run(&inputs, &config, &destination, args.resume, stop, &bar)?;
    bar.finish();
    for e in &summary.write_errors {
        super::say(&format!("error: {e}"));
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
    if !args.quiet {
        for (file, why) in summary.failures.iter().take(NAMED_FAILURES) {
            if why.starts_with(file.as_str()) {
                super::say(&format!("failed: {why}"));
            } else {
                super::say(&format!("failed: {file}: {why}"));
            }
        }
        if summary.failures.len() > NAMED_FAILURES {
            eprintln!(
                "failed: {} more (records with \"failure\" in the output name them all)",
                summary.failures.len() - NAMED_FAILURES
            );
        }
    }
    Ok(if summary.failed > 0 {
        EXIT_SOME_FAILED
    } else {
        0
    })
}
