//! `gwo-keys compare`: the tables, the formats, determinism, and a golden
//! Markdown rendering on the fixtures.

mod common;

use assert_cmd::Command;
use common::{blessing, fixture};
use gwo_keys::io::bvh;
use gwo_keys::study::compare::{self, CompareConfig};
use gwo_keys::study::table;
use serde_json::Value;

const FILES: [&str; 3] = ["wave.bvh", "piecewise_linear.bvh", "six_channels.bvh"];

fn paths() -> Vec<String> {
    FILES
        .iter()
        .map(|f| fixture(f).to_string_lossy().into_owned())
        .collect()
}

fn run(args: &[&str]) -> std::process::Output {
    Command::cargo_bin("gwo-keys")
        .unwrap()
        .arg("compare")
        .args(paths())
        .args(["--seeds", "2"])
        .args(args)
        .output()
        .unwrap()
}

/// Removes every `elapsed_ms` (the only field that varies between runs).
fn strip_timing(v: &mut Value) {
    match v {
        Value::Object(map) => {
            map.remove("elapsed_ms");
            map.values_mut().for_each(strip_timing);
        }
        Value::Array(items) => items.iter_mut().for_each(strip_timing),
        _ => {}
    }
}

#[test]
fn markdown_has_the_three_tables() {
    let out = run(&[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    for heading in [
        "## Table 1",
        "## Table 2:",
        "## Table 2b:",
        "## Fitness of the optimizers",
        "## Cost of the optimizers",
    ] {
        assert!(text.contains(heading), "{heading} missing");
    }
    assert!(text.contains("| wave.bvh | 300 |"), "{text}");
    assert!(text.contains(
        "| file | K | exact min E | gwo | pso | ga | qpso | uniform | saliency | quaternion | distance-curve | simplify | cluster | decimate | salient |"
    ));
    // Readable in a wide terminal: thirteen methods, no line over 150 characters on these files.
    let widest = text.lines().map(|l| l.chars().count()).max().unwrap();
    assert!(widest <= 150, "a line of {widest} characters");
    // The four optimizers reach the optimum on every fixture: they tie, and
    // the tally says so; decimate finds it on the piecewise-linear clip too.
    assert!(
        text.contains(
            "Lowest excess (excluding optimal), files won: tie of gwo, pso, ga, qpso: 2; \
             tie of gwo, pso, ga, qpso, decimate: 1"
        ),
        "{text}"
    );
}

#[test]
fn plot_with_several_files_is_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("c.svg");
    let table = dir.path().join("t.md");
    let out = run(&[
        "--plot",
        svg.to_str().unwrap(),
        "-o",
        table.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(
        String::from_utf8_lossy(&out.stderr),
        "error: compare --plot takes a single input file\n"
    );
    assert!(!svg.exists() && !table.exists());
}

#[test]
fn stable_output_is_byte_identical_across_runs_and_threads() {
    let a = run(&["--stable", "--format", "json"]);
    let b = run(&["--stable", "--format", "json", "--threads", "1"]);
    assert!(a.status.success());
    assert_eq!(a.stdout, b.stdout);
    let text = run(&["--stable"]);
    assert!(!String::from_utf8_lossy(&text.stdout).contains("## Cost of the optimizers"));
}

#[test]
fn json_carries_every_number_and_is_deterministic() {
    let a = run(&["--format", "json"]);
    let b = run(&["--format", "json", "--threads", "1"]);
    let mut va: Value = serde_json::from_slice(&a.stdout).unwrap();
    let mut vb: Value = serde_json::from_slice(&b.stdout).unwrap();
    strip_timing(&mut va);
    strip_timing(&mut vb);
    assert_eq!(va, vb);
    let files = va["files"].as_array().unwrap();
    assert_eq!(files.len(), 3);
    let piecewise = &files[1];
    assert_eq!(piecewise["frames"], 120);
    let methods = piecewise["methods"].as_array().unwrap();
    assert_eq!(methods.len(), 13);
    for m in methods {
        let runs = m["runs"].as_array().unwrap();
        assert_eq!(
            runs.len(),
            if m["chooses_count"] == true { 2 } else { 1 },
            "{}",
            m["method"]
        );
        for r in runs {
            let (e, floor) = (
                r["error"].as_f64().unwrap(),
                r["optimal_error_at_count"].as_f64().unwrap(),
            );
            assert!(
                e >= floor * (1.0 - 1e-9) - 1e-12,
                "{}: {e} < {floor}",
                m["method"]
            );
            assert_eq!(
                r["count"].as_u64().unwrap() as usize,
                r["keyframes"].as_array().unwrap().len()
            );
        }
    }
    // The exact solver at K has zero excess.
    let optimal = methods.iter().find(|m| m["method"] == "optimal").unwrap();
    assert_eq!(optimal["runs"][0]["count"], piecewise["count"]);
    assert!(optimal["excess_percent"]["mean"].as_f64().unwrap().abs() < 1e-6);
}

#[test]
fn csv_has_one_row_per_file_and_method() {
    let out = run(&["--format", "csv", "--methods", "gwo,uniform,optimal"]);
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 1 + 3 * 3);
    assert!(lines[0].starts_with("file,frames,channels,gwo_count,"));
    let columns = lines[0].split(',').count();
    assert!(lines.iter().all(|l| l.split(',').count() == columns));
    assert!(lines[1].contains(",gwo,true,2,"), "{}", lines[1]);
}

#[test]
fn output_file_and_bad_method() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("table.md");
    let out = run(&["--methods", "uniform,optimal", "-o", path.to_str().unwrap()]);
    assert!(out.status.success());
    assert!(out.stdout.is_empty());
    assert!(
        std::fs::read_to_string(&path)
            .unwrap()
            .contains("## Table 2")
    );
    let out = run(&["--methods", "gwo,annealing"]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(
        String::from_utf8(out.stderr).unwrap(),
        "error: --methods: unknown method 'annealing' (choose from gwo, pso, ga, qpso, uniform, saliency, quaternion, distance-curve, simplify, cluster, decimate, salient, optimal)\n"
    );
}

#[test]
fn golden_markdown_on_fixtures() {
    // Paths relative to the crate root, so the golden text does not depend on where it lives.
    std::env::set_current_dir(env!("CARGO_MANIFEST_DIR")).unwrap();
    let clips: Vec<_> = FILES
        .iter()
        .map(|f| bvh::load(&std::path::Path::new("fixtures").join(f)).unwrap())
        .collect();
    let config = CompareConfig {
        seeds: 2,
        ..CompareConfig::new()
    };
    let text = table::markdown_with(&compare::compare(&clips, &config).unwrap(), false);
    let golden = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/compare.md");
    if blessing() {
        std::fs::write(&golden, &text).unwrap();
        return;
    }
    let expected = std::fs::read_to_string(&golden)
        .expect("tests/golden/compare.md (GWO_KEYS_BLESS=1 creates it)");
    assert!(
        expected == text,
        "compare output changed; GWO_KEYS_BLESS=1 rewrites tests/golden/compare.md\n{text}"
    );
}

#[test]
fn plot_shades_the_fastest_third_and_counts_every_method_s_keys_there() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("wave.svg");
    let json = Command::cargo_bin("gwo-keys")
        .unwrap()
        .arg("compare")
        .arg(fixture("wave.bvh"))
        .args(["--seeds", "2", "--format", "json", "--plot"])
        .arg(&svg)
        .output()
        .unwrap();
    assert!(
        json.status.success(),
        "{}",
        String::from_utf8_lossy(&json.stderr)
    );
    let v: Value = serde_json::from_slice(&json.stdout).unwrap();
    let fast = &v["fastest_third"];
    let (first, last) = (
        fast["first"].as_u64().unwrap() as usize,
        fast["last"].as_u64().unwrap() as usize,
    );
    // A third of wave.bvh's 300 frames.
    assert_eq!(last + 1 - first, 100);
    let methods = v["files"][0]["methods"].as_array().unwrap();
    assert_eq!(fast["methods"].as_array().unwrap().len(), methods.len());
    for (m, counted) in methods.iter().zip(fast["methods"].as_array().unwrap()) {
        assert_eq!(m["method"], counted["method"]);
        let runs = m["runs"].as_array().unwrap();
        let inside: f64 = runs
            .iter()
            .map(|r| {
                let keys = r["keyframes"].as_array().unwrap();
                keys.iter()
                    .filter(|k| (first..=last).contains(&(k.as_u64().unwrap() as usize)))
                    .count() as f64
            })
            .sum::<f64>()
            / runs.len() as f64;
        assert_eq!(
            counted["inside"].as_f64().unwrap(),
            inside,
            "{}",
            m["method"]
        );
    }
    let picture = std::fs::read_to_string(&svg).unwrap();
    assert!(picture.contains("shaded: its fastest third"), "title");
    assert!(picture.contains("fill=\"#FAD7A0\""), "no shading");
    let text = Command::cargo_bin("gwo-keys")
        .unwrap()
        .arg("compare")
        .arg(fixture("wave.bvh"))
        .args(["--seeds", "1", "--plot"])
        .arg(&svg)
        .output()
        .unwrap();
    let text = String::from_utf8(text.stdout).unwrap();
    assert!(
        text.contains("## Keys in the fastest third (Figure 2)"),
        "{text}"
    );
    assert!(text.contains("\n| optimal | "), "{text}");
}
