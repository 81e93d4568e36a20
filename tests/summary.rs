//! The lines `extract` prints for a person on a terminal: the keys and how
//! well they hold (checked against the report it writes), and, for keys
//! that hold loosely, the tolerance that would bound the worst joint with
//! at most how many keys (checked against a naive greedy of the same rule
//! and against the exact fewest). Run under `script`, which gives the
//! command a terminal; never printed without one, or with --quiet.

mod common;

use std::path::Path;
use std::process::Command;

use common::{fixture, naive_pose};
use gwo_keys::clip::Clip;
use gwo_keys::clip::motion::Motion;
use gwo_keys::io::bvh;
use serde_json::Value;

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_gwo-keys")
}

/// `args` run on a terminal (util-linux `script`); what the terminal showed.
fn on_terminal(dir: &Path, args: &[&str]) -> String {
    let line = std::iter::once(bin())
        .chain(args.iter().copied())
        .map(|a| format!("'{a}'"))
        .collect::<Vec<_>>()
        .join(" ");
    let typescript = dir.join("typescript");
    let out = Command::new("script")
        .args(["-q", "-e", "-c", &line])
        .arg(&typescript)
        .output()
        .expect("util-linux script runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    String::from_utf8_lossy(&out.stdout).replace("\r\n", "\n")
}

fn cm(v: f64) -> String {
    if v >= 100.0 {
        format!("{v:.0}")
    } else if v >= 10.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    }
}

/// The largest joint displacement over the interior frames of `i..j` rebuilt
/// by straight channel lines, by the naive kinematics.
fn naive_worst(clip: &Clip, poses: &[Vec<[f64; 3]>], i: usize, j: usize) -> f64 {
    let c = clip.motion.channels();
    let (a, b) = (clip.motion.frame(i), clip.motion.frame(j));
    let mut worst: f64 = 0.0;
    for (f, original) in poses.iter().enumerate().take(j).skip(i + 1) {
        let t = (f - i) as f64 / (j - i) as f64;
        let row: Vec<f64> = (0..c).map(|k| a[k] + t * (b[k] - a[k])).collect();
        let one = Clip {
            motion: Motion::from_rows(1, c, row),
            ..clip.clone()
        };
        for (p, q) in naive_pose(&one, 0).iter().zip(original) {
            let d = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt();
            worst = worst.max(d);
        }
    }
    worst
}

/// The greedy rule written out plainly: double the step while within,
/// then bisect between the last step within and the first beyond.
fn naive_greedy(clip: &Clip, tolerance: f64) -> Vec<usize> {
    let n = clip.motion.frames();
    let poses: Vec<Vec<[f64; 3]>> = (0..n).map(|f| naive_pose(clip, f)).collect();
    let within = |i: usize, j: usize| naive_worst(clip, &poses, i, j) <= tolerance;
    let mut keys = vec![0];
    let mut at = 0;
    while at < n - 1 {
        let (mut good, mut step, mut bad) = (at + 1, 1, None);
        while good < n - 1 {
            let probe = (at + 2 * step).min(n - 1);
            if within(at, probe) {
                good = probe;
                step *= 2;
            } else {
                bad = Some(probe);
                break;
            }
        }
        if let Some(mut bad) = bad {
            while bad - good > 1 {
                let mid = (good + bad) / 2;
                if within(at, mid) {
                    good = mid;
                } else {
                    bad = mid;
                }
            }
        }
        keys.push(good);
        at = good;
    }
    keys
}

#[test]
fn a_terminal_gets_the_keys_line_and_loose_keys_get_a_tolerance_with_its_cost() {
    let dir = tempfile::tempdir().unwrap();
    let clip_path = fixture("wave.bvh");
    let json = dir.path().join("wave.keys.json");
    let shown = on_terminal(
        dir.path(),
        &[
            "extract",
            clip_path.to_str().unwrap(),
            "-o",
            json.to_str().unwrap(),
        ],
    );
    let report: Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let worst = &report["position_max"];
    let height_cm = report["height_m"].as_f64().unwrap() * 100.0;
    let lines: Vec<&str> = shown.lines().collect();
    assert_eq!(lines.len(), 2, "{shown}");
    assert_eq!(
        lines[0],
        format!(
            "gwo-keys: wave.bvh: {} keys of {} frames ({:.1}%); joint RMSE {} cm, worst {} cm \
             ({} at frame {}); unit in (guessed), height {:.0} cm",
            report["count"],
            report["range_frames"],
            100.0 * report["compression"].as_f64().unwrap(),
            cm(report["position_rmse_cm"].as_f64().unwrap()),
            cm(worst["distance_cm"].as_f64().unwrap()),
            worst["joint"].as_str().unwrap(),
            worst["frame"],
            height_cm
        )
    );
    // The wave's worst joint is over a tenth of its 122 cm: the advice names
    // 3% of the height in whole cm, and the keys a greedy set within it takes.
    let share = worst["distance_cm"].as_f64().unwrap() / height_cm;
    assert!(share > 0.10, "{share}");
    let tolerance_cm = (0.03 * height_cm).round();
    assert_eq!(tolerance_cm, 4.0);
    let clip = bvh::load(&clip_path).unwrap();
    let greedy = naive_greedy(&clip, tolerance_cm / 2.54);
    assert_eq!(
        lines[1],
        format!(
            "gwo-keys: the worst joint is off by {:.0}% of the figure's height (over 10%): \
             --tolerance 4cm (3% of it) keeps every joint within that with at most {} keys \
             (a greedy bound; --method optimal gives the fewest)",
            100.0 * share,
            greedy.len()
        )
    );
    // A bound indeed: the exact fewest within 4 cm is no more, and the
    // greedy keys themselves hold every joint within 4 cm.
    let out = Command::new(bin())
        .arg("extract")
        .arg(&clip_path)
        .args(["--tolerance", "4cm", "--method", "optimal", "--stable"])
        .output()
        .unwrap();
    let exact: Value = serde_json::from_slice(&out.stdout).unwrap();
    let fewest = exact["count"].as_u64().unwrap() as usize;
    assert!(fewest <= greedy.len(), "{fewest} > {}", greedy.len());
    assert!(exact["max_error_cm"].as_f64().unwrap() <= 4.0 + 1e-9);
    let poses: Vec<Vec<[f64; 3]>> = (0..clip.motion.frames())
        .map(|f| naive_pose(&clip, f))
        .collect();
    for w in greedy.windows(2) {
        assert!(naive_worst(&clip, &poses, w[0], w[1]) * 2.54 <= 4.0 + 1e-9);
    }
}

#[test]
fn nothing_is_printed_without_a_terminal_or_with_quiet() {
    let dir = tempfile::tempdir().unwrap();
    let clip_path = fixture("wave.bvh");
    let quiet = on_terminal(
        dir.path(),
        &["extract", clip_path.to_str().unwrap(), "-q", "-o", "-"],
    );
    let lines: Vec<&str> = quiet.lines().collect();
    // Only the JSON, on the terminal's stdout.
    assert_eq!(lines.len(), 1, "{quiet}");
    assert!(lines[0].starts_with("{\"file\":"), "{quiet}");
    let piped = Command::new(bin())
        .arg("extract")
        .arg(&clip_path)
        .output()
        .unwrap();
    assert!(piped.status.success());
    assert_eq!(String::from_utf8_lossy(&piped.stderr), "");
    let report: Value = serde_json::from_slice(&piped.stdout).unwrap();
    assert_eq!(report["count"], 15);
}

#[test]
fn keys_that_hold_well_get_the_keys_line_alone() {
    let dir = tempfile::tempdir().unwrap();
    let clip_path = fixture("wave.bvh");
    let json = dir.path().join("tight.json");
    let shown = on_terminal(
        dir.path(),
        &[
            "extract",
            clip_path.to_str().unwrap(),
            "--tolerance",
            "2cm",
            "-o",
            json.to_str().unwrap(),
        ],
    );
    let report: Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    assert!(report["position_max"]["distance_cm"].as_f64().unwrap() <= 2.0 + 1e-9);
    let lines: Vec<&str> = shown.lines().collect();
    assert_eq!(lines.len(), 1, "{shown}");
    assert!(
        lines[0].starts_with(&format!(
            "gwo-keys: wave.bvh: {} keys of 300 frames",
            report["count"]
        )),
        "{shown}"
    );
}
