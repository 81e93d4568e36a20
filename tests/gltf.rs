//! glTF export without any client: the written `.glb` is read back by hand
//! (chunks, accessors, nodes, animation) and its poses rebuilt with an
//! independent forward kinematics over the document's nodes, which must
//! agree with the clip's own at every exported frame. Also `.gltf` against
//! `.glb`, names, `extract --gltf`, and bad input.

mod common;

use std::path::{Path, PathBuf};

use assert_cmd::Command;
use base64::Engine;
use common::{bvh_files, fixture, shared_mocap};
use glam::{DQuat, DVec3};
use serde_json::Value;

fn gwo_keys() -> Command {
    Command::cargo_bin("gwo-keys").expect("binary built")
}

/// Runs `gwo-keys args`, which must succeed; returns its stdout as JSON.
fn run_json(args: &[&str]) -> Value {
    let out = gwo_keys().args(args).output().expect("runs");
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is JSON")
}

/// Runs `gwo-keys args`, which must succeed.
fn run_ok(args: &[&str]) {
    let out = gwo_keys().args(args).output().expect("runs");
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// A `.glb` taken apart: its JSON and its BIN chunk.
struct Glb {
    json: Value,
    bin: Vec<u8>,
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(b[at..at + 4].try_into().unwrap())
}

/// Reads a `.glb`, checking the container as the glTF 2.0 specification lays it out.
fn read_glb(path: &Path) -> Glb {
    let b = std::fs::read(path).expect("glb written");
    assert_eq!(&b[..4], b"glTF");
    assert_eq!(u32_at(&b, 4), 2, "container version");
    assert_eq!(u32_at(&b, 8) as usize, b.len(), "total length");
    let json_len = u32_at(&b, 12) as usize;
    assert_eq!(u32_at(&b, 16), 0x4E4F_534A, "first chunk is JSON");
    assert_eq!(json_len % 4, 0, "JSON chunk padded to 4 bytes");
    let json: Value = serde_json::from_slice(&b[20..20 + json_len]).expect("JSON chunk parses");
    let at = 20 + json_len;
    let bin_len = u32_at(&b, at) as usize;
    assert_eq!(u32_at(&b, at + 4), 0x004E_4942, "second chunk is BIN");
    assert_eq!(bin_len % 4, 0, "BIN chunk padded to 4 bytes");
    assert_eq!(at + 8 + bin_len, b.len(), "nothing after the BIN chunk");
    let bin = b[at + 8..].to_vec();
    assert_eq!(
        json["buffers"][0]["byteLength"].as_u64(),
        Some(bin_len as u64)
    );
    assert!(json["buffers"][0].get("uri").is_none());
    Glb { json, bin }
}

impl Glb {
    /// The floats of accessor `a`, one Vec per element.
    fn floats(&self, a: usize) -> Vec<Vec<f64>> {
        let acc = &self.json["accessors"][a];
        assert_eq!(acc["componentType"], 5126, "float accessor");
        let width = match acc["type"].as_str().unwrap() {
            "SCALAR" => 1,
            "VEC3" => 3,
            "VEC4" => 4,
            "MAT4" => 16,
            t => panic!("unexpected accessor type {t}"),
        };
        let view = &self.json["bufferViews"][acc["bufferView"].as_u64().unwrap() as usize];
        let start = view["byteOffset"].as_u64().unwrap_or(0) as usize
            + acc["byteOffset"].as_u64().unwrap_or(0) as usize;
        assert_eq!(start % 4, 0, "aligned");
        let count = acc["count"].as_u64().unwrap() as usize;
        assert!(count * width * 4 <= view["byteLength"].as_u64().unwrap() as usize);
        (0..count)
            .map(|i| {
                (0..width)
                    .map(|k| {
                        let at = start + (i * width + k) * 4;
                        f64::from(f32::from_le_bytes(self.bin[at..at + 4].try_into().unwrap()))
                    })
                    .collect()
            })
            .collect()
    }
}

/// World positions of every node at each input time of the animation,
/// from the document alone: each node's rest TRS, overridden by the
/// animation's output at that time, composed down the hierarchy.
fn document_poses(g: &Glb) -> (Vec<f64>, Vec<Vec<DVec3>>) {
    let nodes = g.json["nodes"].as_array().unwrap();
    let anim = &g.json["animations"][0];
    let samplers = anim["samplers"].as_array().unwrap();
    let input = samplers[0]["input"].as_u64().unwrap() as usize;
    let times: Vec<f64> = g.floats(input).into_iter().map(|v| v[0]).collect();
    let acc = &g.json["accessors"][input];
    // As f32: serde_json's parser (without float_roundtrip) may miss the
    // written f64 by an ulp; the stored values are f32 anyway.
    let f32_of = |v: &Value| v.as_f64().map(|x| x as f32);
    assert_eq!(f32_of(&acc["min"][0]), Some(times[0] as f32));
    assert_eq!(f32_of(&acc["max"][0]), Some(times[times.len() - 1] as f32));
    let mut rotation: Vec<Option<Vec<Vec<f64>>>> = vec![None; nodes.len()];
    let mut translation: Vec<Option<Vec<Vec<f64>>>> = vec![None; nodes.len()];
    for ch in anim["channels"].as_array().unwrap() {
        let sampler = &samplers[ch["sampler"].as_u64().unwrap() as usize];
        assert_eq!(sampler["interpolation"], "LINEAR");
        assert_eq!(sampler["input"].as_u64().unwrap() as usize, input);
        let out = g.floats(sampler["output"].as_u64().unwrap() as usize);
        assert_eq!(out.len(), times.len(), "one output per input time");
        let node = ch["target"]["node"].as_u64().unwrap() as usize;
        match ch["target"]["path"].as_str().unwrap() {
            "rotation" => rotation[node] = Some(out),
            "translation" => translation[node] = Some(out),
            p => panic!("unexpected path {p}"),
        }
    }
    let mut parent = vec![None; nodes.len()];
    for (i, n) in nodes.iter().enumerate() {
        for c in n["children"].as_array().into_iter().flatten() {
            parent[c.as_u64().unwrap() as usize] = Some(i);
        }
    }
    let vec3 = |v: &Value| {
        DVec3::new(
            v[0].as_f64().unwrap(),
            v[1].as_f64().unwrap(),
            v[2].as_f64().unwrap(),
        )
    };
    let poses = (0..times.len())
        .map(|k| {
            let mut world: Vec<Option<(DQuat, DVec3)>> = vec![None; nodes.len()];
            fn place(
                i: usize,
                world: &mut Vec<Option<(DQuat, DVec3)>>,
                local: &dyn Fn(usize) -> (DQuat, DVec3),
                parent: &[Option<usize>],
            ) -> (DQuat, DVec3) {
                if let Some(w) = world[i] {
                    return w;
                }
                let (r, t) = local(i);
                let w = match parent[i] {
                    None => (r, t),
                    Some(p) => {
                        let (pr, pt) = place(p, world, local, parent);
                        (pr * r, pt + pr * t)
                    }
                };
                world[i] = Some(w);
                w
            }
            let local = |i: usize| {
                let n = &nodes[i];
                let r = match (&rotation[i], n.get("rotation")) {
                    (Some(out), _) => {
                        let q = &out[k];
                        DQuat::from_xyzw(q[0], q[1], q[2], q[3])
                    }
                    (None, Some(q)) => DQuat::from_xyzw(
                        q[0].as_f64().unwrap(),
                        q[1].as_f64().unwrap(),
                        q[2].as_f64().unwrap(),
                        q[3].as_f64().unwrap(),
                    ),
                    (None, None) => DQuat::IDENTITY,
                };
                let t = match (&translation[i], n.get("translation")) {
                    (Some(out), _) => DVec3::new(out[k][0], out[k][1], out[k][2]),
                    (None, Some(t)) => vec3(t),
                    (None, None) => DVec3::ZERO,
                };
                (r, t)
            };
            (0..nodes.len())
                .map(|i| place(i, &mut world, &local, &parent).1)
                .collect()
        })
        .collect();
    (times, poses)
}

/// Checks an export of `clip` at `frames` against the clip's own forward
/// kinematics; returns the largest mismatch as a share of the height.
fn check_against_fk(clip_path: &Path, glb: &Path, frames: &[usize], scale: f64) -> f64 {
    let file = gwo_keys::io::bvh::load(clip_path).expect("clip loads");
    let clip = gwo_keys::clip::euler::continuous_clip(&file);
    let height = (gwo_keys::clip::units::standing_height(&clip.skeleton) * scale).max(1e-9);
    let g = read_glb(glb);
    let (times, poses) = document_poses(&g);
    assert_eq!(times.len(), frames.len());
    let mut worst: f64 = 0.0;
    for (k, &f) in frames.iter().enumerate() {
        let want = (f - frames[0]) as f64 * clip.frame_time;
        assert!(
            (times[k] - want).abs() <= 1e-6 * want.max(1.0),
            "time of frame {f}: {} vs {want}",
            times[k]
        );
        let fk = gwo_keys::clip::kinematics::pose(&clip.skeleton, clip.motion.frame(f));
        // The document's first nodes are the joints, then the End Sites, as a Pose.
        for (p, q) in fk.iter().zip(&poses[k]) {
            worst = worst.max((*p * scale - *q).length() / height);
        }
        assert!(poses[k].len() >= fk.len());
    }
    // Quaternions are unit.
    for ch in g.json["animations"][0]["channels"].as_array().unwrap() {
        if ch["target"]["path"] == "rotation" {
            let sampler =
                &g.json["animations"][0]["samplers"][ch["sampler"].as_u64().unwrap() as usize];
            for q in g.floats(sampler["output"].as_u64().unwrap() as usize) {
                let n: f64 = q.iter().map(|v| v * v).sum::<f64>().sqrt();
                assert!((n - 1.0).abs() < 1e-6, "quaternion of length {n}");
            }
        }
    }
    worst
}

/// The node names of a document: unique, and free of what clients rewrite.
fn check_names(g: &Glb) -> Vec<String> {
    let names: Vec<String> = g.json["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n["name"].as_str().expect("every node named").to_string())
        .collect();
    let mut sorted = names.clone();
    sorted.sort();
    sorted.dedup();
    assert_eq!(sorted.len(), names.len(), "names unique: {names:?}");
    for n in &names {
        assert!(!n.is_empty() && n.len() <= 63);
        assert!(!n.contains(['.', ':', '/', '[', ']', ' ']), "{n}");
    }
    names
}

#[test]
fn keys_export_rebuilds_the_clips_poses_at_every_key() {
    let dir = tempfile::tempdir().unwrap();
    for name in [
        "wave.bvh",
        "six_channels.bvh",
        "piecewise_linear.bvh",
        "crlf_tabs.bvh",
        "repeated_axes.bvh",
    ] {
        let clip = fixture(name);
        let keys = dir.path().join("keys.json");
        let glb = dir.path().join("k.glb");
        run_ok(&["extract", s(&clip), "-o", s(&keys), "--gltf", s(&glb)]);
        let report: Value = serde_json::from_slice(&std::fs::read(&keys).unwrap()).unwrap();
        let frames: Vec<usize> = report["keyframes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap() as usize)
            .collect();
        let g = &report["gltf"];
        assert_eq!(g["path"], s(&glb));
        assert_eq!(
            g["bytes"].as_u64(),
            Some(std::fs::metadata(&glb).unwrap().len())
        );
        assert_eq!(g["frames"].as_u64(), Some(frames.len() as u64));
        assert_eq!(g["metres_per_unit"], report["metres_per_unit"]);
        let scale = report["metres_per_unit"].as_f64().unwrap();
        let worst = check_against_fk(&clip, &glb, &frames, scale);
        assert!(
            worst < 1e-6,
            "{name}: worst mismatch {worst:e} of the height"
        );
        let doc = read_glb(&glb);
        let names = check_names(&doc);
        // Joints keep their BVH names; End Sites are <joint>_end.
        let file = gwo_keys::io::bvh::load(&clip).unwrap();
        assert_eq!(names[0], file.skeleton.joints[0].name);
        assert!(names.iter().any(|n| n.ends_with("_end")));
    }
}

#[test]
fn cubic_and_per_channel_reports_export_every_frame_of_their_rebuild() {
    let dir = tempfile::tempdir().unwrap();
    let clip = fixture("wave.bvh");
    let frames: Vec<usize> = (0..300).collect();
    for flags in [
        vec!["--per-channel", "--ratio", "0.1"],
        vec!["--interp", "cubic"],
        vec!["--per-channel", "--interp", "cubic", "--ratio", "0.05"],
    ] {
        let keys = dir.path().join("keys.json");
        let glb = dir.path().join("k.glb");
        let mut args = vec!["extract", s(&clip), "-o", s(&keys), "--gltf", s(&glb)];
        args.extend(&flags);
        run_ok(&args);
        let report: Value = serde_json::from_slice(&std::fs::read(&keys).unwrap()).unwrap();
        assert_eq!(report["gltf"]["resampled"], true, "{flags:?}");
        assert_eq!(report["gltf"]["frames"].as_u64(), Some(300), "{flags:?}");
        // The document plays the rebuild `reconstruct` writes, at every frame.
        let rebuilt = dir.path().join("rebuilt.bvh");
        let interp = report["interp"].as_str().unwrap();
        run_ok(&[
            "reconstruct",
            s(&clip),
            "--keys",
            s(&keys),
            "--interp",
            interp,
            "-o",
            s(&rebuilt),
        ]);
        let scale = report["metres_per_unit"].as_f64().unwrap();
        let worst = check_against_fk(&rebuilt, &glb, &frames, scale);
        assert!(
            worst < 1e-6,
            "{flags:?}: worst mismatch {worst:e} of the height"
        );
        // export of the same report does the same.
        let again = dir.path().join("again.glb");
        let summary = run_json(&["export", s(&clip), "--keys", s(&keys), "-o", s(&again)]);
        assert_eq!(summary["resampled"], true);
        assert_eq!(std::fs::read(&again).unwrap(), std::fs::read(&glb).unwrap());
    }
    // Whole-pose linear keys stay key poses.
    let keys = dir.path().join("keys.json");
    run_ok(&["extract", s(&clip), "-o", s(&keys)]);
    let summary = run_json(&[
        "export",
        s(&clip),
        "--keys",
        s(&keys),
        "-o",
        s(&dir.path().join("w.glb")),
    ]);
    assert_eq!(summary["resampled"], false);
    assert!(summary["frames"].as_u64().unwrap() < 300);
}

#[test]
fn reports_without_gltf_have_no_gltf_field() {
    let v = run_json(&["extract", s(&fixture("wave.bvh"))]);
    assert!(v.get("gltf").is_none());
}

#[test]
fn all_frames_export_matches_every_frame_and_the_accessors_are_counted() {
    let dir = tempfile::tempdir().unwrap();
    let clip = fixture("wave.bvh");
    let glb = dir.path().join("all.glb");
    let v = run_json(&["export", s(&clip), "--all-frames", "-o", s(&glb)]);
    let file = gwo_keys::io::bvh::load(&clip).unwrap();
    let n = file.motion.frames();
    assert_eq!(v["frames"].as_u64(), Some(n as u64));
    assert_eq!(
        v["bytes"].as_u64(),
        Some(std::fs::metadata(&glb).unwrap().len())
    );
    assert_eq!(v["sizes"]["all_frames_glb"], v["bytes"]);
    assert!(v["sizes"].get("keys_glb").is_none());
    assert_eq!(
        v["sizes"]["bvh"].as_u64(),
        Some(std::fs::metadata(&clip).unwrap().len())
    );
    // wave.bvh's figure stands 68 units tall: inches.
    assert_eq!(v["units"], "in");
    assert_eq!(v["metres_per_unit"].as_f64(), Some(0.0254));
    let frames: Vec<usize> = (0..n).collect();
    let worst = check_against_fk(&clip, &glb, &frames, 0.0254);
    assert!(worst < 1e-6, "worst mismatch {worst:e} of the height");
    let g = read_glb(&glb);
    let joints = file.skeleton.joints.len();
    let points = joints + file.skeleton.end_site_count();
    // Joint and End Site nodes, the mesh node (one root: no extra node).
    assert_eq!(g.json["nodes"].as_array().unwrap().len(), points + 1);
    let skin = &g.json["skins"][0];
    assert_eq!(skin["joints"].as_array().unwrap().len(), points);
    let ibm = g.floats(skin["inverseBindMatrices"].as_u64().unwrap() as usize);
    assert_eq!(ibm.len(), points);
    // One rotation channel per joint with rotation channels, a translation for the root only.
    let channels = g.json["animations"][0]["channels"].as_array().unwrap();
    let rotating = file
        .skeleton
        .joints
        .iter()
        .filter(|j| j.channels.iter().any(|c| c.is_rotation()))
        .count();
    let paths: Vec<&str> = channels
        .iter()
        .map(|c| c["target"]["path"].as_str().unwrap())
        .collect();
    assert_eq!(paths.iter().filter(|p| **p == "rotation").count(), rotating);
    assert_eq!(paths.iter().filter(|p| **p == "translation").count(), 1);
    // The stick mesh: 8 vertices per bone with a length, bound to joints of the skin.
    let prim = &g.json["meshes"][0]["primitives"][0];
    let positions = g.floats(prim["attributes"]["POSITION"].as_u64().unwrap() as usize);
    let bones = gwo_keys::clip::kinematics::bones(&file.skeleton).len();
    assert_eq!(positions.len(), 8 * bones);
    let pacc = &g.json["accessors"][prim["attributes"]["POSITION"].as_u64().unwrap() as usize];
    for axis in 0..3 {
        let lo = positions
            .iter()
            .map(|p| p[axis])
            .fold(f64::INFINITY, f64::min);
        let hi = positions
            .iter()
            .map(|p| p[axis])
            .fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(
            pacc["min"][axis].as_f64().map(|x| x as f32),
            Some(lo as f32)
        );
        assert_eq!(
            pacc["max"][axis].as_f64().map(|x| x as f32),
            Some(hi as f32)
        );
    }
    // Every vertex wholly on one joint: weights (1, 0, 0, 0) as normalized bytes.
    let wacc = &g.json["accessors"][prim["attributes"]["WEIGHTS_0"].as_u64().unwrap() as usize];
    assert_eq!(wacc["componentType"], 5121);
    assert_eq!(wacc["normalized"], true);
    let view = &g.json["bufferViews"][wacc["bufferView"].as_u64().unwrap() as usize];
    let start = view["byteOffset"].as_u64().unwrap() as usize;
    let weights = &g.bin[start..start + 4 * positions.len()];
    assert!(weights.chunks(4).all(|w| w == [255, 0, 0, 0]));
}

#[test]
fn gltf_and_glb_carry_the_same_document() {
    let dir = tempfile::tempdir().unwrap();
    let clip = fixture("wave.bvh");
    let keys = dir.path().join("keys.json");
    std::fs::write(&keys, "[0, 10, 25, 39]").unwrap();
    let glb = dir.path().join("k.glb");
    let gltf = dir.path().join("k.gltf");
    let a = run_json(&["export", s(&clip), "--keys", s(&keys), "-o", s(&glb)]);
    let b = run_json(&["export", s(&clip), "--keys", s(&keys), "-o", s(&gltf)]);
    assert_eq!(a["format"], "glb");
    assert_eq!(b["format"], "gltf");
    assert_eq!(a["sizes"], b["sizes"]);
    assert_eq!(a["sizes"]["keys_glb"], a["bytes"]);
    assert!(a["sizes"]["keys_glb"].as_u64() < a["sizes"]["all_frames_glb"].as_u64());
    let g = read_glb(&glb);
    let mut json: Value = serde_json::from_slice(&std::fs::read(&gltf).unwrap()).unwrap();
    let uri = json["buffers"][0]["uri"].take();
    json["buffers"][0].as_object_mut().unwrap().remove("uri");
    let data = uri
        .as_str()
        .unwrap()
        .strip_prefix("data:application/octet-stream;base64,")
        .expect("a data URI");
    let bin = base64::engine::general_purpose::STANDARD
        .decode(data)
        .unwrap();
    assert_eq!(json, g.json);
    assert_eq!(bin, g.bin);
    let (times, _) = document_poses(&g);
    let frame_time = gwo_keys::io::bvh::load(&clip).unwrap().frame_time;
    assert!(
        (frame_time - 1.0 / 30.0).abs() < 1e-9,
        "wave.bvh plays at 30 fps"
    );
    let want: Vec<f64> = [0.0, 10.0, 25.0, 39.0]
        .iter()
        .map(|k| f64::from((k * frame_time) as f32))
        .collect();
    assert_eq!(times, want);
}

#[test]
fn awkward_names_are_made_unique_and_safe() {
    let dir = tempfile::tempdir().unwrap();
    let clip = dir.path().join("names.bvh");
    std::fs::write(
        &clip,
        "HIERARCHY\nROOT my.root\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n \
         JOINT arm.1\n {\n  OFFSET 0 10 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n  End Site\n  {\n   OFFSET 0 5 0\n  }\n }\n \
         JOINT arm_1\n {\n  OFFSET 0 -10 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n  End Site\n  {\n   OFFSET 0 -5 0\n  }\n }\n}\n\
         MOTION\nFrames: 2\nFrame Time: 0.1\n0 0 0 0 0 0 0 0 0 0 0 0\n1 0 0 10 0 0 20 0 0 30 0 0\n",
    )
    .unwrap();
    let glb = dir.path().join("n.glb");
    run_json(&[
        "export",
        s(&clip),
        "--all-frames",
        "--units",
        "cm",
        "-o",
        s(&glb),
    ]);
    let names = check_names(&read_glb(&glb));
    assert_eq!(
        &names[..5],
        &["my_root", "arm_1", "arm_1_2", "arm_1_end", "arm_1_2_end"]
    );
    assert!(check_against_fk(&clip, &glb, &[0, 1], 0.01) < 1e-6);
}

#[test]
fn a_clip_of_two_roots_gets_one_skeleton_node_above_them() {
    let dir = tempfile::tempdir().unwrap();
    let clip = dir.path().join("two.bvh");
    std::fs::write(&clip, common::TWO_ROOTS).unwrap();
    let glb = dir.path().join("two.glb");
    run_json(&[
        "export",
        s(&clip),
        "--all-frames",
        "--units",
        "cm",
        "-o",
        s(&glb),
    ]);
    let g = read_glb(&glb);
    let names = check_names(&g);
    // body, head, prop, head_end, prop_end, the common root, then the mesh.
    assert_eq!(
        names,
        [
            "body", "head", "prop", "head_end", "prop_end", "Skeleton", "Sticks"
        ]
    );
    assert_eq!(g.json["nodes"][5]["children"], serde_json::json!([0, 2]));
    assert_eq!(g.json["skins"][0]["skeleton"], 5);
    assert_eq!(g.json["scenes"][0]["nodes"], serde_json::json!([5, 6]));
    assert!(check_against_fk(&clip, &glb, &[0, 1, 2], 0.01) < 1e-6);
}

#[test]
fn bad_input_is_one_line_naming_the_file_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let clip = fixture("wave.bvh");
    let glb = dir.path().join("x.glb");
    let outside = dir.path().join("outside.json");
    std::fs::write(&outside, "[0, 5, 999]").unwrap();
    let bad_clip = fixture("bad/binary_garbage.bvh");
    let wrong_ext = dir.path().join("x.obj");
    let missing = PathBuf::from("/nonexistent/keys.json");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["export", s(&clip), "--keys", s(&outside), "-o", s(&glb)],
            "outside.json",
        ),
        (
            vec!["export", s(&bad_clip), "--all-frames", "-o", s(&glb)],
            "binary_garbage.bvh",
        ),
        (
            vec!["export", s(&clip), "--all-frames", "-o", s(&wrong_ext)],
            "x.obj",
        ),
        (
            vec!["export", s(&clip), "--keys", s(&missing), "-o", s(&glb)],
            "keys.json",
        ),
        (vec!["extract", s(&clip), "--gltf", s(&wrong_ext)], "x.obj"),
    ];
    for (args, names) in cases {
        let out = gwo_keys().args(&args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(err.contains(names), "{err}");
        assert!(!glb.exists() && !wrong_ext.exists());
    }
    // Neither --keys nor --all-frames: clap's usage error.
    let out = gwo_keys()
        .args(["export", s(&clip), "-o", s(&glb)])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(!glb.exists());
}

/// A root with `children` one-channel children (all in one place), each with an
/// End Site (a figure 170 units tall, so centimetres), two frames.
fn wide_clip(children: usize) -> String {
    let mut text = String::from(
        "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 3 Xposition Yposition Zposition\n",
    );
    for k in 0..children {
        text += &format!(
            "JOINT j{k}\n{{\nOFFSET 0 85 0\nCHANNELS 1 Zrotation\nEnd Site\n{{\nOFFSET 0 85 0\n}}\n}}\n"
        );
    }
    text += "}\nMOTION\nFrames: 2\nFrame Time: 0.1\n";
    for f in 0..2 {
        text += "0 0 0";
        text += &format!(" {f}").repeat(children);
        text += "\n";
    }
    text
}

/// Regression: a skeleton of more joints than JOINTS_0's 16 bits can number
/// panicked in the stick mesh (exit 101); it is one error line naming the
/// limit, from `export` and `extract --gltf`, with nothing written.
#[test]
fn a_skin_past_65536_joints_is_one_error_line_naming_the_limit() {
    let dir = tempfile::tempdir().unwrap();
    let clip = dir.path().join("wide.bvh");
    std::fs::write(&clip, wide_clip(65_536)).unwrap();
    let (glb, report) = (dir.path().join("w.glb"), dir.path().join("r.json"));
    for args in [
        vec!["export", s(&clip), "--all-frames", "-o", s(&glb)],
        vec!["extract", s(&clip), "--gltf", s(&glb), "-o", s(&report)],
    ] {
        let out = gwo_keys().args(&args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(
            err.trim_end(),
            format!(
                "error: {}: 65537 joints and 65536 End Sites: a glTF skin binds a mesh to at most 65536 joints (JOINTS_0 is unsigned 16-bit)",
                clip.display()
            )
        );
        assert!(!glb.exists() && !report.exists());
    }
}

#[test]
fn every_shared_clip_exports_its_keys_with_the_clips_poses() {
    let Some(dir) = shared_mocap("every_shared_clip_exports_its_keys_with_the_clips_poses") else {
        return;
    };
    let work = tempfile::tempdir().unwrap();
    let mut worst: f64 = 0.0;
    for clip in bvh_files(&dir) {
        let keys = work.path().join("keys.json");
        let glb = work.path().join("k.glb");
        run_ok(&[
            "extract",
            s(&clip),
            "--method",
            "uniform",
            "--count",
            "12",
            "-o",
            s(&keys),
            "--gltf",
            s(&glb),
        ]);
        let report: Value = serde_json::from_slice(&std::fs::read(&keys).unwrap()).unwrap();
        let frames: Vec<usize> = report["keyframes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap() as usize)
            .collect();
        let scale = report["metres_per_unit"].as_f64().unwrap();
        let w = check_against_fk(&clip, &glb, &frames, scale);
        assert!(w < 1e-6, "{}: {w:e} of the height", clip.display());
        check_names(&read_glb(&glb));
        worst = worst.max(w);
    }
    eprintln!("largest mismatch over the shared clips: {worst:.1e} of the height");
}

/// Per-channel keys with slerp, whose groups are glTF tracks, are written
/// track by track: each sampler holds its own group's keys, at their times,
/// with the joint's rotation (composed here from its Euler channels) at
/// each; `sampler_keys` counts them, and whole-pose reports say nothing new.
#[test]
fn per_channel_slerp_keys_are_written_track_by_track() {
    let dir = tempfile::tempdir().unwrap();
    let clip_path = fixture("wave.bvh");
    let keys = dir.path().join("keys.json");
    let glb = dir.path().join("k.glb");
    run_ok(&[
        "extract",
        s(&clip_path),
        "--per-channel",
        "--interp",
        "slerp",
        "--ratio",
        "0.1",
        "--raw-angles",
        "-o",
        s(&keys),
        "--gltf",
        s(&glb),
    ]);
    let report: Value = serde_json::from_slice(&std::fs::read(&keys).unwrap()).unwrap();
    assert_eq!(report["gltf"]["per_track"], true);
    assert_eq!(report["gltf"]["resampled"], false);
    let clip = gwo_keys::io::bvh::load(&clip_path).unwrap();
    let g = read_glb(&glb);
    let nodes = g.json["nodes"].as_array().unwrap();
    let animation = &g.json["animations"][0];
    let samplers = animation["samplers"].as_array().unwrap();
    let groups = report["channel_keys"]["groups"].as_array().unwrap();
    let mut sampler_keys = 0;
    let mut rotations = 0;
    for channel in animation["channels"].as_array().unwrap() {
        let node = channel["target"]["node"].as_u64().unwrap() as usize;
        let name = nodes[node]["name"].as_str().unwrap();
        let j = clip
            .skeleton
            .joints
            .iter()
            .position(|joint| joint.name == name)
            .unwrap();
        let joint = &clip.skeleton.joints[j];
        let path = channel["target"]["path"].as_str().unwrap();
        let rotation = path == "rotation";
        let group = groups
            .iter()
            .find(|group| {
                group["joint"] == name
                    && group["channels"]
                        .as_array()
                        .unwrap()
                        .iter()
                        .all(|c| c.as_str().unwrap().ends_with("rotation") == rotation)
            })
            .unwrap_or_else(|| panic!("{name} {path}: no group"));
        let frames: Vec<usize> = group["keys"]
            .as_array()
            .unwrap()
            .iter()
            .map(|k| k.as_u64().unwrap() as usize)
            .collect();
        let sampler = &samplers[channel["sampler"].as_u64().unwrap() as usize];
        assert_eq!(sampler["interpolation"], "LINEAR");
        let times = g.floats(sampler["input"].as_u64().unwrap() as usize);
        let values = g.floats(sampler["output"].as_u64().unwrap() as usize);
        assert_eq!(times.len(), frames.len(), "{name} {path}");
        assert_eq!(values.len(), frames.len(), "{name} {path}");
        sampler_keys += frames.len();
        for ((t, v), &k) in times.iter().zip(&values).zip(&frames) {
            assert!((t[0] - k as f64 * clip.frame_time).abs() < 1e-5, "{name}");
            if !rotation {
                continue;
            }
            // The joint's rotation at frame k, composed in its channel order.
            let row = clip.motion.frame(k);
            let mut q = DQuat::IDENTITY;
            for (c, channel) in joint.channels.iter().enumerate() {
                let axis = match channel.name() {
                    "Xrotation" => DVec3::X,
                    "Yrotation" => DVec3::Y,
                    "Zrotation" => DVec3::Z,
                    _ => continue,
                };
                let angle = row[joint.first_column + c].to_radians();
                q *= DQuat::from_axis_angle(axis, angle);
            }
            let stored = DQuat::from_xyzw(v[0], v[1], v[2], v[3]);
            assert!(
                q.dot(stored).abs() > 1.0 - 1e-6,
                "{name} at frame {k}: {stored:?}, want {q:?}"
            );
        }
        rotations += usize::from(rotation);
    }
    assert_eq!(rotations, clip.skeleton.joints.len());
    assert_eq!(
        report["gltf"]["sampler_keys"].as_u64(),
        Some(sampler_keys as u64)
    );
    // Whole-pose keys keep today's file: no per-track fields.
    let plain = run_json(&["extract", s(&clip_path), "--gltf", s(&glb)]);
    assert!(plain["gltf"].get("per_track").is_none());
    assert!(plain["gltf"].get("sampler_keys").is_none());
}
