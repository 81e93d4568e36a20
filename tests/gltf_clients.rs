//! glTF export checked in real clients. Run by `.ci/run` (ignored otherwise,
//! since it needs them and takes a minute):
//!
//! `cargo test --release --locked --test gltf_clients -- --ignored --nocapture`
//!
//! - the Khronos validator (`tests/js/validate_gltf.mjs`) on the key export
//!   and the every-frame export of every fixture and every shared clip:
//!   0 errors and 0 warnings;
//! - Blender's own glTF importer (`tests/blender_gltf.py`): at every key
//!   every joint's world position is the clip's forward kinematics to 1e-3
//!   of the height; between keys Blender interpolates quaternion components
//!   (not slerp), and the difference is measured and printed, not hidden;
//! - three.js `GLTFLoader` in headless Chromium (`tests/js/three_gltf.mjs`):
//!   the pose played at every frame is `reconstruct --interp slerp`'s to
//!   1e-3 of the height.
//!
//! A missing client skips a check, saying so; with `CI=true` it fails it.

mod common;

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

use common::{bvh_files, fixture};
use glam::DVec3;
use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_gwo-keys");

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn in_ci() -> bool {
    matches!(std::env::var("CI").as_deref(), Ok("true") | Ok("1"))
}

/// The first client of `needs` that is missing.
fn missing(needs: &[&str]) -> Option<String> {
    let runs = |program: &str| {
        Command::new(program)
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success())
    };
    for need in needs {
        let absent = match *need {
            "node" => (!runs("node")).then(|| "node is not installed".to_string()),
            "blender" => (!runs("blender")).then(|| "Blender is not installed".to_string()),
            "numpy" => (!Path::new("/usr/lib/python3/dist-packages/numpy").is_dir()).then(|| {
                "python3-numpy (Blender's glTF importer needs it) is not installed".into()
            }),
            "chromium" => (!Path::new("/usr/bin/chromium").exists())
                .then(|| "/usr/bin/chromium is not installed".into()),
            package => (!root().join("tests/js/node_modules").join(package).is_dir())
                .then(|| format!("tests/js/node_modules/{package} is absent (npm ci in tests/js)")),
        };
        if absent.is_some() {
            return absent;
        }
    }
    None
}

/// Skips (or, with CI=true, fails) when a client is missing; true when the check can run.
fn ready(test: &str, needs: &[&str]) -> bool {
    match missing(needs) {
        None => true,
        Some(why) if in_ci() => panic!("{test}: {why}, and CI=true (.ci/install installs it)"),
        Some(why) => {
            let _ = writeln!(std::io::stderr(), "SKIPPED {test}: {why}");
            false
        }
    }
}

fn run(program: &str, args: &[&str]) -> String {
    let out = Command::new(program)
        .args(args)
        .current_dir(root())
        .output()
        .unwrap_or_else(|e| panic!("{program} runs: {e}"));
    assert!(
        out.status.success(),
        "{program} {args:?}: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("utf-8 output")
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// Every clip the validator sees: the fixtures, and ../shared/mocap when it is there.
fn all_clips() -> Vec<PathBuf> {
    let mut clips = bvh_files(&root().join("fixtures"));
    let shared = root().join("../shared/mocap");
    if shared.is_dir() {
        clips.extend(bvh_files(&shared));
    } else {
        let _ = writeln!(
            std::io::stderr(),
            "gltf_clients: ../shared/mocap is absent; the fixtures only"
        );
    }
    clips
}

/// The clips the Blender and three.js checks play (a few, to stay quick).
fn played_clips() -> Vec<PathBuf> {
    let mut clips = vec![fixture("wave.bvh")];
    for name in [
        "cmu_02_01_walk.bvh",
        "bandai_walk_normal_001.bvh",
        "cmu_05_02_dance_pirouette.bvh",
    ] {
        let path = root().join("../shared/mocap").join(name);
        if path.exists() {
            clips.push(path);
        }
    }
    clips
}

/// The flags of a per-track export: per-channel keys whose groups are glTF
/// tracks (a joint's rotation with slerp, its translation).
const PER_TRACK: &[&str] = &["--per-channel", "--interp", "slerp", "--ratio", "0.1"];

/// A clip's keys exported with `extract --gltf` (and `flags`).
struct Exported {
    clip: PathBuf,
    keys_json: PathBuf,
    glb: PathBuf,
    keys: Vec<usize>,
    metres_per_unit: f64,
    /// Node names of the joints and End Sites, in the order of a pose.
    names: Vec<String>,
    height_m: f64,
    frame_time: f64,
}

fn export_keys(clip: &Path, dir: &Path, stem: &str, flags: &[&str]) -> Exported {
    let keys_json = dir.join(format!("{stem}.keys.json"));
    let glb = dir.join(format!("{stem}.keys.glb"));
    let mut args = vec!["extract", s(clip), "-o", s(&keys_json), "--gltf", s(&glb)];
    args.extend(flags);
    run(BIN, &args);
    let report: Value = serde_json::from_slice(&std::fs::read(&keys_json).unwrap()).unwrap();
    let keys: Vec<usize> = report["keyframes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap() as usize)
        .collect();
    let file = gwo_keys::io::bvh::load(clip).unwrap();
    let points = file.skeleton.joints.len() + file.skeleton.end_site_count();
    let json = glb_json(&glb);
    let names = json["nodes"].as_array().unwrap()[..points]
        .iter()
        .map(|n| n["name"].as_str().unwrap().to_string())
        .collect();
    Exported {
        clip: clip.to_path_buf(),
        keys_json,
        glb,
        keys,
        metres_per_unit: report["metres_per_unit"].as_f64().unwrap(),
        names,
        height_m: report["height_m"].as_f64().unwrap(),
        frame_time: file.frame_time,
    }
}

/// The JSON chunk of a `.glb`.
fn glb_json(path: &Path) -> Value {
    let b = std::fs::read(path).unwrap();
    let len = u32::from_le_bytes(b[12..16].try_into().unwrap()) as usize;
    serde_json::from_slice(&b[20..20 + len]).unwrap()
}

/// World points (m) of every frame of `motion`.
fn fk(
    skeleton: &gwo_keys::clip::skeleton::Skeleton,
    motion: &gwo_keys::clip::motion::Motion,
    scale: f64,
) -> Vec<Vec<DVec3>> {
    motion
        .rows()
        .map(|row| {
            gwo_keys::clip::kinematics::pose(skeleton, row)
                .into_iter()
                .map(|p| p * scale)
                .collect()
        })
        .collect()
}

fn vec3(v: &Value) -> DVec3 {
    DVec3::new(
        v[0].as_f64().unwrap(),
        v[1].as_f64().unwrap(),
        v[2].as_f64().unwrap(),
    )
}

#[test]
#[ignore = "needs node and the Khronos validator; run by .ci/run"]
fn the_khronos_validator_finds_nothing_in_any_export() {
    if !ready(
        "the_khronos_validator_finds_nothing_in_any_export",
        &["node", "gltf-validator"],
    ) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let mut files = Vec::new();
    for (i, clip) in all_clips().iter().enumerate() {
        let stem = format!("{i:02}_{}", clip.file_stem().unwrap().to_string_lossy());
        files.push(export_keys(clip, dir.path(), &stem, &[]).glb);
        // Per-channel slerp keys: each sampler keyed at its own group's keys.
        let tracks = export_keys(clip, dir.path(), &format!("{stem}.tracks"), PER_TRACK);
        files.push(tracks.glb);
        let full = dir.path().join(format!("{stem}.full.glb"));
        run(BIN, &["export", s(clip), "--all-frames", "-o", s(&full)]);
        files.push(full);
        if i == 0 {
            let gltf = dir.path().join(format!("{stem}.keys.gltf"));
            let keys = dir.path().join(format!("{stem}.keys.json"));
            run(
                BIN,
                &["export", s(clip), "--keys", s(&keys), "-o", s(&gltf)],
            );
            files.push(gltf);
        }
    }
    // Two roots: the one shape of skeleton the shared clips lack.
    let two = dir.path().join("two_roots.bvh");
    std::fs::write(&two, common::TWO_ROOTS).unwrap();
    let two_glb = dir.path().join("two_roots.glb");
    run(
        BIN,
        &[
            "export",
            s(&two),
            "--all-frames",
            "--units",
            "cm",
            "-o",
            s(&two_glb),
        ],
    );
    files.push(two_glb);
    let script = root().join("tests/js/validate_gltf.mjs");
    let mut args = vec![s(&script)];
    args.extend(files.iter().map(|f| s(f)));
    let out = run("node", &args);
    let lines: Vec<Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), files.len());
    let total = |field: &str| {
        lines
            .iter()
            .map(|l| l[field].as_u64().unwrap())
            .sum::<u64>()
    };
    let version = lines[0]["validator"].as_str().unwrap_or("?").to_string();
    eprintln!(
        "gltf-validator {version}: {} files, {} errors, {} warnings, {} infos, {} hints",
        lines.len(),
        total("errors"),
        total("warnings"),
        total("infos"),
        total("hints")
    );
    for l in &lines {
        assert!(
            l["errors"] == 0 && l["warnings"] == 0,
            "{}: {} errors, {} warnings: {}",
            l["file"],
            l["errors"],
            l["warnings"],
            l["messages"]
        );
    }
}

#[test]
#[ignore = "needs Blender and python3-numpy; run by .ci/run"]
fn blender_imports_the_keys_at_the_clips_poses() {
    if !ready(
        "blender_imports_the_keys_at_the_clips_poses",
        &["blender", "numpy"],
    ) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let script = root().join("tests/blender_gltf.py");
    let (mut worst_keys, mut worst_between, mut worst_between_orig): (f64, f64, f64) =
        (0.0, 0.0, 0.0);
    for (i, clip) in played_clips().iter().enumerate() {
        let e = export_keys(clip, dir.path(), &format!("b{i}"), &[]);
        let (first, last) = (e.keys[0], e.keys[e.keys.len() - 1]);
        let times: Vec<String> = (first..=last)
            .map(|n| format!("{}", (n - first) as f64 * e.frame_time))
            .collect();
        let out = dir.path().join(format!("b{i}.blender.json"));
        let mut args = vec![
            "-b",
            "--factory-startup",
            "-noaudio",
            "--python",
            s(&script),
            "--",
            s(&e.glb),
            s(&out),
        ];
        args.extend(times.iter().map(String::as_str));
        run("blender", &args);
        let theirs: Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
        let bones: Vec<&str> = theirs["bones"]
            .as_array()
            .unwrap()
            .iter()
            .map(|b| b.as_str().unwrap())
            .collect();
        // Every joint and End Site is a bone of the same name.
        let column: Vec<usize> = e
            .names
            .iter()
            .map(|n| {
                bones
                    .iter()
                    .position(|b| b == n)
                    .unwrap_or_else(|| panic!("no bone {n} in {bones:?}"))
            })
            .collect();
        let file = gwo_keys::io::bvh::load(clip).unwrap();
        let angles = gwo_keys::clip::euler::continuous_clip(&file);
        let original = fk(&angles.skeleton, &angles.motion, e.metres_per_unit);
        let stored = gwo_keys::report::stored::StoredKeys::read(&e.keys_json, &file).unwrap();
        let slerp = gwo_keys::cost::interpolate::reconstruct_with(
            &angles.motion,
            &angles.skeleton,
            &stored.spanning(),
            gwo_keys::vocabulary::Interpolation::Slerp,
        );
        let rebuilt = fk(&angles.skeleton, &slerp, e.metres_per_unit);
        let positions = theirs["positions"].as_array().unwrap();
        let (mut at_keys, mut between, mut between_orig): (f64, f64, f64) = (0.0, 0.0, 0.0);
        for n in first..=last {
            let row = &positions[n - first];
            for (p, &c) in column.iter().enumerate() {
                let b = vec3(&row[c]);
                if e.keys.binary_search(&n).is_ok() {
                    let d = (b - original[n][p]).length() / e.height_m;
                    at_keys = at_keys.max(d);
                    assert!(
                        d < 1e-3,
                        "{}: key {n}, {}: Blender {b:?}, the clip {:?}",
                        clip.display(),
                        e.names[p],
                        original[n][p]
                    );
                } else {
                    between = between.max((b - rebuilt[n][p]).length() / e.height_m);
                    between_orig = between_orig.max((b - original[n][p]).length() / e.height_m);
                }
            }
        }
        eprintln!(
            "blender {}: {} keys of {} frames; at keys {at_keys:.1e} of the height ({:.1e} m); \
             between keys off the slerp rebuild by up to {between:.1e} ({:.2} mm), off the clip by up to {between_orig:.1e}",
            clip.file_name().unwrap().to_string_lossy(),
            e.keys.len(),
            last + 1 - first,
            at_keys * e.height_m,
            between * e.height_m * 1000.0
        );
        worst_keys = worst_keys.max(at_keys);
        worst_between = worst_between.max(between);
        worst_between_orig = worst_between_orig.max(between_orig);
    }
    eprintln!(
        "blender overall: at keys {worst_keys:.1e} of the height; between keys {worst_between:.1e} off slerp, {worst_between_orig:.1e} off the clip"
    );
}

#[test]
#[ignore = "needs node, playwright-core, three and Chromium; run by .ci/run"]
fn three_js_plays_every_frame_as_reconstruct_slerp() {
    if !ready(
        "three_js_plays_every_frame_as_reconstruct_slerp",
        &["node", "playwright-core", "three", "chromium"],
    ) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let clips = played_clips();
    // Whole-pose keys, and per-channel slerp keys written track by track.
    let exports: Vec<Exported> = clips
        .iter()
        .enumerate()
        .flat_map(|(i, clip)| {
            [
                export_keys(clip, dir.path(), &format!("t{i}"), &[]),
                export_keys(clip, dir.path(), &format!("t{i}.tracks"), PER_TRACK),
            ]
        })
        .collect();
    let spec: Vec<Value> = exports
        .iter()
        .map(|e| {
            let (first, last) = (e.keys[0], e.keys[e.keys.len() - 1]);
            let times: Vec<f64> = (first..=last)
                .map(|n| (n - first) as f64 * e.frame_time)
                .collect();
            serde_json::json!({ "glb": s(&e.glb), "names": e.names, "times": times })
        })
        .collect();
    let spec_path = dir.path().join("spec.json");
    std::fs::write(&spec_path, serde_json::to_vec(&spec).unwrap()).unwrap();
    let out_path = dir.path().join("three.json");
    let script = root().join("tests/js/three_gltf.mjs");
    run("node", &[s(&script), s(&spec_path), s(&out_path)]);
    let results: Vec<Value> = serde_json::from_slice(&std::fs::read(&out_path).unwrap()).unwrap();
    let mut worst: f64 = 0.0;
    for (e, r) in exports.iter().zip(&results) {
        // The reference: `gwo-keys reconstruct --interp slerp`, read back and posed.
        let rebuilt_path = dir.path().join("slerp.bvh");
        run(
            BIN,
            &[
                "reconstruct",
                s(&e.clip),
                "--keys",
                s(&e.keys_json),
                "--interp",
                "slerp",
                "-o",
                s(&rebuilt_path),
            ],
        );
        let rebuilt = gwo_keys::io::bvh::load(&rebuilt_path).unwrap();
        let want = fk(&rebuilt.skeleton, &rebuilt.motion, e.metres_per_unit);
        let first = e.keys[0];
        let mut clip_worst: f64 = 0.0;
        for (k, row) in r["positions"].as_array().unwrap().iter().enumerate() {
            let n = first + k;
            for (p, v) in row.as_array().unwrap().iter().enumerate() {
                let d = (vec3(v) - want[n][p]).length() / e.height_m;
                clip_worst = clip_worst.max(d);
                assert!(
                    d < 1e-3,
                    "{}: frame {n}, {}: three.js {:?}, reconstruct --interp slerp {:?}",
                    e.clip.display(),
                    e.names[p],
                    vec3(v),
                    want[n][p]
                );
            }
        }
        eprintln!(
            "three.js r{} {}: {} frames from {} keys, largest mismatch {clip_worst:.1e} of the height ({:.1e} m)",
            r["three"].as_str().unwrap_or("?"),
            e.clip.file_name().unwrap().to_string_lossy(),
            r["positions"].as_array().unwrap().len(),
            e.keys.len(),
            clip_worst * e.height_m
        );
        worst = worst.max(clip_worst);
    }
    eprintln!(
        "three.js overall: every frame within {worst:.1e} of the height of reconstruct --interp slerp"
    );
}

/// A three-node chain whose root turns by a CUBICSPLINE rotation (tangents
/// that bend it off the slerp), whose middle node moves by a CUBICSPLINE
/// translation and whose tip by a STEP rotation, keyed unevenly.
fn cubic_chain() -> Vec<u8> {
    let times = [0.0f32, 0.3, 0.5, 1.1];
    let norm = |q: [f32; 4]| {
        let l = q.iter().map(|v| v * v).sum::<f32>().sqrt();
        q.map(|v| v / l)
    };
    let rotations: Vec<[f32; 4]> = times
        .iter()
        .enumerate()
        .flat_map(|(k, &t)| {
            let value = norm([0.3 * t, (2.0 * t).sin() * 0.4, 0.1, 1.0]);
            let tangent = [0.2, -0.3 * k as f32, 0.1, 0.05];
            [tangent, value, tangent.map(|v| -v)]
        })
        .collect();
    let translations: Vec<[f32; 3]> = times
        .iter()
        .flat_map(|&t| {
            [
                [0.5, 0.0, -0.2],
                [0.1 * t, 1.0 + t * t, 0.2],
                [-0.4, 0.3, 0.0],
            ]
        })
        .collect();
    let steps: Vec<[f32; 4]> = times
        .iter()
        .map(|&t| norm([0.0, 0.0, t.sin(), t.cos()]))
        .collect();
    let mut bin: Vec<u8> = times.iter().flat_map(|t| t.to_le_bytes()).collect();
    let views = [
        (0, 16),
        (16, rotations.len() * 16),
        (16 + rotations.len() * 16, translations.len() * 12),
    ];
    bin.extend(rotations.iter().flatten().flat_map(|v| v.to_le_bytes()));
    bin.extend(translations.iter().flatten().flat_map(|v| v.to_le_bytes()));
    let step_at = bin.len();
    bin.extend(steps.iter().flatten().flat_map(|v| v.to_le_bytes()));
    let json = serde_json::json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [
            {"name": "base", "children": [1], "translation": [0.0, 0.1, 0.0]},
            {"name": "middle", "children": [2], "translation": [0.0, 1.0, 0.0]},
            {"name": "tip", "children": [3], "translation": [0.0, 0.8, 0.0]},
            {"name": "end", "translation": [0.0, 0.5, 0.0]}
        ],
        "buffers": [{"byteLength": bin.len()}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": views[0].0, "byteLength": views[0].1},
            {"buffer": 0, "byteOffset": views[1].0, "byteLength": views[1].1},
            {"buffer": 0, "byteOffset": views[2].0, "byteLength": views[2].1},
            {"buffer": 0, "byteOffset": step_at, "byteLength": steps.len() * 16}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "SCALAR", "min": [0.0], "max": [1.1]},
            {"bufferView": 1, "componentType": 5126, "count": 12, "type": "VEC4"},
            {"bufferView": 2, "componentType": 5126, "count": 12, "type": "VEC3"},
            {"bufferView": 3, "componentType": 5126, "count": 4, "type": "VEC4"}
        ],
        "animations": [{
            "name": "cubic",
            "samplers": [
                {"input": 0, "output": 1, "interpolation": "CUBICSPLINE"},
                {"input": 0, "output": 2, "interpolation": "CUBICSPLINE"},
                {"input": 0, "output": 3, "interpolation": "STEP"}
            ],
            "channels": [
                {"sampler": 0, "target": {"node": 0, "path": "rotation"}},
                {"sampler": 1, "target": {"node": 1, "path": "translation"}},
                {"sampler": 2, "target": {"node": 2, "path": "rotation"}}
            ]
        }]
    });
    gwo_keys::export::gltf::glb_of(serde_json::to_vec(&json).unwrap(), &bin)
}

/// The node index of a glTF clip's joint, from its name (`nodeN` for a
/// node without one, `NAME.nodeN` for a second node of one name).
fn node_of(json: &Value, joint: &str) -> usize {
    if let Some(n) = joint.rsplit_once(".node").and_then(|(_, n)| n.parse().ok()) {
        return n;
    }
    let nodes = json["nodes"].as_array().unwrap();
    nodes
        .iter()
        .position(|n| n["name"] == joint)
        .or_else(|| joint.strip_prefix("node").and_then(|n| n.parse().ok()))
        .unwrap_or_else(|| panic!("no node for joint {joint}"))
}

/// The node a glTF clip's skeleton hangs from (the parent of its first
/// joint), when it has one: the clip's positions are in its space.
fn skeleton_space(json: &Value, root_node: usize) -> Option<usize> {
    json["nodes"].as_array()?.iter().position(|n| {
        n["children"]
            .as_array()
            .is_some_and(|c| c.iter().any(|v| v.as_u64() == Some(root_node as u64)))
    })
}

#[test]
#[ignore = "needs node, three.js and Chromium; run by .ci/run"]
fn three_js_plays_the_shared_gltf_files_as_the_reader_reads_them() {
    if !ready(
        "three_js_plays_the_shared_gltf_files_as_the_reader_reads_them",
        &["node", "playwright-core", "three", "chromium"],
    ) {
        return;
    }
    let Some(shared) =
        common::shared_gltf("three_js_plays_the_shared_gltf_files_as_the_reader_reads_them")
    else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    // Each shared file, every animation (the robot's first four), plus a
    // CUBICSPLINE file of our own making: the reduce test's naive player has
    // one, three.js has its own.
    let mut cases: Vec<(PathBuf, usize)> = Vec::new();
    let mut files: Vec<PathBuf> = std::fs::read_dir(&shared)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "glb"))
        .collect();
    files.sort();
    let cubic = dir.path().join("cubic.glb");
    std::fs::write(&cubic, cubic_chain()).unwrap();
    files.push(cubic);
    for file in &files {
        let bytes = std::fs::read(file).unwrap();
        let count = gwo_keys::io::gltf::animations(&bytes, file).unwrap().len();
        cases.extend((0..count.min(4)).map(|a| (file.clone(), a)));
    }
    let mut clips = Vec::new();
    let mut spec = Vec::new();
    for (file, a) in &cases {
        let bytes = std::fs::read(file).unwrap();
        let clip = gwo_keys::io::gltf::parse(&bytes, file, Some(&a.to_string()), None).unwrap();
        let json = glb_json(file);
        // The first key time of the animation: frame k plays at start + k step.
        let start = json["animations"][*a]["samplers"]
            .as_array()
            .unwrap()
            .iter()
            .map(|sm| {
                json["accessors"][sm["input"].as_u64().unwrap() as usize]["min"][0]
                    .as_f64()
                    .unwrap()
            })
            .fold(f64::INFINITY, f64::min);
        let times: Vec<f64> = (0..clip.motion.frames())
            .map(|k| start + k as f64 * clip.frame_time)
            .collect();
        let nodes: Vec<usize> = clip
            .skeleton
            .joints
            .iter()
            .map(|j| node_of(&json, &j.name))
            .collect();
        let names: Vec<String> = nodes.iter().map(|n| format!("#{n}")).collect();
        let space = skeleton_space(&json, nodes[0]).map(|n| format!("#{n}"));
        spec.push(serde_json::json!({
            "glb": s(file), "names": names, "times": times, "animation": a, "space": space,
        }));
        clips.push(clip);
    }
    let spec_path = dir.path().join("spec.json");
    std::fs::write(&spec_path, serde_json::to_vec(&spec).unwrap()).unwrap();
    let out_path = dir.path().join("three.json");
    let script = root().join("tests/js/three_gltf.mjs");
    run("node", &[s(&script), s(&spec_path), s(&out_path)]);
    let results: Vec<Value> = serde_json::from_slice(&std::fs::read(&out_path).unwrap()).unwrap();
    for (((file, a), clip), r) in cases.iter().zip(&clips).zip(&results) {
        let height = gwo_keys::clip::units::standing_height(&clip.skeleton).max(1e-9);
        // A scale the clip has no channel for moves the figure apart from three.js.
        let scaled = clip.warnings.iter().any(|w| w.contains("scale"));
        let mut worst: f64 = 0.0;
        // How far the joints move from their first pose: a check that plays nothing proves nothing.
        let mut moves: f64 = 0.0;
        let first = gwo_keys::clip::kinematics::pose(&clip.skeleton, clip.motion.frame(0));
        for (k, row) in r["positions"].as_array().unwrap().iter().enumerate() {
            let ours = gwo_keys::clip::kinematics::pose(&clip.skeleton, clip.motion.frame(k));
            for (p, v) in row.as_array().unwrap().iter().enumerate() {
                worst = worst.max((vec3(v) - ours[p]).length() / height);
                moves = moves.max((ours[p] - first[p]).length() / height);
            }
        }
        if file.ends_with("cubic.glb") {
            assert!(moves > 0.1, "the cubic chain moves {moves} of its height");
        }
        eprintln!(
            "three.js r{} {} animation {a}: {} frames of {} joints moving up to {moves:.2} of the height, largest mismatch {worst:.1e} of it{}",
            r["three"].as_str().unwrap_or("?"),
            file.file_name().unwrap().to_string_lossy(),
            clip.motion.frames(),
            clip.skeleton.joints.len(),
            if scaled {
                " (a scale the clip leaves out)"
            } else {
                ""
            }
        );
        if !scaled {
            assert!(
                worst < 1e-5,
                "{} animation {a}: {worst:e} of the height",
                file.display()
            );
        }
    }
}

#[test]
#[ignore = "needs node and the Khronos validator; run by .ci/run"]
fn the_validator_finds_nothing_new_in_reduced_files() {
    if !ready(
        "the_validator_finds_nothing_new_in_reduced_files",
        &["node", "gltf-validator"],
    ) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let mut pairs: Vec<(PathBuf, PathBuf)> = Vec::new();
    // An every-frame export of a fixture, 16-bit rotations too, and the shared files.
    let wave = dir.path().join("wave.glb");
    run(
        BIN,
        &[
            "export",
            s(&fixture("wave.bvh")),
            "--all-frames",
            "-o",
            s(&wave),
        ],
    );
    for (name, flags) in [
        ("wave.r.glb", vec![]),
        ("wave.r16.glb", vec!["--rotation-bits", "16"]),
    ] {
        let out = dir.path().join(name);
        let mut args = vec!["reduce", s(&wave), "-o", s(&out)];
        args.extend(flags);
        run(BIN, &args);
        pairs.push((wave.clone(), out));
    }
    if let Some(shared) = common::shared_gltf("the_validator_finds_nothing_new_in_reduced_files") {
        let out = dir.path().join("shared");
        run(
            BIN,
            &["reduce", s(&shared), "-o", s(&out), "--tolerance", "0.5%"],
        );
        for e in std::fs::read_dir(&shared).unwrap() {
            let input = e.unwrap().path();
            if input.extension().is_some_and(|x| x == "glb") {
                let reduced = out.join(input.file_name().unwrap());
                pairs.push((input, reduced));
            }
        }
    }
    let script = root().join("tests/js/validate_gltf.mjs");
    let mut args = vec![s(&script)];
    for (a, b) in &pairs {
        args.extend([s(a), s(b)]);
    }
    let out = run("node", &args);
    let lines: Vec<Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 2 * pairs.len());
    for pair in lines.chunks(2) {
        let (before, after) = (&pair[0], &pair[1]);
        eprintln!(
            "validator: {}: {} errors, {} warnings, {} infos (the original: {} errors, {} warnings, {} infos)",
            after["file"],
            after["errors"],
            after["warnings"],
            after["infos"],
            before["errors"],
            before["warnings"],
            before["infos"]
        );
        assert_eq!(after["errors"], 0, "{after}");
        for field in ["warnings", "infos", "hints"] {
            assert!(
                after[field].as_u64() <= before[field].as_u64(),
                "{}: more {field} than the original: {after}",
                after["file"]
            );
        }
    }
}
