//! The `gwo-keys` binary end to end: JSON on stdout and to files, methods,
//! `info`, help text, errors and exit codes, determinism across threads.

mod common;

use assert_cmd::Command;
use common::fixture;
use serde_json::Value;

fn gwo_keys() -> Command {
    Command::cargo_bin("gwo-keys").expect("binary built")
}

fn extract_json(args: &[&str]) -> Value {
    let out = gwo_keys().arg("extract").args(args).output().expect("runs");
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is JSON")
}

/// The report without its timing, for byte comparisons.
fn without_elapsed(mut v: Value) -> String {
    v.as_object_mut().expect("object").remove("elapsed_ms");
    v.to_string()
}

#[test]
fn extract_prints_every_documented_field() {
    let path = fixture("wave.bvh");
    let v = extract_json(&[path.to_str().unwrap()]);
    let fields: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
    for f in [
        "file",
        "frames",
        "channels",
        "frame_time",
        "method",
        "params",
        "keyframes",
        "count",
        "compression",
        "error",
        "error_max",
        "fitness",
        "warnings",
        "elapsed_ms",
        "version",
    ] {
        assert!(fields.contains(&f), "missing {f} in {fields:?}");
    }
    assert_eq!(v["method"], "gwo");
    assert_eq!(v["frames"], 300);
    assert_eq!(v["channels"], 18);
    for knob in [
        "seed",
        "variant",
        "wolves",
        "iterations",
        "init_density",
        "refine",
        "refine_window",
    ] {
        assert!(v["params"].get(knob).is_some(), "params lacks {knob}");
    }
    assert_eq!(v["params"]["wolves"], 30);
    // The weight belongs to the objective, not to the method.
    assert_eq!(v["weight"], 0.3);
    assert_eq!(v["params"]["variant"], "bgwo2");
    let keys: Vec<u64> = v["keyframes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|k| k.as_u64().unwrap())
        .collect();
    assert_eq!(keys[0], 0);
    assert_eq!(*keys.last().unwrap(), 299);
    assert!(keys.windows(2).all(|w| w[0] < w[1]));
    assert_eq!(v["count"], keys.len());
    assert_eq!(
        v["compression"].as_f64().unwrap(),
        keys.len() as f64 / 300.0
    );
    assert!(v.get("optimal_fitness").is_none(), "only with --gap");
}

#[test]
fn gap_reports_the_exact_optimum() {
    let path = fixture("wave.bvh");
    let v = extract_json(&[
        path.to_str().unwrap(),
        "--gap",
        "--refine",
        "none",
        "--iterations",
        "20",
    ]);
    let optimal = extract_json(&[path.to_str().unwrap(), "--method", "optimal"]);
    let of = v["optimal_fitness"].as_f64().unwrap();
    assert_eq!(of, optimal["fitness"].as_f64().unwrap());
    let gap = v["optimality_gap"].as_f64().unwrap();
    assert!((gap - (v["fitness"].as_f64().unwrap() / of - 1.0)).abs() < 1e-15);
    assert!(
        gap > 0.0,
        "an unrefined 20-iteration run should not be optimal: {gap}"
    );
}

#[test]
fn optimal_with_count_recovers_the_piecewise_linear_corners() {
    let path = fixture("piecewise_linear.bvh");
    let v = extract_json(&[
        path.to_str().unwrap(),
        "--method",
        "optimal",
        "--count",
        "7",
    ]);
    assert_eq!(
        v["keyframes"],
        serde_json::json!([0, 17, 40, 41, 77, 103, 119])
    );
    assert!(v["error"].as_f64().unwrap() < 1e-20);
    assert_eq!(v["params"]["count"], 7);
}

#[test]
fn output_file_is_written_and_matches_stdout() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("walk.keys.json");
    let path = fixture("wave.bvh");
    gwo_keys()
        .args([
            "extract",
            path.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ])
        .assert()
        .success()
        .stdout("");
    let written: Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
    let printed = extract_json(&[path.to_str().unwrap()]);
    assert_eq!(without_elapsed(written), without_elapsed(printed));
    // Only the target is left in the directory: no temporary file.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn same_seed_same_keys_on_one_and_two_threads() {
    let path = fixture("wave.bvh");
    for variant in ["bgwo2", "bgwo1"] {
        let run = |threads: &str, seed: &str| {
            let out = gwo_keys()
                .args(["--threads", threads, "extract", path.to_str().unwrap()])
                .args(["--seed", seed, "--variant", variant, "--iterations", "60"])
                .output()
                .unwrap();
            assert!(out.status.success());
            without_elapsed(serde_json::from_slice(&out.stdout).unwrap())
        };
        assert_eq!(run("1", "7"), run("2", "7"), "{variant}");
        assert_eq!(run("2", "7"), run("2", "7"), "{variant}");
    }
}

#[test]
fn different_seeds_explore_differently() {
    let path = fixture("wave.bvh");
    let run = |seed: &str| {
        extract_json(&[
            path.to_str().unwrap(),
            "--seed",
            seed,
            "--refine",
            "none",
            "--iterations",
            "30",
        ])["keyframes"]
            .clone()
    };
    assert_ne!(run("1"), run("2"));
}

#[test]
fn info_describes_the_clip() {
    let path = fixture("extra_row.bvh");
    let out = gwo_keys()
        .args(["info", path.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("joints:      5 (3 with End Site), root Hips"),
        "{text}"
    );
    assert!(text.contains("channels:    18"), "{text}");
    assert!(
        text.contains("frames:      120 (header says 119)"),
        "{text}"
    );
    assert!(
        text.contains("warning:     Frames: says 119 but 120 complete rows follow; using all 120"),
        "{text}"
    );
    let out = gwo_keys()
        .args(["info", "--json", path.to_str().unwrap()])
        .output()
        .unwrap();
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["frames"], 120);
    assert_eq!(v["header_frames"], 119);
    assert_eq!(v["rotation_orders"]["ZXY"], 5);
}

#[test]
fn help_documents_every_extract_flag_with_its_default() {
    let out = gwo_keys().args(["extract", "--help"]).output().unwrap();
    let help = String::from_utf8(out.stdout).unwrap();
    for flag in [
        "--output",
        "--method",
        "--weight",
        "--count",
        "--wolves",
        "--iterations",
        "--seed",
        "--variant",
        "--init-density",
        "--refine",
        "--refine-window",
        "--gap",
    ] {
        assert!(help.contains(flag), "{flag} missing from help");
    }
    for default in [
        "[default: gwo]",
        "[default: 0.3]",
        "[default: 30]",
        "[default: 100]",
        "[default: 0]",
        "[default: bgwo2]",
        "[default: auto]",
        "[default: alpha]",
        "[default: 4]",
    ] {
        assert!(
            help.contains(default),
            "{default} missing from help:\n{help}"
        );
    }
    let out = gwo_keys().arg("--help").output().unwrap();
    let help = String::from_utf8(out.stdout).unwrap();
    assert!(help.contains("extract") && help.contains("info") && help.contains("--threads"));
}

#[test]
fn every_malformed_fixture_fails_with_its_expected_line() {
    let dir = fixture("bad");
    let table = std::fs::read_to_string(dir.join("expected.tsv")).unwrap();
    let mut cases = 0;
    for line in table.lines().skip(1) {
        let (file, expected) = line.split_once('\t').expect("two columns");
        let out_dir = tempfile::tempdir().unwrap();
        let out_file = out_dir.path().join("out.json");
        let out = gwo_keys()
            .current_dir(&dir)
            .args(["extract", file, "-o", out_file.to_str().unwrap()])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{file}");
        assert_eq!(
            String::from_utf8_lossy(&out.stderr),
            format!("{expected}\n"),
            "{file}"
        );
        assert!(out.stdout.is_empty(), "{file}");
        assert!(!out_file.exists(), "{file}: no output file on error");
        assert_eq!(
            std::fs::read_dir(out_dir.path()).unwrap().count(),
            0,
            "{file}: nothing left behind"
        );
        cases += 1;
    }
    assert!(cases >= 40, "only {cases} malformed cases");
}

#[test]
fn missing_file_and_directory_are_bad_input() {
    gwo_keys()
        .args(["extract", "no-such.bvh"])
        .assert()
        .code(2)
        .stderr("error: no-such.bvh: no such file\n");
    let dir = fixture("bad");
    let shown = dir.display().to_string();
    gwo_keys()
        .args(["info", &shown])
        .assert()
        .code(2)
        .stderr(format!("error: {shown}: is a directory, not a clip file\n"));
}

#[test]
fn bad_flags_name_themselves() {
    let path = fixture("wave.bvh");
    let p = path.to_str().unwrap();
    gwo_keys()
        .args(["extract", p, "--weight", "1.5"])
        .assert()
        .code(2)
        .stderr("error: --weight must be between 0 and 1, got 1.5\n");
    gwo_keys()
        .args(["extract", p, "--wolves", "2"])
        .assert()
        .code(2)
        .stderr("error: --wolves must be at least 3 (alpha, beta and delta), got 2\n");
    gwo_keys()
        .args(["extract", p, "--init-density", "dense"])
        .assert()
        .code(2)
        .stderr("error: --init-density must be a number in (0, 1] or 'auto', got 'dense'\n");
    gwo_keys()
        .args([
            "extract", p, "--method", "optimal", "--count", "1", "--metric", "channels",
        ])
        .assert()
        .code(2)
        .stderr("error: --count must be between 2 and 300 for a clip of 300 frames, got 1\n");
    // With the joint-position metric a count searches a band it names.
    gwo_keys()
        .args(["extract", p, "--method", "optimal", "--count", "1"])
        .assert()
        .code(2)
        .stderr(
            "error: --count must be between 3 and 300 for a clip of 300 frames \
             (with --metric positions, --method optimal searches a fixed count's keys at most \
             twice their even spacing apart, within 64 to 256 frames; --max-gap G allows \
             wider gaps), got 1\n",
        );
    gwo_keys()
        .args(["extract", p, "--count", "5", "--ratio", "0.1"])
        .assert()
        .code(2)
        .stderr("error: give at most one of --count, --ratio and --tolerance\n");
    gwo_keys()
        .args(["extract", p, "--range", "10:400"])
        .assert()
        .code(2)
        .stderr("error: --range ends at frame 400, but the clip's last frame is 299\n");
    // A ranged report rebuilds the range and copies the frames outside it.
    let dir = tempfile::tempdir().unwrap();
    let (keys, recon) = (dir.path().join("k.json"), dir.path().join("r.bvh"));
    gwo_keys()
        .args([
            "extract",
            p,
            "--range",
            "100:200",
            "-o",
            keys.to_str().unwrap(),
        ])
        .assert()
        .success();
    gwo_keys()
        .args([
            "reconstruct",
            p,
            "--keys",
            keys.to_str().unwrap(),
            "-o",
            recon.to_str().unwrap(),
        ])
        .assert()
        .success();
    let (a, b) = (
        gwo_keys::io::bvh::load(std::path::Path::new(p)).unwrap(),
        gwo_keys::io::bvh::load(&recon).unwrap(),
    );
    assert_eq!(a.motion.frames(), b.motion.frames());
    for n in (0..100).chain(201..300) {
        assert_eq!(a.motion.frame(n), b.motion.frame(n), "frame {n}");
    }
    gwo_keys()
        .args(["extract", p, "--range", "0:100", "--lock", "150"])
        .assert()
        .code(2)
        .stderr("error: --lock 150 is outside the frames extracted (0..=100)\n");
    gwo_keys()
        .args(["extract", p, "--lock", "20,40", "--count", "3"])
        .assert()
        .code(2)
        .stderr(
            "error: --count must be between 5 and 300 for a clip of 300 frames \
             (the first, last and locked frames are keys; with --metric positions, --method \
             gwo searches a fixed count's keys at most twice their even spacing apart, within \
             64 to 256 frames; --max-gap G allows wider gaps), got 3\n",
        );
    gwo_keys()
        .args(["extract", p, "--method", "annealing"])
        .assert()
        .code(2);
}

#[test]
fn unwritable_output_is_a_failure_not_bad_input() {
    let path = fixture("wave.bvh");
    let out = gwo_keys()
        .args([
            "extract",
            path.to_str().unwrap(),
            "-o",
            "/nonexistent-dir/k.json",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.starts_with("error: /nonexistent-dir/k.json: "), "{err}");
    assert_eq!(err.lines().count(), 1);
}

#[test]
fn tiny_clips_have_the_trivial_answer() {
    for (name, keys) in [
        ("single_frame.bvh", serde_json::json!([0])),
        ("two_frames.bvh", serde_json::json!([0, 1])),
    ] {
        for method in ["gwo", "optimal"] {
            let v = extract_json(&[fixture(name).to_str().unwrap(), "--method", method]);
            assert_eq!(v["keyframes"], keys, "{name} {method}");
            assert_eq!(v["error"], 0.0);
        }
    }
}

#[test]
fn static_clip_scores_by_key_count_alone() {
    let v = extract_json(&[fixture("static.bvh").to_str().unwrap()]);
    assert_eq!(v["keyframes"], serde_json::json!([0, 19]));
    assert_eq!(v["error_max"], 0.0);
    assert!((v["fitness"].as_f64().unwrap() - 0.7 * 2.0 / 20.0).abs() < 1e-15);
}

#[test]
fn argument_errors_are_one_line() {
    let out = gwo_keys()
        .args(["extract", "x.bvh", "--weight", "abc"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(
        String::from_utf8(out.stderr).unwrap(),
        "error: invalid value 'abc' for '--weight <L>': invalid float literal (see --help)\n"
    );
    let out = gwo_keys().arg("extract").output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(
        String::from_utf8(out.stderr).unwrap(),
        "error: the following required arguments were not provided: <INPUTS>... (see --help)\n"
    );
}

#[test]
fn reconstruct_rebuilds_the_clip_from_extracted_keys() {
    let dir = tempfile::tempdir().unwrap();
    let keys = dir.path().join("k.json");
    let recon = dir.path().join("r.bvh");
    let poses = dir.path().join("keys.bvh");
    let wave = fixture("wave.bvh");
    let w = wave.to_str().unwrap();
    gwo_keys()
        .args([
            "extract",
            w,
            "-o",
            keys.to_str().unwrap(),
            "--write-keys",
            poses.to_str().unwrap(),
            "--metric",
            "channels",
        ])
        .assert()
        .success();
    let report: Value = serde_json::from_slice(&std::fs::read(&keys).unwrap()).unwrap();
    let key_list: Vec<usize> = serde_json::from_value(report["keyframes"].clone()).unwrap();
    // The key-pose BVH holds exactly the key rows, in order.
    let original = gwo_keys::io::bvh::load(&wave).unwrap();
    let key_clip = gwo_keys::io::bvh::load(&poses).unwrap();
    assert_eq!(key_clip.motion.frames(), key_list.len());
    for (row, &k) in key_clip.motion.rows().zip(&key_list) {
        assert_eq!(row, original.motion.frame(k));
    }
    for interp in ["linear", "slerp"] {
        gwo_keys()
            .args([
                "reconstruct",
                w,
                "--keys",
                keys.to_str().unwrap(),
                "--interp",
                interp,
                "-o",
                recon.to_str().unwrap(),
            ])
            .assert()
            .success()
            .stdout("");
        let rebuilt = gwo_keys::io::bvh::load(&recon).unwrap();
        assert_eq!(rebuilt.motion.frames(), 300);
        assert_eq!(rebuilt.frame_time, original.frame_time);
        assert_eq!(
            rebuilt.skeleton.joints.len(),
            original.skeleton.joints.len()
        );
        for &k in &key_list {
            assert_eq!(
                rebuilt.motion.frame(k),
                original.motion.frame(k),
                "{interp}: key {k}"
            );
        }
        if interp == "linear" {
            // Its channel error is the report's E.
            let e = common::naive_error(&common::rows_of(&original.motion), &key_list);
            let mut d = 0.0;
            for (a, b) in original.motion.rows().zip(rebuilt.motion.rows()) {
                d += a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>();
            }
            assert!((d / 300.0 - e).abs() <= 1e-9 * e);
            assert!((report["error"].as_f64().unwrap() - e).abs() <= 1e-9 * e);
        }
    }
}

#[test]
fn reconstruct_rejects_keys_that_do_not_fit_the_clip() {
    let dir = tempfile::tempdir().unwrap();
    let keys = dir.path().join("k.json");
    std::fs::write(&keys, "[0, 5, 3, 299]").unwrap();
    let out = gwo_keys()
        .args([
            "reconstruct",
            fixture("wave.bvh").to_str().unwrap(),
            "--keys",
            keys.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.ends_with(
            "k.json: keyframes must be increasing frame indices from 0 to 299 (the clip's last frame)\n"
        ),
        "{err}"
    );
}

#[test]
fn info_gives_world_positions_of_a_frame() {
    let out = gwo_keys()
        .args([
            "info",
            "--json",
            "--frame",
            "0",
            fixture("root_only.bvh").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["positions"]["Prop"], serde_json::json!([0.0, 0.0, 0.0]));
    let out = gwo_keys()
        .args([
            "info",
            "--json",
            "--frame",
            "2",
            fixture("root_only.bvh").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["positions"]["Prop"], serde_json::json!([2.0, 1.0, 0.0]));
    gwo_keys()
        .args([
            "info",
            "--json",
            "--frame",
            "5",
            fixture("root_only.bvh").to_str().unwrap(),
        ])
        .assert()
        .code(2)
        .stderr("error: --frame must be below 5 (the clip's frame count), got 5\n");
}

#[test]
fn positions_metric_is_reported_and_its_gap_limit_is_named() {
    let path = fixture("wave.bvh");
    let v = extract_json(&[
        path.to_str().unwrap(),
        "--metric",
        "positions",
        "--max-gap",
        "12",
        "--method",
        "optimal",
    ]);
    assert_eq!(v["metric"], "positions");
    assert_eq!(v["max_gap"], 12);
    let keys: Vec<u64> = serde_json::from_value(v["keyframes"].clone()).unwrap();
    assert!(keys.windows(2).all(|w| w[1] - w[0] <= 12));
    let warnings = v["warnings"].as_array().unwrap();
    assert!(
        warnings
            .iter()
            .any(|w| w == "a gap between keys reached --max-gap 12; a larger gap may fit better"),
        "{warnings:?}"
    );
    // The channel metric, and the default (joint positions) without a count, report no gap.
    let c = extract_json(&[path.to_str().unwrap(), "--metric", "channels"]);
    assert_eq!(c["metric"], "channels");
    assert!(c.get("max_gap").is_none());
    let d = extract_json(&[path.to_str().unwrap()]);
    assert_eq!(d["metric"], "positions");
    assert!(d.get("max_gap").is_none());
}

#[test]
fn static_clip_under_the_positions_gap_limit_needs_the_fewest_keys_that_fit() {
    // Emax is 0, so only the key count and the gap limit matter: 20 frames, gaps <= 5.
    for method in ["gwo", "optimal", "pso", "ga"] {
        let v = extract_json(&[
            fixture("static.bvh").to_str().unwrap(),
            "--metric",
            "positions",
            "--max-gap",
            "5",
            "--method",
            method,
        ]);
        let keys: Vec<u64> = serde_json::from_value(v["keyframes"].clone()).unwrap();
        assert!(
            keys.windows(2).all(|w| w[1] - w[0] <= 5),
            "{method}: {keys:?}"
        );
        // Five keys is the least that fits; the exact solver must find it.
        if method == "optimal" {
            assert_eq!(keys.len(), 5, "{keys:?}");
        } else {
            assert!(keys.len() >= 5, "{method}: {keys:?}");
        }
        assert!(v["fitness"].as_f64().unwrap().is_finite());
    }
}

#[test]
fn positions_count_that_cannot_respect_the_gap_is_refused() {
    // Without --max-gap the band widens to hold the count; with one, it binds.
    gwo_keys()
        .args([
            "extract",
            fixture("wave.bvh").to_str().unwrap(),
            "--metric",
            "positions",
        ])
        .args(["--method", "optimal", "--count", "3"])
        .assert()
        .success();
    gwo_keys()
        .args([
            "extract",
            fixture("wave.bvh").to_str().unwrap(),
            "--metric",
            "positions",
        ])
        .args(["--method", "optimal", "--count", "3", "--max-gap", "64"])
        .assert()
        .code(2)
        .stderr(
            "error: --count must be between 6 and 300 for a clip of 300 frames \
             (no gap may exceed --max-gap 64), got 3\n",
        );
}

#[test]
fn exact_solver_on_a_long_clip_asks_for_a_gap_limit() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("long.bvh");
    let mut text = String::from(
        "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 1 Xposition\n}\nMOTION\nFrames: 20001\nFrame Time: 0.01\n",
    );
    for n in 0..20001 {
        text.push_str(&format!("{}\n", ((n as f64) * 0.01).sin()));
    }
    std::fs::write(&path, text).unwrap();
    let p = path.to_str().unwrap();
    gwo_keys()
        .args(["extract", p, "--method", "optimal", "--metric", "channels"])
        .assert()
        .code(2)
        .stderr(
            "error: the exact solver is O(N^2) and this clip has 20001 frames: give --max-gap G (the longest distance between keys, e.g. 1000) for an answer exact within it\n",
        );
    // The joint-position exact solver asks for it from 5000 frames.
    let out = gwo_keys()
        .args(["extract", p, "--method", "optimal"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("(at most 5000)"));
    let v = extract_json(&[
        p,
        "--method",
        "optimal",
        "--max-gap",
        "400",
        "--metric",
        "channels",
    ]);
    assert_eq!(v["max_gap"], 400);
    let keys: Vec<u64> = serde_json::from_value(v["keyframes"].clone()).unwrap();
    assert!(keys.windows(2).all(|w| w[1] - w[0] <= 400));
}

#[test]
fn range_locks_and_targets_from_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("r.svg");
    let path = fixture("wave.bvh");
    let out = gwo_keys()
        .args(["extract", path.to_str().unwrap()])
        .args(["--range", "40:200", "--lock", "77,150", "--ratio", "0.06"])
        .args(["--unwrap", "--plot", svg.to_str().unwrap()])
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let r: Value = serde_json::from_slice(&out).unwrap();
    let keys: Vec<u64> = r["keyframes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|k| k.as_u64().unwrap())
        .collect();
    // round(0.06 x 161 frames) = 10 keys, from 40 to 200, locks included.
    assert_eq!(keys.len(), 10, "{keys:?}");
    assert_eq!((keys[0], keys[9]), (40, 200));
    assert!(keys.contains(&77) && keys.contains(&150));
    assert_eq!(r["range"], serde_json::json!([40, 200]));
    assert_eq!(r["locks"], serde_json::json!([77, 150]));
    assert!(std::fs::read_to_string(&svg).unwrap().starts_with("<svg"));
    let out = gwo_keys()
        .args(["extract", path.to_str().unwrap(), "--method", "optimal"])
        .args(["--tolerance", "30", "--levels=20", "--metric", "channels"])
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let r: Value = serde_json::from_slice(&out).unwrap();
    assert!(r["max_error"].as_f64().unwrap() <= 30.0);
    assert_eq!(r["tolerance"], 30.0);
    assert_eq!(r["levels"].as_array().unwrap().len(), 19);
    assert!(r["knee"].as_u64().is_some());
}
