//! Continuous Euler angles, the default preparation: every pose unchanged
//! frame by frame (on every real clip and on generated gimbal flips), no
//! step over 180 degrees left, and rebuilt BVH written with them.

mod common;

use assert_cmd::Command;
use common::shared_mocap;
use glam::{DQuat, EulerRot};
use gwo_keys::clip::Clip;
use gwo_keys::clip::euler::{continuous, count_wraps};
use gwo_keys::clip::kinematics;
use gwo_keys::clip::motion::Motion;
use gwo_keys::clip::skeleton::Skeleton;
use gwo_keys::io::bvh;

/// The largest distance between the poses of two motions, frame by frame,
/// relative to the largest coordinate.
fn pose_difference(skeleton: &Skeleton, a: &Motion, b: &Motion) -> f64 {
    let mut worst: f64 = 0.0;
    let mut scale: f64 = 1.0;
    for n in 0..a.frames() {
        let (pa, pb) = (
            kinematics::pose(skeleton, a.frame(n)),
            kinematics::pose(skeleton, b.frame(n)),
        );
        for (p, q) in pa.iter().zip(&pb) {
            worst = worst.max(p.distance(*q));
            scale = scale.max(p.abs().max_element());
        }
    }
    worst / scale
}

/// The largest step between neighbouring frames over all rotation channels.
fn largest_step(skeleton: &Skeleton, m: &Motion) -> f64 {
    let mut worst: f64 = 0.0;
    for joint in &skeleton.joints {
        for (k, c) in joint.channels.iter().enumerate() {
            if c.is_rotation() {
                let col = joint.first_column + k;
                for n in 1..m.frames() {
                    worst = worst.max((m.frame(n)[col] - m.frame(n - 1)[col]).abs());
                }
            }
        }
    }
    worst
}

/// A clip of one joint (ZXY) turning smoothly through gimbal lock: its X
/// angle runs from 40 to 140 degrees while Z and Y turn, written as an
/// exporter writes it, with X folded into [-90, 90] (so Z and Y flip by 180
/// where X passes 90) and every angle into (-180, 180].
fn gimbal_clip() -> Clip {
    let skeleton = common::two_joint_skeleton("Arm", [0.0, 20.0, 0.0], [15.0, 0.0, 5.0]);
    let frames = 120;
    let mut values = Vec::new();
    for n in 0..frames {
        let t = n as f64 / (frames - 1) as f64;
        let (z, x, y) = (
            (10.0 + 200.0 * t).to_radians(),
            (40.0 + 100.0 * t).to_radians(),
            (-30.0 + 90.0 * t).to_radians(),
        );
        let q = DQuat::from_euler(EulerRot::ZXY, z, x, y);
        let (a, b, c) = q.to_euler(EulerRot::ZXY);
        values.extend([0.0, 90.0, 0.0, 5.0, -3.0, 170.0 + 20.0 * t]);
        values.extend([a.to_degrees(), b.to_degrees(), c.to_degrees()]);
    }
    // The root's Y angle passes 180 too: a plain wrap.
    for n in 0..frames {
        let v = &mut values[n * 9 + 5];
        if *v > 180.0 {
            *v -= 360.0;
        }
    }
    Clip {
        path: "gimbal.bvh".into(),
        skeleton,
        motion: Motion::from_rows(frames, 9, values),
        frame_time: 1.0 / 30.0,
        header_frames: frames as u64,
        warnings: Vec::new(),
        unit: None,
    }
}

#[test]
fn gimbal_flips_and_wraps_become_smooth_with_every_pose_kept() {
    let clip = gimbal_clip();
    let n = clip.motion.frames();
    let raw_step = largest_step(&clip.skeleton, &clip.motion);
    assert!(raw_step > 150.0, "the generated clip flips: {raw_step}");
    let (smooth, changed) = continuous(&clip.motion, &clip.skeleton);
    let smooth = smooth.unwrap();
    assert!(changed.iter().any(|&c| c));
    assert!(pose_difference(&clip.skeleton, &clip.motion, &smooth) < 1e-12);
    // The true per-frame turn is at most about 2 degrees per angle.
    let step = largest_step(&clip.skeleton, &smooth);
    assert!(step < 5.0, "largest step {step}");
    assert_eq!(count_wraps(&smooth, &clip.skeleton, 0, n - 1), 0);
}

#[test]
fn every_real_clip_keeps_every_pose_and_loses_every_wrap() {
    let Some(dir) = shared_mocap("every_real_clip_keeps_every_pose_and_loses_every_wrap") else {
        return;
    };
    for path in common::bvh_files(&dir) {
        let clip = bvh::load(&path).unwrap();
        let name = path.file_name().unwrap().to_string_lossy();
        let n = clip.motion.frames();
        let (smooth, changed) = continuous(&clip.motion, &clip.skeleton);
        let wraps = count_wraps(&clip.motion, &clip.skeleton, 0, n - 1);
        let Some(smooth) = smooth else {
            assert_eq!(wraps, 0, "{name}: wraps left as they were");
            continue;
        };
        assert!(changed.iter().any(|&c| c), "{name}");
        let d = pose_difference(&clip.skeleton, &clip.motion, &smooth);
        assert!(
            d < 1e-12,
            "{name}: poses moved by {d:e} of the largest coordinate"
        );
        assert_eq!(count_wraps(&smooth, &clip.skeleton, 0, n - 1), 0, "{name}");
        assert!(largest_step(&clip.skeleton, &smooth) <= 180.0, "{name}");
    }
}

#[test]
fn rebuilt_bvh_has_continuous_angles_unless_asked_for_raw_ones() {
    let dir = tempfile::tempdir().unwrap();
    let clip = gimbal_clip();
    let source = dir.path().join("gimbal.bvh");
    std::fs::write(
        &source,
        bvh::to_bvh_string(&clip.skeleton, &clip.motion, clip.frame_time),
    )
    .unwrap();
    let keys = dir.path().join("k.json");
    std::fs::write(&keys, "[0, 40, 80, 119]").unwrap();
    let rebuild = |extra: &[&str]| {
        let out = dir.path().join("r.bvh");
        Command::cargo_bin("gwo-keys")
            .unwrap()
            .args(["reconstruct"])
            .arg(&source)
            .arg("--keys")
            .arg(&keys)
            .arg("-o")
            .arg(&out)
            .args(extra)
            .assert()
            .success();
        bvh::load(&out).unwrap()
    };
    let n = clip.motion.frames();
    let smooth = rebuild(&[]);
    assert_eq!(count_wraps(&smooth.motion, &smooth.skeleton, 0, n - 1), 0);
    // From the file's angles the rebuild sweeps the long way round between
    // keys: a spin that is not in the motion.
    let raw = rebuild(&["--raw-angles"]);
    let (e_smooth, e_raw) = (
        gwo_keys::cost::interpolate::position_error(&clip.motion, &smooth.motion, &clip.skeleton),
        gwo_keys::cost::interpolate::position_error(&clip.motion, &raw.motion, &clip.skeleton),
    );
    assert!(
        e_raw.max > 5.0 * e_smooth.max,
        "raw {} vs continuous {}",
        e_raw.max,
        e_smooth.max
    );
    // The continuous rebuild passes through the same key poses.
    for &k in &[0usize, 40, 80, 119] {
        let (a, b) = (
            kinematics::pose(&clip.skeleton, clip.motion.frame(k)),
            kinematics::pose(&smooth.skeleton, smooth.motion.frame(k)),
        );
        for (p, q) in a.iter().zip(&b) {
            assert!(p.distance(*q) < 1e-9, "key {k}");
        }
    }
}
