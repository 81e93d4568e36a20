//! The viewer and gallery pages opened in real browsers: headless Chromium
//! (Playwright) and Firefox ESR under Xvfb (Puppeteer). The pages are built
//! here by the CLI, the expected figures come from `extract`'s report of
//! the same flags, and `tests/js/check_pages.mjs` checks in the page what a
//! user would see: the ready marker, pixels drawn, the ghost on the original
//! at every key and `position_max` apart at the worst frame, clicks, play,
//! the first frame shown (the report's range's), `#frame=N` links, the worst
//! joint in view after the worst-frame button, a figure filling the view
//! whatever its unit, the pose strip's poses (the library's rule), the
//! per-channel lanes, the gallery's cards, failures, links and filters, no
//! network.
//!
//! Screenshots land in `target/browser/`. Without node, the npm packages
//! (`.ci/install`) or the browser these tests print SKIPPED, unless
//! `CI=true`, where a missing client is a failure.

mod common;

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

use gwo_keys::cost::per_channel::ChannelKeys;
use serde_json::{Value, json};

const BIN: &str = env!("CARGO_BIN_EXE_gwo-keys");

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Whether a missing client must fail the test rather than skip it.
fn in_ci() -> bool {
    matches!(std::env::var("CI").as_deref(), Ok("true") | Ok("1"))
}

/// The clients `browser` needs, or the first one missing.
fn missing_client(browser: &str) -> Option<String> {
    let has = |program: &str| {
        Command::new(program)
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success())
    };
    if !has("node") {
        return Some("node is not installed".into());
    }
    let package = if browser == "chromium" {
        "playwright-core"
    } else {
        "puppeteer-core"
    };
    if !root().join("tests/js/node_modules").join(package).is_dir() {
        return Some(format!(
            "tests/js/node_modules/{package} is absent (npm ci in tests/js)"
        ));
    }
    let executable = if browser == "chromium" {
        "/usr/bin/chromium"
    } else {
        "/usr/bin/firefox-esr"
    };
    if !Path::new(executable).exists() {
        return Some(format!("{executable} is not installed"));
    }
    if browser == "firefox" && !has_xvfb() {
        return Some("xvfb-run is not installed (Firefox has WebGL only under Xvfb)".into());
    }
    None
}

fn has_xvfb() -> bool {
    Command::new("sh")
        .args(["-c", "command -v xvfb-run"])
        .output()
        .is_ok_and(|o| o.status.success())
}

/// Skips (or, in CI, fails) when a client is missing; true when the test can run.
fn clients_ready(test: &str, browser: &str) -> bool {
    match missing_client(browser) {
        None => true,
        Some(why) if in_ci() => panic!("{test}: {why}, and CI=true (.ci/install installs it)"),
        Some(why) => {
            let _ = writeln!(std::io::stderr(), "SKIPPED {test}: {why}");
            false
        }
    }
}

fn run(args: &[&str]) -> std::process::Output {
    Command::new(BIN)
        .args(args)
        .output()
        .expect("the binary runs")
}

/// `extract`'s report of `clip` with `flags`.
fn report(clip: &Path, flags: &[&str]) -> Value {
    let mut args = vec!["extract", clip.to_str().unwrap()];
    args.extend(flags);
    let out = run(&args);
    assert!(
        out.status.success(),
        "extract {}: {}",
        clip.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("a JSON report")
}

/// The poses a page's strip shows at the most (the issue's number).
const STRIP: usize = 24;

/// What check_pages.mjs expects of one viewer page.
fn page_spec(name: &str, html: &Path, report: &Value) -> Value {
    let height = report["height_m"].as_f64().unwrap() / report["metres_per_unit"].as_f64().unwrap();
    let keys: Vec<usize> = serde_json::from_value(report["keyframes"].clone()).unwrap();
    let first = report["range"][0].as_u64().unwrap_or(0);
    let mut spec = json!({
        "name": name,
        "html": html,
        "count": report["count"],
        "keys": keys,
        "worst": report["position_max"]["frame"],
        "position_max": report["position_max"]["distance"],
        "height": height,
        "first": first,
    });
    match report.get("channel_keys") {
        Some(groups) => {
            let groups: ChannelKeys = serde_json::from_value(groups.clone()).unwrap();
            spec["poses"] = json!(groups.key_poses(STRIP));
            // Where every group has a key, the rebuild is the original.
            let every: Vec<usize> = keys
                .iter()
                .copied()
                .filter(|k| groups.groups.iter().all(|g| g.keys.contains(k)))
                .collect();
            assert!(
                every.len() >= 2,
                "{name}: the range's ends are keys of every group"
            );
            spec["whole"] = json!(every);
            spec["groups"] = json!(groups.groups.iter().map(|g| &g.keys).collect::<Vec<_>>());
        }
        None => {
            // At most STRIP keys, the first, the last and the rest evenly in key order.
            let poses: Vec<usize> = if keys.len() <= STRIP {
                keys.clone()
            } else {
                (0..STRIP)
                    .map(|i| keys[i * (keys.len() - 1) / (STRIP - 1)])
                    .collect()
            };
            spec["poses"] = json!(poses);
            spec["whole"] = json!(keys);
        }
    }
    spec
}

/// `from` written to `to` with every length (offsets, position channels)
/// times `factor`: the same clip in another unit.
fn scaled_bvh(from: &Path, to: &Path, factor: f64) {
    let text = std::fs::read_to_string(from).unwrap();
    let (mut out, mut positions, mut motion, mut header_lines) =
        (String::new(), Vec::new(), false, 0);
    for line in text.lines() {
        let words: Vec<&str> = line.split_whitespace().collect();
        let scaled = |w: &&str| format!("{}", w.parse::<f64>().unwrap() * factor);
        if !motion {
            match words.first() {
                Some(&"OFFSET") => {
                    let v: Vec<String> = words[1..].iter().map(scaled).collect();
                    out.push_str(&format!("OFFSET {}\n", v.join(" ")));
                    continue;
                }
                Some(&"CHANNELS") => {
                    positions.extend(words[2..].iter().map(|c| c.ends_with("position")));
                }
                Some(&"MOTION") => motion = true,
                _ => {}
            }
        } else if header_lines < 2 {
            header_lines += 1;
        } else if !words.is_empty() {
            assert_eq!(words.len(), positions.len(), "a row of {}", from.display());
            let v: Vec<String> = words
                .iter()
                .zip(&positions)
                .map(|(w, &p)| if p { scaled(w) } else { w.to_string() })
                .collect();
            out.push_str(&v.join(" "));
            out.push('\n');
            continue;
        }
        out.push_str(line);
        out.push('\n');
    }
    std::fs::write(to, out).unwrap();
}

/// Writes the viewer page of `clip` (view with `flags`) and its spec.
fn viewer(dir: &Path, name: &str, clip: &Path, flags: &[&str]) -> Value {
    let html = dir.join(format!("{name}.html"));
    let mut args = vec!["view", clip.to_str().unwrap(), "-o", html.to_str().unwrap()];
    args.extend(flags);
    let out = run(&args);
    assert!(
        out.status.success(),
        "view {}: {}",
        clip.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    // With --keys the page shows stored keys; the same keys scored are its report.
    let expected = match flags.iter().position(|f| *f == "--keys") {
        Some(_) => {
            let mut args = vec!["score", clip.to_str().unwrap()];
            args.extend(flags);
            let out = run(&args);
            assert!(
                out.status.success(),
                "{}",
                String::from_utf8_lossy(&out.stderr)
            );
            serde_json::from_slice(&out.stdout).unwrap()
        }
        None => report(clip, flags),
    };
    page_spec(name, &html, &expected)
}

/// A folder of fixtures for a gallery: nested, with a space and a `#` in a
/// name, and one clip that does not load.
fn gallery_folder(dir: &Path) -> (PathBuf, Vec<&'static str>, Vec<&'static str>) {
    let folder = dir.join("motions");
    for (from, to) in [
        ("wave.bvh", "wave.bvh"),
        ("piecewise_linear.bvh", "steps/piecewise #1 linear.bvh"),
        ("six_channels.bvh", "steps/deeper/six_channels.bvh"),
        ("single_frame.bvh", "single_frame.bvh"),
        ("bad/nan_value.bvh", "broken.bvh"),
    ] {
        let target = folder.join(to);
        std::fs::create_dir_all(target.parent().unwrap()).unwrap();
        std::fs::copy(common::fixture(from), &target).unwrap();
    }
    (
        folder,
        vec![
            "wave.bvh",
            "steps/piecewise #1 linear.bvh",
            "steps/deeper/six_channels.bvh",
            "single_frame.bvh",
        ],
        vec!["broken.bvh"],
    )
}

fn gallery(folder: &Path, site: &Path, expect_failures: bool) {
    let out = run(&[
        "gallery",
        folder.to_str().unwrap(),
        "-r",
        "-o",
        site.to_str().unwrap(),
        "--quiet",
    ]);
    let code = out.status.code();
    assert_eq!(
        code,
        Some(if expect_failures { 3 } else { 0 }),
        "gallery {}: {}",
        folder.display(),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Runs check_pages.mjs on `spec` in `browser`; panics with its report on failure.
fn check(browser: &str, spec: &Value, dir: &Path) {
    let spec_path = dir.join(format!("spec-{browser}.json"));
    std::fs::write(&spec_path, serde_json::to_vec_pretty(spec).unwrap()).unwrap();
    let shots = root().join("target/browser");
    let script = root().join("tests/js/check_pages.mjs");
    let node_args = [
        script.to_str().unwrap(),
        "--browser",
        browser,
        "--shots",
        shots.to_str().unwrap(),
        spec_path.to_str().unwrap(),
    ];
    let mut command = if browser == "firefox" {
        let mut c = Command::new("xvfb-run");
        c.args(["-a", "-s", "-screen 0 1280x1024x24", "node"]);
        c
    } else {
        Command::new("node")
    };
    let out = command
        .args(node_args)
        .current_dir(root().join("tests/js"))
        .output()
        .expect("node runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    // What the pages measured (load-to-ready times, pixels), for the log.
    let _ = writeln!(std::io::stderr(), "{stdout}");
    assert!(
        out.status.success() && stdout.trim_end().ends_with("ok"),
        "check_pages.mjs in {browser} failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The fixture pages and gallery every run checks, and the shared clips' when present.
fn spec(dir: &Path, with_shared: bool) -> Value {
    let wave = common::fixture("wave.bvh");
    let keys = dir.join("wave.keys.json");
    std::fs::write(&keys, "[0, 40, 150, 299]").unwrap();
    // The wave in hundredths and hundreds of its inches (read as metres and
    // millimetres) must fill the view as the wave does.
    let (small, large) = (dir.join("wave-small.bvh"), dir.join("wave-large.bvh"));
    scaled_bvh(&wave, &small, 0.01);
    scaled_bvh(&wave, &large, 100.0);
    let mut with_hash = viewer(dir, "wave-range", &wave, &["--range", "40:250"]);
    with_hash["hash_frame"] = json!(7);
    let (mut small, mut large) = (
        viewer(dir, "wave-small", &small, &[]),
        viewer(dir, "wave-large", &large, &[]),
    );
    small["fill_like"] = json!("wave");
    large["fill_like"] = json!("wave");
    let mut pages = vec![
        viewer(dir, "wave", &wave, &[]),
        with_hash,
        viewer(
            dir,
            "wave-per-channel",
            &wave,
            &["--per-channel", "--ratio", "0.1"],
        ),
        small,
        large,
        viewer(
            dir,
            "wave-slerp-stored",
            &wave,
            &["--interp", "slerp", "--keys", keys.to_str().unwrap()],
        ),
        viewer(
            dir,
            "piecewise-channels",
            &common::fixture("piecewise_linear.bvh"),
            &["--metric", "channels"],
        ),
    ];
    let (folder, clips, failed) = gallery_folder(dir);
    let site = dir.join("site");
    gallery(&folder, &site, true);
    let mut galleries = vec![json!({
        "name": "fixtures",
        "index": site.join("index.html"),
        "clips": clips,
        "failed": failed,
    })];
    if with_shared && let Some(mocap) = common::shared_mocap("browser pages of ../shared/mocap") {
        for (name, file, flags) in [
            ("dance", "cmu_05_02_dance_pirouette.bvh", &[][..]),
            (
                "walk-slerp",
                "cmu_02_01_walk.bvh",
                &["--interp", "slerp"][..],
            ),
            ("boxing", "assimp_boxing_toes.bvh", &[][..]),
            (
                "bandai-cm",
                "bandai_walk_normal_001.bvh",
                &["--method", "optimal"][..],
            ),
        ] {
            let mut page = viewer(dir, name, &mocap.join(file), flags);
            if name == "dance" {
                // The user's case: the dance opened at a link to a frame.
                page["hash_frame"] = json!(306);
            }
            pages.push(page);
        }
        for (name, file) in [
            ("dance-per-channel", "cmu_05_02_dance_pirouette.bvh"),
            ("walk-per-channel", "cmu_02_01_walk.bvh"),
            ("boxing-per-channel", "assimp_boxing_toes.bvh"),
        ] {
            let flags = ["--per-channel", "--ratio", "0.1"];
            pages.push(viewer(dir, name, &mocap.join(file), &flags));
        }
        let shared_site = dir.join("shared-site");
        gallery(&mocap, &shared_site, false);
        let names: Vec<String> = common::bvh_files(&mocap)
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        galleries.push(json!({
            "name": "shared",
            "index": shared_site.join("index.html"),
            "clips": names,
            "failed": [],
        }));
    }
    json!({ "pages": pages, "galleries": galleries })
}

#[test]
fn pages_work_in_chromium() {
    if !clients_ready("pages_work_in_chromium", "chromium") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let spec = spec(dir.path(), true);
    check("chromium", &spec, dir.path());
}

#[test]
fn pages_work_in_firefox() {
    if !clients_ready("pages_work_in_firefox", "firefox") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let spec = spec(dir.path(), false);
    check("firefox", &spec, dir.path());
}

/// The page of the longest shared CMU clip the issue names stays under 2 MB,
/// and pages carry no address to fetch.
#[test]
fn the_dance_page_is_under_two_megabytes() {
    let Some(mocap) = common::shared_mocap("the_dance_page_is_under_two_megabytes") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let html = dir.path().join("dance.html");
    let clip = mocap.join("cmu_05_02_dance_pirouette.bvh");
    let out = run(&["view", clip.to_str().unwrap(), "-o", html.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&html).unwrap();
    assert!(text.len() < 2_000_000, "{} bytes", text.len());
    for reference in ["src=\"http", "href=\"http", "import(\"http", "from\"http"] {
        assert!(
            !text.contains(reference),
            "the page refers to the network: {reference}"
        );
    }
}
