//! `gwo-keys reduce`: every animation of a glTF file keyed afresh per track.
//! The figures it prints are checked against a naive player written apart
//! from the library (tests/common/naive_gltf.rs). The parts it does not
//! touch must keep their JSON text and their bytes. Counts, containers,
//! folders, refusals and determinism are checked too.

mod common;

use std::path::{Path, PathBuf};

use assert_cmd::Command;
use common::naive_gltf::Glb;
use common::{fixture, shared_gltf, shared_mocap};
use serde_json::Value;
use serde_json::value::RawValue;

fn gwo_keys() -> Command {
    Command::cargo_bin("gwo-keys").expect("binary built")
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Runs `gwo-keys args`, which must succeed; its stdout lines as JSON.
fn lines(args: &[&str]) -> Vec<Value> {
    let out = gwo_keys().args(args).output().expect("runs");
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// Every frame of a clip exported as a .glb in `dir`.
fn all_frames(clip: &Path, dir: &Path, name: &str) -> PathBuf {
    let glb = dir.join(name);
    let out = gwo_keys()
        .args(["export", s(clip), "--all-frames", "-o", s(&glb)])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    glb
}

/// The naive joint RMSE and worst displacement (metres) of animation `a`
/// of `reduced` against `original`, at `frames` frames `step` apart from
/// `start`: every node but the mesh's, in the scene's space.
fn naive_error(original: &Glb, reduced: &Glb, a: usize, frames: usize, step: f64) -> (f64, f64) {
    let skip = original.mesh_nodes();
    let (mut sum, mut count, mut worst) = (0.0, 0usize, 0.0f64);
    for f in 0..frames {
        let t = f as f64 * step;
        let p = original.world(&original.trs_at(a, t));
        let q = reduced.world(&reduced.trs_at(a, t));
        for (i, (x, y)) in p.iter().zip(&q).enumerate() {
            if skip.contains(&i) {
                continue;
            }
            let d = ((x[0] - y[0]).powi(2) + (x[1] - y[1]).powi(2) + (x[2] - y[2]).powi(2)).sqrt();
            sum += d * d;
            count += 1;
            worst = worst.max(d);
        }
    }
    ((sum / count as f64).sqrt(), worst)
}

fn f(v: &Value, key: &str) -> f64 {
    v[key].as_f64().unwrap_or_else(|| panic!("{key} in {v}"))
}

fn u(v: &Value, key: &str) -> usize {
    v[key].as_u64().unwrap_or_else(|| panic!("{key} in {v}")) as usize
}

#[test]
fn the_printed_error_is_the_naive_players_and_within_the_tolerance() {
    let dir = tempfile::tempdir().unwrap();
    for (clip, tolerance, cm) in [
        (fixture("wave.bvh"), "1cm", 1.0),
        (fixture("repeated_axes.bvh"), "2mm", 0.2),
        (fixture("piecewise_linear.bvh"), "0.5%", f64::INFINITY),
    ] {
        let stem = clip.file_stem().unwrap().to_str().unwrap().to_string();
        let glb = all_frames(&clip, dir.path(), &format!("{stem}.glb"));
        let out = dir.path().join(format!("{stem}.reduced.glb"));
        let line = &lines(&["reduce", s(&glb), "-o", s(&out), "--tolerance", tolerance])[0];
        let original = Glb::parse(&std::fs::read(&glb).unwrap());
        let reduced = Glb::parse(&std::fs::read(&out).unwrap());
        let (frames, fps) = (u(line, "frames"), f(line, "fps"));
        let (rmse, worst) = naive_error(&original, &reduced, 0, frames, 1.0 / fps);
        eprintln!(
            "{stem}: {} -> {} keys, {:.4} cm RMSE, {:.4} cm worst (naive {:.4} / {:.4})",
            u(line, "keys_before"),
            u(line, "keys_after"),
            f(line, "rmse_cm"),
            f(line, "worst_cm"),
            rmse * 100.0,
            worst * 100.0
        );
        // The clip's points are the skeleton's joints and End Sites, the
        // naive player's every node but the mesh's: the same points.
        assert!(
            (rmse * 100.0 - f(line, "rmse_cm")).abs() < 1e-4,
            "{stem}: {line}"
        );
        assert!(
            (worst * 100.0 - f(line, "worst_cm")).abs() < 1e-4,
            "{stem}: {line}"
        );
        assert!(f(line, "worst_cm") <= cm + 1e-4, "{stem}: {line}");
        assert!(
            u(line, "keys_after") < u(line, "keys_before"),
            "{stem}: {line}"
        );
        assert!(
            u(line, "bytes_after") < u(line, "bytes_before"),
            "{stem}: {line}"
        );
        assert_eq!(
            u(line, "keys_after"),
            sampler_keys(&reduced.json, 0),
            "{stem}: the keys printed are the file's"
        );
    }
}

/// Keys over the samplers of animation `a`.
fn sampler_keys(json: &Value, a: usize) -> usize {
    json["animations"][a]["samplers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| {
            json["accessors"][s["input"].as_u64().unwrap() as usize]["count"]
                .as_u64()
                .unwrap() as usize
        })
        .sum()
}

/// The raw text of each top-level member of a GLB's JSON.
fn members(bytes: &[u8]) -> Vec<(String, String)> {
    let len = u32::from_le_bytes([bytes[12], bytes[13], bytes[14], bytes[15]]) as usize;
    let map: serde_json::Map<String, Value> = serde_json::from_slice(&bytes[20..20 + len]).unwrap();
    let raw: std::collections::BTreeMap<String, Box<RawValue>> =
        serde_json::from_slice(&bytes[20..20 + len]).unwrap();
    map.keys()
        .map(|k| (k.clone(), raw[k].get().to_string()))
        .collect()
}

/// The accessors meshes and skins use, with their JSON and their bytes.
fn mesh_data(glb: &Glb) -> Vec<(usize, Value, Vec<Vec<f64>>)> {
    let mut used = std::collections::BTreeSet::new();
    for m in glb.json["meshes"].as_array().into_iter().flatten() {
        for p in m["primitives"].as_array().unwrap() {
            used.extend(
                p["attributes"]
                    .as_object()
                    .unwrap()
                    .values()
                    .map(|v| v.as_u64().unwrap()),
            );
            used.extend(p["indices"].as_u64());
            for t in p["targets"].as_array().into_iter().flatten() {
                used.extend(t.as_object().unwrap().values().map(|v| v.as_u64().unwrap()));
            }
        }
    }
    for s in glb.json["skins"].as_array().into_iter().flatten() {
        used.extend(s["inverseBindMatrices"].as_u64());
    }
    used.into_iter()
        .map(|i| {
            let i = i as usize;
            let mut a = glb.json["accessors"][i].clone();
            a.as_object_mut().unwrap().remove("bufferView");
            (i, a, glb.accessor(i))
        })
        .collect()
}

/// The bytes of each image's view.
fn images(glb: &Glb) -> Vec<Vec<u8>> {
    glb.json["images"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|im| im["bufferView"].as_u64())
        .map(|v| {
            let view = &glb.json["bufferViews"][v as usize];
            let at = view["byteOffset"].as_u64().unwrap_or(0) as usize;
            glb.bin[at..at + view["byteLength"].as_u64().unwrap() as usize].to_vec()
        })
        .collect()
}

fn untouched(input: &Path, output: &Path) {
    let (a, b) = (
        std::fs::read(input).unwrap(),
        std::fs::read(output).unwrap(),
    );
    let changed = ["accessors", "bufferViews", "buffers", "animations"];
    let (ma, mb) = (members(&a), members(&b));
    let kept = |m: &[(String, String)]| -> Vec<(String, String)> {
        m.iter()
            .filter(|(k, _)| !changed.contains(&k.as_str()))
            .cloned()
            .collect()
    };
    assert_eq!(
        kept(&ma),
        kept(&mb),
        "{}: the untouched members keep their text",
        input.display()
    );
    let (ga, gb) = (Glb::parse(&a), Glb::parse(&b));
    assert_eq!(
        mesh_data(&ga),
        mesh_data(&gb),
        "{}: mesh and skin data",
        input.display()
    );
    assert_eq!(images(&ga), images(&gb), "{}: images", input.display());
    // Channels still drive the same properties of the same nodes.
    for (x, y) in ga.json["animations"]
        .as_array()
        .unwrap()
        .iter()
        .zip(gb.json["animations"].as_array().unwrap())
    {
        let targets = |v: &Value| -> Vec<Value> {
            v["channels"]
                .as_array()
                .unwrap()
                .iter()
                .map(|c| c["target"].clone())
                .collect()
        };
        assert_eq!(targets(x), targets(y));
        assert_eq!(x["name"], y["name"]);
    }
}

#[test]
fn meshes_skins_materials_and_images_keep_their_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let glb = all_frames(&fixture("wave.bvh"), dir.path(), "wave.glb");
    let out = dir.path().join("wave.reduced.glb");
    lines(&["reduce", s(&glb), "-o", s(&out)]);
    untouched(&glb, &out);
    let Some(shared) = shared_gltf("meshes_skins_materials_and_images_keep_their_bytes") else {
        return;
    };
    let out = dir.path().join("shared");
    let all = lines(&["reduce", s(&shared), "-o", s(&out), "--tolerance", "0.5%"]);
    let mut files = 0;
    for entry in std::fs::read_dir(&shared).unwrap() {
        let input = entry.unwrap().path();
        if input.extension().is_some_and(|e| e == "glb") {
            untouched(&input, &out.join(input.file_name().unwrap()));
            files += 1;
        }
    }
    assert_eq!(files, 5);
    for line in &all {
        assert!(line.get("error").is_none(), "{line}");
        assert!(u(line, "bytes_after") <= u(line, "bytes_before"), "{line}");
        if line["notes"].as_array().is_none_or(|n| n.is_empty()) {
            assert!(
                f(line, "worst_cm") <= 0.005 * f(line, "height_cm") + 1e-6,
                "{line}"
            );
        }
    }
    let before: u64 = std::fs::read_dir(&shared)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "glb"))
        .map(|p| p.metadata().unwrap().len())
        .sum();
    let after: u64 = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().metadata().unwrap().len())
        .sum();
    eprintln!("shared glTF files: {before} bytes -> {after} bytes at 0.5% of the height");
    assert!(after < before);
}

#[test]
fn the_shared_files_play_as_the_naive_player_says() {
    let Some(shared) = shared_gltf("the_shared_files_play_as_the_naive_player_says") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    // The Blender re-export runs children before parents and has STEP tracks;
    // the robot has 14 animations.
    for name in ["khronos_fox_blender_reexport.glb", "quaternius_robot.glb"] {
        let input = shared.join(name);
        let out = dir.path().join(name);
        let all = lines(&["reduce", s(&input), "-o", s(&out), "--tolerance", "1cm"]);
        let original = Glb::parse(&std::fs::read(&input).unwrap());
        let reduced = Glb::parse(&std::fs::read(&out).unwrap());
        for line in all.iter().take(3) {
            let a = u(line, "index");
            let (frames, fps) = (u(line, "frames"), f(line, "fps"));
            // Every sampler of these files starts at 0.
            let (_, worst) = naive_error(&original, &reduced, a, frames, 1.0 / fps);
            // The naive player's points are every node in the scene's space
            // (an armature node above the skeleton scales them); the
            // reducer's are the skeleton's joints, so compare worst to worst
            // within that scale.
            let scale = scene_scale(&original);
            assert!(
                (worst * 100.0 / scale - f(line, "worst_cm")).abs()
                    < 1e-3 + 1e-4 * f(line, "worst_cm"),
                "{name} {a}: naive {} cm / {scale}, printed {line}",
                worst * 100.0
            );
            assert!(f(line, "worst_cm") <= 1.0 + 1e-6, "{line}");
        }
    }
}

/// The uniform scale of the nodes above a file's skin (1 when none).
fn scene_scale(glb: &Glb) -> f64 {
    let nodes = glb.json["nodes"].as_array().unwrap();
    let joints: Vec<u64> = glb.json["skins"][0]["joints"]
        .as_array()
        .map_or(Vec::new(), |j| {
            j.iter().map(|v| v.as_u64().unwrap()).collect()
        });
    let mut parent = vec![None; nodes.len()];
    for (p, n) in nodes.iter().enumerate() {
        for c in n["children"].as_array().into_iter().flatten() {
            parent[c.as_u64().unwrap() as usize] = Some(p);
        }
    }
    let Some(&first) = joints.first() else {
        return 1.0;
    };
    let mut scale = 1.0;
    let mut at = parent[first as usize];
    while let Some(p) = at {
        if !joints.contains(&(p as u64)) {
            scale *= nodes[p]["scale"]
                .as_array()
                .map_or(1.0, |s| s[0].as_f64().unwrap());
        }
        at = parent[p];
    }
    scale
}

#[test]
fn count_ratio_and_sixteen_bit_rotations() {
    let dir = tempfile::tempdir().unwrap();
    let glb = all_frames(&fixture("wave.bvh"), dir.path(), "wave.glb");
    let out = dir.path().join("out.glb");
    let full = &lines(&["reduce", s(&glb), "-o", s(&out), "--tolerance", "1cm"])[0];
    let before = u(full, "rewritten_keys_before");
    let tracks = u(full, "tracks_rewritten");
    assert_eq!((before, tracks), (1800, 6), "{full}");
    for k in [2 * tracks, 3 * tracks + 1, before / 2] {
        let line = &lines(&["reduce", s(&glb), "-o", s(&out), "--count", &k.to_string()])[0];
        assert_eq!(u(line, "rewritten_keys_after"), k, "{line}");
        let reduced = Glb::parse(&std::fs::read(&out).unwrap());
        assert_eq!(sampler_keys(&reduced.json, 0), u(line, "keys_after"));
    }
    let line = &lines(&["reduce", s(&glb), "-o", s(&out), "--ratio", "0.25"])[0];
    assert_eq!(
        u(line, "rewritten_keys_after"),
        (before as f64 * 0.25).round() as usize,
        "{line}"
    );
    // Fewer than two keys a track is refused.
    let refused = gwo_keys()
        .args([
            "reduce",
            s(&glb),
            "-o",
            s(&out),
            "--count",
            &(2 * tracks - 1).to_string(),
        ])
        .output()
        .unwrap();
    assert_eq!(refused.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&refused.stderr).contains("fewer than 2"));

    // 16-bit rotations: smaller, and as close within a few 1e-5 of the figure.
    let wide = &lines(&["reduce", s(&glb), "-o", s(&out), "--tolerance", "1cm"])[0];
    let short = dir.path().join("short.glb");
    let narrow = &lines(&[
        "reduce",
        s(&glb),
        "-o",
        s(&short),
        "--tolerance",
        "1cm",
        "--rotation-bits",
        "16",
    ])[0];
    assert_eq!(u(wide, "keys_after"), u(narrow, "keys_after"));
    assert!(u(narrow, "bytes_after") < u(wide, "bytes_after"));
    let original = Glb::parse(&std::fs::read(&glb).unwrap());
    let reduced = Glb::parse(&std::fs::read(&short).unwrap());
    let (rmse, worst) = naive_error(
        &original,
        &reduced,
        0,
        u(narrow, "frames"),
        1.0 / f(narrow, "fps"),
    );
    assert!(
        (worst * 100.0 - f(narrow, "worst_cm")).abs() < 1e-4,
        "{narrow}"
    );
    assert!(
        (rmse * 100.0 - f(narrow, "rmse_cm")).abs() < 1e-4,
        "{narrow}"
    );
    assert!(
        (f(narrow, "worst_cm") - f(wide, "worst_cm")).abs() < 0.05,
        "{wide} {narrow}"
    );
}

#[test]
fn gltf_with_a_buffer_file_is_written_with_its_own() {
    let dir = tempfile::tempdir().unwrap();
    let glb = all_frames(&fixture("wave.bvh"), dir.path(), "wave.glb");
    // The same document as .gltf with its buffer in wave.bin.
    let g = Glb::parse(&std::fs::read(&glb).unwrap());
    let mut json = g.json.clone();
    json["buffers"][0]["uri"] = Value::from("wave.bin");
    std::fs::write(dir.path().join("wave.bin"), &g.bin).unwrap();
    let gltf = dir.path().join("wave.gltf");
    std::fs::write(&gltf, serde_json::to_vec(&json).unwrap()).unwrap();
    let out_dir = dir.path().join("out");
    std::fs::create_dir(&out_dir).unwrap();
    let out = out_dir.join("small wave.gltf");
    let from_gltf = &lines(&["reduce", s(&gltf), "-o", s(&out)])[0];
    let written: Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
    assert_eq!(written["buffers"][0]["uri"], "small%20wave.bin");
    assert!(out_dir.join("small wave.bin").is_file());
    let from_glb = &lines(&["reduce", s(&glb), "-o", s(&dir.path().join("w.glb"))])[0];
    for key in ["keys_after", "bytes_after"] {
        assert_eq!(from_gltf[key], from_glb[key]);
    }
    assert_eq!(from_gltf["worst_cm"], from_glb["worst_cm"]);
    // Such a file cannot go to standard output; a .glb can, byte for byte.
    let refused = gwo_keys()
        .args(["reduce", s(&gltf), "-o", "-"])
        .output()
        .unwrap();
    assert_eq!(refused.status.code(), Some(2));
    let piped = gwo_keys()
        .args(["reduce", s(&glb), "-o", "-"])
        .output()
        .unwrap();
    assert!(piped.status.success());
    assert_eq!(
        piped.stdout,
        std::fs::read(dir.path().join("w.glb")).unwrap()
    );
    assert!(String::from_utf8_lossy(&piped.stderr).contains("\"keys_after\""));
}

#[test]
fn the_same_input_gives_the_same_bytes_on_any_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let glb = all_frames(&fixture("repeated_axes.bvh"), dir.path(), "r.glb");
    let mut outputs = Vec::new();
    for threads in ["1", "2", "1"] {
        let out = dir.path().join(format!("out{threads}.glb"));
        lines(&[
            "--threads",
            threads,
            "reduce",
            s(&glb),
            "-o",
            s(&out),
            "--tolerance",
            "1mm",
        ]);
        outputs.push(std::fs::read(&out).unwrap());
    }
    assert_eq!(outputs[0], outputs[1]);
    assert_eq!(outputs[0], outputs[2]);
}

#[test]
fn bad_requests_are_one_line_errors_and_a_folder_keeps_going() {
    let dir = tempfile::tempdir().unwrap();
    let glb = all_frames(&fixture("wave.bvh"), dir.path(), "wave.glb");
    let refuse = |args: &[&str], says: &str| {
        let out = gwo_keys().args(args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?}");
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
        assert!(!err.contains("panicked"));
    };
    refuse(&["reduce", s(&glb), "-o", s(&glb)], "wave.glb");
    refuse(
        &["reduce", s(&glb), "-o", s(&dir.path().join("x.gltf"))],
        ".glb",
    );
    refuse(
        &[
            "reduce",
            s(&glb),
            "-o",
            s(&dir.path().join("x.glb")),
            "--ratio",
            "0",
        ],
        "--ratio",
    );
    refuse(
        &[
            "reduce",
            s(&glb),
            "-o",
            s(&dir.path().join("x.glb")),
            "--fps",
            "-1",
        ],
        "--fps",
    );
    refuse(
        &[
            "reduce",
            s(&glb),
            "-o",
            s(&dir.path().join("x.glb")),
            "--count",
            "9",
            "--ratio",
            "0.5",
        ],
        "at most one",
    );
    let bvh = fixture("wave.bvh");
    refuse(
        &["reduce", s(&bvh), "-o", s(&dir.path().join("x.glb"))],
        "wave.bvh",
    );
    assert!(!dir.path().join("x.glb").exists());

    // A folder: the broken file is a failure line, the others are written.
    let folder = dir.path().join("in");
    std::fs::create_dir(&folder).unwrap();
    std::fs::copy(&glb, folder.join("a.glb")).unwrap();
    let mut cut = std::fs::read(&glb).unwrap();
    cut.truncate(cut.len() / 2);
    std::fs::write(folder.join("b.glb"), cut).unwrap();
    std::fs::copy(&glb, folder.join("c.glb")).unwrap();
    let out = dir.path().join("out");
    let run = gwo_keys()
        .args(["reduce", s(&folder), "-o", s(&out)])
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(3));
    let records: Vec<Value> = String::from_utf8_lossy(&run.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(records.len(), 3);
    assert!(records[1]["error"].as_str().unwrap().contains("b.glb"));
    assert!(out.join("a.glb").is_file() && out.join("c.glb").is_file());
    assert!(!out.join("b.glb").exists());
    refuse(&["reduce", s(&folder), "-o", s(&folder)], "input folder");
    let empty = dir.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    refuse(&["reduce", s(&empty), "-o", s(&out)], "no .glb");
}

#[test]
fn a_shared_clip_exported_is_reduced_below_its_tolerance() {
    let Some(mocap) = shared_mocap("a_shared_clip_exported_is_reduced_below_its_tolerance") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let clip = mocap.join("cmu_02_01_walk.bvh");
    let glb = all_frames(&clip, dir.path(), "walk.glb");
    let out = dir.path().join("walk.reduced.glb");
    let line = &lines(&["reduce", s(&glb), "-o", s(&out), "--tolerance", "1cm"])[0];
    let original = Glb::parse(&std::fs::read(&glb).unwrap());
    let reduced = Glb::parse(&std::fs::read(&out).unwrap());
    let (rmse, worst) = naive_error(
        &original,
        &reduced,
        0,
        u(line, "frames"),
        1.0 / f(line, "fps"),
    );
    eprintln!("{line}");
    assert!((worst * 100.0 - f(line, "worst_cm")).abs() < 1e-4);
    assert!((rmse * 100.0 - f(line, "rmse_cm")).abs() < 1e-4);
    assert!(worst <= 0.01 + 1e-6);
    assert!(u(line, "keys_after") * 4 < u(line, "keys_before"), "{line}");
}

/// Regression (found by the reduce fuzz target): a file of six keys, two
/// tracks unevenly keyed over 8,209 s, was sampled at 30 fps to 246,278
/// frames and the per-track solve ran for hours. Uneven keys are now
/// sampled to at most 4 frames per key (1,000 at least).
#[test]
fn a_few_uneven_keys_over_hours_are_sampled_to_a_bounded_number_of_frames() {
    let dir = tempfile::tempdir().unwrap();
    let input = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/regressions/reduce_uneven_keys_over_hours.glb");
    let out = dir.path().join("out.glb");
    let records = lines(&["reduce", s(&input), "-o", s(&out)]);
    assert_eq!(records.len(), 1);
    let r = &records[0];
    assert_eq!(r["frames"], 1000, "{r}");
    assert_eq!(r["keys_before"], 6);
    // 999 steps over the keys' span, 0.007827 s to 8209.25 s.
    let fps = r["fps"].as_f64().unwrap();
    assert!((fps - 999.0 / (8209.25 - 0.007827)).abs() < 1e-6, "{fps}");
    assert!(out.is_file());
}
