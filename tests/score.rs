//! CI regression use: `--stable` reports that compare byte for byte, and
//! `gwo-keys score`, which measures stored keys and holds them to thresholds.

mod common;

use assert_cmd::Command;
use common::fixture;
use serde_json::Value;

fn gwo_keys() -> Command {
    Command::cargo_bin("gwo-keys").expect("binary built")
}

#[test]
fn stable_reports_are_byte_identical_and_carry_no_timing() {
    let p = fixture("wave.bvh");
    let run = |threads: &str| {
        gwo_keys()
            .args([
                "--threads",
                threads,
                "extract",
                p.to_str().unwrap(),
                "--stable",
            ])
            .args(["--metric", "positions"])
            .output()
            .unwrap()
            .stdout
    };
    let (a, b) = (run("1"), run("2"));
    assert_eq!(a, b);
    let v: Value = serde_json::from_slice(&a).unwrap();
    assert!(v.get("elapsed_ms").is_none());
    // Without --stable the timing is there.
    let v: Value = serde_json::from_slice(
        &gwo_keys()
            .args(["extract", p.to_str().unwrap()])
            .output()
            .unwrap()
            .stdout,
    )
    .unwrap();
    assert!(v["elapsed_ms"].as_f64().unwrap() >= 0.0);
}

#[test]
fn score_reproduces_the_extract_report_of_the_same_keys() {
    let dir = tempfile::tempdir().unwrap();
    let keys = dir.path().join("k.json");
    let p = fixture("wave.bvh");
    for metric in ["channels", "positions"] {
        gwo_keys()
            .args([
                "extract",
                p.to_str().unwrap(),
                "--metric",
                metric,
                "--stable",
                "-o",
            ])
            .arg(&keys)
            .assert()
            .success();
        let extracted: Value = serde_json::from_slice(&std::fs::read(&keys).unwrap()).unwrap();
        let out = gwo_keys()
            .args(["score", p.to_str().unwrap(), "--metric", metric, "--keys"])
            .arg(&keys)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let scored: Value = serde_json::from_slice(&out.stdout).unwrap();
        for field in [
            "keyframes",
            "count",
            "compression",
            "error",
            "error_max",
            "fitness",
            "position_rmse",
            "position_max",
            "max_error",
            "metric",
        ] {
            assert_eq!(scored[field], extracted[field], "{metric}: {field}");
        }
        assert_eq!(scored["method"], "stored");
    }
}

#[test]
fn score_fails_with_one_line_when_a_threshold_is_exceeded() {
    let dir = tempfile::tempdir().unwrap();
    let keys = dir.path().join("k.json");
    let p = fixture("wave.bvh");
    gwo_keys()
        .args(["extract", p.to_str().unwrap(), "-o"])
        .arg(&keys)
        .assert()
        .success();
    let report: Value = serde_json::from_slice(&std::fs::read(&keys).unwrap()).unwrap();
    let rmse = report["position_rmse"].as_f64().unwrap();
    let worst = report["position_max"]["distance"].as_f64().unwrap();
    let score = |limits: &[String]| {
        gwo_keys()
            .args(["score", p.to_str().unwrap(), "--keys"])
            .arg(&keys)
            .args(limits)
            .output()
            .unwrap()
    };
    let within = score(&[
        "--max-rmse".into(),
        format!("{}", rmse * 1.01),
        "--max-error".into(),
        format!("{}", worst * 1.01),
    ]);
    assert_eq!(within.status.code(), Some(0));
    assert!(within.stderr.is_empty());
    let over = score(&["--max-rmse".into(), format!("{}", rmse * 0.5)]);
    assert_eq!(over.status.code(), Some(4));
    let why = String::from_utf8(over.stderr).unwrap();
    assert_eq!(why.lines().count(), 1, "{why}");
    assert!(
        why.starts_with("gwo-keys: over threshold: ") && why.contains("joint RMSE"),
        "{why}"
    );
    // The report is still written, for the CI log.
    let v: Value = serde_json::from_slice(&over.stdout).unwrap();
    assert_eq!(v["position_rmse"], report["position_rmse"]);
}

/// Every report carries its schema version after `version`; stored keys of a newer
/// schema are refused in one line naming the file, and a report of the
/// version before the field (none) still scores.
#[test]
fn reports_carry_their_schema_and_a_newer_one_is_refused() {
    let clip = fixture("wave.bvh");
    let dir = tempfile::tempdir().unwrap();
    let out = gwo_keys()
        .args(["extract", clip.to_str().unwrap(), "--stable"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.starts_with("{\"file\":"), "{text}");
    assert!(
        text.contains("\"version\":\"0.1.0\",\"schema\":1}"),
        "{text}"
    );
    let mut report: Value = serde_json::from_str(&text).unwrap();
    let score = |report: &Value| {
        let keys = dir.path().join("keys.json");
        std::fs::write(&keys, report.to_string()).unwrap();
        gwo_keys()
            .args(["score", clip.to_str().unwrap(), "--keys"])
            .arg(&keys)
            .output()
            .unwrap()
    };
    report["schema"] = Value::from(2);
    let refused = score(&report);
    assert_eq!(refused.status.code(), Some(2));
    let err = String::from_utf8(refused.stderr).unwrap();
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("keys.json") && err.contains("schema 2: written by a newer gwo-keys"),
        "{err}"
    );
    report.as_object_mut().unwrap().remove("schema");
    let scored = score(&report);
    assert!(scored.status.success(), "{scored:?}");
    let scored: Value = serde_json::from_slice(&scored.stdout).unwrap();
    assert_eq!(scored["schema"], 1);
    assert_eq!(scored["keyframes"], report["keyframes"]);
}
