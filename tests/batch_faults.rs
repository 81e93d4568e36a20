//! Batch extraction when the world misbehaves: special files in the input
//! folder, clips that vanish or shrink mid-run, a read-only or full output
//! file system, two runs on one output, repeated signals and repeated kills.
//!
//! The file-system cases mount small tmpfs file systems, which needs root;
//! without it they say so and pass, except with `CI=true`, where they fail.

mod common;

use std::io::Write;
use std::path::Path;
use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

use assert_cmd::Command;
use common::fixture;
use rand::{RngExt, SeedableRng};
use serde_json::Value;

fn gwo_keys() -> Command {
    let mut cmd = Command::cargo_bin("gwo-keys").expect("binary built");
    // Nothing here may hang: a run that does fails its test instead.
    cmd.timeout(Duration::from_secs(120));
    cmd
}

fn spawn(args: &[String]) -> Child {
    std::process::Command::new(assert_cmd::cargo::cargo_bin("gwo-keys"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn strings(args: &[&str]) -> Vec<String> {
    args.iter().map(|s| s.to_string()).collect()
}

fn read_records(path: &Path) -> Vec<Value> {
    common::records(&std::fs::read_to_string(path).unwrap())
}

fn lines_in(path: &Path) -> usize {
    std::fs::read_to_string(path)
        .map(|t| t.matches('\n').count())
        .unwrap_or(0)
}

fn wait_for_lines(path: &Path, n: usize) {
    let start = Instant::now();
    while lines_in(path) < n {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "{} never reached {n} lines",
            path.display()
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn wait_with_timeout(child: &mut Child, limit: Duration) -> Option<i32> {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status.code();
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("the run did not end within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn signal(child: &Child, name: &str) {
    let status = std::process::Command::new("kill")
        .args([&format!("-{name}"), &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
}

/// `n` copies of the wave fixture, `clip00.bvh`...: with `SLOW` each takes a
/// few tens of milliseconds, so a run can be caught in the middle.
fn clips(n: usize) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    for k in 0..n {
        std::fs::copy(
            fixture("wave.bvh"),
            dir.path().join(format!("clip{k:02}.bvh")),
        )
        .unwrap();
    }
    dir
}

const SLOW: [&str; 4] = ["--iterations", "400", "--jobs", "1"];

/// `extract -r DIR SLOW -o OUT` as arguments.
fn batch_args(dir: &Path, out: &Path) -> Vec<String> {
    let mut args = strings(&["extract", "-r", dir.to_str().unwrap()]);
    args.extend(strings(&SLOW));
    args.extend(["-o".to_string(), out.display().to_string()]);
    args
}

/// The records of an uninterrupted run over `dir`.
fn uninterrupted(dir: &Path) -> Vec<Value> {
    let elsewhere = tempfile::tempdir().unwrap();
    let out = elsewhere.path().join("whole.jsonl");
    gwo_keys().args(batch_args(dir, &out)).assert().success();
    read_records(&out)
}

/// A tmpfs mounted on a fresh folder for as long as it lives.
struct Mount {
    dir: tempfile::TempDir,
}

impl Mount {
    /// Mounts a tmpfs with `options`, or says why it cannot (not root).
    fn tmpfs(options: &str, test: &str) -> Option<Mount> {
        let dir = tempfile::tempdir().unwrap();
        let ok = std::process::Command::new("mount")
            .args(["-t", "tmpfs", "-o", options, "tmpfs"])
            .arg(dir.path())
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        if ok {
            return Some(Mount { dir });
        }
        assert!(
            std::env::var("CI").as_deref() != Ok("true"),
            "{test}: cannot mount a tmpfs (run as root); CI=true needs this test"
        );
        let _ = writeln!(
            std::io::stderr(),
            "SKIPPED {test}: mounting a tmpfs needs root"
        );
        None
    }

    fn path(&self) -> &Path {
        self.dir.path()
    }

    fn remount(&self, options: &str) {
        let status = std::process::Command::new("mount")
            .args(["-o", &format!("remount,{options}")])
            .arg(self.path())
            .status()
            .unwrap();
        assert!(status.success());
    }
}

impl Drop for Mount {
    fn drop(&mut self) {
        let _ = std::process::Command::new("umount")
            .arg(self.dir.path())
            .status();
    }
}

#[cfg(unix)]
#[test]
fn special_files_are_skipped_in_folders_and_fail_when_named_never_hanging() {
    let dir = clips(2);
    let fifo = dir.path().join("pipe.bvh");
    let status = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(status.success());
    let socket = dir.path().join("socket.bvh");
    let _listener = std::os::unix::net::UnixListener::bind(&socket).unwrap();
    // A link to the pipe is as special as the pipe.
    std::os::unix::fs::symlink(&fifo, dir.path().join("link.bvh")).unwrap();

    // In a folder, they are not clips at all.
    let out = dir.path().join("keys.jsonl");
    gwo_keys()
        .args(["extract", "-r", dir.path().to_str().unwrap(), "-o"])
        .arg(&out)
        .assert()
        .code(0);
    let files: Vec<String> = read_records(&out)
        .iter()
        .map(|r| r["file"].as_str().unwrap().to_string())
        .collect();
    let root = dir.path().display();
    assert_eq!(
        files,
        [format!("{root}/clip00.bvh"), format!("{root}/clip01.bvh")]
    );

    // Named on the command line, each is a failure record and the batch goes on.
    let run = gwo_keys()
        .arg("extract")
        .arg(&fifo)
        .arg(&socket)
        .arg("/dev/null")
        .arg(dir.path().join("clip00.bvh"))
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(3));
    let recs = common::records(std::str::from_utf8(&run.stdout).unwrap());
    let failures: Vec<&str> = recs.iter().filter_map(|r| r["failure"].as_str()).collect();
    assert_eq!(
        failures,
        [
            "/dev/null: is a device, not a clip file".to_string(),
            format!("{root}/pipe.bvh: is a named pipe, not a clip file"),
            format!("{root}/socket.bvh: is a socket, not a clip file"),
        ]
    );
    assert_eq!(recs.len(), 4);

    // One pipe alone is a one-line error, not a wait for a writer.
    gwo_keys()
        .arg("extract")
        .arg(&fifo)
        .assert()
        .code(2)
        .stderr(format!(
            "error: {root}/pipe.bvh: is a named pipe, not a clip file\n"
        ));
}

#[test]
fn clips_deleted_or_truncated_mid_run_become_failure_records() {
    let dir = clips(12);
    let out = dir.path().join("out").join("keys.jsonl");
    std::fs::create_dir(out.parent().unwrap()).unwrap();
    let partial = out.with_file_name("keys.jsonl.partial");
    let mut child = spawn(&batch_args(dir.path(), &out));
    // With one job the clips run in order; the last two are not read yet.
    wait_for_lines(&partial, 2);
    let gone = dir.path().join("clip10.bvh");
    let short = dir.path().join("clip11.bvh");
    std::fs::remove_file(&gone).unwrap();
    let text = std::fs::read(&short).unwrap();
    std::fs::write(&short, &text[..text.len() / 2]).unwrap();
    assert_eq!(
        wait_with_timeout(&mut child, Duration::from_secs(60)),
        Some(3)
    );

    let recs = read_records(&out);
    assert_eq!(recs.len(), 12);
    assert!(recs[..10].iter().all(|r| r.get("failure").is_none()));
    assert_eq!(
        recs[10],
        serde_json::json!({
            "file": gone.display().to_string(),
            "failure": format!("{}: no such file", gone.display()),
        })
    );
    let why = recs[11]["failure"].as_str().unwrap();
    assert!(
        why.starts_with(&format!("{}:", short.display())),
        "a truncated clip is a format error naming it: {why}"
    );
}

#[test]
fn a_read_only_output_is_refused_before_any_work() {
    let test = "a_read_only_output_is_refused_before_any_work";
    let Some(mount) = Mount::tmpfs("ro,size=64k", test) else {
        return;
    };
    let dir = clips(2);
    let src = dir.path().to_str().unwrap();
    let root = mount.path().display();
    let expected = format!(
        "error: {root}: the output folder is not writable (read-only file system); nothing was run\n"
    );
    gwo_keys()
        .args(["extract", "-r", src, "-o"])
        .arg(mount.path().join("keys.jsonl"))
        .assert()
        .code(1)
        .stdout("")
        .stderr(expected.clone());
    gwo_keys()
        .args(["extract", "-r", src, "--resume", "--out-dir"])
        .arg(mount.path())
        .assert()
        .code(1)
        .stderr(expected);
    assert_eq!(std::fs::read_dir(mount.path()).unwrap().count(), 0);
}

#[test]
fn a_second_run_on_the_same_output_refuses_and_a_killed_runs_lock_is_taken_over() {
    let dir = clips(30);
    let out = dir.path().join("keys.jsonl");
    let partial = dir.path().join("keys.jsonl.partial");
    let lock = dir.path().join("keys.jsonl.lock");
    let args = batch_args(dir.path(), &out);
    let mut first = spawn(&args);
    wait_for_lines(&partial, 2);
    let mut resumed = args.clone();
    resumed.push("--resume".into());
    for second in [&args, &resumed] {
        let run = gwo_keys().args(second).output().unwrap();
        assert_eq!(run.status.code(), Some(2));
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(
            stderr,
            format!(
                "error: {}: another gwo-keys batch is writing it (lock {} is held, pid {}); wait for it to finish\n",
                out.display(),
                lock.display(),
                first.id()
            )
        );
    }
    // The first run was not disturbed.
    assert_eq!(
        wait_with_timeout(&mut first, Duration::from_secs(60)),
        Some(0)
    );
    assert!(!lock.exists(), "a finished run removes its lock file");
    let whole = read_records(&out);
    assert_eq!(whole, uninterrupted(dir.path()));

    // A run killed outright leaves its lock file, but not the lock.
    std::fs::remove_file(&out).unwrap();
    let mut killed = spawn(&args);
    wait_for_lines(&partial, 2);
    killed.kill().unwrap();
    killed.wait().unwrap();
    assert!(lock.exists());
    gwo_keys().args(&resumed).assert().success();
    assert_eq!(read_records(&out), whole);
    assert!(!lock.exists());
}

#[test]
fn a_full_disk_is_a_clear_error_and_resume_completes_the_records() {
    let test = "a_full_disk_is_a_clear_error_and_resume_completes_the_records";
    // Each record is about 1 kB: 16 kB holds some of the 40, not all.
    let Some(mount) = Mount::tmpfs("size=16k", test) else {
        return;
    };
    let dir = clips(40);
    let out = mount.path().join("keys.jsonl");
    let partial = mount.path().join("keys.jsonl.partial");
    let run = gwo_keys()
        .args(batch_args(dir.path(), &out))
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(1));
    assert_eq!(
        String::from_utf8_lossy(&run.stderr),
        format!(
            "error: {}: No space left on device (os error 28); the records before it are kept, \
             rerun with --resume when it can be written\n",
            partial.display()
        )
    );
    assert!(!out.exists());
    assert!(
        !mount.path().join("keys.jsonl.lock").exists(),
        "a lock file was left"
    );
    // Every complete line is a whole record of a clip, in input order.
    let text = std::fs::read_to_string(&partial).unwrap();
    let whole_lines = &text[..text.rfind('\n').map_or(0, |k| k + 1)];
    let kept = common::records(whole_lines);
    let expected = uninterrupted(dir.path());
    assert!((3..40).contains(&kept.len()), "{} records kept", kept.len());
    assert_eq!(kept, expected[..kept.len()]);

    // Given room, --resume finishes the job.
    mount.remount("size=1m");
    let mut args = batch_args(dir.path(), &out);
    args.push("--resume".into());
    gwo_keys().args(&args).assert().success();
    assert_eq!(read_records(&out), expected);
    assert!(!partial.exists());
}

#[test]
fn a_full_disk_under_out_dir_stops_the_batch_and_resume_completes_it() {
    let test = "a_full_disk_under_out_dir_stops_the_batch_and_resume_completes_it";
    // Each record takes a 4 kB page: 24 kB holds a few of the 40.
    let Some(mount) = Mount::tmpfs("size=24k", test) else {
        return;
    };
    let dir = clips(40);
    let keys = mount.path().join("keys");
    let mut args = strings(&["extract", "-r", dir.path().to_str().unwrap()]);
    args.extend(strings(&SLOW));
    args.extend(["--out-dir".to_string(), keys.display().to_string()]);
    let run = gwo_keys().args(&args).output().unwrap();
    assert_eq!(run.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&run.stderr);
    // One line, naming the record that did not fit, not one per clip left.
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(
        stderr.starts_with(&format!("error: {}/clip", keys.display()))
            && stderr.contains(
                ".keys.json: No space left on device (os error 28); the records before it are kept"
            ),
        "{stderr}"
    );
    let written = |k: usize| keys.join(format!("clip{k:02}.keys.json"));
    let done = (0..40).filter(|&k| written(k).exists()).count();
    assert!((1..40).contains(&done), "{done} records written");
    let expected = uninterrupted(dir.path());
    for k in 0..done {
        assert_eq!(read_records(&written(k)), expected[k..=k], "clip {k}");
    }

    mount.remount("size=1m");
    args.push("--resume".into());
    gwo_keys().args(&args).assert().success();
    for (k, record) in expected.iter().enumerate() {
        assert_eq!(&read_records(&written(k))[0], record, "clip {k}");
    }
    assert!(!keys.join(".gwo-keys.lock").exists());
}

#[test]
fn a_disk_too_full_for_the_lock_leaves_no_lock_and_no_empty_folder() {
    let test = "a_disk_too_full_for_the_lock_leaves_no_lock_and_no_empty_folder";
    let Some(mount) = Mount::tmpfs("size=4k", test) else {
        return;
    };
    // Fill the file system, so not even the lock's pid fits.
    let filler = mount.path().join("filler");
    let mut f = std::fs::File::create(&filler).unwrap();
    while f.write_all(&[0u8; 1024]).is_ok() {}
    drop(f);
    let dir = clips(2);
    for (flag, out) in [
        ("-o", mount.path().join("keys.jsonl")),
        ("--out-dir", mount.path().join("a").join("b")),
    ] {
        let run = gwo_keys()
            .args(["extract", "-r", dir.path().to_str().unwrap(), flag])
            .arg(&out)
            .output()
            .unwrap();
        assert_eq!(run.status.code(), Some(1), "{flag}");
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert!(
            stderr.contains("No space left on device"),
            "{flag}: {stderr}"
        );
        let mut left: Vec<String> = std::fs::read_dir(mount.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        left.sort();
        assert_eq!(left, ["filler"], "{flag} left files or folders behind");
    }
}

#[cfg(unix)]
#[test]
fn a_second_sigterm_ends_the_run_at_once_keeping_finished_records() {
    let dir = clips(3);
    // Sorted last, and many seconds long at these settings.
    common::long_clip(&dir.path().join("zz_long.bvh"), 60_000);
    let out = dir.path().join("keys.jsonl");
    let partial = dir.path().join("keys.jsonl.partial");
    let mut child = spawn(&batch_args(dir.path(), &out));
    wait_for_lines(&partial, 3);
    signal(&child, "TERM");
    // The first signal waits for the clip in flight...
    std::thread::sleep(Duration::from_millis(300));
    assert!(
        child.try_wait().unwrap().is_none(),
        "the long clip is still running"
    );
    // ...the second does not.
    let second = Instant::now();
    signal(&child, "TERM");
    let code = wait_with_timeout(&mut child, Duration::from_secs(5));
    assert_eq!(
        code,
        Some(130),
        "ended {:?} after the second signal",
        second.elapsed()
    );
    let mut stderr = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut stderr).unwrap();
    assert_eq!(
        stderr,
        "gwo-keys: stopped at once; finished records are kept, rerun with --resume\n"
    );
    let text = std::fs::read_to_string(&partial).unwrap();
    assert!(text.ends_with('\n'));
    let kept = common::records(&text);
    assert_eq!(kept.len(), 3);
    assert!(kept.iter().all(|r| r.get("failure").is_none()));
}

#[test]
fn twenty_random_kills_then_resume_give_the_uninterrupted_records() {
    let dir = clips(40);
    let expected = uninterrupted(dir.path());
    let out = dir.path().join("keys.jsonl");
    let mut args = batch_args(dir.path(), &out);
    args.push("--resume".into());
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(17);
    let mut finished_early = 0;
    for _ in 0..20 {
        let mut child = spawn(&args);
        std::thread::sleep(Duration::from_millis(rng.random_range(0..120)));
        match child.try_wait().unwrap() {
            Some(_) => finished_early += 1,
            None => {
                child.kill().unwrap();
                child.wait().unwrap();
            }
        }
    }
    assert!(finished_early < 20, "no run was killed");
    gwo_keys().args(&args).assert().success();
    let got = read_records(&out);
    let files: std::collections::BTreeSet<&str> =
        got.iter().map(|r| r["file"].as_str().unwrap()).collect();
    assert_eq!(files.len(), 40, "every clip once");
    assert_eq!(got, expected);
    assert!(!dir.path().join("keys.jsonl.partial").exists());
    assert!(!dir.path().join("keys.jsonl.lock").exists());
}
