//! A batch killed (SIGKILL) at any moment keeps every record it finished,
//! whatever the order the clips finished in, and the progress bar it draws
//! on a terminal.
//!
//! The runs here have a pseudo-terminal as stderr, as a user's shell gives
//! them, so the bar is drawn as it is for a user; what it says is finished
//! is what each check holds the `.partial` file to. Only fixtures are used.

#![cfg(unix)]

mod common;

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{Read, Write};
use std::os::fd::{FromRawFd, OwnedFd};
use std::path::{Path, PathBuf};
use std::process::{Child, Stdio};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use rand::{RngExt, SeedableRng};

/// Longest any run here may take before its test fails.
const LIMIT: Duration = Duration::from_secs(120);

/// A run of gwo-keys whose stderr is a terminal, and what it drew there.
struct OnTerminal {
    child: Child,
    seen: Arc<Mutex<Vec<u8>>>,
    reader: Option<JoinHandle<()>>,
}

impl OnTerminal {
    /// Starts `gwo-keys args` with a 160-column pseudo-terminal as stderr.
    fn spawn(args: &[String]) -> OnTerminal {
        let (mut master, mut slave) = (-1, -1);
        let size = libc::winsize {
            ws_row: 24,
            ws_col: 160,
            ws_xpixel: 0,
            ws_ypixel: 0,
        };
        // SAFETY: two out-pointers to ints, no name buffer, default terminal
        // settings, and a valid window size.
        let rc = unsafe {
            libc::openpty(
                &mut master,
                &mut slave,
                std::ptr::null_mut(),
                std::ptr::null(),
                &size,
            )
        };
        assert_eq!(rc, 0, "openpty: {}", std::io::Error::last_os_error());
        for fd in [master, slave] {
            // SAFETY: fcntl on a descriptor just opened here. Close-on-exec,
            // so that the children of other tests do not hold this terminal
            // open (the child's own stderr is a dup2 copy, which keeps it).
            assert_eq!(
                unsafe { libc::fcntl(fd, libc::F_SETFD, libc::FD_CLOEXEC) },
                0
            );
        }
        // SAFETY: both descriptors are open and owned by nothing else.
        let (mut master, slave) =
            unsafe { (File::from_raw_fd(master), OwnedFd::from_raw_fd(slave)) };
        // The command (and with it this side's copy of the terminal) is
        // dropped once spawned, so the reader sees the end when the child ends.
        let child = std::process::Command::new(assert_cmd::cargo::cargo_bin("gwo-keys"))
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::from(slave))
            .spawn()
            .unwrap();
        let seen = Arc::new(Mutex::new(Vec::new()));
        let sink = Arc::clone(&seen);
        let reader = std::thread::spawn(move || {
            let mut buf = [0u8; 4096];
            // Reading ends with EIO once no process holds the terminal open.
            while let Ok(n @ 1..) = master.read(&mut buf) {
                sink.lock().unwrap().extend_from_slice(&buf[..n]);
            }
        });
        OnTerminal {
            child,
            seen,
            reader: Some(reader),
        }
    }

    /// The bar's frames drawn so far.
    fn frames(&self) -> Vec<Frame> {
        frames(&self.seen.lock().unwrap())
    }

    /// Waits (failing the test after `limit`) until the bar shows `done`
    /// clips, or the run ends; returns whether it shows them.
    fn wait_for_shown(&mut self, done: usize, limit: Duration) -> bool {
        let start = Instant::now();
        loop {
            if self.frames().iter().any(|f| f.done == done) {
                return true;
            }
            if self.child.try_wait().unwrap().is_some() {
                return false;
            }
            assert!(
                start.elapsed() < limit,
                "the bar never showed {done} clips done"
            );
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    /// Waits until the bar shows at least `done` clips done, or the run ends.
    fn wait_for_at_least(&mut self, done: usize, limit: Duration) {
        let start = Instant::now();
        while !self.frames().iter().any(|f| f.done >= done)
            && self.child.try_wait().unwrap().is_none()
        {
            assert!(
                start.elapsed() < limit,
                "the bar never showed {done} clips done"
            );
            std::thread::sleep(Duration::from_millis(2));
        }
    }

    /// Kills the run with SIGKILL (unless it has ended) and returns
    /// everything it drew, and whether it had ended by itself.
    fn kill(mut self) -> (Vec<u8>, bool) {
        let ended = self.child.try_wait().unwrap().is_some();
        if !ended {
            self.child.kill().unwrap();
        }
        self.finish();
        (std::mem::take(&mut *self.seen.lock().unwrap()), ended)
    }

    /// Waits for the run to end by itself: its exit code and what it drew.
    fn wait(mut self) -> (Option<i32>, Vec<u8>) {
        let start = Instant::now();
        let code = loop {
            if let Some(status) = self.child.try_wait().unwrap() {
                break status.code();
            }
            assert!(
                start.elapsed() < LIMIT,
                "the run did not end within {LIMIT:?}"
            );
            std::thread::sleep(Duration::from_millis(10));
        };
        self.finish();
        (code, std::mem::take(&mut *self.seen.lock().unwrap()))
    }

    fn finish(&mut self) {
        self.child.wait().unwrap();
        if let Some(reader) = self.reader.take() {
            reader.join().unwrap();
        }
    }
}

impl Drop for OnTerminal {
    fn drop(&mut self) {
        // A test that fails midway leaves no run behind.
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// One frame of the bar: its bar glyphs and its text.
#[derive(Debug, Clone, PartialEq)]
struct Frame {
    bar: String,
    text: String,
    /// The clips it shows done.
    done: usize,
}

/// The bar's frames in what a run drew on its terminal: the text between
/// carriage returns and newlines, escape sequences taken out, whose first
/// word is the bar itself (no ASCII in it). Other lines (the summary) are
/// left out.
fn frames(bytes: &[u8]) -> Vec<Frame> {
    let text = String::from_utf8_lossy(bytes);
    let mut out = Vec::new();
    for piece in text.split(['\r', '\n']) {
        let plain = without_escapes(piece);
        let plain = plain.trim();
        let Some((bar, rest)) = plain.split_once(' ') else {
            continue;
        };
        if bar.is_empty() || bar.chars().any(|c| c.is_ascii()) {
            continue;
        }
        let done = rest
            .split_once('/')
            .and_then(|(d, _)| d.parse().ok())
            .unwrap_or_else(|| panic!("a bar frame without a count: {plain:?}"));
        out.push(Frame {
            bar: bar.to_string(),
            text: rest.to_string(),
            done,
        });
    }
    out
}

/// `text` without its terminal control sequences (`ESC [ ... letter`).
fn without_escapes(text: &str) -> String {
    let mut out = String::new();
    let mut chars = text.chars();
    while let Some(c) = chars.next() {
        if c != '\x1b' {
            out.push(c);
            continue;
        }
        if chars.next() == Some('[') {
            for d in chars.by_ref() {
                if ('@'..='~').contains(&d) {
                    break;
                }
            }
        }
    }
    out
}

/// What the bar's text says.
#[derive(Debug, Clone, PartialEq)]
struct Shown {
    done: usize,
    total: usize,
    /// Frames/s, failures and the ETA in seconds, once a clip is done.
    known: Option<(f64, usize, u64)>,
}

/// What the bar's text `text` says; panics when it says anything else.
fn parse_text(text: &str) -> Shown {
    parsed(text).unwrap_or_else(|| panic!("not what the bar says: {text:?}"))
}

fn parsed(text: &str) -> Option<Shown> {
    let (count, rest) = text.split_once(" clips")?;
    let (done, total) = count.split_once('/')?;
    let (done, total) = (done.parse().ok()?, total.parse().ok()?);
    if rest.is_empty() {
        return Some(Shown {
            done,
            total,
            known: None,
        });
    }
    let fields: Vec<&str> = rest.strip_prefix(", ")?.split(", ").collect();
    let [rate, failed, eta] = fields[..] else {
        return None;
    };
    let rate = rate.strip_suffix(" frames/s")?.parse().ok()?;
    let failed = failed.strip_suffix(" failed")?.parse().ok()?;
    let eta = eta.strip_prefix("ETA ")?.strip_suffix('s')?.parse().ok()?;
    Some(Shown {
        done,
        total,
        known: Some((rate, failed, eta)),
    })
}

/// A clip of `frames` frames of the wave fixture at `dir/name`.
fn clip(dir: &Path, name: &str, frames: usize) -> PathBuf {
    let path = dir.join(name);
    common::long_clip(&path, frames);
    path
}

/// `extract -r DIR --stable --jobs 2 -o OUT` (with `more`) as arguments.
fn batch_args(dir: &Path, out: &Path, more: &[&str]) -> Vec<String> {
    jobs_args(dir, out, 2, more)
}

/// `extract -r DIR --stable --jobs JOBS -o OUT` (with `more`) as arguments.
fn jobs_args(dir: &Path, out: &Path, jobs: usize, more: &[&str]) -> Vec<String> {
    let mut args: Vec<String> = ["extract", "-r", dir.to_str().unwrap(), "--stable"]
        .map(String::from)
        .to_vec();
    args.extend(["--jobs".to_string(), jobs.to_string()]);
    args.extend(["-o".to_string(), out.display().to_string()]);
    args.extend(more.iter().map(|s| s.to_string()));
    args
}

/// The file of an uninterrupted run over `dir` (written elsewhere), and its
/// lines by the clip each names.
fn uninterrupted(dir: &Path) -> (Vec<u8>, BTreeMap<String, String>) {
    let elsewhere = tempfile::tempdir().unwrap();
    let out = elsewhere.path().join("whole.jsonl");
    let run = std::process::Command::new(assert_cmd::cargo::cargo_bin("gwo-keys"))
        .args(batch_args(dir, &out, &[]))
        .output()
        .unwrap();
    assert_eq!(
        run.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let bytes = std::fs::read(&out).unwrap();
    let by_file = lines_by_file(&String::from_utf8(bytes.clone()).unwrap());
    (bytes, by_file)
}

/// The complete lines of JSON Lines `text` by the `file` each names.
fn lines_by_file(text: &str) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    for line in text.lines() {
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        let file = v["file"].as_str().unwrap().to_string();
        assert!(out.insert(file, line.to_string()).is_none(), "{line} twice");
    }
    out
}

/// Checks a killed run's `.partial` text against the uninterrupted lines:
/// each complete line is the record of its clip, no clip twice, and a cut
/// last line (a write the kill stopped midway) is the start of one.
/// Returns the clips recorded in complete lines.
fn check_partial(text: &str, expected: &BTreeMap<String, String>) -> Vec<String> {
    let (complete, cut) = match text.rfind('\n') {
        Some(end) => text.split_at(end + 1),
        None => ("", text),
    };
    let mut files = Vec::new();
    for line in complete.lines() {
        let v: serde_json::Value = serde_json::from_str(line)
            .unwrap_or_else(|e| panic!("not a whole record ({e}): {line}"));
        let file = v["file"].as_str().unwrap().to_string();
        assert_eq!(
            Some(&line.to_string()),
            expected.get(&file),
            "{file}'s record"
        );
        assert!(!files.contains(&file), "{file} recorded twice");
        files.push(file);
    }
    if !cut.is_empty() {
        assert!(
            expected.values().any(|l| l.starts_with(cut)),
            "a cut last line that starts no record: {cut}"
        );
    }
    files
}

#[test]
fn the_bar_counts_clips_from_its_first_frame_then_adds_rate_and_eta() {
    let dir = tempfile::tempdir().unwrap();
    for k in 0..4 {
        std::fs::copy(
            common::fixture("wave.bvh"),
            dir.path().join(format!("clip{k}.bvh")),
        )
        .unwrap();
    }
    std::fs::copy(
        common::fixture("bad/short_row.bvh"),
        dir.path().join("clip9_bad.bvh"),
    )
    .unwrap();
    let out = dir.path().join("keys.jsonl");
    let (code, drawn) = OnTerminal::spawn(&jobs_args(dir.path(), &out, 1, &[])).wait();
    assert_eq!(code, Some(3), "one clip fails");
    let frames = frames(&drawn);
    let text = String::from_utf8_lossy(&drawn);
    assert!(!frames.is_empty(), "no bar was drawn: {text:?}");
    // The first frame: an empty bar and the count, nothing unknown shown.
    assert_eq!(frames[0].bar, "░".repeat(30));
    assert_eq!(frames[0].text, "0/5 clips");
    let mut last_done = 0;
    for f in &frames {
        let Shown { done, total, known } = parse_text(&f.text);
        assert_eq!(total, 5, "{f:?}");
        assert!(done >= last_done, "the count went back: {frames:?}");
        last_done = done;
        match known {
            None => assert_eq!(done, 0, "rate and ETA are shown once a clip is done: {f:?}"),
            Some((rate, failed, eta)) => {
                assert!(done >= 1, "{f:?}");
                assert!(rate > 0.0, "{f:?}");
                // The bad clip sorts last, after the four good ones.
                assert_eq!(failed, usize::from(done == 5), "{f:?}");
                // Never "ETA 0s" while clips are left.
                assert_eq!(eta == 0, done == 5, "{f:?}");
            }
        }
    }
    assert!(last_done >= 1, "no frame after a clip was done: {frames:?}");
    // The bar is cleared and the summary follows.
    assert!(
        text.contains("gwo-keys: 4 clips ok, 1 failed, 0 skipped, 1200 frames in"),
        "{text:?}"
    );
}

#[test]
fn a_kill_keeps_the_clips_finished_behind_a_slow_first_one() {
    let dir = tempfile::tempdir().unwrap();
    // First in sorted order and tens of times longer than all others together.
    clip(dir.path(), "a_slow.bvh", 4000);
    for k in 0..8 {
        clip(dir.path(), &format!("clip{k}.bvh"), 40);
    }
    let (whole, expected) = uninterrupted(dir.path());
    let out = dir.path().join("keys.jsonl");
    let partial = dir.path().join("keys.jsonl.partial");
    let mut run = OnTerminal::spawn(&batch_args(dir.path(), &out, &[]));
    // Every fast clip shown done, the slow one still running.
    let shown = run.wait_for_shown(8, LIMIT);
    let (drawn, ended) = run.kill();
    assert!(
        shown && !ended,
        "the slow clip was not still running when the fast ones were done: {:?}",
        frames(&drawn)
    );
    assert!(!out.exists(), "an unfinished run left the final file");
    let text = std::fs::read_to_string(&partial).unwrap();
    let mut kept = check_partial(&text, &expected);
    let slow = dir.path().join("a_slow.bvh").display().to_string();
    assert!(
        !kept.contains(&slow),
        "the slow clip was done before the fast ones"
    );
    kept.sort();
    let fast: Vec<String> = (0..8)
        .map(|k| {
            dir.path()
                .join(format!("clip{k}.bvh"))
                .display()
                .to_string()
        })
        .collect();
    assert_eq!(kept, fast, "every finished record is in the .partial file");
    // Resumed, the records are the uninterrupted run's, byte for byte.
    let (code, _) = OnTerminal::spawn(&batch_args(dir.path(), &out, &["--resume"])).wait();
    assert_eq!(code, Some(0));
    assert_eq!(std::fs::read(&out).unwrap(), whole);
    assert!(!partial.exists());
}

#[test]
fn random_kills_keep_every_record_shown_finished_and_resume_to_the_same_file() {
    let dir = tempfile::tempdir().unwrap();
    // Slow clips among fast ones, the first of all among them: records
    // finish out of input order all the time with two jobs.
    for (k, frames) in [1500, 300, 40, 300, 1000, 40, 300, 300, 1500, 40, 300, 300]
        .into_iter()
        .enumerate()
    {
        clip(dir.path(), &format!("k{k:02}.bvh"), frames);
    }
    let (whole, expected) = uninterrupted(dir.path());
    let out = dir.path().join("keys.jsonl");
    let partial = dir.path().join("keys.jsonl.partial");
    let args = batch_args(dir.path(), &out, &["--resume"]);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(23);
    let mut telling = 0;
    for round in 0..8 {
        let before = std::fs::read_to_string(&partial)
            .map(|t| check_partial(&t, &expected).len())
            .unwrap_or(0);
        // Killed at a random point after a random number of clips (at most
        // half of those left, so that several rounds land mid-run whatever
        // the machine's speed), a few milliseconds into the next ones.
        let left = 12 - before;
        if left <= 1 {
            break;
        }
        let mut run = OnTerminal::spawn(&args);
        let target = rng.random_range(1..=(left / 2).max(1));
        run.wait_for_at_least(target, LIMIT);
        let wait = rng.random_range(0..40);
        std::thread::sleep(Duration::from_millis(wait));
        let (drawn, ended) = run.kill();
        let shown = frames(&drawn).last().map_or(0, |f| f.done);
        let recorded = match std::fs::read_to_string(&partial) {
            Ok(text) => check_partial(&text, &expected).len(),
            // Completed: the partial was renamed over the output.
            Err(_) => lines_by_file(&std::fs::read_to_string(&out).unwrap()).len(),
        };
        let _ = writeln!(
            std::io::stderr(),
            "round {round}: killed {wait} ms after {target} clips{}: {before} records before, \
             {shown} clips shown done, {recorded} records after",
            if ended { " (it had ended)" } else { "" }
        );
        assert!(
            recorded >= before + shown,
            "round {round}: the bar showed {shown} clips done but only {} records were added",
            recorded - before
        );
        if !ended && shown > 0 {
            telling += 1;
        }
        if ended {
            break;
        }
    }
    assert!(
        telling >= 2,
        "too few kills landed while clips were being done"
    );
    let (code, _) = OnTerminal::spawn(&args).wait();
    assert_eq!(code, Some(0));
    assert_eq!(
        std::fs::read(&out).unwrap(),
        whole,
        "resumed to the uninterrupted file"
    );
    assert!(!partial.exists());
}
