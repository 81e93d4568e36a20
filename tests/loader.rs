//! The loader against `bvh_anim` 0.4.0 on the cases where that crate falls
//! short (the reasons gwo-keys reads BVH itself), and the loading quirks that
//! real exports have.

mod common;

use common::fixture;
use gwo_keys::io::bvh;

fn read(name: &str) -> Vec<u8> {
    std::fs::read(fixture(name)).unwrap()
}

#[test]
fn root_without_end_site_keeps_its_joint() {
    let theirs = bvh_anim::from_bytes(&read("root_only.bvh")[..]).unwrap();
    assert_eq!(theirs.joints().count(), 0, "bvh_anim drops the joint");
    let ours = bvh::load(&fixture("root_only.bvh")).unwrap();
    assert_eq!(ours.skeleton.joints.len(), 1);
    assert_eq!(ours.motion.channels(), 3);
    assert_eq!(ours.motion.frame(2), &[2.0, 1.0, 0.0]);
}

#[test]
fn channel_count_mismatch_is_rejected() {
    assert!(
        bvh_anim::from_bytes(&read("bad/channels_count_mismatch.bvh")[..]).is_ok(),
        "bvh_anim accepts it"
    );
    let err = bvh::load(&fixture("bad/channels_count_mismatch.bvh")).unwrap_err();
    assert!(
        err.to_string()
            .ends_with("channels_count_mismatch.bvh:9: CHANNELS declares 7 channels but names 3")
    );
}

#[test]
fn nan_is_rejected() {
    let theirs = bvh_anim::from_bytes(&read("bad/nan_value.bvh")[..]).unwrap();
    assert!(
        theirs
            .frames()
            .any(|f| f.as_slice().iter().any(|v| v.is_nan())),
        "bvh_anim keeps NaN"
    );
    let err = bvh::load(&fixture("bad/nan_value.bvh")).unwrap_err();
    assert!(err.to_string().ends_with(
        "nan_value.bvh:20: value 'NaN' is not a finite number (column 5, Hips Xrotation)"
    ));
}

#[test]
fn one_extra_row_is_kept_with_a_warning() {
    assert!(
        bvh_anim::from_bytes(&read("extra_row.bvh")[..]).is_err(),
        "bvh_anim rejects it"
    );
    let clip = bvh::load(&fixture("extra_row.bvh")).unwrap();
    assert_eq!((clip.motion.frames(), clip.header_frames), (120, 119));
    assert_eq!(clip.warnings.len(), 1);
    let full = bvh::load(&fixture("piecewise_linear.bvh")).unwrap();
    assert_eq!(clip.motion, full.motion);
}

#[test]
fn motion_errors_carry_line_numbers() {
    let theirs = bvh_anim::from_bytes(&read("bad/short_row.bvh")[..])
        .unwrap_err()
        .to_string();
    assert!(!theirs.contains("20"), "bvh_anim names no line: {theirs}");
    let err = bvh::load(&fixture("bad/short_row.bvh")).unwrap_err();
    assert!(
        err.to_string()
            .ends_with("short_row.bvh:20: expected 9 values, found 8")
    );
}

#[test]
fn exporter_quirks_load_identically() {
    // Same motion written with CRLF, tabs, runs of spaces, `.0333333` and no final newline.
    let quirky = bvh::load(&fixture("crlf_tabs.bvh")).unwrap();
    let plain = bvh::load(&fixture("wave.bvh")).unwrap();
    assert_eq!(quirky.motion, plain.motion);
    assert_eq!(quirky.skeleton.joints.len(), plain.skeleton.joints.len());
    assert_eq!(quirky.frame_time, 0.0333333);
}

#[test]
fn six_channels_on_every_joint_and_per_joint_rotation_orders() {
    let clip = bvh::load(&fixture("six_channels.bvh")).unwrap();
    assert_eq!(clip.motion.channels(), 18);
    let orders: Vec<String> = (0..3).map(|j| clip.skeleton.rotation_order(j)).collect();
    assert_eq!(orders, ["ZXY", "XYZ", "YZX"]);
    assert_eq!(clip.skeleton.joints[2].first_column, 12);
}

/// A chain of `depth` joints below one root, optionally missing its last brace.
fn deep(depth: usize, closed: bool) -> String {
    let mut text = String::from("HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n");
    for i in 0..depth {
        text.push_str(&format!("JOINT j{i}\n{{\nOFFSET 0 1 0\n"));
    }
    text.push_str(&"}\n".repeat(depth));
    if closed {
        text.push_str("}\n");
    }
    text.push_str("MOTION\nFrames: 1\nFrame Time: 0.1\n0\n");
    text
}

#[test]
fn hundred_thousand_levels_neither_overflow_nor_hang() {
    let clip = bvh::parse(
        deep(100_000, true).as_bytes(),
        std::path::Path::new("deep.bvh"),
    )
    .unwrap();
    assert_eq!(clip.skeleton.joints.len(), 100_001);
    let err = bvh::parse(
        deep(100_000, false).as_bytes(),
        std::path::Path::new("deep.bvh"),
    )
    .unwrap_err();
    assert_eq!(
        err.to_string(),
        "deep.bvh:400006: MOTION inside joint 'r' opened at line 2 (missing '}')"
    );
}
