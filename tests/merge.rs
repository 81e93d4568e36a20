//! `gwo-keys merge`: the parts of a sharded batch merged into the file one
//! run writes, duplicates refused, missing and stray clips named, nothing
//! written on refusal.

mod common;

use std::path::{Path, PathBuf};

use assert_cmd::Command;
use common::fixture;

fn gwo_keys() -> Command {
    Command::cargo_bin("gwo-keys").expect("binary built")
}

/// Six good clips in two folders, and one that fails.
fn folder() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let sub = dir.path().join("sub");
    std::fs::create_dir(&sub).unwrap();
    for name in ["wave.bvh", "six_channels.bvh", "piecewise_linear.bvh"] {
        std::fs::copy(fixture(name), dir.path().join(name)).unwrap();
        std::fs::copy(fixture(name), sub.join(name)).unwrap();
    }
    std::fs::copy(fixture("bad/short_row.bvh"), sub.join("short_row.bvh")).unwrap();
    dir
}

/// `extract -r SRC --stable [more] -o OUT`: exit 0, or 3 with the failing clip.
fn extract(src: &Path, out: &Path, more: &[&str]) {
    let code = gwo_keys()
        .args(["extract", "-r", src.to_str().unwrap(), "--stable", "-q"])
        .args(more)
        .arg("-o")
        .arg(out)
        .output()
        .unwrap()
        .status
        .code();
    let failing = std::fs::read_to_string(out)
        .unwrap()
        .contains("short_row.bvh\",\"failure\"");
    assert_eq!(code, Some(if failing { 3 } else { 0 }));
}

/// Shards 1..=n of `src` as parts in `dir`.
fn shards(src: &Path, dir: &Path, n: usize) -> Vec<PathBuf> {
    (1..=n)
        .map(|i| {
            let part = dir.join(format!("part{i}.jsonl"));
            extract(src, &part, &["--shard", &format!("{i}/{n}")]);
            part
        })
        .collect()
}

#[test]
fn merged_shards_are_the_file_of_one_run() {
    let src = folder();
    let work = tempfile::tempdir().unwrap();
    let whole = work.path().join("whole.jsonl");
    extract(src.path(), &whole, &[]);
    let parts = shards(src.path(), work.path(), 3);
    let all = work.path().join("all.jsonl");
    // Parts given in any order; with and without the check against the folder.
    for check in [false, true] {
        let mut cmd = gwo_keys();
        cmd.arg("merge")
            .args(parts.iter().rev())
            .arg("-o")
            .arg(&all);
        if check {
            cmd.arg("--inputs").arg(src.path()).arg("-r");
        }
        let summary = if check {
            "gwo-keys: merged 7 records from 3 parts, every one of the 7 input clips once; 1 failed\n"
        } else {
            "gwo-keys: merged 7 records from 3 parts; 1 failed\n"
        };
        // Exit 3, as the batch: one record is a failure.
        cmd.assert().code(3).stdout("").stderr(summary);
        assert_eq!(
            std::fs::read_to_string(&all).unwrap(),
            std::fs::read_to_string(&whole).unwrap()
        );
    }
    // To stdout, quietly.
    gwo_keys()
        .arg("merge")
        .args(&parts)
        .arg("-q")
        .assert()
        .code(3)
        .stderr("")
        .stdout(std::fs::read_to_string(&whole).unwrap());
}

#[test]
fn a_clip_in_two_parts_is_refused_naming_both() {
    let src = folder();
    let work = tempfile::tempdir().unwrap();
    let parts = shards(src.path(), work.path(), 2);
    // Shard 1 run again into another file: every clip of it twice.
    let again = work.path().join("again.jsonl");
    extract(src.path(), &again, &["--shard", "1/2"]);
    let all = work.path().join("all.jsonl");
    let first = format!("{}/piecewise_linear.bvh", src.path().display());
    gwo_keys()
        .args(["merge"])
        .args(&parts)
        .arg(&again)
        .arg("-o")
        .arg(&all)
        .assert()
        .code(2)
        .stdout("")
        .stderr(format!(
            "error: {}:1: {first} is recorded twice: in {}:1 and here\n",
            again.display(),
            parts[0].display()
        ));
    assert!(!all.exists());
}

#[test]
fn missing_and_stray_clips_are_named_and_nothing_is_written() {
    let src = folder();
    let work = tempfile::tempdir().unwrap();
    let parts = shards(src.path(), work.path(), 3);
    let all = work.path().join("all.jsonl");
    let root = src.path().display();
    // Part 3 lost: its two clips (the 3rd and 6th of the sorted list) are missing.
    let sub = format!("{root}/sub");
    gwo_keys()
        .arg("merge")
        .args(&parts[..2])
        .arg("-o")
        .arg(&all)
        .arg("--inputs")
        .arg(src.path())
        .arg("-r")
        .assert()
        .code(2)
        .stderr(format!(
            "error: 2 of 7 clips have no record: {sub}/piecewise_linear.bvh, {sub}/wave.bvh \
             (rerun their shards with --resume); nothing written\n"
        ));
    assert!(!all.exists());
    // Checked against the subfolder alone, the top-level clips are strays.
    let err = gwo_keys()
        .arg("merge")
        .args(&parts)
        .arg("-o")
        .arg(&all)
        .arg("--inputs")
        .arg(src.path().join("sub"))
        .arg("-r")
        .output()
        .unwrap();
    assert_eq!(err.status.code(), Some(2));
    assert_eq!(
        String::from_utf8_lossy(&err.stderr),
        format!(
            "error: {}:1: {root}/piecewise_linear.bvh is not among the inputs \
             (3 records name clips outside them)\n",
            parts[0].display()
        )
    );
    assert!(!all.exists());
}

#[test]
fn bad_parts_are_one_line_errors() {
    let work = tempfile::tempdir().unwrap();
    let cut = work.path().join("cut.jsonl");
    std::fs::write(
        &cut,
        "{\"file\":\"a.bvh\",\"keyframes\":[0]}\n{\"file\":\"b.b",
    )
    .unwrap();
    gwo_keys()
        .arg("merge")
        .arg(&cut)
        .assert()
        .code(2)
        .stderr(format!(
            "error: {}:2: the last record is cut short (was its run stopped? finish it with --resume)\n",
            cut.display()
        ));
    let junk = work.path().join("junk.jsonl");
    std::fs::write(&junk, "{\"keyframes\":[0]}\n").unwrap();
    gwo_keys()
        .arg("merge")
        .arg(&junk)
        .assert()
        .code(2)
        .stderr(format!(
            "error: {}:1: not a gwo-keys record (it names no \"file\")\n",
            junk.display()
        ));
    gwo_keys()
        .arg("merge")
        .arg(&junk)
        .arg("-o")
        .arg(&junk)
        .assert()
        .code(2)
        .stderr(format!(
            "error: -o {0}: the same file as the part {0}; refusing to overwrite an input\n",
            junk.display()
        ));
    let missing = work.path().join("nope.jsonl");
    gwo_keys()
        .arg("merge")
        .arg(&missing)
        .assert()
        .code(2)
        .stderr(format!("error: {}: no such file\n", missing.display()));
}
