//! Batch extraction: folders, failure records and exit codes, shards,
//! ordering, and resuming after a killed or stopped run.

mod common;

use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::{Duration, Instant};

use assert_cmd::Command;
use common::fixture;

fn gwo_keys() -> Command {
    Command::cargo_bin("gwo-keys").expect("binary built")
}

/// A folder with good clips (some in a subfolder), a malformed one and a non-BVH file.
fn mixed_folder() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let sub = dir.path().join("sub");
    std::fs::create_dir(&sub).unwrap();
    for name in ["wave.bvh", "six_channels.bvh", "piecewise_linear.bvh"] {
        std::fs::copy(fixture(name), dir.path().join(name)).unwrap();
    }
    std::fs::copy(fixture("root_only.bvh"), sub.join("root_only.bvh")).unwrap();
    std::fs::copy(fixture("bad/short_row.bvh"), sub.join("short_row.bvh")).unwrap();
    std::fs::write(sub.join("readme.txt"), "not a clip").unwrap();
    dir
}

#[test]
fn folder_gives_good_records_one_error_record_and_exit_3() {
    let dir = mixed_folder();
    let out = dir.path().join("keys.jsonl");
    let run = gwo_keys()
        .args([
            "extract",
            "-r",
            dir.path().to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(3));
    let text = std::fs::read_to_string(&out).unwrap();
    let recs = common::records(&text);
    let files: Vec<String> = recs
        .iter()
        .map(|r| r["file"].as_str().unwrap().to_string())
        .collect();
    let root = dir.path().display().to_string();
    assert_eq!(
        files,
        [
            "piecewise_linear.bvh",
            "six_channels.bvh",
            "sub/root_only.bvh",
            "sub/short_row.bvh",
            "wave.bvh"
        ]
        .map(|f| format!("{root}/{f}"))
    );
    let bad = &recs[3];
    assert_eq!(
        bad.as_object().unwrap().keys().collect::<Vec<_>>(),
        ["failure", "file"]
    );
    assert_eq!(
        bad["failure"],
        format!("{root}/sub/short_row.bvh:20: expected 9 values, found 8")
    );
    // Failures are told apart without looking at types: no report has `failure`.
    assert_eq!(
        recs.iter().filter(|r| r.get("failure").is_some()).count(),
        1
    );
    assert!(text.starts_with("{\"file\":"));
    // Each good record is the single-file extract output.
    let single = gwo_keys().args(["extract", &files[4]]).output().unwrap();
    assert_eq!(
        common::records(std::str::from_utf8(&single.stdout).unwrap())[0],
        recs[4]
    );
    // The summary counts and names the failure, off a terminal too; nothing is left but the output.
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(stderr.contains("4 clips ok, 1 failed"), "{stderr}");
    assert!(
        stderr.contains(&format!(
            "failed: {root}/sub/short_row.bvh:20: expected 9 values, found 8"
        )),
        "{stderr}"
    );
    assert!(!out.with_file_name("keys.jsonl.partial").exists());
}

#[test]
fn output_order_does_not_depend_on_jobs() {
    let dir = mixed_folder();
    let run = |jobs: &str| {
        let out = gwo_keys()
            .args([
                "extract",
                "-r",
                dir.path().to_str().unwrap(),
                "--jobs",
                jobs,
            ])
            .output()
            .unwrap();
        common::records(std::str::from_utf8(&out.stdout).unwrap())
    };
    assert_eq!(run("1"), run("2"));
}

#[test]
fn shards_partition_the_sorted_list() {
    let dir = mixed_folder();
    let all: Vec<String> = {
        let out = gwo_keys()
            .args(["extract", "-r", dir.path().to_str().unwrap()])
            .output()
            .unwrap();
        common::records(std::str::from_utf8(&out.stdout).unwrap())
            .iter()
            .map(|r| r["file"].to_string())
            .collect()
    };
    for n in 1..=5 {
        let mut union: Vec<String> = Vec::new();
        for i in 1..=n {
            let out = gwo_keys()
                .args([
                    "extract",
                    "-r",
                    dir.path().to_str().unwrap(),
                    "--shard",
                    &format!("{i}/{n}"),
                ])
                .output()
                .unwrap();
            union.extend(
                common::records(std::str::from_utf8(&out.stdout).unwrap())
                    .iter()
                    .map(|r| r["file"].to_string()),
            );
        }
        union.sort();
        let mut expected = all.clone();
        expected.sort();
        assert_eq!(
            union, expected,
            "n = {n}: union is everything, with no overlap"
        );
    }
    gwo_keys()
        .args([
            "extract",
            "-r",
            dir.path().to_str().unwrap(),
            "--shard",
            "4/3",
        ])
        .assert()
        .code(2)
        .stderr("error: --shard must be I/N with 1 <= I <= N, got '4/3'\n");
}

#[test]
fn out_dir_mirrors_the_tree_and_resume_skips_done_clips() {
    let dir = mixed_folder();
    let keys = dir.path().join("keys");
    let src = dir.path().to_str().unwrap().to_string();
    gwo_keys()
        .args(["extract", "-r", &src, "--out-dir", keys.to_str().unwrap()])
        .assert()
        .code(3);
    for f in [
        "wave.keys.json",
        "six_channels.keys.json",
        "sub/root_only.keys.json",
        "sub/short_row.failed.json",
    ] {
        assert!(keys.join(f).exists(), "{f}");
    }
    // A failure is never written as if it were a result.
    assert!(!keys.join("sub/short_row.keys.json").exists());
    let rerun = gwo_keys()
        .args([
            "extract",
            "-r",
            &src,
            "--out-dir",
            keys.to_str().unwrap(),
            "--resume",
        ])
        .output()
        .unwrap();
    // The clips done are skipped; the failed one is retried, and fails again.
    assert_eq!(rerun.status.code(), Some(3));
    let stderr = String::from_utf8_lossy(&rerun.stderr);
    assert!(
        stderr.contains("0 clips ok, 1 failed, 4 skipped"),
        "{stderr}"
    );
    // Once the clip is mended, a resumed run extracts it and drops its failure record.
    std::fs::copy(fixture("wave.bvh"), dir.path().join("sub/short_row.bvh")).unwrap();
    gwo_keys()
        .args([
            "extract",
            "-r",
            &src,
            "--out-dir",
            keys.to_str().unwrap(),
            "--resume",
            "--quiet",
        ])
        .assert()
        .code(0);
    assert!(keys.join("sub/short_row.keys.json").exists());
    assert!(!keys.join("sub/short_row.failed.json").exists());
    // Two clips that would write the same file are refused up front.
    let other = tempfile::tempdir().unwrap();
    std::fs::copy(fixture("wave.bvh"), other.path().join("wave.bvh")).unwrap();
    let a = dir.path().join("wave.bvh");
    let b = other.path().join("wave.bvh");
    let out = gwo_keys()
        .args([
            "extract",
            a.to_str().unwrap(),
            b.to_str().unwrap(),
            "--out-dir",
            keys.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("would both write"));
}

#[test]
fn resume_recognises_clips_however_their_path_is_spelled() {
    let dir = mixed_folder();
    let out = dir.path().join("keys.jsonl");
    let src = dir.path().to_str().unwrap().to_string();
    gwo_keys()
        .args(["extract", "-r", &src, "-o", out.to_str().unwrap()])
        .assert()
        .code(3);
    let before = std::fs::read_to_string(&out).unwrap();
    // The same folder by a relative path, from its parent.
    let name = dir
        .path()
        .file_name()
        .unwrap()
        .to_str()
        .unwrap()
        .to_string();
    gwo_keys()
        .current_dir(dir.path().parent().unwrap())
        .args([
            "extract",
            "-r",
            &format!("./{name}"),
            "-o",
            out.to_str().unwrap(),
            "--resume",
        ])
        .assert()
        .code(3);
    // Only the failed clip is redone (its record names it as this run spells
    // it), and the records stay in input order.
    let after = std::fs::read_to_string(&out).unwrap();
    let (a, b): (Vec<&str>, Vec<&str>) = (after.lines().collect(), before.lines().collect());
    assert_eq!(a.len(), b.len());
    for (k, (x, y)) in a.iter().zip(&b).enumerate() {
        if k == 3 {
            assert!(
                x.contains("\"failure\"") && x.contains(&format!("./{name}/sub/short_row.bvh"))
            );
        } else {
            assert_eq!(x, y, "record {k}");
        }
    }
}

#[test]
fn single_file_mode_refuses_to_overwrite_its_input() {
    let dir = mixed_folder();
    let clip = dir.path().join("wave.bvh");
    let before = std::fs::read(&clip).unwrap();
    for flag in ["-o", "--write-keys"] {
        gwo_keys()
            .args([
                "extract",
                clip.to_str().unwrap(),
                flag,
                clip.to_str().unwrap(),
            ])
            .assert()
            .code(2)
            .stderr(format!(
                "error: {flag} {0}: the same file as the input clip {0}; refusing to overwrite an input\n",
                clip.display()
            ));
    }
    assert_eq!(std::fs::read(&clip).unwrap(), before);
}

#[test]
fn refuses_to_write_onto_an_input() {
    let dir = mixed_folder();
    let target = dir.path().join("wave.bvh");
    gwo_keys()
        .args([
            "extract",
            "-r",
            dir.path().to_str().unwrap(),
            "-o",
            target.to_str().unwrap(),
        ])
        .assert()
        .code(2)
        .stderr(format!(
            "error: -o {0}: the same file as the input clip {0}; refusing to overwrite an input\n",
            target.display()
        ));
}

/// Forty slow clips: enough for a run to be caught in the middle.
fn slow_folder() -> (tempfile::TempDir, Vec<&'static str>) {
    let dir = tempfile::tempdir().unwrap();
    for k in 0..40 {
        std::fs::copy(
            fixture("wave.bvh"),
            dir.path().join(format!("clip{k:02}.bvh")),
        )
        .unwrap();
    }
    (dir, vec!["--iterations", "400", "--jobs", "1"])
}

fn lines_in(path: &Path) -> usize {
    std::fs::read_to_string(path)
        .map(|t| t.matches('\n').count())
        .unwrap_or(0)
}

fn spawn_until_some_records(args: &[String], partial: &Path) -> std::process::Child {
    let bin: PathBuf = assert_cmd::cargo::cargo_bin("gwo-keys");
    let child = std::process::Command::new(bin)
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while lines_in(partial) < 3 && start.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(20));
    }
    child
}

#[test]
fn resume_after_a_kill_gives_the_uninterrupted_output() {
    let (dir, slow) = slow_folder();
    let src = dir.path().to_str().unwrap().to_string();
    let whole = dir.path().join("whole.jsonl");
    let mut args: Vec<String> = ["extract", "-r", &src].map(String::from).to_vec();
    args.extend(slow.iter().map(|s| s.to_string()));
    gwo_keys()
        .args(&args)
        .args(["-o", whole.to_str().unwrap()])
        .assert()
        .success();

    let out = dir.path().join("out.jsonl");
    let partial = dir.path().join("out.jsonl.partial");
    let mut killed = args.clone();
    killed.extend(["-o".to_string(), out.display().to_string()]);
    let mut child = spawn_until_some_records(&killed, &partial);
    child.kill().unwrap();
    child.wait().unwrap();
    let kept = lines_in(&partial);
    assert!((3..40).contains(&kept), "killed run kept {kept} records");
    assert!(
        !out.exists(),
        "an unfinished run must not produce the final file"
    );
    let mut resumed = killed.clone();
    resumed.push("--resume".into());
    let rerun = gwo_keys().args(&resumed).output().unwrap();
    assert!(
        rerun.status.success(),
        "{}",
        String::from_utf8_lossy(&rerun.stderr)
    );
    assert!(!partial.exists());
    assert_eq!(
        common::records(&std::fs::read_to_string(&out).unwrap()),
        common::records(&std::fs::read_to_string(&whole).unwrap())
    );
}

#[cfg(unix)]
#[test]
fn sigterm_stops_cleanly_keeping_whole_records() {
    let (dir, slow) = slow_folder();
    let src = dir.path().to_str().unwrap().to_string();
    let out = dir.path().join("out.jsonl");
    let partial = dir.path().join("out.jsonl.partial");
    let mut args: Vec<String> = ["extract", "-r", &src, "-o"].map(String::from).to_vec();
    args.push(out.display().to_string());
    args.extend(slow.iter().map(|s| s.to_string()));
    let mut child = spawn_until_some_records(&args, &partial);
    let status = std::process::Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let code = child.wait().unwrap().code();
    assert_eq!(code, Some(130));
    let text = std::fs::read_to_string(&partial).unwrap();
    assert!(text.ends_with('\n'));
    assert!(common::records(&text).len() < 40);
}

#[test]
fn folders_without_clips_say_so_exit_5_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let empty = dir.path().join("empty");
    std::fs::create_dir_all(empty.join("sub")).unwrap();
    std::fs::write(empty.join("sub/readme.txt"), "not a clip").unwrap();
    let other = dir.path().join("other");
    std::fs::create_dir(&other).unwrap();
    let out = dir.path().join("keys.jsonl");
    let keys = dir.path().join("keys");
    let (o, k) = (out.to_str().unwrap(), keys.to_str().unwrap());
    let warning = |folders: &str| {
        format!(
            "warning: {folders}: no clips (.bvh, .amc, .glb, .gltf) found; nothing was written\n"
        )
    };
    let one = warning(&empty.display().to_string());
    for extra in [
        vec!["-o", o],
        vec!["--out-dir", k],
        vec![],
        vec!["-o", "-"],
        // Said even with --quiet: it is why the run exits 5.
        vec!["--quiet", "-o", o],
        vec!["--resume", "-o", o],
    ] {
        gwo_keys()
            .args(["extract", "-r", empty.to_str().unwrap()])
            .args(&extra)
            .assert()
            .code(5)
            .stdout("")
            .stderr(one.clone());
    }
    let mut left: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(
        left,
        ["empty", "other"],
        "no output, .partial, lock or folder"
    );
    // An earlier output is left as it was.
    std::fs::write(&out, "{\"file\":\"earlier.bvh\",\"keyframes\":[0]}\n").unwrap();
    gwo_keys()
        .args(["extract", "-r", empty.to_str().unwrap(), "-o", o])
        .assert()
        .code(5);
    assert_eq!(
        std::fs::read_to_string(&out).unwrap(),
        "{\"file\":\"earlier.bvh\",\"keyframes\":[0]}\n"
    );
    // Every folder named is named in the one line.
    gwo_keys()
        .args([
            "extract",
            "-r",
            empty.to_str().unwrap(),
            other.to_str().unwrap(),
        ])
        .assert()
        .code(5)
        .stdout("")
        .stderr(warning(&format!(
            "{}, {}",
            empty.display(),
            other.display()
        )));
}

#[test]
fn an_empty_shard_of_a_folder_with_clips_is_an_empty_part() {
    let dir = mixed_folder();
    let out = dir.path().join("part6.jsonl");
    // Five clips in six shards: the sixth has none, and is complete.
    gwo_keys()
        .args([
            "extract",
            "-r",
            dir.path().to_str().unwrap(),
            "--shard",
            "6/6",
        ])
        .args(["-o", out.to_str().unwrap()])
        .assert()
        .code(0)
        .stderr("");
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "");
}
