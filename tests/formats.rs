//! Clip formats are recognised by their bytes: the formats gwo-keys knows
//! but does not read are refused in one line saying what the file is and
//! what to convert it with, and `-` reads a clip from standard input.

mod common;

use assert_cmd::Command;
use common::fixture;

fn gwo_keys() -> Command {
    Command::cargo_bin("gwo-keys").expect("binary built")
}

#[test]
fn foreign_formats_are_named_not_parsed_as_bvh() {
    let dir = tempfile::tempdir().unwrap();
    let mut c3d = vec![0u8; 1024];
    c3d[0] = 2;
    c3d[1] = 0x50;
    let cases: [(&str, Vec<u8>, &str); 5] = [
        (
            "walk.bvh",
            b"Kaydara FBX Binary  \0\x1a\0\xe8\x1c\0\0".to_vec(),
            "is an FBX file (binary, Kaydara)",
        ),
        (
            "walk.fbx",
            b"; FBX 7.4.0 project file\nFBXHeaderExtension:  {\n".to_vec(),
            "is an FBX file (ASCII)",
        ),
        ("trial.c3d", c3d, "is a C3D file"),
        (
            "scene.dae",
            b"<?xml version=\"1.0\"?>\n<COLLADA xmlns=\"x\">".to_vec(),
            "is a COLLADA file",
        ),
        (
            "skeleton.asf",
            b":version 1.10\n:name VICON\n:units\n  length 0.45\n:root\n".to_vec(),
            "is an ASF skeleton, which holds no motion",
        ),
    ];
    for (name, bytes, says) in cases {
        let path = dir.path().join(name);
        std::fs::write(&path, bytes).unwrap();
        for command in ["extract", "info", "view"] {
            let out = gwo_keys().arg(command).arg(&path).output().unwrap();
            assert_eq!(out.status.code(), Some(2), "{command} {name}");
            let err = String::from_utf8(out.stderr).unwrap();
            assert_eq!(err.lines().count(), 1, "{command} {name}: {err}");
            assert!(
                err.contains(name) && err.contains(says),
                "{command} {name}: {err}"
            );
            assert!(out.stdout.is_empty());
        }
    }
}

#[test]
fn dash_reads_the_clip_from_standard_input() {
    let path = fixture("wave.bvh");
    let from_file = gwo_keys()
        .args(["extract", "--stable"])
        .arg(&path)
        .output()
        .unwrap();
    let from_stdin = gwo_keys()
        .args(["extract", "--stable", "-"])
        .pipe_stdin(&path)
        .unwrap()
        .output()
        .unwrap();
    assert!(from_stdin.status.success(), "{from_stdin:?}");
    let a = String::from_utf8(from_file.stdout).unwrap();
    let b = String::from_utf8(from_stdin.stdout).unwrap();
    let name = format!("\"file\":\"{}\"", path.display());
    assert!(a.contains(&name));
    assert_eq!(a.replace(&name, "\"file\":\"-\""), b);
    // Garbage on standard input is a one-line error naming it.
    let out = gwo_keys()
        .args(["info", "-"])
        .write_stdin("HIERARCHY\nROOT\n")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.starts_with("error: -:"), "{err}");
}

/// An AMC motion is read with its skeleton: named before it, beside it, or
/// by `--skeleton`, all alike; every output works on it; a folder finds its
/// AMC files, and one without a skeleton is a failure record.
#[test]
fn amc_motions_are_read_with_their_skeleton_in_every_form() {
    let Some(shared) =
        common::shared_asfamc("amc_motions_are_read_with_their_skeleton_in_every_form")
    else {
        return;
    };
    let asf = shared.join("cmu_09_06_run.asf");
    let amc = shared.join("cmu_09_06_run.amc");
    let dir = tempfile::tempdir().unwrap();
    let stable = |args: &[&std::ffi::OsStr]| {
        let out = gwo_keys().args(args).arg("--stable").output().unwrap();
        assert!(out.status.success(), "{args:?}: {out:?}");
        String::from_utf8(out.stdout).unwrap()
    };
    let beside = stable(&["extract".as_ref(), amc.as_os_str()]);
    let pair = stable(&["extract".as_ref(), asf.as_os_str(), amc.as_os_str()]);
    let lone = dir.path().join("motion.amc");
    std::fs::copy(&amc, &lone).unwrap();
    let flag = stable(&[
        "extract".as_ref(),
        lone.as_os_str(),
        "--skeleton".as_ref(),
        asf.as_os_str(),
    ]);
    assert_eq!(beside, pair);
    let name = |path: &std::path::Path| format!("\"file\":\"{}\"", path.display());
    assert_eq!(beside.replace(&name(&amc), &name(&lone)), flag);
    let report: serde_json::Value = serde_json::from_str(&beside).unwrap();
    assert_eq!(report["frames"], 141);
    assert_eq!(report["units"], "cmu");
    assert!((report["frame_time"].as_f64().unwrap() - 1.0 / 120.0).abs() < 1e-15);
    // The outputs of a single clip, with the skeleton named first.
    let out = gwo_keys()
        .arg("extract")
        .arg(&asf)
        .arg(&amc)
        .arg("--plot")
        .arg(dir.path().join("p.svg"))
        .arg("--gltf")
        .arg(dir.path().join("k.glb"))
        .arg("--write-keys")
        .arg(dir.path().join("k.bvh"))
        .arg("-o")
        .arg(dir.path().join("r.json"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{out:?}");
    for f in ["p.svg", "k.glb", "k.bvh", "r.json"] {
        assert!(
            std::fs::metadata(dir.path().join(f)).unwrap().len() > 100,
            "{f}"
        );
    }
    // An output onto the skeleton is refused before any work.
    let out = gwo_keys()
        .arg("extract")
        .arg(&lone)
        .arg("--skeleton")
        .arg(dir.path().join("k.bvh"))
        .arg("--write-keys")
        .arg(dir.path().join("k.bvh"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    // A folder: the AMC beside its skeleton is a report, the lone one a failure record.
    let folder = dir.path().join("takes");
    std::fs::create_dir(&folder).unwrap();
    std::fs::copy(&asf, folder.join("cmu_09_06_run.asf")).unwrap();
    std::fs::copy(&amc, folder.join("cmu_09_06_run.amc")).unwrap();
    std::fs::copy(&amc, folder.join("orphan.amc")).unwrap();
    let out = gwo_keys()
        .args(["extract", "-r", "--stable"])
        .arg(&folder)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(3), "{out:?}");
    let records = common::records(&String::from_utf8(out.stdout).unwrap());
    assert_eq!(records.len(), 2);
    assert_eq!(records[0]["frames"], 141);
    assert!(
        records[1]["failure"]
            .as_str()
            .unwrap()
            .contains("orphan.amc: is an AMC motion with no skeleton beside it"),
        "{:?}",
        records[1]
    );
}

/// A glTF file is a clip: its first animation by default, another by name
/// or index, listed by `info`; an unknown one is a one-line error.
#[test]
fn gltf_animations_are_clips() {
    let Some(shared) = common::shared_gltf("gltf_animations_are_clips") else {
        return;
    };
    let fox = shared.join("khronos_fox.glb");
    let run = |extra: &[&str]| {
        gwo_keys()
            .arg("extract")
            .arg(&fox)
            .args(["--stable"])
            .args(extra)
            .output()
            .unwrap()
    };
    let report = |out: std::process::Output| -> serde_json::Value {
        assert!(out.status.success(), "{out:?}");
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let survey = report(run(&[]));
    assert_eq!(survey["frames"], 83);
    assert_eq!(survey["units"], "m");
    assert_eq!(survey["units_guessed"], false);
    assert_eq!(report(run(&["--animation", "0"])), survey);
    let walk = report(run(&["--animation", "Walk"]));
    assert_eq!(report(run(&["--animation", "1"])), walk);
    assert_ne!(walk["frames"], survey["frames"]);
    let out = run(&["--animation", "Gallop"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("khronos_fox.glb"), "{err}");
    let info = gwo_keys()
        .args(["info", "--json"])
        .arg(&fox)
        .output()
        .unwrap();
    let info: serde_json::Value = serde_json::from_slice(&info.stdout).unwrap();
    let names: Vec<&str> = info["animations"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["Survey", "Walk", "Run"]);
}

/// Every command that takes a clip reads `-` as standard input.
#[test]
fn every_clip_command_reads_standard_input() {
    let path = fixture("wave.bvh");
    let dir = tempfile::tempdir().unwrap();
    let keys = dir.path().join("keys.json");
    let out = gwo_keys()
        .arg("extract")
        .arg(&path)
        .arg("-o")
        .arg(&keys)
        .output()
        .unwrap();
    assert!(out.status.success());
    let o = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let k = keys.to_str().unwrap();
    let commands: [Vec<String>; 6] = [
        vec!["view".into(), "-".into(), "-o".into(), o("v.html")],
        vec![
            "plot".into(),
            "-".into(),
            "--keys".into(),
            k.into(),
            "-o".into(),
            o("p.svg"),
        ],
        vec!["score".into(), "-".into(), "--keys".into(), k.into()],
        vec![
            "reconstruct".into(),
            "-".into(),
            "--keys".into(),
            k.into(),
            "-o".into(),
            o("r.bvh"),
        ],
        vec![
            "export".into(),
            "-".into(),
            "--keys".into(),
            k.into(),
            "-o".into(),
            o("e.glb"),
        ],
        vec!["info".into(), "-".into()],
    ];
    for args in commands {
        let out = gwo_keys()
            .args(&args)
            .pipe_stdin(&path)
            .unwrap()
            .output()
            .unwrap();
        assert!(out.status.success(), "{args:?}: {out:?}");
    }
    let summary: serde_json::Value = serde_json::from_slice(
        &gwo_keys()
            .args(["export", "-", "--all-frames", "-o", &o("all.glb")])
            .pipe_stdin(&path)
            .unwrap()
            .output()
            .unwrap()
            .stdout,
    )
    .unwrap();
    assert_eq!(
        summary["sizes"]["bvh"].as_u64(),
        Some(std::fs::metadata(&path).unwrap().len())
    );
}
