//! The glTF reader (`gwo_keys::io::gltf`) against hand-built documents evaluated naively, the shared real files, and malformed input.

mod common;

use std::path::Path;

use base64::Engine;
use glam::DVec3;
use gwo_keys::clip::kinematics::pose;
use gwo_keys::io::gltf;
use serde_json::{Value, json};

/// A document's binary buffer, built accessor by accessor.
#[derive(Default)]
struct Bin {
    bytes: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl Bin {
    /// Adds f32 values as an accessor of `kind`; returns its index.
    fn add(&mut self, kind: &str, values: &[f64]) -> usize {
        let width = match kind {
            "SCALAR" => 1,
            "VEC3" => 3,
            _ => 4,
        };
        let offset = self.bytes.len();
        for v in values {
            self.bytes.extend((*v as f32).to_le_bytes());
        }
        self.views
            .push(json!({"buffer": 0, "byteOffset": offset, "byteLength": values.len() * 4}));
        self.accessors.push(json!({
            "bufferView": self.views.len() - 1, "componentType": 5126,
            "count": values.len() / width, "type": kind
        }));
        self.accessors.len() - 1
    }

    fn data_uri(&self) -> String {
        format!(
            "data:application/octet-stream;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(&self.bytes)
        )
    }
}

/// What a value looks like once stored as f32, as the reader sees it.
fn f(v: f64) -> f64 {
    v as f32 as f64
}

// The chain: node 0 "tip" is listed before its parent, node 1 "base"; node 2
// is a non-joint child of the tip (its end site).
const BASE_T: [f64; 3] = [1.0, 2.0, 3.0];
const TIP_T: [f64; 3] = [0.0, 1.0, 0.0];
const END_T: [f64; 3] = [0.0, 0.5, 0.25];
// LINEAR rotation on the base, unevenly keyed.
const ROT_TIMES: [f64; 3] = [0.0, 0.3, 1.0];
// STEP translation on the tip, starting late.
const STEP_TIMES: [f64; 2] = [0.5, 0.8];
const STEP_VALUES: [[f64; 3]; 2] = [[0.0, 1.5, 0.0], [0.2, 2.0, -0.1]];
// CUBICSPLINE rotation on the tip.
const CUBIC_TIMES: [f64; 3] = [0.1, 0.45, 0.9];

fn unit(q: [f64; 4]) -> [f64; 4] {
    let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    q.map(|v| v / n)
}

fn rot_keys() -> Vec<[f64; 4]> {
    vec![
        unit([0.0, 0.0, 0.0, 1.0]),
        unit([0.3, -0.2, 0.5, 0.8]),
        // The far hemisphere: slerp must turn the short way.
        unit([-0.1, 0.6, -0.2, -0.7]),
    ]
}

/// Per key: in-tangent, value, out-tangent.
fn cubic_keys() -> Vec<[[f64; 4]; 3]> {
    vec![
        [[0.0; 4], unit([0.1, 0.0, 0.2, 0.97]), [0.4, 0.1, -0.3, 0.0]],
        [
            [0.2, -0.5, 0.1, 0.1],
            unit([-0.2, 0.3, 0.1, 0.9]),
            [0.3, 0.2, 0.0, -0.1],
        ],
        [[-0.1, 0.2, 0.4, 0.0], unit([0.5, 0.1, -0.3, 0.8]), [0.0; 4]],
    ]
}

fn chain_document(uri: Option<String>) -> (Value, Bin) {
    let mut bin = Bin::default();
    let rt = bin.add("SCALAR", &ROT_TIMES);
    let rv = bin.add("VEC4", &rot_keys().concat());
    let st = bin.add("SCALAR", &STEP_TIMES);
    let sv = bin.add("VEC3", &STEP_VALUES.concat());
    let ct = bin.add("SCALAR", &CUBIC_TIMES);
    let cv = bin.add(
        "VEC4",
        &cubic_keys()
            .iter()
            .flat_map(|k| k.concat())
            .collect::<Vec<_>>(),
    );
    let uri = uri.unwrap_or_else(|| bin.data_uri());
    let doc = json!({
        "asset": {"version": "2.0"},
        "nodes": [
            {"name": "tip", "translation": TIP_T, "children": [2]},
            {"name": "base", "translation": BASE_T, "children": [0]},
            {"name": "end", "translation": END_T}
        ],
        "animations": [{
            "name": "chain",
            "samplers": [
                {"input": rt, "output": rv, "interpolation": "LINEAR"},
                {"input": st, "output": sv, "interpolation": "STEP"},
                {"input": ct, "output": cv, "interpolation": "CUBICSPLINE"}
            ],
            "channels": [
                {"sampler": 0, "target": {"node": 1, "path": "rotation"}},
                {"sampler": 1, "target": {"node": 0, "path": "translation"}},
                {"sampler": 2, "target": {"node": 0, "path": "rotation"}}
            ]
        }],
        "accessors": bin.accessors,
        "bufferViews": bin.views,
        "buffers": [{"byteLength": bin.bytes.len(), "uri": uri}]
    });
    (doc, bin)
}

// Naive glTF evaluation, written apart from the reader: quaternions as
// [x, y, z, w] arrays, rotation matrices by the textbook formula.
fn qnorm(q: [f64; 4]) -> [f64; 4] {
    unit(q)
}

fn naive_slerp(a: [f64; 4], b: [f64; 4], s: f64) -> [f64; 4] {
    let mut d: f64 = (0..4).map(|i| a[i] * b[i]).sum();
    let b = if d < 0.0 {
        d = -d;
        b.map(|v| -v)
    } else {
        b
    };
    let th = d.min(1.0).acos();
    if th < 1e-9 {
        return qnorm([0, 1, 2, 3].map(|i| a[i] + (b[i] - a[i]) * s));
    }
    let (wa, wb) = (((1.0 - s) * th).sin() / th.sin(), (s * th).sin() / th.sin());
    qnorm([0, 1, 2, 3].map(|i| wa * a[i] + wb * b[i]))
}

fn matrix(q: [f64; 4]) -> [[f64; 3]; 3] {
    let [x, y, z, w] = q;
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - z * w),
            2.0 * (x * z + y * w),
        ],
        [
            2.0 * (x * y + z * w),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - x * w),
        ],
        [
            2.0 * (x * z - y * w),
            2.0 * (y * z + x * w),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ]
}

fn mul(a: [[f64; 3]; 3], b: [[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut m = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            m[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    m
}

fn apply(m: [[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| (0..3).map(|k| m[i][k] * v[k]).sum())
}

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn base_rotation(t: f64) -> [f64; 4] {
    let keys: Vec<[f64; 4]> = rot_keys().iter().map(|q| q.map(f)).collect();
    let times = ROT_TIMES.map(f);
    if t >= times[2] {
        return qnorm(keys[2]);
    }
    let k = if t < times[1] { 0 } else { 1 };
    naive_slerp(
        qnorm(keys[k]),
        qnorm(keys[k + 1]),
        (t - times[k]) / (times[k + 1] - times[k]),
    )
}

fn tip_translation(t: f64) -> [f64; 3] {
    let k = if t < f(STEP_TIMES[1]) { 0 } else { 1 };
    STEP_VALUES[k].map(f)
}

fn tip_rotation(t: f64) -> [f64; 4] {
    let keys: Vec<[[f64; 4]; 3]> = cubic_keys().iter().map(|k| k.map(|q| q.map(f))).collect();
    let times = CUBIC_TIMES.map(f);
    if t < times[0] {
        return qnorm(keys[0][1]);
    }
    if t >= times[2] {
        return qnorm(keys[2][1]);
    }
    let k = if t < times[1] { 0 } else { 1 };
    let dt = times[k + 1] - times[k];
    let s = (t - times[k]) / dt;
    let (p0, m0, p1, m1) = (keys[k][1], keys[k][2], keys[k + 1][1], keys[k + 1][0]);
    qnorm([0, 1, 2, 3].map(|i| {
        (2.0 * s.powi(3) - 3.0 * s * s + 1.0) * p0[i]
            + (s.powi(3) - 2.0 * s * s + s) * dt * m0[i]
            + (-2.0 * s.powi(3) + 3.0 * s * s) * p1[i]
            + (s.powi(3) - s * s) * dt * m1[i]
    }))
}

/// World points of base, tip and the tip's end at time `t`.
fn naive_points(t: f64) -> [[f64; 3]; 3] {
    let rb = matrix(base_rotation(t));
    let base = BASE_T.map(f);
    let tip_local = if t < f(STEP_TIMES[0]) {
        tip_translation(f(STEP_TIMES[0]))
    } else {
        tip_translation(t)
    };
    let tip = add(base, apply(rb, tip_local));
    let rt = mul(rb, matrix(tip_rotation(t)));
    let end = add(tip, apply(rt, END_T.map(f)));
    [base, tip, end]
}

fn check_chain(clip: &gwo_keys::clip::Clip, fps: f64) {
    let names: Vec<&str> = clip
        .skeleton
        .joints
        .iter()
        .map(|j| j.name.as_str())
        .collect();
    assert_eq!(names, ["base", "tip"], "parents first");
    assert_eq!(clip.skeleton.joints[1].end_site, Some(END_T.map(f)));
    assert!((clip.frame_time - 1.0 / fps).abs() < 1e-15);
    // 0 s to 1 s: every 1/fps, both ends included when they fall on a frame.
    assert_eq!(clip.motion.frames(), (fps + 1e-6).floor() as usize + 1);
    let mut worst = 0.0f64;
    for (n, row) in clip.motion.rows().enumerate() {
        let t = n as f64 * clip.frame_time;
        let p = pose(&clip.skeleton, row);
        for (got, want) in p.iter().zip(naive_points(t)) {
            worst = worst.max((*got - DVec3::from_array(want)).length());
        }
    }
    assert!(worst < 1e-9, "worst point error {worst}");
}

#[test]
fn chain_of_linear_step_and_cubic_samplers_matches_a_naive_evaluation() {
    let (doc, _) = chain_document(None);
    let bytes = serde_json::to_vec(&doc).unwrap();
    let path = Path::new("chain.gltf");
    let clip = gltf::parse(&bytes, path, None, None).unwrap();
    // Uneven keys: the default 30 fps, and the warning says why.
    assert!(
        clip.warnings
            .iter()
            .any(|w| w.contains("sampled at 30 fps, the default")),
        "{:?}",
        clip.warnings
    );
    check_chain(&clip, 30.0);
    assert_eq!(clip.unit, Some(gwo_keys::clip::units::Unit::Metre));
    check_chain(
        &gltf::parse(&bytes, path, Some("chain"), Some(7.0)).unwrap(),
        7.0,
    );
    check_chain(
        &gltf::parse(&bytes, path, Some("0"), Some(120.0)).unwrap(),
        120.0,
    );
    assert_eq!(
        gltf::animations(&bytes, path).unwrap(),
        vec![("chain".to_string(), 1.0f32 as f64, 3)]
    );
}

#[test]
fn external_buffer_and_glb_read_as_the_embedded_document() {
    let (doc, bin) = chain_document(None);
    let embedded = gltf::parse(
        &serde_json::to_vec(&doc).unwrap(),
        Path::new("c.gltf"),
        None,
        None,
    )
    .unwrap();
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("data")).unwrap();
    std::fs::write(dir.path().join("data/chain one.bin"), &bin.bytes).unwrap();
    let (doc, _) = chain_document(Some("data/chain%20one.bin".to_string()));
    let path = dir.path().join("c.gltf");
    let external = gltf::parse(&serde_json::to_vec(&doc).unwrap(), &path, None, None).unwrap();
    assert_eq!(external.motion, embedded.motion);
    assert_eq!(external.skeleton, embedded.skeleton);
    let glb = glb_of(&doc, &bin.bytes);
    let from_glb = gltf::parse(&glb, Path::new("c.glb"), None, None).unwrap();
    assert_eq!(from_glb.motion, embedded.motion);
    // A URI with a scheme is refused in one line.
    let (doc, _) = chain_document(Some("http://example.com/a.bin".to_string()));
    let e = gltf::parse(&serde_json::to_vec(&doc).unwrap(), &path, None, None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("uses the 'http:' scheme"), "{e}");
}

/// A GLB of `doc` whose buffer 0 is the BIN chunk.
fn glb_of(doc: &Value, bin: &[u8]) -> Vec<u8> {
    let mut doc = doc.clone();
    doc["buffers"][0].as_object_mut().unwrap().remove("uri");
    let mut json = serde_json::to_vec(&doc).unwrap();
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    let mut bin = bin.to_vec();
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let mut out = b"glTF".to_vec();
    out.extend(2u32.to_le_bytes());
    out.extend(((12 + 8 + json.len() + 8 + bin.len()) as u32).to_le_bytes());
    out.extend((json.len() as u32).to_le_bytes());
    out.extend(0x4E4F_534Au32.to_le_bytes());
    out.extend(&json);
    out.extend((bin.len() as u32).to_le_bytes());
    out.extend(0x004E_4942u32.to_le_bytes());
    out.extend(&bin);
    out
}

fn one_line_error(bytes: &[u8], path: &Path) -> String {
    let e = gltf::parse(bytes, path, None, None)
        .unwrap_err()
        .to_string();
    assert!(e.starts_with(&format!("{}: ", path.display())), "{e}");
    assert!(!e.contains('\n'), "{e}");
    e
}

#[test]
fn malformed_files_give_one_line_errors_naming_the_file() {
    let (doc, bin) = chain_document(None);
    let p = Path::new("bad.glb");
    let glb = glb_of(&doc, &bin.bytes);
    for cut in [0, 5, 11, 12, 19, 40, glb.len() - 1] {
        let e = one_line_error(&glb[..cut], p);
        assert!(
            e.contains("GLB container: truncated") || e.contains("not a glTF JSON document"),
            "{cut}: {e}"
        );
    }
    let e = one_line_error(b"{\"nodes\": [", Path::new("bad.gltf"));
    assert!(e.contains("not a glTF JSON document"), "{e}");

    let mut big = doc.clone();
    big["accessors"][1]["count"] = json!(4);
    let e = one_line_error(&serde_json::to_vec(&big).unwrap(), p);
    assert!(e.contains("accessor 1: 4 elements of 16 bytes"), "{e}");
    let mut huge = doc.clone();
    huge["accessors"][0]["count"] = json!(u64::MAX);
    one_line_error(&serde_json::to_vec(&huge).unwrap(), p);
    let mut missing = doc.clone();
    missing["animations"][0]["samplers"][0]["output"] = json!(99);
    let e = one_line_error(&serde_json::to_vec(&missing).unwrap(), p);
    assert!(e.contains("accessor 99 does not exist"), "{e}");

    let dir = tempfile::tempdir().unwrap();
    let (nofile, _) = chain_document(Some("gone.bin".to_string()));
    let e = one_line_error(
        &serde_json::to_vec(&nofile).unwrap(),
        &dir.path().join("a.gltf"),
    );
    assert!(
        e.contains("buffer 0 ('gone.bin')") && e.contains("no such file"),
        "{e}"
    );

    let mut cycle = doc.clone();
    cycle["nodes"][2]["children"] = json!([1]);
    let e = one_line_error(&serde_json::to_vec(&cycle).unwrap(), p);
    assert!(e.contains("cycle"), "{e}");
    let mut own = doc.clone();
    own["nodes"][1]["children"] = json!([0, 1]);
    assert!(one_line_error(&serde_json::to_vec(&own).unwrap(), p).contains("cycle"));
    let mut out = doc.clone();
    out["nodes"][0]["children"] = json!([7]);
    assert!(one_line_error(&serde_json::to_vec(&out).unwrap(), p).contains("child 7"));

    // NaN key times (stored as f32 bits) are refused.
    let mut nan_bin = bin.bytes.clone();
    nan_bin[4..8].copy_from_slice(&f32::NAN.to_le_bytes());
    let e = one_line_error(&glb_of(&doc, &nan_bin), p);
    assert!(e.contains("not a finite number"), "{e}");
    let e = gltf::parse(&glb, p, Some("nope"), None)
        .unwrap_err()
        .to_string();
    assert_eq!(e, "bad.glb: has no animation 'nope' (it has 0: chain)");
}

#[test]
fn every_shared_gltf_file_loads_its_first_animation() {
    let Some(dir) = common::shared_gltf("every_shared_gltf_file_loads_its_first_animation") else {
        return;
    };
    // file, joints, the first animation's name, frames.
    let expected = [
        ("ip_greenman.glb", 12, "0_pose", 4),
        ("khronos_box_animated.glb", 3, "animation 0", 0),
        ("khronos_fox.glb", 24, "Survey", 83),
        ("khronos_fox_blender_reexport.glb", 24, "Run", 28),
        ("quaternius_robot.glb", 43, "Robot_Dance", 81),
    ];
    for (file, joints, first, frames) in expected {
        let path = dir.join(file);
        let bytes = std::fs::read(&path).unwrap();
        let clip = gltf::parse(&bytes, &path, None, None).unwrap_or_else(|e| panic!("{e}"));
        let list = gltf::animations(&bytes, &path).unwrap();
        eprintln!(
            "{file}: {} joints, {} channels, {} frames at {:.3} fps; animations {:?}; warnings {:?}",
            clip.skeleton.joints.len(),
            clip.motion.channels(),
            clip.motion.frames(),
            1.0 / clip.frame_time,
            list,
            clip.warnings
        );
        assert_eq!(clip.skeleton.joints.len(), joints, "{file}");
        assert_eq!(list[0].0, first, "{file}");
        if frames > 0 {
            assert_eq!(clip.motion.frames(), frames, "{file}");
            assert!((1.0 / clip.frame_time - 24.0).abs() < 1e-3, "{file}");
        }
        assert!(clip.motion.values().iter().all(|v| v.is_finite()));
        for (k, j) in clip.skeleton.joints.iter().enumerate() {
            assert!(j.parent.is_none_or(|p| p < k), "{file}: parents first");
        }
    }
}

#[test]
fn shared_fox_animations_are_listed_with_their_durations() {
    let Some(dir) = common::shared_gltf("shared_fox_animations_are_listed_with_their_durations")
    else {
        return;
    };
    let path = dir.join("khronos_fox.glb");
    let bytes = std::fs::read(&path).unwrap();
    let list = gltf::animations(&bytes, &path).unwrap();
    let names: Vec<&str> = list.iter().map(|a| a.0.as_str()).collect();
    assert_eq!(names, ["Survey", "Walk", "Run"]);
    for ((_, seconds, channels), want) in list.iter().zip([3.4167, 0.7083, 1.1583]) {
        assert!((seconds - want).abs() < 1e-3, "{seconds}");
        assert_eq!(*channels, 21);
    }
    // Run has one 0.2 s gap: 30 fps, from 0 to 1.1583 s.
    let run = gltf::parse(&bytes, &path, Some("Run"), None).unwrap();
    assert!((run.frame_time - 1.0 / 30.0).abs() < 1e-12);
    assert_eq!(run.motion.frames(), 35);
    // BoxAnimated: the rotation starts at 1.25 s, the clip at 0.
    let boxed = dir.join("khronos_box_animated.glb");
    let b = std::fs::read(&boxed).unwrap();
    let clip = gltf::parse(&b, &boxed, None, None).unwrap();
    assert_eq!(clip.motion.frames(), 112);
}
