//! Helpers shared by the integration tests: fixture paths, the shared mocap
//! folder, a naive evaluator written independently of the library's
//! prefix sums (it interpolates every frame, channel by channel), and naive
//! forward kinematics by rotation matrices.

#![allow(dead_code)] // each test binary uses a different subset

pub mod naive_gltf;

use std::path::{Path, PathBuf};

use gwo_keys::clip::Clip;
use gwo_keys::clip::skeleton::Channel;

/// Every fixture that loads (the malformed ones live in `fixtures/bad`).
pub const VALID_FIXTURES: [&str; 10] = [
    "piecewise_linear.bvh",
    "wave.bvh",
    "six_channels.bvh",
    "static.bvh",
    "single_frame.bvh",
    "two_frames.bvh",
    "crlf_tabs.bvh",
    "extra_row.bvh",
    "root_only.bvh",
    "repeated_axes.bvh",
];

/// Runs `command`, which must succeed (else its stderr is the failure); its stdout.
pub fn succeed(command: &mut std::process::Command) -> Vec<u8> {
    let out = command.output().expect("the command runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

/// `fixtures/NAME`.
pub fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures")
        .join(name)
}

/// `../shared/mocap`, or `None` (with a message saying the tests are skipped).
pub fn shared_mocap(test: &str) -> Option<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/mocap");
    if dir.is_dir() {
        Some(dir)
    } else {
        // Written to the stderr handle directly: libtest captures eprintln! of
        // passing tests, and a skip must be visible.
        use std::io::Write;
        let _ = writeln!(
            std::io::stderr(),
            "SKIPPED {test}: ../shared/mocap is absent (real-data checks need it)"
        );
        None
    }
}

/// `../shared/asfamc` (ASF/AMC pairs), or `None` (with a message saying the
/// test is skipped).
pub fn shared_asfamc(test: &str) -> Option<PathBuf> {
    shared_folder("asfamc", test)
}

/// `../shared/gltf` (real glTF animations), or `None` (with a message
/// saying the test is skipped).
pub fn shared_gltf(test: &str) -> Option<PathBuf> {
    shared_folder("gltf", test)
}

/// `../shared/NAME`, or `None` after saying on stderr that `test` is skipped.
fn shared_folder(name: &str, test: &str) -> Option<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared")
        .join(name);
    if dir.is_dir() {
        Some(dir)
    } else {
        use std::io::Write;
        let _ = writeln!(
            std::io::stderr(),
            "SKIPPED {test}: ../shared/{name} is absent (real-data checks need it)"
        );
        None
    }
}

/// Every `.bvh` in `dir`, sorted.
pub fn bvh_files(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("readable dir")
        .map(|e| e.expect("dir entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "bvh"))
        .collect();
    files.sort();
    files
}

/// Naive eq. (12): mean over frames of the squared per-channel linear
/// interpolation error between consecutive keys. `rows[n]` is frame n.
pub fn naive_error(rows: &[Vec<f64>], keys: &[usize]) -> f64 {
    let n = rows.len();
    assert!(keys.first() == Some(&0) && keys.last() == Some(&(n - 1)));
    let mut total = 0.0;
    for frame in 0..n {
        // The keys around this frame.
        let right = keys
            .iter()
            .position(|&k| k >= frame)
            .expect("last key is n-1");
        if keys[right] == frame {
            continue;
        }
        let (i, j) = (keys[right - 1], keys[right]);
        let t = (frame - i) as f64 / (j - i) as f64;
        for ((&f, &a), &b) in rows[frame].iter().zip(&rows[i]).zip(&rows[j]) {
            let d = f - (a + t * (b - a));
            total += d * d;
        }
    }
    total / n as f64
}

/// Naive eq. (9) with Emax from eq. (11).
pub fn naive_fitness(rows: &[Vec<f64>], keys: &[usize], weight: f64) -> f64 {
    let n = rows.len();
    let e = naive_error(rows, keys);
    let emax = if n >= 2 {
        naive_error(rows, &[0, n - 1])
    } else {
        0.0
    };
    let ratio = if emax > 0.0 { e / emax } else { 0.0 };
    weight * ratio + (1.0 - weight) * keys.len() as f64 / n as f64
}

/// Rows of a loaded clip as owned vectors.
pub fn rows_of(motion: &gwo_keys::clip::motion::Motion) -> Vec<Vec<f64>> {
    motion.rows().map(|r| r.to_vec()).collect()
}

/// Relative difference, with an absolute floor for values near zero.
pub fn rel_diff(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-300)
}

/// All key sets over n frames that contain 0 and n-1, by brute force.
pub fn all_key_sets(n: usize) -> Vec<Vec<usize>> {
    if n == 1 {
        return vec![vec![0]];
    }
    let inner = n - 2;
    (0u64..1 << inner)
        .map(|mask| {
            let mut keys = vec![0];
            keys.extend((0..inner).filter(|b| mask >> b & 1 == 1).map(|b| b + 1));
            keys.push(n - 1);
            keys
        })
        .collect()
}

/// Whether the environment asks to rewrite golden files and fixtures.
pub fn blessing() -> bool {
    std::env::var_os("GWO_KEYS_BLESS").is_some()
}

/// A clip of two root joints (a prop beside a figure), as some exporters write.
pub const TWO_ROOTS: &str = "HIERARCHY\nROOT body\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n \
     JOINT head\n {\n  OFFSET 0 20 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n  End Site\n  {\n   OFFSET 0 5 0\n  }\n }\n}\n\
     ROOT prop\n{\n OFFSET 50 0 0\n CHANNELS 3 Xposition Yposition Zposition\n End Site\n {\n  OFFSET 0 10 0\n }\n}\n\
     MOTION\nFrames: 3\nFrame Time: 0.1\n0 0 0 0 0 0 0 0 0 50 0 0\n1 0 0 10 0 0 20 0 0 50 1 0\n2 0 0 20 0 0 40 0 0 50 2 0\n";

/// A root with six channels (ZXY rotations) and one child joint `child`
/// with three (ZXY), at `offset` from the root, its End Site at `end`:
/// nine motion columns.
pub fn two_joint_skeleton(
    child: &str,
    offset: [f64; 3],
    end: [f64; 3],
) -> gwo_keys::clip::skeleton::Skeleton {
    use gwo_keys::clip::skeleton::{Channel::*, Joint, Skeleton};
    Skeleton {
        joints: vec![
            Joint {
                name: "Hips".into(),
                parent: None,
                offset: [0.0; 3],
                channels: vec![
                    Xposition, Yposition, Zposition, Zrotation, Xrotation, Yrotation,
                ],
                first_column: 0,
                end_site: None,
                line: 0,
            },
            Joint {
                name: child.into(),
                parent: Some(0),
                offset,
                channels: vec![Zrotation, Xrotation, Yrotation],
                first_column: 6,
                end_site: Some(end),
                line: 0,
            },
        ],
    }
}

/// JSON Lines records without their timings (`elapsed_ms`), to compare runs.
pub fn records(text: &str) -> Vec<serde_json::Value> {
    text.lines()
        .map(|l| {
            let mut v: serde_json::Value = serde_json::from_str(l).unwrap();
            v.as_object_mut().unwrap().remove("elapsed_ms");
            v
        })
        .collect()
}

/// `frames` frames of the wave fixture, repeated: a clip that takes long.
pub fn long_clip(path: &Path, frames: usize) {
    let text = std::fs::read_to_string(fixture("wave.bvh")).unwrap();
    let (head, motion) = text.split_once("MOTION").unwrap();
    let rows: Vec<&str> = motion.lines().skip(3).filter(|l| !l.is_empty()).collect();
    let mut out = format!("{head}MOTION\nFrames: {frames}\nFrame Time: 0.03333333333333333\n");
    for k in 0..frames {
        out.push_str(rows[k % rows.len()]);
        out.push('\n');
    }
    std::fs::write(path, out).unwrap();
}

/// A 3x3 rotation matrix, row by row.
type M3 = [[f64; 3]; 3];

fn mul(a: &M3, b: &M3) -> M3 {
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

fn apply(a: &M3, v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| (0..3).map(|k| a[i][k] * v[k]).sum())
}

fn axis(channel: Channel, degrees: f64) -> M3 {
    let (s, c) = degrees.to_radians().sin_cos();
    match channel {
        Channel::Xrotation => [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]],
        Channel::Yrotation => [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]],
        _ => [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]],
    }
}

/// World positions of the joints, then the End Sites, of one frame by
/// rotation matrices, written without the library's quaternions: each
/// rotation channel in the order written, however many a joint has.
pub fn naive_pose(clip: &Clip, frame: usize) -> Vec<[f64; 3]> {
    let row = clip.motion.frame(frame);
    let id: M3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let mut world: Vec<(M3, [f64; 3])> = Vec::new();
    for joint in &clip.skeleton.joints {
        let mut t = joint.offset;
        let mut r = id;
        for (k, &c) in joint.channels.iter().enumerate() {
            let v = row[joint.first_column + k];
            match c {
                Channel::Xposition => t[0] = v,
                Channel::Yposition => t[1] = v,
                Channel::Zposition => t[2] = v,
                rot => r = mul(&r, &axis(rot, v)),
            }
        }
        world.push(match joint.parent {
            None => (r, t),
            Some(p) => {
                let (pr, pt) = world[p];
                let moved = apply(&pr, t);
                (
                    mul(&pr, &r),
                    [pt[0] + moved[0], pt[1] + moved[1], pt[2] + moved[2]],
                )
            }
        });
    }
    let mut points: Vec<[f64; 3]> = world.iter().map(|w| w.1).collect();
    for (joint, (r, t)) in clip.skeleton.joints.iter().zip(&world) {
        if let Some(e) = joint.end_site {
            let m = apply(r, e);
            points.push([t[0] + m[0], t[1] + m[1], t[2] + m[2]]);
        }
    }
    points
}
