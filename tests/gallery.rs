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

/// `extract CLIP --per-channel --ratio 0.1`'s report, as the pages above show it.
fn per_channel_report(clip: &Path) -> Value {
    let out = gwo(&[
        "extract",
        clip.to_str().unwrap(),
        "--per-channel",
        "--ratio",
        "0.1",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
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
    // The run's summary line: the pages' keys and frames, the median and
    // range of their joint RMSE (two pages: the mean of the two), the worst.
    let ok: Vec<&Value> = records
        .iter()
        .filter(|r| r.get("count").is_some())
        .collect();
    let f = |r: &Value, k: &str| r[k].as_f64().unwrap();
    let (a, b) = (f(ok[0], "position_rmse_cm"), f(ok[1], "position_rmse_cm"));
    let worst = ok
        .iter()
        .max_by(|x, y| {
            let d = |r: &Value| r["position_max"]["distance_cm"].as_f64().unwrap();
            d(x).total_cmp(&d(y))
        })
        .unwrap();
    let worst_name = cards
        .iter()
        .find(|c| {
            worst["file"]
                .as_str()
                .unwrap()
                .ends_with(c["name"].as_str().unwrap())
        })
        .unwrap()["name"]
        .as_str()
        .unwrap()
        .to_string();
    let line = format!(
        "gwo-keys: {} keys of {} frames in 2 pages; joint RMSE median {:.2} cm ({:.2} to {:.2}); worst {:.1} cm, {} frame {} ({})",
        ok.iter().map(|r| r["count"].as_u64().unwrap()).sum::<u64>(),
        ok.iter()
            .map(|r| r["frames"].as_u64().unwrap())
            .sum::<u64>(),
        (a + b) / 2.0,
        a.min(b),
        a.max(b),
        worst["position_max"]["distance_cm"].as_f64().unwrap(),
        worst_name,
        worst["position_max"]["frame"],
        worst["position_max"]["joint"].as_str().unwrap(),
    );
    assert!(
        stderr.lines().any(|l| l == line),
        "no line\n{line}\nin\n{stderr}"
    );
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
    // On success it says where it wrote and the page's summary, on stderr.
    let report: Value =
        serde_json::from_slice(&gwo(&["extract", wave.to_str().unwrap()]).stdout).unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    let size = std::fs::metadata(&html).unwrap().len();
    let said = format!(
        "gwo-keys: wrote {} ({:.2} MB): {} keys of {} frames ({:.1}%), joint RMSE {:.2} cm, worst {:.1} cm at frame {} ({})\n",
        html.display(),
        size as f64 / 1e6,
        report["count"],
        report["frames"],
        100.0 * report["compression"].as_f64().unwrap(),
        report["position_rmse_cm"].as_f64().unwrap(),
        report["position_max"]["distance_cm"].as_f64().unwrap(),
        report["position_max"]["frame"],
        report["position_max"]["joint"].as_str().unwrap(),
    );
    assert_eq!(stderr, said);
    assert!(out.stdout.is_empty());
    // To standard output it is the page alone, and stderr stays empty; so
    // with --quiet.
    let out = gwo(&["view", wave.to_str().unwrap(), "-o", "-"]);
    assert!(out.status.success());
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(out.stdout, std::fs::read(&html).unwrap());
    let out = gwo(&["view", wave.to_str().unwrap()]);
    assert!(out.stderr.is_empty() && out.stdout.starts_with(b"<!doctype html>"));
    let out = gwo(&[
        "view",
        wave.to_str().unwrap(),
        "-q",
        "-o",
        html.to_str().unwrap(),
    ]);
    assert!(out.status.success() && out.stderr.is_empty() && out.stdout.is_empty());
    // A per-channel page says its key points the same way.
    let out = gwo(&[
        "view",
        wave.to_str().unwrap(),
        "--per-channel",
        "--ratio",
        "0.1",
        "-o",
        html.to_str().unwrap(),
    ]);
    let per = per_channel_report(&wave);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let part = format!(
        "): {} key points on {} of {} frames",
        per["key_points"], per["count"], per["frames"]
    );
    assert!(out.status.success() && stderr.contains(&part), "{stderr}");
    let out = gwo(&["view", wave.to_str().unwrap(), "-o", html.to_str().unwrap()]);
    assert!(out.status.success());

    let text = std::fs::read_to_string(&html).unwrap();
    assert!(text.starts_with("<!doctype html>"));
    assert!(text.contains("id=\"gwo-data\""));
    assert!(
        text.contains("window.GWO_THREE"),
        "three.js is not in the page"
    );
    // The header states the report's figures.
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

/// The number in `data-key-poses="N"` of a page.
fn key_poses_attribute(page: &str) -> usize {
    let at = page.find("data-key-poses=\"").expect("a pose strip") + "data-key-poses=\"".len();
    page[at..at + page[at..].find('"').unwrap()]
        .parse()
        .unwrap()
}

#[test]
fn a_pose_strip_holds_at_most_24_poses_whatever_the_keys() {
    let dir = tempfile::tempdir().unwrap();
    let wave = common::fixture("wave.bvh");
    let html = dir.path().join("wave.html");
    // Every frame a whole-pose key: 300 keys, 24 poses.
    let keys = dir.path().join("all.json");
    let all: Vec<usize> = (0..300).collect();
    std::fs::write(&keys, serde_json::to_string(&all).unwrap()).unwrap();
    let view = |extra: &[&str]| {
        let mut args = vec![
            "view",
            wave.to_str().unwrap(),
            "-q",
            "-o",
            html.to_str().unwrap(),
        ];
        args.extend(extra);
        let out = gwo(&args);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        std::fs::read_to_string(&html).unwrap()
    };
    let page = view(&["--keys", keys.to_str().unwrap()]);
    assert_eq!(key_poses_attribute(&page), 24);
    assert!(page.contains("24 of the 300 keys: the first, the last, and 22 between"));
    assert!(!page.contains("id=\"lanes\""), "lanes on a whole-pose page");
    // Fewer keys than that: all of them.
    std::fs::write(&keys, "[0, 40, 150, 299]").unwrap();
    assert_eq!(
        key_poses_attribute(&view(&["--keys", keys.to_str().unwrap()])),
        4
    );
    // Per-channel: the library's rule, and a lane per group.
    let page = view(&["--per-channel", "--ratio", "0.1"]);
    let report = per_channel_report(&wave);
    let groups: gwo_keys::cost::per_channel::ChannelKeys =
        serde_json::from_value(report["channel_keys"].clone()).unwrap();
    assert!(
        groups.union().len() > 24,
        "the wave keys more frames than that"
    );
    assert_eq!(key_poses_attribute(&page), groups.key_poses(24).len());
    assert!(page.contains(&format!("data-lanes=\"{}\"", groups.groups.len())));
}

/// A gallery of folders without clips says so, exits 5 as a batch does,
/// and makes no site folder.
#[test]
fn a_gallery_of_no_clips_says_so_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let empty = dir.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    std::fs::write(empty.join("notes.txt"), "not a clip").unwrap();
    let site = dir.path().join("site");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_gwo-keys"))
        .args(["gallery", "-r", "-q"])
        .arg(&empty)
        .arg("-o")
        .arg(&site)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(5));
    assert_eq!(
        String::from_utf8_lossy(&out.stderr),
        format!(
            "warning: {}: no clips (.bvh, .amc, .glb, .gltf) found; nothing was written\n",
            empty.display()
        )
    );
    assert!(!site.exists());
}
