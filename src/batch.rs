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
    /// Outputs that could not be written (their clips count as failed).
    pub write_errors: Vec<String>,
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
                    let kind = entry.file_type().map_err(|e| Error::read(&p, &e))?;
                    if kind.is_dir() {
                        // Symbolic links to folders are not followed, so a loop cannot recur.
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
/// A panic inside the method is caught and recorded as an internal error,
/// so one clip cannot end the batch.
pub fn record(input: &Input, config: &ExtractConfig) -> (String, Option<usize>) {
    let run = || {
        bvh::load(&input.path).and_then(|clip| {
            let frames = clip.motion.frames();
            extract(&clip, config).map(|r| (r, frames))
        })
    };
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(run)).unwrap_or_else(|_| {
        Err(Error::format(
            &input.path,
            None,
            "internal error: the method panicked (please report it)",
        ))
    });
    match result {
        Ok((report, frames)) => (
            serde_json::to_string(&report).expect("reports serialise"),
            Some(frames),
        ),
        Err(e) => (
            failure_line(&input.path.display().to_string(), &e.to_string()),
            None,
        ),
    }
}

fn failure_line(file: &str, error: &str) -> String {
    #[derive(serde::Serialize)]
    struct Failure<'a> {
        file: &'a str,
        error: &'a str,
    }
    serde_json::to_string(&Failure { file, error }).expect("failures serialise")
}

/// A path made comparable however it was spelled (`data/x.bvh`, `./data/x.bvh`, absolute).
fn identity(path: &Path) -> PathBuf {
    std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf())
}

/// What complete records of a JSON Lines file say: clips recorded (by
/// identity), how many of them failed, and the byte length of the complete
/// lines (a trailing partial line is not counted).
struct Recorded {
    done: HashSet<PathBuf>,
    failed: usize,
    complete_len: u64,
}

fn read_recorded(path: &Path) -> Result<Option<Recorded>> {
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(Error::read(path, &e)),
    };
    let complete = match bytes.iter().rposition(|&b| b == b'\n') {
        Some(end) => &bytes[..=end],
        None => &[][..],
    };
    let mut rec = Recorded {
        done: HashSet::new(),
        failed: 0,
        complete_len: complete.len() as u64,
    };
    for (k, line) in complete
        .split(|&b| b == b'\n')
        .filter(|l| !l.is_empty())
        .enumerate()
    {
        let v: serde_json::Value = serde_json::from_slice(line).map_err(|e| {
            Error::format(
                path,
                Some(k + 1),
                format!("not a gwo-keys JSON Lines record ({e})"),
            )
        })?;
        if let Some(f) = v.get("file").and_then(|f| f.as_str()) {
            rec.done.insert(identity(Path::new(f)));
        }
        if v.get("error").is_some_and(serde_json::Value::is_string) {
            rec.failed += 1;
        }
    }
    Ok(Some(rec))
}

/// Observes progress (a progress bar, or nothing).
pub trait Progress: Sync {
    /// The batch is about to run `clips` clips.
    fn start(&self, clips: usize);
    /// One clip finished; `failed` counts failures so far.
    fn clip_done(&self, frames: usize, failed: usize);
}

impl Progress for () {
    fn start(&self, _: usize) {}
    fn clip_done(&self, _: usize, _: usize) {}
}

/// Where the writer puts lines.
enum Sink {
    Stdout(std::io::Stdout),
    File(std::fs::File, PathBuf),
    /// Folder outputs are written by the workers.
    Nowhere,
}

impl Sink {
    fn put(&mut self, line: &str) -> Result<()> {
        let (w, name): (&mut dyn Write, PathBuf) = match self {
            Sink::Stdout(s) => (s, PathBuf::from("<stdout>")),
            Sink::File(f, p) => (f, p.clone()),
            Sink::Nowhere => return Ok(()),
        };
        w.write_all(line.as_bytes())
            .and_then(|()| w.write_all(b"\n"))
            .and_then(|()| w.flush())
            .map_err(|e| Error::write(&name, &e))
    }
}

/// Refuses `--out-dir` layouts where two clips would write the same file.
pub fn check_folder_collisions(root: &Path, inputs: &[Input]) -> Result<()> {
    let mut seen: std::collections::HashMap<String, &Path> = std::collections::HashMap::new();
    for input in inputs {
        let target = folder_path(root, input);
        let key = target.to_string_lossy().to_lowercase();
        if let Some(other) = seen.insert(key, &input.path) {
            return Err(Error::Config(format!(
                "--out-dir: {} and {} would both write {}",
                other.display(),
                input.path.display(),
                target.display()
            )));
        }
    }
    Ok(())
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
    let mut earlier_failed = 0;
    let mut done: HashSet<PathBuf> = HashSet::new();
    let mut finish: Option<(PathBuf, PathBuf)> = None;
    let mut sink = match destination {
        Destination::Stdout => {
            if resume {
                return Err(Error::Config(
                    "--resume needs -o FILE or --out-dir DIR".into(),
                ));
            }
            Sink::Stdout(std::io::stdout())
        }
        Destination::Folder(root) => {
            check_folder_collisions(root, inputs)?;
            if resume {
                for input in inputs {
                    let path = folder_path(root, input);
                    if let Some(rec) = read_recorded(&path)?
                        && rec.complete_len > 0
                    {
                        done.insert(identity(&input.path));
                        earlier_failed += rec.failed;
                    }
                }
            }
            Sink::Nowhere
        }
        Destination::JsonLines(out) => {
            let partial = partial_path(out);
            let mut file = if resume {
                match (read_recorded(&partial)?, read_recorded(out)?) {
                    (Some(rec), _) => {
                        // Carry on in place: cut a half-written last line, then append.
                        let f = std::fs::OpenOptions::new()
                            .write(true)
                            .open(&partial)
                            .map_err(|e| Error::write(&partial, &e))?;
                        f.set_len(rec.complete_len)
                            .map_err(|e| Error::write(&partial, &e))?;
                        (done, earlier_failed) = (rec.done, rec.failed);
                        f
                    }
                    (None, Some(rec)) => {
                        // Resume from a finished file: copy its records; it stays intact until the rename.
                        let bytes = std::fs::read(out).map_err(|e| Error::read(out, &e))?;
                        let mut f = std::fs::File::create(&partial)
                            .map_err(|e| Error::write(&partial, &e))?;
                        f.write_all(&bytes[..rec.complete_len as usize])
                            .map_err(|e| Error::write(&partial, &e))?;
                        (done, earlier_failed) = (rec.done, rec.failed);
                        f
                    }
                    (None, None) => {
                        std::fs::File::create(&partial).map_err(|e| Error::write(&partial, &e))?
                    }
                }
            } else {
                std::fs::File::create(&partial).map_err(|e| Error::write(&partial, &e))?
            };
            use std::io::Seek;
            file.seek(std::io::SeekFrom::End(0))
                .map_err(|e| Error::write(&partial, &e))?;
            finish = Some((partial.clone(), out.clone()));
            Sink::File(file, partial)
        }
    };
    let todo: Vec<&Input> = inputs
        .iter()
        .filter(|i| !done.contains(&identity(&i.path)))
        .collect();
    let skipped = inputs.len() - todo.len();
    progress.start(todo.len());
    let failed = AtomicUsize::new(0);
    let abort = AtomicBool::new(false);
    let write_errors = std::sync::Mutex::new(Vec::<String>::new());
    let (send, receive) = mpsc::channel::<(usize, Option<(String, Option<usize>)>)>();
    let outcome: Result<Summary> = std::thread::scope(|scope| {
        let sink = &mut sink;
        let abort = &abort;
        let writer = scope.spawn(move || -> Result<Summary> {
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
                    if let Err(e) = sink.put(&line) {
                        abort.store(true, Ordering::SeqCst);
                        return Err(e);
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
                if stop.load(Ordering::SeqCst) || abort.load(Ordering::SeqCst) {
                    let _ = send.send((k, None));
                    return;
                }
                let (mut line, mut frames) = record(input, config);
                if let Destination::Folder(root) = destination {
                    let path = folder_path(root, input);
                    let written = path
                        .parent()
                        .map_or(Ok(()), std::fs::create_dir_all)
                        .map_err(|e| Error::write(&path, &e))
                        .and_then(|()| write_atomic(&path, format!("{line}\n").as_bytes()));
                    if let Err(e) = written {
                        write_errors
                            .lock()
                            .expect("no panics while locked")
                            .push(e.to_string());
                        line = failure_line(&input.path.display().to_string(), &e.to_string());
                        frames = None;
                    }
                }
                if frames.is_none() {
                    failed.fetch_add(1, Ordering::SeqCst);
                }
                progress.clip_done(frames.unwrap_or(0), failed.load(Ordering::SeqCst));
                let _ = send.send((k, Some((line, frames))));
            });
        writer.join().expect("the writer thread does not panic")
    });
    let mut summary = outcome?;
    let complete = summary.ok + summary.failed == todo.len();
    if let Sink::File(file, partial) = &sink {
        file.sync_all().map_err(|e| Error::write(partial, &e))?;
    }
    if let Some((partial, out)) = finish
        && complete
        && !summary.interrupted
    {
        std::fs::rename(&partial, &out).map_err(|e| Error::write(&out, &e))?;
    }
    summary.skipped = skipped;
    summary.failed += earlier_failed;
    summary.write_errors = write_errors.into_inner().expect("no panics while locked");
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
