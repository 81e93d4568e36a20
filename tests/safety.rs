//! The tool pointed at anything: outputs onto links, devices, pipes, inputs
//! and each other; inputs that are devices, pipes, folders or too large;
//! `score` as a gate that cannot be fooled; signals, thread counts and the
//! smaller edges. Each test is named in the table of docs/safety.md, and
//! the last test here checks that the table names only tests that exist.
//!
//! Device nodes are made with mknod in a temporary folder (never the
//! machine's own /dev), which needs root: without it those tests say so and
//! pass, except with `CI=true`, where they fail.

mod common;

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Duration;

use assert_cmd::Command;
use common::fixture;

fn gwo_keys() -> Command {
    let mut cmd = Command::cargo_bin("gwo-keys").expect("binary built");
    // Nothing here may hang: a run that does fails its test instead.
    cmd.timeout(Duration::from_secs(60));
    cmd
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Every name in `dir`, sorted.
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// A folder holding a copy of the wave fixture and its keys, `k.json`.
fn workspace() -> (tempfile::TempDir, PathBuf, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let clip = dir.path().join("wave.bvh");
    std::fs::copy(fixture("wave.bvh"), &clip).unwrap();
    let keys = dir.path().join("k.json");
    gwo_keys()
        .args(["extract", s(&clip), "--stable", "-o", s(&keys)])
        .assert()
        .success();
    (dir, clip, keys)
}

/// A named pipe at `path`.
fn mkfifo(path: &Path) {
    let c = std::ffi::CString::new(path.as_os_str().as_encoded_bytes()).unwrap();
    // SAFETY: mkfifo on a NUL-terminated path the test owns.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
}

/// A character device node `major:minor` at `path` (1:3 is a null device,
/// 1:5 a zero device), or `None` when not root (a skip, failing with CI=true).
fn mknod(path: &Path, major: u32, minor: u32, test: &str) -> Option<()> {
    let c = std::ffi::CString::new(path.as_os_str().as_encoded_bytes()).unwrap();
    // SAFETY: mknod on a NUL-terminated path in the test's own folder.
    let rc = unsafe {
        libc::mknod(
            c.as_ptr(),
            libc::S_IFCHR | 0o666,
            libc::makedev(major, minor),
        )
    };
    if rc == 0 {
        return Some(());
    }
    assert!(
        std::env::var("CI").as_deref() != Ok("true"),
        "{test}: mknod needs root; CI=true needs this test"
    );
    let _ = writeln!(std::io::stderr(), "SKIPPED {test}: mknod needs root");
    None
}

fn is_char_device(path: &Path) -> bool {
    use std::os::unix::fs::FileTypeExt;
    std::fs::symlink_metadata(path)
        .unwrap()
        .file_type()
        .is_char_device()
}

fn stderr_of(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn output_onto_a_device_writes_through_it_and_keeps_the_node() {
    let test = "output_onto_a_device_writes_through_it_and_keeps_the_node";
    let (dir, clip, keys) = workspace();
    let null = dir.path().join("null");
    let Some(()) = mknod(&null, 1, 3, test) else {
        return;
    };
    for args in [
        vec!["extract", s(&clip), "-o", s(&null)],
        vec!["reconstruct", s(&clip), "--keys", s(&keys), "-o", s(&null)],
        vec!["extract", s(dir.path()), "-r", "-o", s(&null)],
    ] {
        gwo_keys().args(&args).assert().success();
        assert!(is_char_device(&null), "{args:?} replaced the device");
    }
    // Two outputs to one null device are allowed: nothing there is overwritten.
    gwo_keys()
        .args(["extract", s(&clip), "-o", s(&null), "--plot"])
        .arg(dir.path().join("p.svg"))
        .assert()
        .success();
    assert!(is_char_device(&null));
    assert_eq!(names(dir.path()), ["k.json", "null", "p.svg", "wave.bvh"]);
}

#[test]
fn output_onto_a_named_pipe_streams_into_it() {
    let (dir, clip, _) = workspace();
    let fifo = dir.path().join("pipe");
    mkfifo(&fifo);
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read(fifo).unwrap())
    };
    gwo_keys()
        .args(["extract", s(&clip), "--stable", "-o", s(&fifo)])
        .assert()
        .success();
    let got = reader.join().unwrap();
    let expected = gwo_keys()
        .args(["extract", s(&clip), "--stable"])
        .output()
        .unwrap()
        .stdout;
    assert_eq!(got, expected);
    use std::os::unix::fs::FileTypeExt;
    assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
}

#[test]
fn output_through_a_link_replaces_its_target_and_keeps_the_link() {
    let (dir, clip, _) = workspace();
    let real = dir.path().join("real.json");
    std::fs::write(&real, "old").unwrap();
    let link = dir.path().join("link.json");
    std::os::unix::fs::symlink("real.json", &link).unwrap();
    gwo_keys()
        .args(["extract", s(&clip), "--stable", "-o", s(&link)])
        .assert()
        .success();
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    let text = std::fs::read_to_string(&real).unwrap();
    assert!(text.starts_with("{\"file\":"), "{text}");
    // A batch's output through a link lands at the link's target, with no
    // partial or lock left beside either.
    let rec = dir.path().join("rec.jsonl");
    std::fs::write(&rec, "").unwrap();
    let blink = dir.path().join("batch.jsonl");
    std::os::unix::fs::symlink("rec.jsonl", &blink).unwrap();
    gwo_keys()
        .args(["extract", s(&clip), s(&clip), "-o", s(&blink)])
        .assert()
        .success();
    assert!(
        std::fs::symlink_metadata(&blink)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert_eq!(
        common::records(&std::fs::read_to_string(&rec).unwrap()).len(),
        1
    );
    assert_eq!(
        names(dir.path()),
        [
            "batch.jsonl",
            "k.json",
            "link.json",
            "real.json",
            "rec.jsonl",
            "wave.bvh"
        ]
    );
}

#[test]
fn dash_is_standard_output() {
    let (dir, clip, _) = workspace();
    let out = gwo_keys()
        .current_dir(dir.path())
        .args(["extract", s(&clip), "--stable", "-o", "-"])
        .output()
        .unwrap();
    assert!(out.status.success());
    assert!(out.stdout.starts_with(b"{\"file\":"));
    assert!(!dir.path().join("-").exists());
}

#[test]
fn an_output_that_is_an_input_is_refused_naming_both_flags() {
    let (dir, clip, keys) = workspace();
    let before = std::fs::read(&keys).unwrap();
    // Keys files named as the page and the picture would be.
    let (html, svg) = (dir.path().join("k.html"), dir.path().join("k.svg"));
    std::fs::copy(&keys, &html).unwrap();
    std::fs::copy(&keys, &svg).unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["reconstruct", s(&clip), "--keys", s(&keys), "-o", s(&keys)],
            "--keys",
        ),
        (
            vec!["score", s(&clip), "--keys", s(&keys), "-o", s(&keys)],
            "--keys",
        ),
        (
            vec!["view", s(&clip), "--keys", s(&html), "-o", s(&html)],
            "--keys",
        ),
        (
            vec!["plot", s(&clip), "--keys", s(&svg), "-o", s(&svg)],
            "--keys",
        ),
        (
            vec!["extract", s(&clip), "--write-keys", s(&clip)],
            "the input clip",
        ),
        (vec!["merge", s(&keys), "-o", s(&keys)], "the part"),
    ];
    for (args, flag) in cases {
        let out = gwo_keys().args(&args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = stderr_of(&out);
        assert!(
            err.contains(&format!("the same file as {flag} ")) && err.lines().count() == 1,
            "{args:?}: {err}"
        );
    }
    // export's output is checked for its extension first; named as the keys it is refused too.
    let glb = dir.path().join("k.glb");
    std::fs::copy(&keys, &glb).unwrap();
    let out = gwo_keys()
        .args(["export", s(&clip), "--keys", s(&glb), "-o", s(&glb)])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr_of(&out).contains("-o") && stderr_of(&out).contains("--keys"));
    for path in [&keys, &html, &svg, &glb] {
        assert_eq!(std::fs::read(path).unwrap(), before);
    }
}

#[test]
fn two_outputs_of_one_run_on_one_file_are_refused() {
    let (dir, clip, _) = workspace();
    let a = dir.path().join("a.svg");
    let b = dir.path().join("s.bvh");
    for (args, flags) in [
        (
            vec!["extract", s(&clip), "-o", s(&a), "--plot", s(&a)],
            ("-o", "--plot"),
        ),
        (
            vec!["extract", s(&clip), "-o", s(&b), "--write-keys", s(&b)],
            ("-o", "--write-keys"),
        ),
        (vec!["extract", s(&clip), "--plot", "-"], ("-o", "--plot")),
    ] {
        let out = gwo_keys().args(&args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = stderr_of(&out);
        assert!(
            err.contains(flags.0) && err.contains(flags.1) && err.contains("are the same file"),
            "{err}"
        );
    }
    assert!(!a.exists() && !b.exists());
}

#[test]
fn a_run_that_fails_writes_none_of_its_outputs() {
    let (dir, clip, _) = workspace();
    let plot = dir.path().join("p.svg");
    let bvh = dir.path().join("k.bvh");
    let missing = dir.path().join("missing").join("x.json");
    let out = gwo_keys()
        .args(["extract", s(&clip), "-o", s(&missing), "--plot", s(&plot)])
        .args(["--write-keys", s(&bvh)])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(
        stderr_of(&out).contains("does not exist; nothing was run"),
        "{}",
        stderr_of(&out)
    );
    assert_eq!(names(dir.path()), ["k.json", "wave.bvh"]);
}

#[test]
fn inputs_that_are_devices_pipes_or_folders_are_refused_at_once() {
    let test = "inputs_that_are_devices_pipes_or_folders_are_refused_at_once";
    let (dir, clip, _) = workspace();
    let fifo = dir.path().join("pipe.json");
    mkfifo(&fifo);
    let mut cases: Vec<(Vec<String>, String)> = Vec::new();
    let str_vec = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    for cmd in ["reconstruct", "score", "view", "plot"] {
        cases.push((
            str_vec(&[cmd, s(&clip), "--keys", s(&fifo)]),
            "is a named pipe, not a keys file".into(),
        ));
        cases.push((
            str_vec(&[cmd, s(&clip), "--keys", s(dir.path())]),
            "is a directory, not a keys file".into(),
        ));
    }
    cases.push((
        str_vec(&["merge", s(&fifo)]),
        "is a named pipe, not a JSON Lines file".into(),
    ));
    cases.push((
        str_vec(&["merge", s(dir.path())]),
        "is a directory, not a JSON Lines file".into(),
    ));
    let zero = dir.path().join("zero");
    if mknod(&zero, 1, 5, test).is_some() {
        for cmd in ["reconstruct", "score", "view", "plot", "export"] {
            let mut args = str_vec(&[cmd, s(&clip), "--keys", s(&zero)]);
            if cmd == "export" {
                args.extend(str_vec(&["-o", s(&dir.path().join("x.glb"))]));
            }
            cases.push((args, "is a device, not a keys file".into()));
        }
        cases.push((
            str_vec(&["merge", s(&zero)]),
            "is a device, not a JSON Lines file".into(),
        ));
        cases.push((
            str_vec(&["extract", s(&clip), s(&clip), "--resume", "-o", s(&zero)]),
            "cannot be read back".into(),
        ));
    }
    for (args, want) in cases {
        let out = gwo_keys().args(&args).output().unwrap();
        let err = stderr_of(&out);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains(&want) && err.lines().count() == 1,
            "{args:?}: {err}"
        );
    }
    if zero.exists() {
        assert!(is_char_device(&zero));
    }
}

#[test]
fn a_keys_file_larger_than_its_clip_can_need_is_refused() {
    let (dir, clip, _) = workspace();
    // wave.bvh: 300 frames of 18 channels, so at most 1 MiB + 2 * 8 * 22 * 300 bytes.
    let limit = (1 << 20) + 2 * 8 * (18 + 4) * 300;
    let big = dir.path().join("big.json");
    let mut text = vec![b' '; limit + 1];
    text[..8].copy_from_slice(b"[0, 299]");
    std::fs::write(&big, &text).unwrap();
    let out = gwo_keys()
        .args(["reconstruct", s(&clip), "--keys", s(&big)])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr_of(&out).contains("is larger than a keys file can need here"),
        "{}",
        stderr_of(&out)
    );
    text.truncate(limit);
    std::fs::write(&big, &text).unwrap();
    gwo_keys()
        .args(["reconstruct", s(&clip), "--keys", s(&big), "-o"])
        .arg(dir.path().join("r.bvh"))
        .assert()
        .success();
}

/// `score`'s exit code and stderr for keys `text` on the wave clip.
fn score_with(dir: &Path, clip: &Path, text: &str, extra: &[&str]) -> (Option<i32>, String) {
    let keys = dir.join("gate.json");
    std::fs::write(&keys, text).unwrap();
    let out = gwo_keys()
        .args([
            "score",
            s(clip),
            "--keys",
            s(&keys),
            "--max-rmse",
            "0.0001cm",
        ])
        .args(extra)
        .output()
        .unwrap();
    (out.status.code(), stderr_of(&out))
}

#[test]
fn score_refuses_keys_that_do_not_cover_the_clip() {
    let (dir, clip, _) = workspace();
    let (code, err) = score_with(dir.path(), &clip, "[0, 1]", &[]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("the keys run from frame 0 to 1, but must cover frames 0 to 299"),
        "{err}"
    );
    // Over a range the user names, the same keys are a fair gate (and hold it: no frame lies between).
    let (code, err) = score_with(dir.path(), &clip, "[0, 1]", &["--range", "0:1"]);
    assert_eq!(code, Some(0), "{err}");
    let (code, err) = score_with(dir.path(), &clip, "[0, 150, 299]", &[]);
    assert_eq!(code, Some(4), "{err}");
}

#[test]
fn score_refuses_per_channel_keys_with_groups_missing_twice_or_unknown() {
    let (dir, clip, _) = workspace();
    let pc = dir.path().join("pc.json");
    gwo_keys()
        .args([
            "extract",
            s(&clip),
            "--per-channel",
            "--stable",
            "-o",
            s(&pc),
        ])
        .assert()
        .success();
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&pc).unwrap()).unwrap();
    let edit = |f: &dyn Fn(&mut Vec<serde_json::Value>)| {
        let mut r = report.clone();
        f(r["channel_keys"]["groups"].as_array_mut().unwrap());
        r.to_string()
    };
    let (code, err) = score_with(dir.path(), &clip, &report.to_string(), &[]);
    assert!(
        matches!(code, Some(0 | 4)),
        "the real file is measured: {err}"
    );
    let cases = [
        (edit(&|g| drop(g.remove(3))), "no keys for"),
        (edit(&|g| g.push(g[2].clone())), "is listed twice"),
        (
            edit(&|g| g[1]["joint"] = "Tail".into()),
            "is not a linear group of",
        ),
        (
            edit(&|g| g[1]["channels"] = serde_json::json!(["Wrotation"])),
            "is not a linear group of",
        ),
        (
            edit(&|g| {
                let keys = g[4]["keys"].as_array_mut().unwrap();
                keys.pop();
            }),
            "must run from frame 0 to 299",
        ),
    ];
    for (text, want) in cases {
        let (code, err) = score_with(dir.path(), &clip, &text, &[]);
        assert_eq!(code, Some(2), "{want}: {err}");
        assert!(err.contains(want), "{want}: {err}");
    }
    // Keys of another clip: a report of 300 frames on a clip of another length.
    let other = dir.path().join("short.bvh");
    let text = std::fs::read_to_string(&clip).unwrap();
    let (head, motion) = text.split_once("MOTION").unwrap();
    let rows: Vec<&str> = motion.lines().skip(3).filter(|l| !l.is_empty()).collect();
    let mut short = format!("{head}MOTION\nFrames: 310\nFrame Time: 0.0333333\n");
    for k in 0..310 {
        short.push_str(rows[k % rows.len()]);
        short.push('\n');
    }
    std::fs::write(&other, short).unwrap();
    let (code, err) = score_with(dir.path(), &other, &report.to_string(), &[]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("the keys are of a clip of 300 frames"),
        "{err}"
    );
}

#[test]
fn score_measures_with_the_reports_own_interpolation() {
    let (dir, clip, _) = workspace();
    let cubic = dir.path().join("cubic.json");
    gwo_keys()
        .args([
            "extract",
            s(&clip),
            "--interp",
            "cubic",
            "--stable",
            "-o",
            s(&cubic),
        ])
        .assert()
        .success();
    let made: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&cubic).unwrap()).unwrap();
    let out = gwo_keys()
        .args(["score", s(&clip), "--keys", s(&cubic)])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr_of(&out));
    let scored: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(scored["interp"], "cubic");
    assert_eq!(scored["position_rmse"], made["position_rmse"]);
    assert_eq!(scored["position_max"], made["position_max"]);
    let out = gwo_keys()
        .args(["score", s(&clip), "--keys", s(&cubic), "--interp", "linear"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr_of(&out).contains("was made with --interp cubic"),
        "{}",
        stderr_of(&out)
    );
}

#[test]
fn an_empty_output_path_is_bad_input() {
    let (dir, clip, _) = workspace();
    for flag in ["-o", "--plot", "--gltf", "--write-keys", "--out-dir"] {
        for args in [
            vec!["extract", s(&clip), flag, ""],
            vec!["extract", s(&clip), s(&clip), flag, ""],
        ] {
            let out = gwo_keys().args(&args).output().unwrap();
            assert_eq!(out.status.code(), Some(2), "{args:?}");
            assert_eq!(stderr_of(&out).lines().count(), 1, "{args:?}");
        }
    }
    // The library refuses an empty path itself, whoever calls it.
    let err = gwo_keys::io::output::write_atomic(Path::new(""), b"x").unwrap_err();
    assert!(err.is_bad_input() && err.to_string().contains("an output path is empty"));
    assert_eq!(names(dir.path()), ["k.json", "wave.bvh"]);
}

#[test]
fn thread_counts_are_capped_per_core() {
    let (_dir, clip, _) = workspace();
    let out = gwo_keys()
        .args(["--threads", "2000", "extract", s(&clip), "--stable"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let cores = std::thread::available_parallelism().unwrap().get();
    assert!(
        stderr_of(&out).contains(&format!(
            "this machine has {cores} cores; using {} threads",
            4 * cores
        )),
        "{}",
        stderr_of(&out)
    );
    let plain = gwo_keys()
        .args(["extract", s(&clip), "--stable"])
        .output()
        .unwrap();
    assert_eq!(out.stdout, plain.stdout);
}

#[test]
fn a_single_extract_stopped_by_sigterm_exits_130_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let clip = dir.path().join("long.bvh");
    common::long_clip(&clip, 6000);
    let json = dir.path().join("k.json");
    let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("gwo-keys"))
        .args([
            "extract",
            s(&clip),
            "--iterations",
            "100000",
            "-o",
            s(&json),
        ])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(700));
    // SAFETY: kill(2) on the child this test started.
    unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130));
    let mut err = String::new();
    std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut err).unwrap();
    assert_eq!(err, "gwo-keys: interrupted; no output was written\n");
    assert_eq!(names(dir.path()), ["long.bvh"]);
}

#[test]
fn resume_drops_lines_that_are_no_record_so_merge_takes_the_output() {
    let (dir, clip, _) = workspace();
    let out = dir.path().join("b.jsonl");
    std::fs::write(&out, "{\"frames\":3}\n[1,2]\n").unwrap();
    gwo_keys()
        .args([
            "extract",
            s(&clip),
            s(&fixture("static.bvh")),
            "--resume",
            "--stable",
        ])
        .args(["-o", s(&out)])
        .assert()
        .success();
    let text = std::fs::read_to_string(&out).unwrap();
    let recs = common::records(&text);
    assert_eq!(recs.len(), 2, "{text}");
    assert!(recs.iter().all(|r| r.get("keyframes").is_some()));
    gwo_keys().args(["merge", s(&out)]).assert().success();
}

#[test]
fn gallery_resume_after_a_clip_was_removed_leaves_it_out() {
    let dir = tempfile::tempdir().unwrap();
    let clips = dir.path().join("clips");
    std::fs::create_dir(&clips).unwrap();
    for name in ["wave.bvh", "static.bvh"] {
        std::fs::copy(fixture(name), clips.join(name)).unwrap();
    }
    let site = dir.path().join("site");
    let run = |resume: bool| {
        let mut cmd = gwo_keys();
        cmd.args([
            "gallery",
            s(&clips),
            "-r",
            "-q",
            "-o",
            s(&site),
            "--iterations",
            "5",
        ]);
        if resume {
            cmd.arg("--resume");
        }
        cmd.output().unwrap()
    };
    assert!(run(false).status.success());
    std::fs::remove_file(clips.join("static.bvh")).unwrap();
    let again = run(true);
    assert!(again.status.success(), "{}", stderr_of(&again));
    let index = std::fs::read_to_string(site.join("index.html")).unwrap();
    assert!(index.contains("wave") && !index.contains("static.bvh"));
}

#[test]
fn an_out_dir_that_is_a_file_says_so() {
    let (dir, clip, keys) = workspace();
    let out = gwo_keys()
        .args(["extract", s(&clip), "--out-dir", s(&keys)])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(
        stderr_of(&out),
        format!(
            "error: --out-dir {}: is a file, not a folder\n",
            keys.display()
        )
    );
    let out = gwo_keys()
        .args(["gallery", s(dir.path()), "-r", "-o", s(&keys)])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr_of(&out).contains("is a file, not a folder"));
}

#[test]
fn a_lock_is_never_taken_through_a_planted_link() {
    let (dir, clip, keys) = workspace();
    let before = std::fs::read(&keys).unwrap();
    let out = dir.path().join("b.jsonl");
    std::os::unix::fs::symlink(&keys, dir.path().join("b.jsonl.lock")).unwrap();
    let run = gwo_keys()
        .args(["extract", s(&clip), s(&clip), "-o", s(&out)])
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(1), "{}", stderr_of(&run));
    assert!(stderr_of(&run).contains("is a symbolic link; a lock is never taken through one"));
    assert_eq!(std::fs::read(&keys).unwrap(), before);
}

/// Every test the safety table of docs/safety.md names is one of this file's.
#[test]
fn the_safety_table_names_tests_that_exist() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let doc = std::fs::read_to_string(root.join("docs/safety.md")).unwrap();
    let mut sources = String::new();
    for file in ["safety.rs", "batch_faults.rs", "names.rs", "panics.rs"] {
        if let Ok(text) = std::fs::read_to_string(root.join("tests").join(file)) {
            sources.push_str(&text);
        }
    }
    let mut named = 0;
    for line in doc.lines().filter(|l| l.starts_with('|')) {
        for part in line.split('`').skip(1).step_by(2) {
            if let Some(test) = part.strip_prefix("test:") {
                assert!(
                    sources.contains(&format!("fn {test}(")),
                    "docs/safety.md names {test}, which no test file defines"
                );
                named += 1;
            }
        }
    }
    assert!(named >= 15, "docs/safety.md names only {named} tests");
}
