//! What a new user meets at the command line, each case guarded: flags that
//! take negative numbers or an optional value, output into a closed pipe or
//! a picture file of the wrong kind, and what `info` and `reconstruct` say
//! about a clip or keys that need a word.

mod common;

use std::io::Read;
use std::process::Stdio;

use assert_cmd::Command;
use common::fixture;

fn gwo_keys() -> Command {
    Command::cargo_bin("gwo-keys").expect("binary built")
}

/// A clip whose frame 0 is a T-pose (every rotation 0) before a sharp jump,
/// and whose root Y rotation wraps from 179 to -179 later.
fn tpose_and_wrap_clip(dir: &std::path::Path) -> std::path::PathBuf {
    let mut text = String::from(
        "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition \
         Zrotation Xrotation Yrotation\nJOINT Spine\n{\nOFFSET 0 10 0\nCHANNELS 3 Zrotation \
         Xrotation Yrotation\nEnd Site\n{\nOFFSET 0 10 0\n}\n}\n}\nMOTION\nFrames: 40\nFrame Time: 0.04\n",
    );
    for n in 0..40 {
        let (yaw, bend) = if n == 0 {
            (0.0, 0.0)
        } else {
            let y = 170.0 + n as f64;
            (if y > 180.0 { y - 360.0 } else { y }, 40.0 + n as f64 * 0.5)
        };
        text.push_str(&format!("{} 90 0 0 0 {yaw} {bend} 0 0\n", n as f64 * 0.5));
    }
    let path = dir.join("tpose.bvh");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn negative_numbers_reach_validation_and_name_their_flag() {
    let p = fixture("wave.bvh");
    let p = p.to_str().unwrap();
    for (flag, value, message) in [
        (
            "--tolerance",
            "-1",
            "error: --tolerance must be a finite length of at least 0, got '-1'\n",
        ),
        (
            "--weight",
            "-0.1",
            "error: --weight must be between 0 and 1, got -0.1\n",
        ),
        (
            "--ratio",
            "-0.5",
            "error: --ratio must be in (0, 1], got -0.5\n",
        ),
    ] {
        gwo_keys()
            .args(["extract", p, flag, value])
            .assert()
            .code(2)
            .stderr(message);
    }
}

#[test]
fn levels_takes_its_maximum_only_after_an_equals_sign() {
    let p = fixture("wave.bvh");
    let out = gwo_keys()
        .args([
            "extract",
            "--levels",
            p.to_str().unwrap(),
            "--method",
            "optimal",
            "--metric",
            "channels",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    // The file is the input, and MAX is its default of 50.
    assert_eq!(v["levels"].as_array().unwrap().len(), 49);
    let v: serde_json::Value = serde_json::from_slice(
        &gwo_keys()
            .args([
                "extract",
                p.to_str().unwrap(),
                "--levels=10",
                "--metric",
                "channels",
            ])
            .output()
            .unwrap()
            .stdout,
    )
    .unwrap();
    assert_eq!(v["levels"].as_array().unwrap().len(), 9);
}

#[test]
fn a_closed_pipe_ends_the_run_quietly() {
    // A long clip, so the rebuilt BVH is far larger than a pipe holds.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("long.bvh");
    let mut text = String::from(
        "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 3 Xposition Yposition Zposition\n}\nMOTION\nFrames: 20000\nFrame Time: 0.01\n",
    );
    for n in 0..20000 {
        let t = n as f64 * 0.01;
        text.push_str(&format!("{} {} {}\n", t.sin(), t.cos(), t));
    }
    std::fs::write(&path, text).unwrap();
    std::fs::write(dir.path().join("k.json"), "[0, 19999]").unwrap();
    let bin = assert_cmd::cargo::cargo_bin("gwo-keys");
    let mut child = std::process::Command::new(bin)
        .args(["reconstruct", path.to_str().unwrap(), "--keys"])
        .arg(dir.path().join("k.json"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Read a little, as `head` would, then close the pipe.
    let mut first = [0u8; 64];
    child
        .stdout
        .as_mut()
        .unwrap()
        .read_exact(&mut first)
        .unwrap();
    drop(child.stdout.take());
    let mut stderr = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut stderr)
        .unwrap();
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(0), "{stderr}");
    assert_eq!(stderr, "");
}

#[test]
fn a_picture_that_is_not_svg_or_png_is_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("p.jpg");
    let out = dir.path().join("k.json");
    gwo_keys()
        .args(["extract", fixture("wave.bvh").to_str().unwrap(), "--plot"])
        .arg(&png)
        .arg("-o")
        .arg(&out)
        .assert()
        .code(2)
        .stderr(format!(
            "error: --plot {}: a picture is SVG or PNG; give the file a .svg or .png name\n",
            png.display()
        ));
    assert!(!png.exists() && !out.exists());
}

#[test]
fn info_warns_as_extract_does_and_gives_positions_as_text() {
    let dir = tempfile::tempdir().unwrap();
    let clip = tpose_and_wrap_clip(dir.path());
    let text = String::from_utf8(
        gwo_keys()
            .args(["info"])
            .arg(&clip)
            .args(["--frame", "3"])
            .output()
            .unwrap()
            .stdout,
    )
    .unwrap();
    assert!(!text.contains("warnings:    none"), "{text}");
    assert!(text.contains("T-pose lead-in"), "{text}");
    assert!(
        text.contains("positions at frame 3 (file units):"),
        "{text}"
    );
    let spine = text
        .lines()
        .find(|l| l.trim_start().starts_with("Spine "))
        .expect("a Spine row");
    assert_eq!(spine.split_whitespace().count(), 4, "{spine}");
    // The JSON carries the same warnings as extract's report.
    let info: serde_json::Value = serde_json::from_slice(
        &gwo_keys()
            .args(["info", "--json"])
            .arg(&clip)
            .output()
            .unwrap()
            .stdout,
    )
    .unwrap();
    let report: serde_json::Value = serde_json::from_slice(
        &gwo_keys()
            .arg("extract")
            .arg(&clip)
            .output()
            .unwrap()
            .stdout,
    )
    .unwrap();
    assert_eq!(info["warnings"], report["warnings"]);
}

#[test]
fn reconstruct_says_which_frames_keys_leave_as_they_are() {
    let dir = tempfile::tempdir().unwrap();
    let keys = dir.path().join("k.json");
    std::fs::write(&keys, "[0, 50]").unwrap();
    let out = gwo_keys()
        .args([
            "reconstruct",
            fixture("wave.bvh").to_str().unwrap(),
            "--keys",
        ])
        .arg(&keys)
        .args(["-o"])
        .arg(dir.path().join("r.bvh"))
        .output()
        .unwrap();
    assert!(out.status.success());
    assert_eq!(
        String::from_utf8_lossy(&out.stderr),
        format!(
            "warning: {}: the keys cover frames 0..=50 of 300; frames 51..=299 are copied unchanged\n",
            keys.display()
        )
    );
}

#[test]
fn an_impossible_count_under_a_gap_limit_is_one_error_for_every_method() {
    let p = fixture("wave.bvh");
    for method in ["optimal", "gwo", "uniform", "simplify"] {
        gwo_keys()
            .args(["extract", p.to_str().unwrap(), "--method", method])
            .args(["--count", "5", "--max-gap", "20"])
            .assert()
            .code(2)
            .stderr(
                "error: --count must be between 16 and 300 for a clip of 300 frames \
                 (no gap may exceed --max-gap 20), got 5\n",
            );
    }
    // At the least possible count every method keeps every gap within the limit.
    for method in ["optimal", "gwo", "uniform", "simplify"] {
        let out = gwo_keys()
            .args(["extract", p.to_str().unwrap(), "--method", method])
            .args(["--count", "16", "--max-gap", "20"])
            .output()
            .unwrap();
        assert!(out.status.success(), "{method}");
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let keys: Vec<usize> = serde_json::from_value(v["keyframes"].clone()).unwrap();
        assert_eq!(keys.len(), 16, "{method}");
        assert!(
            keys.windows(2).all(|w| w[1] - w[0] <= 20),
            "{method}: {keys:?}"
        );
    }
}

/// The count range an error gives is the range that works, for every method
/// and metric, with and without locks: its lowest count runs, the one below
/// is refused with the same message, and `--ratio` says the same.
#[test]
fn the_advertised_count_range_is_the_one_that_works_for_every_method() {
    const METHODS: [&str; 13] = [
        "gwo",
        "pso",
        "ga",
        "qpso",
        "uniform",
        "saliency",
        "quaternion",
        "distance-curve",
        "simplify",
        "cluster",
        "decimate",
        "salient",
        "optimal",
    ];
    let p = fixture("wave.bvh");
    let p = p.to_str().unwrap();
    let run = |method: &str, extra: &[&str], count: usize| {
        gwo_keys()
            .args(["extract", p, "--method", method, "--iterations", "10"])
            .args(extra)
            .args(["--count", &count.to_string()])
            .output()
            .unwrap()
    };
    let range_of = |stderr: &[u8]| -> (usize, usize) {
        let text = String::from_utf8_lossy(stderr);
        let after = text
            .split("must be between ")
            .nth(1)
            .unwrap_or_else(|| panic!("no range in {text}"));
        let mut words = after.split_whitespace();
        let low = words.next().unwrap().parse().unwrap();
        assert_eq!(words.next(), Some("and"));
        (low, words.next().unwrap().parse().unwrap())
    };
    // 300 frames. With joint positions the exact solver and the optimizers
    // search a fixed count within a band no wider than 256 frames, so 3 keys
    // at the least; the count-driven methods keep their own keys, so 2; with
    // channels any two; locks 10 and 11 leave a 288-frame gap that takes two
    // keys' gaps in a band (5), and none without one (4).
    let banded = |m: &str| matches!(m, "optimal" | "gwo" | "pso" | "ga" | "qpso");
    for (extra, low_banded, low_free) in [
        (&[][..], 3, 2),
        (&["--metric", "channels"][..], 2, 2),
        (&["--lock", "10,11"][..], 5, 4),
    ] {
        for method in METHODS {
            let low = if banded(method) { low_banded } else { low_free };
            let refused = run(method, extra, 1);
            assert_eq!(refused.status.code(), Some(2), "{method} {extra:?}");
            assert_eq!(range_of(&refused.stderr), (low, 300), "{method} {extra:?}");
            if low > 2 {
                let below = run(method, extra, low - 1);
                assert_eq!(below.status.code(), Some(2), "{method} {extra:?}");
                assert_eq!(range_of(&below.stderr), (low, 300), "{method} {extra:?}");
            }
            let lowest = run(method, extra, low);
            assert!(
                lowest.status.success(),
                "{method} {extra:?} at {low}: {}",
                String::from_utf8_lossy(&lowest.stderr)
            );
            let v: serde_json::Value = serde_json::from_slice(&lowest.stdout).unwrap();
            assert_eq!(v["count"], low, "{method} {extra:?}");
        }
    }
    // --ratio gives the same message, with the count it came to.
    let ratio = gwo_keys()
        .args(["extract", p, "--ratio", "0.001"])
        .output()
        .unwrap();
    assert_eq!(ratio.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&ratio.stderr).starts_with(
            "error: --ratio 0.001 gives 2 keys, but the count must be between 3 and 300"
        ),
        "{}",
        String::from_utf8_lossy(&ratio.stderr)
    );
}

/// `--paper` is the paper's form, one flag: the channel metric on the angles
/// as written, for extract and compare alike; it refuses a metric beside it.
#[test]
fn paper_is_the_channel_metric_on_raw_angles_for_extract_and_compare() {
    let p = fixture("wave.bvh");
    let p = p.to_str().unwrap();
    let out = |args: &[&str]| {
        let o = gwo_keys().args(args).output().unwrap();
        assert!(
            o.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        o.stdout
    };
    let paper = out(&["extract", p, "--paper", "--stable"]);
    assert_eq!(
        paper,
        out(&[
            "extract",
            p,
            "--metric",
            "channels",
            "--raw-angles",
            "--stable"
        ])
    );
    let v: serde_json::Value = serde_json::from_slice(&paper).unwrap();
    assert_eq!(
        (v["metric"].as_str(), v["angles"].as_str()),
        (Some("channels"), Some("raw"))
    );
    // The default differs: joint positions on continuous angles.
    let default: serde_json::Value =
        serde_json::from_slice(&out(&["extract", p, "--stable"])).unwrap();
    assert_eq!(default["metric"], "positions");
    assert_ne!(default["keyframes"], v["keyframes"]);
    // compare: the same defaults as extract, and --paper the same flag.
    let methods = [
        "--methods",
        "gwo,optimal",
        "--seeds",
        "1",
        "--stable",
        "--format",
        "json",
    ];
    let compared = |extra: &[&str]| -> serde_json::Value {
        let args: Vec<&str> = ["compare", p]
            .iter()
            .chain(extra)
            .chain(&methods)
            .copied()
            .collect();
        serde_json::from_slice(&out(&args)).unwrap()
    };
    assert_eq!(
        compared(&["--paper"]),
        compared(&["--metric", "channels", "--raw-angles"])
    );
    let plain = compared(&[]);
    assert_eq!(plain["metric"], "positions");
    // GWO's count in compare is extract's, by default and with --paper.
    assert_eq!(plain["files"][0]["count"], default["count"]);
    assert_eq!(compared(&["--paper"])["files"][0]["count"], v["count"]);
    gwo_keys()
        .args(["extract", p, "--paper", "--metric", "positions"])
        .assert()
        .code(2);
}

/// The plot's plane flag is `--plane`; `--view`, its name before the `view`
/// command, still draws the same picture, for extract and plot alike.
#[test]
fn the_old_plane_flag_still_draws_the_same_picture() {
    let dir = tempfile::tempdir().unwrap();
    let p = fixture("wave.bvh");
    let p = p.to_str().unwrap();
    let draw = |flag: &str, plane: &str| {
        let out = dir.path().join(format!("{}{plane}.svg", &flag[2..]));
        gwo_keys()
            .args(["extract", p, "--stable", "-o", "-", "--plot"])
            .arg(&out)
            .args([flag, plane])
            .assert()
            .success();
        std::fs::read(out).unwrap()
    };
    let new = draw("--plane", "front");
    assert_eq!(new, draw("--view", "front"));
    assert_ne!(new, draw("--plane", "top"));
    let keys = dir.path().join("keys.json");
    gwo_keys()
        .args(["extract", p, "-o"])
        .arg(&keys)
        .assert()
        .success();
    let plot = |flag: &str| {
        let out = gwo_keys()
            .args(["plot", p, "--keys"])
            .arg(&keys)
            .args([flag, "front"])
            .output()
            .unwrap();
        assert!(out.status.success());
        out.stdout
    };
    assert_eq!(plot("--plane"), plot("--view"));
    assert_ne!(plot("--plane"), {
        let out = gwo_keys()
            .args(["plot", p, "--keys"])
            .arg(&keys)
            .args(["--plane", "top"])
            .output()
            .unwrap();
        out.stdout
    });
}
