//! Extracting keys from many clips: input discovery, shards, parallel runs
//! with output in input order, failure records, resumable JSON Lines.
//!
//! Clips run in parallel; a writer puts their records out in the sorted input
//! order, one flushed line at a time, into `<output>.partial`, which is
//! renamed to `<output>` when the batch completes. An interrupted run thus
//! keeps every finished record and never half a line, and `--resume` carries
//! on from the partial (or finished) file, skipping the clips it records.
//! A clip that fails becomes `{"file": ..., "error": ...}` and the batch goes on.

use std::collections::{BTreeMap, HashSet};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;
use std::time::Instant;

use rayon::prelude::*;

use crate::bvh;
use crate::error::{Error, Result};
use crate::extract::{ExtractConfig, extract};
use crate::output::write_atomic;

/// One clip to process.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub struct Input {
    /// Path as it will appear in records.
    pub path: PathBuf,
    /// Folder the path was found under (for mirroring into `--out-dir`).
    pub base: PathBuf,
}

/// Where records go.
#[derive(Debug, Clone, PartialEq)]
pub enum Destination {
    /// JSON Lines on stdout.
    Stdout,
    /// JSON Lines in this file.
    JsonLines(PathBuf),
    /// One `<name>.keys.json` per clip below this folder, mirroring the inputs.
    Folder(PathBuf),
}

/// How a batch ended.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Summary {
    /// Clips extracted.
    pub ok: usize,
    /// Clips that failed (their records carry the error).
    pub failed: usize,
    /// Clips skipped because an earlier run recorded them.
    pub skipped: usize,
    /// Frames of the clips extracted.
    pub frames: usize,
    /// Wall time, seconds.
    pub seconds: f64,
    /// True when a stop signal ended the batch early.
    pub interrupted: bool,
}

/// Every `.bvh` file named or found below the named folders (with `recursive`), sorted and deduplicated.
pub fn discover(paths: &[PathBuf], recursive: bool) -> Result<Vec<Input>> {
    let mut out = Vec::new();
    for path in paths {
        if path.is_dir() {
            if !recursive {
                return Err(Error::Config(format!(
                    "{}: is a directory (use -r to extract every .bvh below it)",
                    path.display()
                )));
            }
            let mut stack = vec![path.clone()];
            while let Some(dir) = stack.pop() {
                let entries = std::fs::read_dir(&dir).map_err(|e| Error::read(&dir, &e))?;
                for entry in entries {
                    let entry = entry.map_err(|e| Error::read(&dir, &e))?;
                    let p = entry.path();
                    if p.is_dir() {
                        stack.push(p);
                    } else if p.extension().is_some_and(|e| e.eq_ignore_ascii_case("bvh")) {
                        out.push(Input {
                            path: p,
                            base: path.clone(),
                        });
                    }
                }
            }
        } else {
            let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
            out.push(Input {
                path: path.clone(),
                base,
            });
        }
    }
    out.sort();
    out.dedup_by(|a, b| a.path == b.path);
    Ok(out)
}

/// Shard `index` of `count` (1-based): every `count`-th input of the sorted list, starting at `index`.
pub fn shard(inputs: Vec<Input>, index: usize, count: usize) -> Vec<Input> {
    inputs
        .into_iter()
        .enumerate()
        .filter(|(k, _)| k % count == index - 1)
        .map(|(_, i)| i)
        .collect()
}

/// Parses `I/N` for `--shard`.
pub fn parse_shard(text: &str) -> Result<(usize, usize)> {
    let bad = || {
        Error::Config(format!(
            "--shard must be I/N with 1 <= I <= N, got '{text}'"
        ))
    };
    let (i, n) = text.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) = (i.parse().map_err(|_| bad())?, n.parse().map_err(|_| bad())?);
    if i == 0 || n == 0 || i > n {
        return Err(bad());
    }
    Ok((i, n))
}

/// The `.keys.json` path of `input` below `root`.
pub fn folder_path(root: &Path, input: &Input) -> PathBuf {
    let relative = input.path.strip_prefix(&input.base).unwrap_or(&input.path);
    let mut out = root.join(relative);
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    out.set_file_name(format!("{stem}.keys.json"));
    out
}

/// The one-line record of one clip: the extract report, or the error.
pub fn record(input: &Input, config: &ExtractConfig) -> (String, Option<usize>) {
    let result = bvh::load(&input.path).and_then(|clip| {
        let frames = clip.motion.frames();
        extract(&clip, config).map(|r| (r, frames))
    });
    match result {
        Ok((report, frames)) => (
            serde_json::to_string(&report).expect("reports serialise"),
            Some(frames),
        ),
        Err(e) => {
            #[derive(serde::Serialize)]
            struct Failure {
                file: String,
                error: String,
            }
            let failure = Failure {
                file: input.path.display().to_string(),
                error: e.to_string(),
            };
            (
                serde_json::to_string(&failure).expect("failures serialise"),
                None,
            )
        }
    }
}

/// The `file` of every complete record in a JSON Lines file; a trailing partial line is dropped.
fn recorded(path: &Path) -> Result<(HashSet<String>, Vec<u8>)> {
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Ok((HashSet::new(), Vec::new()));
        }
        Err(e) => return Err(Error::read(path, &e)),
    };
    let complete = match bytes.iter().rposition(|&b| b == b'\n') {
        Some(end) => &bytes[..=end],
        None => &[][..],
    };
    let mut files = HashSet::new();
    for line in complete.split(|&b| b == b'\n').filter(|l| !l.is_empty()) {
        let v: serde_json::Value = serde_json::from_slice(line).map_err(|e| {
            Error::format(path, None, format!("not a gwo-keys JSON Lines file ({e})"))
        })?;
        if let Some(f) = v.get("file").and_then(|f| f.as_str()) {
            files.insert(f.to_string());
        }
    }
    Ok((files, complete.to_vec()))
}

/// Clips already done, where new records go, and (partial, final) paths to rename at the end.
type Opened = (
    HashSet<String>,
    Box<dyn Write + Send>,
    Option<(PathBuf, PathBuf)>,
);

/// Observes progress (a progress bar, or nothing).
pub trait Progress: Sync {
    /// One clip finished; `failed` counts failures so far.
    fn clip_done(&self, frames: usize, failed: usize);
}

impl Progress for () {
    fn clip_done(&self, _: usize, _: usize) {}
}

/// Runs `inputs`, writing records to `destination` in input order, until done or `stop` is set.
pub fn run(
    inputs: &[Input],
    config: &ExtractConfig,
    destination: &Destination,
    resume: bool,
    stop: &AtomicBool,
    progress: &dyn Progress,
) -> Result<Summary> {
    let start = Instant::now();
    let mut summary = Summary::default();
    // What is done already, and where new records go.
    let (done, mut sink, partial): Opened = match destination {
        Destination::Stdout => (HashSet::new(), Box::new(std::io::stdout()), None),
        Destination::Folder(root) => {
            let done = if resume {
                inputs
                    .iter()
                    .filter(|i| folder_path(root, i).exists())
                    .map(|i| i.path.display().to_string())
                    .collect()
            } else {
                HashSet::new()
            };
            (done, Box::new(std::io::sink()), None)
        }
        Destination::JsonLines(out) => {
            let partial = partial_path(out);
            let (done, kept) = if resume {
                let (from_partial, kept) = recorded(&partial)?;
                if kept.is_empty() {
                    recorded(out)?
                } else {
                    (from_partial, kept)
                }
            } else {
                (HashSet::new(), Vec::new())
            };
            let mut file =
                std::fs::File::create(&partial).map_err(|e| Error::write(&partial, &e))?;
            file.write_all(&kept)
                .map_err(|e| Error::write(&partial, &e))?;
            (done, Box::new(file), Some((partial, out.clone())))
        }
    };
    let todo: Vec<&Input> = inputs
        .iter()
        .filter(|i| !done.contains(&i.path.display().to_string()))
        .collect();
    summary.skipped = inputs.len() - todo.len();
    let failed = AtomicUsize::new(0);
    let (send, receive) = mpsc::channel::<(usize, Option<(String, Option<usize>)>)>();
    let write_error: std::result::Result<(), Error> = std::thread::scope(|scope| {
        let writer = scope.spawn(move || -> std::result::Result<Summary, Error> {
            let mut pending: BTreeMap<usize, Option<(String, Option<usize>)>> = BTreeMap::new();
            let mut next = 0;
            let mut s = Summary::default();
            for (k, item) in receive {
                pending.insert(k, item);
                while let Some(item) = pending.remove(&next) {
                    let Some((line, frames)) = item else {
                        s.interrupted = true;
                        return Ok(s);
                    };
                    if let Destination::Folder(_) = destination {
                        // Folder records are written by the workers.
                    } else {
                        sink.write_all(line.as_bytes())
                            .and_then(|()| sink.write_all(b"\n"))
                            .and_then(|()| sink.flush())
                            .map_err(|e| Error::write(Path::new("<output>"), &e))?;
                    }
                    match frames {
                        Some(f) => {
                            s.ok += 1;
                            s.frames += f;
                        }
                        None => s.failed += 1,
                    }
                    next += 1;
                }
            }
            Ok(s)
        });
        todo.par_iter()
            .enumerate()
            .for_each_with(send, |send, (k, input)| {
                if stop.load(Ordering::SeqCst) {
                    let _ = send.send((k, None));
                    return;
                }
                let (line, frames) = record(input, config);
                if let Destination::Folder(root) = destination {
                    let path = folder_path(root, input);
                    let written = path
                        .parent()
                        .map_or(Ok(()), std::fs::create_dir_all)
                        .map_err(|e| Error::write(&path, &e))
                        .and_then(|()| write_atomic(&path, format!("{line}\n").as_bytes()));
                    if let Err(e) = written {
                        // Keep going: the failure is recorded for this clip.
                        let _ = send.send((k, Some((e.to_string(), None))));
                        failed.fetch_add(1, Ordering::SeqCst);
                        progress.clip_done(0, failed.load(Ordering::SeqCst));
                        return;
                    }
                }
                if frames.is_none() {
                    failed.fetch_add(1, Ordering::SeqCst);
                }
                progress.clip_done(frames.unwrap_or(0), failed.load(Ordering::SeqCst));
                let _ = send.send((k, Some((line, frames))));
            });
        match writer.join().expect("writer thread does not panic") {
            Ok(s) => {
                summary = Summary {
                    skipped: summary.skipped,
                    ..s
                };
                Ok(())
            }
            Err(e) => Err(e),
        }
    });
    write_error?;
    if let Some((partial, out)) = partial
        && !summary.interrupted
    {
        std::fs::rename(&partial, &out).map_err(|e| Error::write(&out, &e))?;
    }
    summary.seconds = start.elapsed().as_secs_f64();
    Ok(summary)
}

/// `<output>.partial`, beside the output.
pub fn partial_path(out: &Path) -> PathBuf {
    let mut name = out
        .file_name()
        .map(|n| n.to_os_string())
        .unwrap_or_default();
    name.push(".partial");
    out.with_file_name(name)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inputs(n: usize) -> Vec<Input> {
        (0..n)
            .map(|k| Input {
                path: format!("c{k:02}.bvh").into(),
                base: PathBuf::new(),
            })
            .collect()
    }

    #[test]
    fn shards_partition_the_list() {
        for n in 1..=5 {
            let mut all: Vec<PathBuf> = (1..=n)
                .flat_map(|i| shard(inputs(13), i, n))
                .map(|i| i.path)
                .collect();
            all.sort();
            assert_eq!(
                all,
                inputs(13).into_iter().map(|i| i.path).collect::<Vec<_>>(),
                "n = {n}"
            );
        }
        assert_eq!(parse_shard("3/16").unwrap(), (3, 16));
        assert!(
            parse_shard("0/4").is_err() && parse_shard("5/4").is_err() && parse_shard("x").is_err()
        );
    }

    #[test]
    fn folder_paths_mirror_the_tree() {
        let input = Input {
            path: "cmu/02/02_01.bvh".into(),
            base: "cmu".into(),
        };
        assert_eq!(
            folder_path(Path::new("keys"), &input),
            PathBuf::from("keys/02/02_01.keys.json")
        );
    }
}
