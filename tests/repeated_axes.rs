//! Joints that name a rotation axis more than once (`fixtures/repeated_axes.bvh`:
//! a pre-rotation written as three more channels, `ZXZ`, two channels about
//! one axis, four rotation channels): every subcommand runs on them, and
//! continuous angles, reports and rebuilds agree with naive forward
//! kinematics by rotation matrices.

mod common;

use assert_cmd::Command;
use common::{fixture, naive_pose};
use gwo_keys::clip::Clip;
use gwo_keys::clip::euler::{continuous, count_wraps};
use gwo_keys::io::bvh;
use serde_json::Value;

fn gwo_keys() -> Command {
    Command::cargo_bin("gwo-keys").unwrap()
}

fn s(p: &std::path::Path) -> &str {
    p.to_str().unwrap()
}

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt()
}

/// Runs gwo-keys with `args`; it must exit 0 with nothing on stderr but warnings.
fn run_ok(args: &[&str]) -> Vec<u8> {
    let out = gwo_keys().args(args).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{args:?}: {:?}\n{stderr}", out.status);
    assert!(
        stderr.lines().all(|l| l.starts_with("warning: ")),
        "{args:?}: {stderr}"
    );
    out.stdout
}

/// Regression: every subcommand but `--raw-angles` panicked (exit 101) in
/// the continuous-angle code on a joint with more than three rotation channels.
#[test]
fn every_subcommand_runs_on_repeated_axes() {
    let clip = fixture("repeated_axes.bvh");
    let dir = tempfile::tempdir().unwrap();
    let out = |name: &str| dir.path().join(name);
    let report = out("keys.json");
    let extracts: [&[&str]; 8] = [
        &[],
        &["--per-channel"],
        &["--interp", "cubic"],
        &["--interp", "slerp"],
        &["--metric", "channels"],
        &["--method", "optimal"],
        &["--tolerance", "1cm"],
        &["--raw-angles"],
    ];
    for flags in extracts {
        let mut args = vec!["extract", s(&clip), "-o", s(&report)];
        args.extend(flags);
        run_ok(&args);
        let v: Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
        assert_eq!(v["frames"], 90, "{flags:?}");
        assert!(v["error"].as_f64().unwrap().is_finite(), "{flags:?}");
    }
    run_ok(&["extract", s(&clip), "-o", s(&report)]);
    let keys = s(&report);
    let clip = s(&clip);
    let (bvh, svg, glb, gltf, html) = (
        out("r.bvh"),
        out("p.svg"),
        out("k.glb"),
        out("a.gltf"),
        out("v.html"),
    );
    run_ok(&["reconstruct", clip, "--keys", keys, "-o", s(&bvh)]);
    let scored: Value = serde_json::from_slice(&run_ok(&["score", clip, "--keys", keys])).unwrap();
    assert_eq!(scored["frames"], 90);
    run_ok(&["plot", clip, "--keys", keys, "-o", s(&svg)]);
    run_ok(&["export", clip, "--keys", keys, "-o", s(&glb)]);
    run_ok(&["export", clip, "--all-frames", "-o", s(&gltf)]);
    run_ok(&["extract", clip, "--gltf", s(&glb), "-o", keys]);
    run_ok(&["view", clip, "-q", "-o", s(&html)]);
    run_ok(&["view", clip, "-q", "--keys", keys, "-o", s(&html)]);
    let info = String::from_utf8(run_ok(&["info", clip])).unwrap();
    assert!(
        info.contains("XX x1, YXYZ x1, ZXY x1, ZXZ x1, ZYXZYX x1"),
        "{info}"
    );
    run_ok(&["compare", clip]);
    for file in [&bvh, &svg, &glb, &gltf, &html] {
        assert!(std::fs::metadata(file).unwrap().len() > 0, "{file:?}");
    }
    bvh::load(&bvh).unwrap();
}

/// Continuous angles undo the fixture's wraps on every kind of joint and
/// leave every pose where the file's own angles put it.
#[test]
fn continuous_angles_keep_the_poses_of_repeated_axes() {
    let clip = bvh::load(&fixture("repeated_axes.bvh")).unwrap();
    let (m, sk) = (&clip.motion, &clip.skeleton);
    assert_eq!(count_wraps(m, sk, 0, m.frames() - 1), 4);
    let (fixed, _) = continuous(m, sk);
    let fixed = clip.with_motion(fixed.expect("the fixture has wraps to undo"));
    assert_eq!(count_wraps(&fixed.motion, sk, 0, m.frames() - 1), 0);
    for n in 0..m.frames() {
        for (a, b) in naive_pose(&clip, n).iter().zip(naive_pose(&fixed, n)) {
            assert!(distance(*a, b) < 1e-9, "frame {n}: {a:?} vs {b:?}");
        }
    }
}

/// The largest point distance between two clips' naive poses, with its
/// frame, and the mean over frames of the summed squared distances.
fn naive_difference(a: &Clip, b: &Clip) -> (f64, usize, f64) {
    let (mut most, mut at, mut total) = (0.0f64, 0, 0.0);
    for n in 0..a.motion.frames() {
        for (p, q) in naive_pose(a, n).iter().zip(naive_pose(b, n)) {
            let d = distance(*p, q);
            total += d * d;
            if d > most {
                (most, at) = (d, n);
            }
        }
    }
    (most, at, total / a.motion.frames() as f64)
}

/// What `extract` reports of its keys (the joint error and the largest
/// point distance) is what naive kinematics measures between the clip and
/// what `reconstruct` rebuilds from the report, for each interpolation.
#[test]
fn reports_match_naive_kinematics_of_the_rebuild() {
    let path = fixture("repeated_axes.bvh");
    let clip = bvh::load(&path).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let (report, rebuilt) = (dir.path().join("keys.json"), dir.path().join("r.bvh"));
    for (interp, per_channel) in [
        ("linear", false),
        ("slerp", false),
        ("cubic", false),
        ("linear", true),
    ] {
        let mut args = vec!["extract", s(&path), "--interp", interp, "-o", s(&report)];
        if per_channel {
            // A budget, so that the rebuild is not every frame.
            args.extend(["--per-channel", "--ratio", "0.2"]);
        }
        run_ok(&args);
        let v: Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
        run_ok(&[
            "reconstruct",
            s(&path),
            "--keys",
            s(&report),
            "--interp",
            interp,
            "-o",
            s(&rebuilt),
        ]);
        let back = bvh::load(&rebuilt).unwrap();
        let (most, at, mean) = naive_difference(&clip, &back);
        let what = format!("{interp} per_channel={per_channel}");
        let reported = v["position_max"]["distance"].as_f64().unwrap();
        assert!(most > 0.1, "{what}: {most}");
        assert!(
            (most - reported).abs() <= 1e-9 * most,
            "{what}: {most} vs {reported}"
        );
        assert_eq!(v["position_max"]["frame"], at, "{what}");
        let rmse = v["position_rmse"].as_f64().unwrap();
        let points = naive_pose(&clip, 0).len() as f64;
        let naive_rmse = (mean / points).sqrt();
        assert!(
            (rmse - naive_rmse).abs() <= 1e-9 * rmse,
            "{what}: {rmse} vs {naive_rmse}"
        );
        if !per_channel {
            // The whole-pose keys are rebuilt as they were.
            for k in v["keyframes"].as_array().unwrap() {
                let k = k.as_u64().unwrap() as usize;
                for (a, b) in naive_pose(&clip, k).iter().zip(naive_pose(&back, k)) {
                    assert!(distance(*a, b) < 1e-9, "{what} key {k}");
                }
            }
        }
    }
}
