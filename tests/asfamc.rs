//! ASF/AMC input on the real pairs of `../shared/asfamc`: joint positions
//! against an independent forward kinematics written here from the Acclaim
//! numbers, and against the cgspeed BVH conversions of the same trials;
//! every pair against its MANIFEST; malformed pairs as one-line errors.

mod common;

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use common::{shared_asfamc, shared_mocap};
use gwo_keys::clip::kinematics::{point_names, pose};
use gwo_keys::clip::units::{Unit, UnitChoice, Units};
use gwo_keys::io::{asfamc, bvh};

type M3 = [[f64; 3]; 3];

fn mul(a: &M3, b: &M3) -> M3 {
    let mut out = [[0.0; 3]; 3];
    for (i, row) in out.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    out
}

fn apply(a: &M3, v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| (0..3).map(|k| a[i][k] * v[k]).sum())
}

fn transpose(a: &M3) -> M3 {
    [0, 1, 2].map(|i| [0, 1, 2].map(|j| a[j][i]))
}

/// Rotation by `degrees` about axis 0, 1 or 2.
fn about(axis: usize, degrees: f64) -> M3 {
    let (s, c) = degrees.to_radians().sin_cos();
    match axis {
        0 => [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]],
        1 => [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]],
        _ => [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]],
    }
}

/// Rz(z) * Ry(y) * Rx(x): X applied first.
fn xyz(angles: [f64; 3]) -> M3 {
    compose(X_FIRST, angles)
}

/// Rotation by angles about X, Y and Z, applied in `order` (first listed first).
fn compose(order: [usize; 3], angles: [f64; 3]) -> M3 {
    let [a, b, c] = order;
    mul(
        &about(c, angles[c]),
        &mul(&about(b, angles[b]), &about(a, angles[a])),
    )
}

const X_FIRST: [usize; 3] = [0, 1, 2];
const Z_FIRST: [usize; 3] = [2, 1, 0];

/// A bone as the naive reader keeps it.
struct NaiveBone {
    vector: [f64; 3],
    axis: [f64; 3],
    dof: Vec<usize>,
    children: Vec<String>,
}

/// A deliberately small reader for the CMU files (all `axis ... XYZ`,
/// degrees, root `order TX TY TZ RX RY RZ` and `orientation 0 0 0`).
fn naive_asf(text: &str) -> HashMap<String, NaiveBone> {
    let mut bones = HashMap::new();
    bones.insert(
        "root".to_string(),
        NaiveBone {
            vector: [0.0; 3],
            axis: [0.0; 3],
            dof: vec![],
            children: vec![],
        },
    );
    let mut name = String::new();
    let (mut dir, mut len, mut axis, mut dof) = ([0.0; 3], 0.0, [0.0; 3], vec![]);
    let mut in_hierarchy = false;
    for line in text.lines() {
        let t: Vec<&str> = line.split_whitespace().collect();
        let Some(&key) = t.first() else { continue };
        let nums = |k: usize| -> [f64; 3] { [1, 2, 3].map(|i| t[k + i - 1].parse().unwrap()) };
        match key {
            ":hierarchy" => in_hierarchy = true,
            "begin" | "end" if in_hierarchy => {}
            _ if in_hierarchy => {
                let children = t[1..].iter().map(|s| s.to_string()).collect();
                bones.get_mut(t[0]).unwrap().children = children;
            }
            "order" => assert_eq!(t[1..], ["TX", "TY", "TZ", "RX", "RY", "RZ"]),
            "orientation" => assert_eq!(nums(1), [0.0; 3]),
            "name" => name = t[1].to_string(),
            "direction" => dir = nums(1),
            "length" => len = t[1].parse().unwrap(),
            "axis" if t.len() == 5 => {
                assert_eq!(t[4], "XYZ");
                axis = nums(1);
            }
            "dof" => {
                dof = t[1..]
                    .iter()
                    .map(|d| ["rx", "ry", "rz"].iter().position(|x| x == d).unwrap())
                    .collect()
            }
            "end" => {
                let bone = NaiveBone {
                    vector: dir.map(|d| d * len),
                    axis,
                    dof: std::mem::take(&mut dof),
                    children: vec![],
                };
                bones.insert(std::mem::take(&mut name), bone);
                axis = [0.0; 3];
            }
            _ => {}
        }
    }
    bones
}

/// Frames of an AMC: bone name -> values.
fn naive_amc(text: &str) -> Vec<HashMap<String, Vec<f64>>> {
    let mut frames: Vec<HashMap<String, Vec<f64>>> = Vec::new();
    for line in text.lines() {
        let t: Vec<&str> = line.split_whitespace().collect();
        match t.as_slice() {
            [] => {}
            [first, ..] if first.starts_with(':') || first.starts_with('#') => {}
            [n] if n.parse::<usize>().is_ok() => frames.push(HashMap::new()),
            [name, values @ ..] => {
                let v = values.iter().map(|s| s.parse().unwrap()).collect();
                frames.last_mut().unwrap().insert(name.to_string(), v);
            }
        }
    }
    frames
}

/// Bone start positions by name (and `<bone> End Site` for the leaves):
/// W_b = W_parent * C * M * C^T, the bone's end at start + W_b * vector.
fn naive_pose(
    bones: &HashMap<String, NaiveBone>,
    frame: &HashMap<String, Vec<f64>>,
) -> HashMap<String, [f64; 3]> {
    naive_pose_in(bones, frame, X_FIRST, X_FIRST)
}

/// [`naive_pose`] with the dof and the axis angles applied in other orders.
fn naive_pose_in(
    bones: &HashMap<String, NaiveBone>,
    frame: &HashMap<String, Vec<f64>>,
    dof_order: [usize; 3],
    axis_order: [usize; 3],
) -> HashMap<String, [f64; 3]> {
    let root = &frame["root"];
    let mut out = HashMap::new();
    let mut stack = vec![(
        "root".to_string(),
        [root[0], root[1], root[2]],
        xyz([root[3], root[4], root[5]]),
    )];
    while let Some((name, start, parent_w)) = stack.pop() {
        let bone = &bones[&name];
        let w = if name == "root" {
            parent_w
        } else {
            let mut angles = [0.0; 3];
            if let Some(values) = frame.get(&name) {
                for (&axis, &v) in bone.dof.iter().zip(values) {
                    angles[axis] = v;
                }
            }
            let c = compose(axis_order, bone.axis);
            let m = compose(dof_order, angles);
            mul(&parent_w, &mul(&c, &mul(&m, &transpose(&c))))
        };
        out.insert(name.clone(), start);
        let step = apply(&w, bone.vector);
        let end = [0, 1, 2].map(|i| start[i] + step[i]);
        if bone.children.is_empty() {
            out.insert(format!("{name} End Site"), end);
        }
        for child in &bone.children {
            stack.push((child.clone(), end, w));
        }
    }
    out
}

fn distance(a: [f64; 3], b: glam::DVec3) -> f64 {
    (glam::DVec3::from_array(a) - b).length()
}

fn pair(dir: &Path, name: &str) -> (PathBuf, PathBuf) {
    (
        dir.join(format!("{name}.asf")),
        dir.join(format!("{name}.amc")),
    )
}

/// The cgspeed BVH joints whose positions equal the Acclaim bones' starts:
/// the root, legs and lower spine (cgspeed zeroes thorax and wrists).
const SAME_POINTS: [(&str, &str); 16] = [
    ("Hips", "root"),
    ("LHipJoint", "lhipjoint"),
    ("LeftUpLeg", "lfemur"),
    ("LeftLeg", "ltibia"),
    ("LeftFoot", "lfoot"),
    ("LeftToeBase", "ltoes"),
    ("LeftToeBase End Site", "ltoes End Site"),
    ("RHipJoint", "rhipjoint"),
    ("RightUpLeg", "rfemur"),
    ("RightLeg", "rtibia"),
    ("RightFoot", "rfoot"),
    ("RightToeBase", "rtoes"),
    ("RightToeBase End Site", "rtoes End Site"),
    ("LowerBack", "lowerback"),
    ("Spine", "upperback"),
    ("Spine1", "thorax"),
];

/// Largest differences (loader vs naive over every point, BVH vs naive and
/// BVH vs loader over [`SAME_POINTS`]) and where the BVH one is.
fn measure(name: &str) -> Option<(f64, f64, f64, String)> {
    let dir = shared_asfamc(name)?;
    let mocap = shared_mocap(name)?;
    let (asf_path, amc_path) = pair(&dir, name);
    let clip = asfamc::load(&asf_path, &amc_path, asfamc::CMU_FPS).unwrap();
    let reference = bvh::load(&mocap.join(format!("{name}.bvh"))).unwrap();
    let bones = naive_asf(&std::fs::read_to_string(&asf_path).unwrap());
    let frames = naive_amc(&std::fs::read_to_string(&amc_path).unwrap());
    assert_eq!(frames.len(), clip.motion.frames());
    assert_eq!(
        reference.motion.frames(),
        frames.len() + 1,
        "BVH row 0 is a T-pose"
    );
    let ours = point_names(&clip.skeleton);
    let theirs = point_names(&reference.skeleton);
    let index = |names: &[String], n: &str| names.iter().position(|x| x == n).unwrap();
    let (mut loader, mut against_bvh, mut loader_bvh) = (0.0f64, 0.0f64, 0.0f64);
    let mut worst = String::new();
    for (k, frame) in frames.iter().enumerate() {
        let naive = naive_pose(&bones, frame);
        let p = pose(&clip.skeleton, clip.motion.frame(k));
        assert_eq!(naive.len(), p.len());
        for (point, name) in p.iter().zip(&ours) {
            loader = loader.max(distance(naive[name], *point));
        }
        let q = pose(&reference.skeleton, reference.motion.frame(k + 1));
        for (b, a) in SAME_POINTS {
            let d = distance(naive[a], q[index(&theirs, b)]);
            loader_bvh = loader_bvh.max((p[index(&ours, a)] - q[index(&theirs, b)]).length());
            if d > against_bvh {
                against_bvh = d;
                worst = format!("{b} = {a} at AMC frame {}", k + 1);
            }
        }
    }
    use std::io::Write;
    let _ = writeln!(
        std::io::stderr(),
        "{name}: loader vs naive FK {loader:.3e}, naive FK vs BVH {against_bvh:.3e} ({worst}), \
         loader vs BVH {loader_bvh:.3e} units"
    );
    Some((loader, against_bvh, loader_bvh, worst))
}

/// The BVH has 4 decimals: angles within 5e-5 degrees and offsets within
/// 5e-6 units, which over the ~25 units from the root to a toe add up to a
/// few 1e-5 units. Measured: see the message.
const BVH_ROUNDING: f64 = 2e-4;

fn check_same_trial(name: &str) {
    let Some((loader, bvh, loader_bvh, worst)) = measure(name) else {
        return;
    };
    assert!(
        loader < 1e-9,
        "{name}: loader vs naive FK differs by {loader:e} units"
    );
    assert!(
        bvh < BVH_ROUNDING && loader_bvh < BVH_ROUNDING,
        "{name}: largest difference from the BVH {bvh:e} units ({worst}), loader {loader_bvh:e}"
    );
}

#[test]
fn forward_jumps_match_naive_kinematics_and_the_cgspeed_bvh() {
    check_same_trial("cmu_01_01_forward_jumps_turn");
}

#[test]
fn walk_matches_naive_kinematics_and_the_cgspeed_bvh() {
    check_same_trial("cmu_02_01_walk");
}

/// The naive kinematics with the dof (or the axis angles) composed the other
/// way round, Z applied first: more than 0.1 units (a thousand times the
/// rounding) from the BVH, so the comparison above
/// does tell the conventions apart.
#[test]
fn the_other_rotation_orders_do_not_match_the_bvh() {
    let name = "cmu_02_01_walk";
    let (Some(dir), Some(mocap)) = (shared_asfamc(name), shared_mocap(name)) else {
        return;
    };
    let (asf_path, amc_path) = pair(&dir, name);
    let reference = bvh::load(&mocap.join(format!("{name}.bvh"))).unwrap();
    let theirs = point_names(&reference.skeleton);
    let frames = naive_amc(&std::fs::read_to_string(&amc_path).unwrap());
    let bones = naive_asf(&std::fs::read_to_string(&asf_path).unwrap());
    for (what, dof, axis) in [
        ("X first", X_FIRST, X_FIRST),
        ("dof Z first", Z_FIRST, X_FIRST),
        ("axis Z first", X_FIRST, Z_FIRST),
    ] {
        let mut worst = 0.0f64;
        for (k, frame) in frames.iter().enumerate().step_by(10) {
            let naive = naive_pose_in(&bones, frame, dof, axis);
            let q = pose(&reference.skeleton, reference.motion.frame(k + 1));
            for (b, a) in SAME_POINTS {
                let at = theirs.iter().position(|x| x == b).unwrap();
                worst = worst.max(distance(naive[a], q[at]));
            }
        }
        if dof == X_FIRST && axis == X_FIRST {
            assert!(worst < BVH_ROUNDING, "{what}: {worst}");
        } else {
            assert!(worst > 0.1, "{what} is within {worst} units of the BVH");
        }
    }
}

/// The first number in a MANIFEST cell ("2751 frames (120 fps)", "30 bones + root").
fn leading_number(cell: &str) -> usize {
    cell.split_whitespace().next().unwrap().parse().unwrap()
}

#[test]
fn every_shared_pair_loads_with_its_manifest_counts() {
    let Some(dir) = shared_asfamc("every_shared_pair_loads_with_its_manifest_counts") else {
        return;
    };
    let manifest = std::fs::read_to_string(dir.join("MANIFEST.tsv")).unwrap();
    let mut rows: HashMap<String, Vec<String>> = HashMap::new();
    for line in manifest.lines().skip(1) {
        let cells: Vec<String> = line.split('\t').map(str::to_string).collect();
        rows.insert(cells[0].clone(), cells);
    }
    let mut names: Vec<&str> = rows.keys().filter_map(|f| f.strip_suffix(".amc")).collect();
    names.sort();
    assert_eq!(names.len(), 6);
    for name in names {
        let (asf_path, amc_path) = pair(&dir, name);
        assert_eq!(asfamc::skeleton_beside(&amc_path), Some(asf_path.clone()));
        let clip = asfamc::load(&asf_path, &amc_path, asfamc::CMU_FPS)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let frames = leading_number(&rows[&format!("{name}.amc")][5]);
        let bones = leading_number(&rows[&format!("{name}.asf")][6]);
        assert_eq!(clip.motion.frames(), frames, "{name}");
        assert_eq!(clip.header_frames, frames as u64, "{name}");
        assert_eq!(
            clip.skeleton.joints.len(),
            bones + 1,
            "{name}: bones + root"
        );
        assert!(clip.motion.values().iter().all(|v| v.is_finite()), "{name}");
        let units = Units::resolve(UnitChoice::Auto, &clip.skeleton, clip.unit);
        let units_warnings: Vec<&String> = clip
            .warnings
            .iter()
            .filter(|w| w.starts_with("units:"))
            .collect();
        if name.starts_with("cmu_") {
            // `length 0.45` and the standing height agree on the CMU unit.
            assert_eq!((units.unit, &units.doubt), (Unit::Cmu, &None), "{name}");
            assert!(units_warnings.is_empty(), "{name}: {units_warnings:?}");
        } else {
            // endorphin: `length 0.01`, data in metres.
            assert_eq!((units.unit, &units.doubt), (Unit::Metre, &None), "{name}");
            assert_eq!(units_warnings.len(), 1, "{name}: {:?}", clip.warnings);
            assert!(units_warnings[0].contains("declares 'length 0.01'"));
            assert!(
                units_warnings[0].contains("takes m"),
                "{}",
                units_warnings[0]
            );
        }
        assert!(clip.warnings[0].starts_with("frame rate: AMC files do not store one; 120 fps"));
    }
}

/// The walk pair with one file changed: the error, which must be one line
/// naming the changed file and a line.
fn broken(asf: impl Fn(&str) -> String, amc: impl Fn(&str) -> String) -> Option<String> {
    let dir = shared_asfamc("broken pairs")?;
    let (asf_path, amc_path) = pair(&dir, "cmu_02_01_walk");
    let asf_text = asf(&std::fs::read_to_string(&asf_path).unwrap());
    let amc_text = amc(&std::fs::read_to_string(&amc_path).unwrap());
    let e = asfamc::parse(
        asf_text.as_bytes(),
        Path::new("walk.asf"),
        amc_text.as_bytes(),
        Path::new("walk.amc"),
        120.0,
    )
    .unwrap_err()
    .to_string();
    assert!(!e.contains('\n'), "{e}");
    Some(e)
}

fn same(text: &str) -> String {
    text.to_string()
}

#[test]
fn broken_real_pairs_are_one_line_errors() {
    let cases: [(Option<String>, &str); 8] = [
        (broken(same, |t| t[..t.len() / 2].to_string()), "walk.amc:"),
        (
            broken(same, |t| t.replacen("lfemur", "lfemurr", 1)),
            "walk.amc:30: unknown bone 'lfemurr' (not in the ASF)",
        ),
        (
            broken(same, |t| t.replacen("-28.0191", "-28,0191", 1)),
            "walk.amc:30: value '-28,0191' is not a number (lfemur rx)",
        ),
        (
            broken(same, |t| t.replacen("\n2\n", "\n3\n", 1)),
            "walk.amc:34: frame 3 follows frame 1 (frame numbers must count up by one)",
        ),
        (
            broken(same, |t| t.replacen("ltoes -10.2227\n", "", 1)),
            "walk.amc:4: frame 1 has no line for bone 'ltoes'",
        ),
        (broken(|t| t.replace(":root", ":base"), same), "walk.asf:"),
        (
            broken(|t| t.replace(":bonedata", ":bones"), same),
            "walk.asf:",
        ),
        (broken(|t| t[..t.len() / 2].to_string(), same), "walk.asf:"),
    ];
    for (got, expected) in cases {
        let Some(got) = got else { return };
        assert!(got.starts_with(expected), "{got}");
        let after = &got[got.find(':').unwrap() + 1..];
        assert!(
            after.split(':').next().unwrap().parse::<usize>().is_ok(),
            "no line: {got}"
        );
    }
}
