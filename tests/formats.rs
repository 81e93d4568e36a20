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
