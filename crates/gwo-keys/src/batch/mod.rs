//! Extracting keys from many clips: input discovery, shards, parallel runs
//! with output in input order, failure records, resumable JSON Lines.
//!
//! Clips run in parallel; one writer puts each record out as its clip
//! finishes, a whole line in one write, into `<output>.partial`, which is put
//! in the sorted input order and renamed to `<output>` when the batch
//! completes. A killed run thus keeps every finished record and never half a
//! line, and `--resume` carries on from the partial (or finished) file,
//! whatever its order, skipping the clips it records as done and retrying
//! the ones it records as failed. Standard output and streams, which cannot
//! be reordered afterwards, get the records in input order as they go.
//! A clip that fails becomes `{"file": ..., "failure": ...}` (a record no
//! report has a `failure` field in) and the batch goes on; with `--out-dir`
//! its record is `<name>.failed.json`, never a `.keys.json`.

#[cfg(feature = "pages")]
pub mod gallery;
mod inputs;
mod lock;
mod merge;
mod records;

use std::collections::{BTreeMap, HashSet};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::Instant;

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::io::output::{write_atomic, write_atomic_io};
use crate::pipeline::config::ExtractConfig;
pub use inputs::{
    CLIP_EXTENSIONS, Input, check_folder_collisions, discover, failure_path, folder_path,
    parse_shard, shard,
};
pub use lock::{OutputLock, folder_lock_path, lock_path};
pub use merge::{Merged, merge, merge_contents};
pub use records::{
    Record, Recorded, failure_line, is_failure, parse_recorded, record, recorded_file,
};
use records::{identity, read_recorded};

/// Where records go.
#[derive(Debug, Clone, PartialEq)]
pub enum Destination {
    /// JSON Lines on stdout.
    Stdout,
    /// JSON Lines in this regular file (or new path), written as
    /// `<file>.partial` and renamed over it when the batch completes.
    JsonLines(PathBuf),
    /// JSON Lines written straight into this device or named pipe, which is
    /// never replaced (and cannot be resumed from).
    Stream(PathBuf),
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
    /// The files that failed (named as their records name them) and why, in input order.
    pub failures: Vec<(String, String)>,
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

/// Observes progress (a progress bar, or nothing).
pub trait Progress: Sync {
    /// The batch is about to run `clips` clips.
    fn start(&self, clips: usize);
    /// One clip finished (with a file output, its record is written);
    /// `failed` counts failures so far.
    fn clip_done(&self, frames: usize, failed: usize);
}

impl Progress for () {
    fn start(&self, _: usize) {}
    fn clip_done(&self, _: usize, _: usize) {}
}

/// Where the writer puts lines.
enum Sink {
    Stdout(std::io::Stdout),
    /// A device or named pipe, written in place.
    Stream(std::fs::File, PathBuf),
    File(std::fs::File, PathBuf),
    /// Folder outputs are written by the workers.
    Nowhere,
}

impl Sink {
    fn put(&mut self, line: &str) -> Result<()> {
        // One write per record, newline included, so that a process ended at
        // any moment leaves whole lines and at most one partial last line.
        let mut bytes = Vec::with_capacity(line.len() + 1);
        bytes.extend_from_slice(line.as_bytes());
        bytes.push(b'\n');
        match self {
            Sink::Stdout(s) => {
                let mut s = s.lock();
                s.write_all(&bytes)
                    .and_then(|()| s.flush())
                    .map_err(|e| Error::write(Path::new("<stdout>"), &e))
            }
            Sink::File(f, p) => f.write_all(&bytes).map_err(|e| kept_on_error(p, &e)),
            Sink::Stream(f, p) => f.write_all(&bytes).map_err(|e| Error::write(p, &e)),
            Sink::Nowhere => Ok(()),
        }
    }
}

/// Runs `inputs`, writing records to `destination` (in input order once
/// done), until done or `stop` is set.
pub fn run(
    inputs: &[Input],
    config: &ExtractConfig,
    destination: &Destination,
    resume: bool,
    stop: &AtomicBool,
    progress: &dyn Progress,
) -> Result<Summary> {
    let start = Instant::now();
    config.validate()?;
    // Held until the function returns, the final rename included.
    let made = Folders::default();
    let result = run_locked(inputs, config, destination, resume, stop, progress, &made);
    if result.is_err() {
        // A run that failed leaves no empty folder it made.
        made.remove_empty();
    }
    let mut summary = result?;
    summary.seconds = start.elapsed().as_secs_f64();
    Ok(summary)
}

/// [`run`] once its folders are known: takes the output's lock, then runs.
fn run_locked(
    inputs: &[Input],
    config: &ExtractConfig,
    destination: &Destination,
    resume: bool,
    stop: &AtomicBool,
    progress: &dyn Progress,
    made: &Folders,
) -> Result<Summary> {
    let _lock = match destination {
        Destination::Stdout | Destination::Stream(_) => None,
        Destination::JsonLines(out) => Some(OutputLock::acquire(&lock_path(out), out)?),
        Destination::Folder(root) => {
            if root.exists() && !root.is_dir() {
                return Err(Error::Config(format!(
                    "--out-dir {}: is a file, not a folder",
                    root.display()
                )));
            }
            made.create(root).map_err(|e| Error::write(root, &e))?;
            Some(OutputLock::acquire(&folder_lock_path(root), root)?)
        }
    };
    let mut done: HashSet<PathBuf> = HashSet::new();
    let mut finish: Option<(PathBuf, PathBuf)> = None;
    // Lines an earlier run left in the `.partial` file, kept ahead of the new ones.
    let mut earlier_lines = 0;
    let mut sink = match destination {
        Destination::Stdout => {
            if resume {
                return Err(Error::Config(
                    "--resume needs -o FILE or --out-dir DIR".into(),
                ));
            }
            Sink::Stdout(std::io::stdout())
        }
        Destination::Stream(path) => {
            if resume {
                return Err(Error::Config(format!(
                    "--resume: -o {} is a device or named pipe, which cannot be read back; \
                     give a file",
                    path.display()
                )));
            }
            let file = std::fs::OpenOptions::new()
                .write(true)
                .open(path)
                .map_err(|e| Error::write(path, &e))?;
            Sink::Stream(file, path.clone())
        }
        Destination::Folder(root) => {
            check_folder_collisions(root, inputs)?;
            if resume {
                for input in inputs {
                    if let Some(rec) = read_recorded(&folder_path(root, input))?
                        && !rec.kept.is_empty()
                    {
                        done.insert(identity(&input.path));
                    }
                }
            }
            Sink::Nowhere
        }
        Destination::JsonLines(out) => {
            let partial = partial_path(out);
            let earlier = if resume {
                match read_recorded(&partial)? {
                    Some(rec) => Some(rec),
                    None => read_recorded(out)?,
                }
            } else {
                None
            };
            // Carry on from the clips recorded as done: their lines are kept
            // (the finished output stays intact until the final rename), a
            // half-written last line and failure records are dropped.
            let kept = match earlier {
                Some(rec) => {
                    done = rec.done;
                    rec.kept
                }
                None => Vec::new(),
            };
            earlier_lines = kept.iter().filter(|&&b| b == b'\n').count();
            write_atomic(&partial, &kept)?;
            let file = {
                use std::os::unix::fs::OpenOptionsExt;
                std::fs::OpenOptions::new()
                    .append(true)
                    .custom_flags(libc::O_NOFOLLOW | libc::O_CLOEXEC)
                    .open(&partial)
                    .map_err(|e| Error::write(&partial, &e))?
            };
            finish = Some((partial.clone(), out.clone()));
            Sink::File(file, partial)
        }
    };
    // Each clip to run, with its place in `inputs`.
    let todo: Vec<(usize, &Input)> = inputs
        .iter()
        .enumerate()
        .filter(|(_, i)| !done.contains(&identity(&i.path)))
        .collect();
    let skipped = inputs.len() - todo.len();
    progress.start(todo.len());
    // A file is put in input order when the batch completes, so its records
    // go out as their clips finish and a kill loses only the clips in
    // flight; standard output and streams cannot be reordered afterwards.
    let in_order = matches!(sink, Sink::Stdout(_) | Sink::Stream(..));
    let abort = AtomicBool::new(false);
    let write_errors = std::sync::Mutex::new(Vec::<String>::new());
    let fatal = std::sync::Mutex::new(None::<Error>);
    let (send, receive) = mpsc::channel::<(usize, Option<Record>)>();
    let outcome: Result<Written> = std::thread::scope(|scope| {
        let sink = &mut sink;
        let abort = &abort;
        let todo = &todo;
        let writer = scope.spawn(move || -> Result<Written> {
            let mut w = Written::default();
            let mut put = |w: &mut Written, k: usize, rec: Record| {
                sink.put(&rec.line)
                    .inspect_err(|_| abort.store(true, Ordering::SeqCst))?;
                w.note(k, todo[k].1, rec);
                Ok::<(), Error>(())
            };
            if !in_order {
                for (k, item) in receive {
                    match item {
                        Some(rec) => {
                            let frames = rec.frames;
                            put(&mut w, k, rec)?;
                            // Told once the record is out: a clip shown done is on disk.
                            progress.clip_done(frames.unwrap_or(0), w.summary.failed);
                        }
                        None => w.summary.interrupted = true,
                    }
                }
                return Ok(w);
            }
            let mut pending = BTreeMap::new();
            let mut next = 0;
            let mut failed = 0;
            for (k, item) in receive {
                if let Some(rec) = &item {
                    failed += usize::from(rec.frames.is_none());
                    progress.clip_done(rec.frames.unwrap_or(0), failed);
                }
                pending.insert(k, item);
                while let Some(item) = pending.remove(&next) {
                    let Some(rec) = item else {
                        w.summary.interrupted = true;
                        return Ok(w);
                    };
                    put(&mut w, next, rec)?;
                    next += 1;
                }
            }
            Ok(w)
        });
        // One clip per task, so that no clip waits behind a slow one in a
        // worker's share while another worker is idle.
        todo.par_iter()
            .with_max_len(1)
            .enumerate()
            .for_each_with(send, |send, (k, (_, input))| {
                if stop.load(Ordering::SeqCst) || abort.load(Ordering::SeqCst) {
                    let _ = send.send((k, None));
                    return;
                }
                let mut rec = record(input, config);
                if let Destination::Folder(root) = destination
                    && let Err((path, e)) = write_folder_record(root, input, &rec, made)
                {
                    if no_room(&e) {
                        // Every clip after this one would fail the same way.
                        abort.store(true, Ordering::SeqCst);
                        fatal
                            .lock()
                            .expect("no panics while locked")
                            .get_or_insert_with(|| kept_on_error(&path, &e));
                    }
                    let e = Error::write(&path, &e);
                    write_errors
                        .lock()
                        .expect("no panics while locked")
                        .push(e.to_string());
                    rec = Record::failed(&input.path, e.to_string());
                }
                let _ = send.send((k, Some(rec)));
            });
        writer.join().expect("the writer thread does not panic")
    });
    if let Some(e) = fatal.into_inner().expect("no panics while locked") {
        return Err(e);
    }
    let mut written = outcome?;
    written.failures.sort_by_key(|f| f.0);
    let mut summary = written.summary;
    summary.failures = written
        .failures
        .into_iter()
        .map(|(_, file, why)| (file, why))
        .collect();
    let complete = summary.ok + summary.failed == todo.len();
    if let Sink::File(file, partial) = &sink {
        file.sync_all().map_err(|e| Error::write(partial, &e))?;
    }
    if let Some((partial, out)) = finish
        && complete
        && !summary.interrupted
    {
        // Earlier records (resumed) came first and the new ones as they
        // finished: put all in input order, as one uninterrupted run writes.
        let placed: Vec<usize> = written.order.iter().map(|&k| todo[k].0).collect();
        if earlier_lines > 0 || !placed.is_sorted() {
            records::reorder(&partial, inputs, earlier_lines, &placed)?;
        }
        std::fs::rename(&partial, &out).map_err(|e| Error::write(&out, &e))?;
    }
    summary.skipped = skipped;
    summary.write_errors = write_errors.into_inner().expect("no panics while locked");
    Ok(summary)
}

/// What the writer put out: the summary so far, and the clips (by place
/// in the list run) in the order their records were written.
#[derive(Debug, Default)]
struct Written {
    summary: Summary,
    order: Vec<usize>,
    /// The failures with their place in the list run, to be put in order.
    failures: Vec<(usize, String, String)>,
}

impl Written {
    /// Counts the record of clip `k` (`input`) as written.
    fn note(&mut self, k: usize, input: &Input, rec: Record) {
        self.order.push(k);
        match (rec.frames, rec.failure) {
            (Some(f), _) => {
                self.summary.ok += 1;
                self.summary.frames += f;
            }
            (None, failure) => {
                self.summary.failed += 1;
                self.failures.push((
                    k,
                    crate::io::escape::path_text(input.path.as_os_str())
                        .0
                        .into_owned(),
                    failure.unwrap_or_default(),
                ));
            }
        }
    }
}

/// The folders a run created, so a failed run can take away those it left empty.
#[derive(Debug, Default)]
struct Folders(std::sync::Mutex<Vec<PathBuf>>);

impl Folders {
    /// Creates `dir` and any missing folder above it, noting each one made.
    fn create(&self, dir: &Path) -> std::io::Result<()> {
        let missing: Vec<&Path> = dir
            .ancestors()
            .take_while(|d| !d.as_os_str().is_empty() && !d.exists())
            .collect();
        for d in missing.iter().rev() {
            match std::fs::create_dir(d) {
                Ok(()) => self
                    .0
                    .lock()
                    .expect("no panics while locked")
                    .push(d.to_path_buf()),
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && d.is_dir() => {}
                Err(e) => return Err(e),
            }
        }
        Ok(())
    }

    /// Removes every folder made that is empty now, deepest first.
    fn remove_empty(&self) {
        let mut made = self.0.lock().expect("no panics while locked").clone();
        made.sort_by_key(|d| std::cmp::Reverse(d.components().count()));
        for d in made {
            let _ = std::fs::remove_dir(d);
        }
    }
}

/// The error that ends a batch whose output cannot take more records.
fn kept_on_error(path: &Path, err: &std::io::Error) -> Error {
    Error::Write {
        path: path.to_path_buf(),
        message: format!(
            "{err}; the records before it are kept, rerun with --resume when it can be written"
        ),
        closed: false,
    }
}

/// Whether a write failed for want of room (or of a writable file system),
/// as every later write to the same output would.
fn no_room(err: &std::io::Error) -> bool {
    use std::io::ErrorKind::{QuotaExceeded, ReadOnlyFilesystem, StorageFull};
    matches!(err.kind(), StorageFull | QuotaExceeded | ReadOnlyFilesystem)
}

/// Writes a clip's record below `root`: `<name>.keys.json` when it was
/// extracted, `<name>.failed.json` when it failed; the other is removed, so
/// the folder never holds a stale result beside a new failure.
fn write_folder_record(
    root: &Path,
    input: &Input,
    rec: &Record,
    made: &Folders,
) -> std::result::Result<(), (PathBuf, std::io::Error)> {
    let (path, stale) = match rec.frames {
        Some(_) => (folder_path(root, input), failure_path(root, input)),
        None => (failure_path(root, input), folder_path(root, input)),
    };
    path.parent()
        .map_or(Ok(()), |dir| made.create(dir))
        .and_then(|()| write_atomic_io(&path, format!("{}\n", rec.line).as_bytes()))
        .map_err(|e| (path.clone(), e))?;
    match std::fs::remove_file(&stale) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err((stale, e)),
        _ => Ok(()),
    }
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
