//! `gwo-keys gallery` and `view` without a browser: the site's files, its
//! index's cards against the batch's records, failures, resume, names that
//! need escaping, links to one file, refused collisions and bad output
//! names. The pages themselves are opened in browsers by tests/browser.rs.

mod common;

use std::path::Path;
use std::process::Command;

use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_gwo-keys");

fn gwo(args: &[&str]) -> std::process::Output {
    Command::new(BIN)
        .args(args)
        .output()
        .expect("the binary runs")
}

/// The cards an index holds: the JSON array after `const cards = `.
fn cards(index: &Path) -> Vec<Value> {
    let text = std::fs::read_to_string(index).unwrap();
    let start = text.find("const cards = ").expect("cards in the index") + "const cards = ".len();
    let end = start + text[start..].find(";\n").unwrap();
    serde_json::from_str(&text[start..end].replace("<\\/", "</")).unwrap()
}

#[test]
fn a_gallery_is_a_page_and_a_thumbnail_per_clip_and_an_index_of_their_figures() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in");
    std::fs::create_dir_all(input.join("sub dir")).unwrap();
    std::fs::copy(common::fixture("wave.bvh"), input.join("wave.bvh")).unwrap();
    std::fs::copy(
        common::fixture("piecewise_linear.bvh"),
        input.join("sub dir/a#b.bvh"),
    )
    .unwrap();
    std::fs::copy(
        common::fixture("bad/nan_value.bvh"),
        input.join("broken.bvh"),
    )
    .unwrap();
    let site = dir.path().join("site");
    let out = gwo(&[
        "gallery",
        input.to_str().unwrap(),
        "-r",
        "-o",
        site.to_str().unwrap(),
    ]);
    assert_eq!(
        out.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("2 clips ok, 1 failed"), "{stderr}");

    for file in [
        "index.html",
        "records.jsonl",
        "assets/gwo-viewer.js",
        "clips/wave.html",
        "clips/sub dir/a#b.html",
        "thumbs/wave.svg",
        "thumbs/sub dir/a#b.svg",
    ] {
        assert!(site.join(file).is_file(), "{file} missing");
    }
    assert!(!site.join("clips/broken.html").exists());

    // Every card's figures are its record's.
    let records: Vec<Value> = std::fs::read_to_string(site.join("records.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let cards = cards(&site.join("index.html"));
    assert_eq!(cards.len(), 2);
    for card in &cards {
        let name = card["name"].as_str().unwrap();
        let record = records
            .iter()
            .find(|r| r["file"].as_str().unwrap().ends_with(name))
            .unwrap_or_else(|| panic!("no record for {name}"));
        assert_eq!(card["keys"], record["count"]);
        assert_eq!(card["frames"], record["frames"]);
        assert_eq!(card["rmse_cm"], record["position_rmse_cm"]);
        assert_eq!(card["worst_cm"], record["position_max"]["distance_cm"]);
        let seconds = record["frames"].as_f64().unwrap() * record["frame_time"].as_f64().unwrap();
        assert!((card["seconds"].as_f64().unwrap() - seconds).abs() < 1e-12);
    }
    // Links are percent-encoded, and the nested page finds the shared script.
    let nested = cards
        .iter()
        .find(|c| c["name"] == "sub dir/a#b.bvh")
        .unwrap();
    assert_eq!(nested["page"], "clips/sub%20dir/a%23b.html");
    assert_eq!(nested["thumb"], "thumbs/sub%20dir/a%23b.svg");
    let page = std::fs::read_to_string(site.join("clips/sub dir/a#b.html")).unwrap();
    assert!(page.contains("<script src=\"../../assets/gwo-viewer.js\"></script>"));
    // The failure is listed with its one-line error.
    let index = std::fs::read_to_string(site.join("index.html")).unwrap();
    assert!(
        index.contains("\"name\":\"broken.bvh\",\"failure\":\""),
        "failures not in the index"
    );

    // --resume keeps the two and retries the failure (which fails again).
    let out = gwo(&[
        "gallery",
        input.to_str().unwrap(),
        "-r",
        "-o",
        site.to_str().unwrap(),
        "--resume",
    ]);
    assert_eq!(out.status.code(), Some(3));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("2 skipped"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(self::cards(&site.join("index.html")).len(), 2);
}

#[cfg(unix)]
#[test]
fn links_to_one_file_are_distinct_clips() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in");
    std::fs::create_dir_all(&input).unwrap();
    for name in ["one.bvh", "two.bvh", "three.bvh"] {
        std::os::unix::fs::symlink(common::fixture("wave.bvh"), input.join(name)).unwrap();
    }
    let site = dir.path().join("site");
    let out = gwo(&[
        "gallery",
        input.to_str().unwrap(),
        "-r",
        "-o",
        site.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut names: Vec<String> = cards(&site.join("index.html"))
        .iter()
        .map(|c| c["name"].as_str().unwrap().to_string())
        .collect();
    names.sort();
    assert_eq!(names, ["one.bvh", "three.bvh", "two.bvh"]);
    for name in ["one", "two", "three"] {
        assert!(site.join(format!("clips/{name}.html")).is_file());
    }
}

#[test]
fn pages_that_would_be_one_file_are_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    for folder in ["a", "b"] {
        std::fs::create_dir_all(dir.path().join(folder)).unwrap();
        std::fs::copy(
            common::fixture("wave.bvh"),
            dir.path().join(folder).join("walk.bvh"),
        )
        .unwrap();
    }
    let site = dir.path().join("site");
    let out = gwo(&[
        "gallery",
        dir.path().join("a").to_str().unwrap(),
        dir.path().join("b").to_str().unwrap(),
        "-r",
        "-o",
        site.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("would both be clips/walk.html"), "{stderr}");
    assert!(!site.exists(), "the site was started");
}

#[test]
fn view_writes_one_page_and_refuses_what_it_cannot_write() {
    let dir = tempfile::tempdir().unwrap();
    let wave = common::fixture("wave.bvh");
    let html = dir.path().join("wave.html");
    let out = gwo(&["view", wave.to_str().unwrap(), "-o", html.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&html).unwrap();
    assert!(text.starts_with("<!doctype html>"));
    assert!(text.contains("id=\"gwo-data\""));
    assert!(
        text.contains("window.GWO_THREE"),
        "three.js is not in the page"
    );
    // The header states the report's figures.
    let report: Value =
        serde_json::from_slice(&gwo(&["extract", wave.to_str().unwrap()]).stdout).unwrap();
    let stat = format!("{} keys of {} frames", report["count"], report["frames"]);
    assert!(text.contains(&stat), "no '{stat}' in the page");

    // A page is HTML: another name is refused, and nothing is written.
    let svg = dir.path().join("wave.svg");
    let out = gwo(&["view", wave.to_str().unwrap(), "-o", svg.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(!svg.exists());
    // Bad input: one line naming the file, and no page.
    let bad = common::fixture("bad/nan_value.bvh");
    let page = dir.path().join("bad.html");
    let out = gwo(&["view", bad.to_str().unwrap(), "-o", page.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("nan_value.bvh"), "{stderr}");
    assert!(!page.exists());
    // Stored keys that do not fit the clip are refused the same way.
    let keys = dir.path().join("keys.json");
    std::fs::write(&keys, "[0, 5000]").unwrap();
    let out = gwo(&[
        "view",
        wave.to_str().unwrap(),
        "--keys",
        keys.to_str().unwrap(),
        "-o",
        page.to_str().unwrap(),
    ]);
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(!page.exists());
}
