//! Loading ASF/AMC pairs (Acclaim, the CMU database's native format) into
//! a [`Clip`]: the ASF skeleton ([`asf`]) and AMC motion ([`amc`]) converted
//! to the clip model's BVH-like joints, offsets and Euler channels.
//!
//! Each ASF bone becomes a joint at the bone's start, so its offset is its
//! parent bone's `direction * length` (zero for the root's children), and a
//! bone without children gets an End Site at its own end. Acclaim rotates a
//! bone by L = C * M * C^-1, with C its `axis` frame and M its dof rotation
//! (X applied first, then Y, then Z); L is stored as `Zrotation Yrotation
//! Xrotation` channels, whose product is L again ([`rotation`]). The root
//! also gets `Xposition Yposition Zposition`. Numbers stay in the file's
//! unit: the ASF `:units length` only tells which unit that is (0.45 is the
//! CMU unit, 1/0.45 inch), checked against the skeleton's standing height.

mod amc;
mod asf;
mod rotation;
mod text;

use std::path::{Path, PathBuf};

use glam::{DMat3, DVec3};

use crate::clip::Clip;
use crate::clip::motion::Motion;
use crate::clip::skeleton::{Channel, Joint, Skeleton};
use crate::clip::units::{Unit, UnitChoice, Units};
use crate::error::{Error, Result};
use amc::Amc;
use asf::Asf;

/// The frame rate CMU recorded at (AMC files do not store one).
pub const CMU_FPS: f64 = 120.0;

/// Whether `path` names an ASF skeleton file (by extension, any case).
pub fn is_asf(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("asf"))
}

/// Whether `path` names an AMC motion file (by extension, any case).
pub fn is_amc(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("amc"))
}

/// The skeleton file for the motion file `amc`: `x.asf` beside `x.amc`, or
/// else the CMU subject's file, named by the stem before its first `_`
/// (`02.asf` for `02_01.amc`); `None` when neither is a file.
pub fn skeleton_beside(amc: &Path) -> Option<PathBuf> {
    let stem = amc.file_stem()?.to_str();
    let dir = amc.parent().unwrap_or(Path::new(""));
    let mut candidates = vec![amc.with_extension("asf"), amc.with_extension("ASF")];
    if let Some(subject) = stem.and_then(|s| s.split_once('_')).map(|(s, _)| s)
        && !subject.is_empty()
    {
        candidates.push(dir.join(format!("{subject}.asf")));
        candidates.push(dir.join(format!("{subject}.ASF")));
    }
    candidates.into_iter().find(|c| c.is_file())
}

/// Reads and converts the skeleton `asf` and motion `amc` (regular files,
/// see [`crate::io::input`]); `fps` is the frame rate, which AMC files do
/// not store ([`CMU_FPS`] for the CMU database).
pub fn load(asf: &Path, amc: &Path, fps: f64) -> Result<Clip> {
    let asf_bytes = crate::io::input::read(asf, crate::io::input::Kind::Clip, None)?;
    let amc_bytes = crate::io::input::read(amc, crate::io::input::Kind::Clip, None)?;
    parse(&asf_bytes, asf, &amc_bytes, amc, fps)
}

/// Converts ASF and AMC text already in memory; the paths are used in
/// error messages, and the clip's path is `amc_path`.
pub fn parse(
    asf_bytes: &[u8],
    asf_path: &Path,
    amc_bytes: &[u8],
    amc_path: &Path,
    fps: f64,
) -> Result<Clip> {
    if !(fps.is_finite() && fps > 0.0) {
        return Err(Error::Config(format!(
            "the frame rate must be a positive number of frames per second, got {fps}"
        )));
    }
    let asf = asf::parse(asf_bytes, asf_path)?;
    let (skeleton, order) = skeleton(&asf);
    if skeleton.channel_count() == 0 {
        return Err(Error::format(
            asf_path,
            Some(asf.bones[0].line),
            "no bone has a dof: there is no motion to read",
        ));
    }
    let amc = amc::parse(amc_bytes, amc_path, &asf)?;
    let motion = motion(&asf, &order, &amc, skeleton.channel_count());
    let mut warnings = vec![format!(
        "frame rate: AMC files do not store one; {fps} fps assumed (frame time {:.7} s)",
        1.0 / fps
    )];
    warnings.extend(units_warning(&asf, &skeleton));
    Ok(Clip {
        path: amc_path.to_path_buf(),
        skeleton,
        motion,
        frame_time: 1.0 / fps,
        header_frames: amc.frames as u64,
        warnings,
        // Decided by the standing height: the header's length is not always true.
        unit: None,
    })
}

/// The joints, one per bone in depth-first order (which is returned too).
fn skeleton(asf: &Asf) -> (Skeleton, Vec<usize>) {
    let order = asf.depth_first();
    let mut joint_of = vec![0; asf.bones.len()];
    let mut joints = Vec::with_capacity(order.len());
    let mut column = 0;
    for (j, &b) in order.iter().enumerate() {
        joint_of[b] = j;
        let bone = &asf.bones[b];
        let mut channels = Vec::new();
        if bone.dof.iter().any(|d| !d.is_rotation()) {
            channels.extend([Channel::Xposition, Channel::Yposition, Channel::Zposition]);
        }
        if bone.dof.iter().any(|d| d.is_rotation()) {
            channels.extend([Channel::Zrotation, Channel::Yrotation, Channel::Xrotation]);
        }
        let offset = match bone.parent {
            None => bone.position,
            Some(0) => [0.0; 3],
            Some(p) => asf.bones[p].vector,
        };
        let first_column = column;
        column += channels.len();
        joints.push(Joint {
            name: bone.name.clone(),
            parent: bone.parent.map(|p| joint_of[p]),
            offset,
            channels,
            first_column,
            end_site: (bone.parent.is_some() && bone.children.is_empty()).then_some(bone.vector),
            line: bone.line,
        });
    }
    (Skeleton { joints }, order)
}

/// Each frame's channel values: per joint, its position (rest offset plus
/// the dof translation in the bone's axis frame), then Z, Y and X angles of
/// C * M * C^-1, kept continuous from frame to frame.
fn motion(asf: &Asf, order: &[usize], amc: &Amc, channels: usize) -> Motion {
    struct Frames {
        c: DMat3,
        c_inverse: DMat3,
    }
    let frames: Vec<Frames> = asf
        .bones
        .iter()
        .map(|bone| {
            let c = rotation::applied_in_order(bone.axis_order, bone.axis);
            Frames {
                c,
                c_inverse: c.transpose(),
            }
        })
        .collect();
    let mut previous: Vec<Option<[f64; 3]>> = vec![None; asf.bones.len()];
    let mut values = Vec::with_capacity(amc.frames * channels);
    for row in amc.values.chunks_exact(amc.width.max(1)).take(amc.frames) {
        for &b in order {
            let bone = &asf.bones[b];
            let dof = &row[amc.columns[b]..amc.columns[b] + bone.dof.len()];
            let (mut t, mut r) = ([0.0; 3], [0.0; 3]);
            let (mut moves, mut turns) = (false, false);
            for (&d, &v) in bone.dof.iter().zip(dof) {
                if d.is_rotation() {
                    r[d.axis()] = v;
                    turns = true;
                } else {
                    t[d.axis()] = v;
                    moves = true;
                }
            }
            let f = &frames[b];
            if moves {
                let rest = match bone.parent {
                    None => DVec3::from_array(bone.position),
                    Some(0) => DVec3::ZERO,
                    Some(p) => DVec3::from_array(asf.bones[p].vector),
                };
                values.extend((rest + f.c * DVec3::from_array(t)).to_array());
            }
            if turns {
                let m = rotation::applied_in_order(
                    [rotation::Axis::X, rotation::Axis::Y, rotation::Axis::Z],
                    r,
                );
                let angles = rotation::zyx_degrees(&(f.c * m * f.c_inverse), previous[b]);
                previous[b] = Some(angles);
                values.extend(angles);
            }
        }
    }
    Motion::from_rows(amc.frames, channels, values)
}

/// The unit `:units length` declares, by the CMU reading (one unit is
/// 1/length inch), as metres per unit.
fn declared_metres(length: f64) -> f64 {
    0.0254 / length
}

/// A warning when `:units length` and the skeleton's standing height tell
/// different units (the height telling one for certain); `--units auto`
/// goes by the height.
fn units_warning(asf: &Asf, skeleton: &Skeleton) -> Option<String> {
    let (length, line) = asf.length?;
    let metres = declared_metres(length);
    let guess = Units::resolve(UnitChoice::Auto, skeleton, None);
    // A height no unit makes a person's is reported by Units itself.
    if guess.doubt.is_some() {
        return None;
    }
    let declared = Unit::ALL
        .iter()
        .find(|u| (u.metres() - metres).abs() <= 1e-9 * metres)
        .copied();
    if declared == Some(guess.unit) {
        return None;
    }
    let named = match declared {
        Some(u) => format!("{} ", u.name()),
        None => String::new(),
    };
    Some(format!(
        "units: the ASF (line {line}) declares 'length {length}', one unit = 1/{length} inch \
         ({named}{metres:.4} m), which makes the skeleton's standing height of {:.4} units \
         {:.2} m; --units auto goes by the height and takes {} ({:.2} m)",
        guess.height,
        guess.height * metres,
        guess.unit.name(),
        guess.height_m()
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::clip::kinematics::pose;

    /// Root, a 3-dof bone `a` up, a zero-dof bone `b` along X, and a 1-dof
    /// bone `c` along X whose axis is turned 90 degrees about Z, so its `rx`
    /// turns it about the world's Y.
    const ASF: &str = "# three bones\n:version 1.10\n:name t\n:units\n  mass 1.0\n  length 0.45\n  angle deg\n:documentation\n  anything at all\n:root\n  order TX TY TZ RX RY RZ\n  axis XYZ\n  position 0 0 0\n  orientation 0 0 0\n:bonedata\n  begin\n    id 1\n    name a\n    direction 0 1 0\n    length 2\n    axis 0 0 0 XYZ\n    dof rx ry rz\n    limits (-180 180)\n           (-180 180)\n           (-180 180)\n  end\n  begin\n    id 2\n    name b\n    direction 1 0 0\n    length 1\n    axis 0 0 90 XYZ\n  end\n  begin\n    id 3\n    name c\n    direction 1 0 0\n    length 3\n    axis 0 0 90 XYZ\n    dof rx\n  end\n:hierarchy\n  begin\n    root a\n    a b\n    b c\n  end\n";

    const AMC: &str = "#!OML:ASF t.asf\n:FULLY-SPECIFIED\n:DEGREES\n1\nroot 1 2 3 0 0 0\na 0 0 0\nc 90\n2\nc 90\nroot 1 2 3 0 0 90\na 0 0 0\n";

    fn load_str(asf: &str, amc: &str) -> Result<Clip> {
        parse(
            asf.as_bytes(),
            Path::new("t.asf"),
            amc.as_bytes(),
            Path::new("t.amc"),
            CMU_FPS,
        )
    }

    fn err(asf: &str, amc: &str) -> String {
        load_str(asf, amc).unwrap_err().to_string()
    }

    fn assert_points(clip: &Clip, frame: usize, expected: &[[f64; 3]]) {
        let p = pose(&clip.skeleton, clip.motion.frame(frame));
        assert_eq!(p.len(), expected.len());
        for (k, (got, want)) in p.iter().zip(expected).enumerate() {
            assert!(
                (*got - DVec3::from_array(*want)).length() < 1e-12,
                "frame {frame} point {k}: {got:?}, expected {want:?}"
            );
        }
    }

    #[test]
    fn three_bones_by_hand() {
        let clip = load_str(ASF, AMC).unwrap();
        let names: Vec<&str> = clip
            .skeleton
            .joints
            .iter()
            .map(|j| j.name.as_str())
            .collect();
        assert_eq!(names, ["root", "a", "b", "c"]);
        let joints = &clip.skeleton.joints;
        assert_eq!(joints[1].offset, [0.0; 3]);
        assert_eq!(joints[2].offset, [0.0, 2.0, 0.0]);
        assert_eq!(joints[3].offset, [1.0, 0.0, 0.0]);
        assert_eq!(joints[3].end_site, Some([3.0, 0.0, 0.0]));
        assert!(joints[2].channels.is_empty());
        assert_eq!(clip.skeleton.rotation_order(3), "ZYX");
        assert_eq!(clip.skeleton.channel_count(), 6 + 3 + 3);
        assert_eq!(joints[3].line, 36);
        assert_eq!((clip.motion.frames(), clip.header_frames), (2, 2));
        assert!((clip.frame_time - 1.0 / 120.0).abs() < 1e-15);
        // c turns 90 about the world's Y: its (3, 0, 0) becomes (0, 0, -3).
        assert_points(
            &clip,
            0,
            &[
                [1.0, 2.0, 3.0],
                [1.0, 2.0, 3.0],
                [1.0, 4.0, 3.0],
                [2.0, 4.0, 3.0],
                [2.0, 4.0, 0.0],
            ],
        );
        // The root turned 90 about Z as well; lines in another order.
        assert_points(
            &clip,
            1,
            &[
                [1.0, 2.0, 3.0],
                [1.0, 2.0, 3.0],
                [-1.0, 2.0, 3.0],
                [-1.0, 3.0, 3.0],
                [-1.0, 3.0, 0.0],
            ],
        );
        assert_eq!(clip.warnings.len(), 1, "{:?}", clip.warnings);
        assert!(clip.warnings[0].starts_with("frame rate: AMC files do not store one; 120 fps"));
    }

    #[test]
    fn endorphin_style_text_loads_the_same() {
        // CRLF, tabs, trailing spaces, lower-case order after axis, comments.
        let asf = ASF
            .replace(
                "  order TX TY TZ RX RY RZ\n  axis XYZ\n",
                "  axis xyz\n  order tx ty tz rx ry rz \n",
            )
            .replace("dof rx ry rz", "dof rx ry rz # all three")
            .replace("    ", "\t")
            .replace('\n', " \r\n");
        let clip = load_str(&asf, &AMC.replace('\n', " \n")).unwrap();
        assert_eq!(clip.motion, load_str(ASF, AMC).unwrap().motion);
    }

    #[test]
    fn radians_are_degrees_after_loading() {
        let asf = ASF
            .replace("angle deg", "angle rad")
            .replace("axis 0 0 90 XYZ", "axis 0 0 1.5707963267948966 XYZ");
        let amc = AMC
            .replace(":DEGREES", ":RADIANS")
            .replace("c 90", "c 1.5707963267948966");
        let amc = amc.replace("0 0 90\n", "0 0 1.5707963267948966\n");
        let clip = load_str(&asf, &amc).unwrap();
        assert_points(
            &clip,
            1,
            &[
                [1.0, 2.0, 3.0],
                [1.0, 2.0, 3.0],
                [-1.0, 2.0, 3.0],
                [-1.0, 3.0, 3.0],
                [-1.0, 3.0, 0.0],
            ],
        );
    }

    #[test]
    fn malformed_pairs_are_one_line_errors() {
        assert_eq!(
            err(ASF, &AMC.replace("\n2\n", "\n3\n")),
            "t.amc:8: frame 3 follows frame 1 (frame numbers must count up by one)"
        );
        assert_eq!(
            err(ASF, &AMC.replace("\nc 90\n2", "\n2")),
            "t.amc:4: frame 1 has no line for bone 'c'"
        );
        assert_eq!(
            err(ASF, AMC.trim_end_matches("a 0 0 0\n")),
            "t.amc:8: frame 2 has no line for bone 'a' (file truncated?)"
        );
        assert_eq!(
            err(ASF, &AMC.replacen("a 0", "z 0", 1)),
            "t.amc:6: unknown bone 'z' (not in the ASF)"
        );
        assert_eq!(
            err(ASF, &AMC.replacen("c 90", "c 9x0", 1)),
            "t.amc:7: value '9x0' is not a number (c rx)"
        );
        assert_eq!(
            err(ASF, &AMC.replacen("c 90", "c nan", 1)),
            "t.amc:7: value 'nan' is not a finite number (c rx)"
        );
        assert_eq!(
            err(ASF, &AMC.replacen("c 90", "c -inf", 1)),
            "t.amc:7: value '-inf' is not a finite number (c rx)"
        );
        assert_eq!(
            err(ASF, &AMC.replacen("c 90", "c 1e13", 1)),
            "t.amc:7: value '1e13' is out of range, above 1e12 in magnitude (c rx)"
        );
        assert_eq!(
            err(ASF, &AMC.replacen("c 90", "c 90 1", 1)),
            "t.amc:7: expected 1 value for bone 'c', found 2"
        );
        assert_eq!(
            err(ASF, &AMC.replacen("c 90", "a 1 2 3", 1)),
            "t.amc:7: bone 'a' appears twice in frame 1"
        );
        assert_eq!(
            err(ASF, "root 1 2 3 4 5 6\n"),
            "t.amc:1: expected a frame number, found 'root'"
        );
        assert_eq!(
            err(ASF, ":FULLY-SPECIFIED\n"),
            "t.amc:1: no frames (expected a frame number line)"
        );
        assert_eq!(
            err(ASF, ""),
            "t.amc:1: no frames (expected a frame number line)"
        );
        assert_eq!(
            err(&ASF.replace(":root", ":rot"), AMC),
            "t.asf:47: no ':root' section before the end of the file"
        );
        assert_eq!(
            err(&ASF.replace(":bonedata", ":bones"), AMC),
            "t.asf:44: unknown bone 'a' in :hierarchy (there is no ':bonedata' section)"
        );
        assert_eq!(
            err(&ASF[..ASF.find("  end\n  begin\n    id 2").unwrap()], AMC),
            "t.asf:16: truncated: the file ends inside this bone (no 'end')"
        );
        assert_eq!(
            err(&ASF.replace("length 2\n", "length two\n"), AMC),
            "t.asf:20: value 'two' is not a number (length)"
        );
        assert_eq!(
            err(&ASF.replace("length 2\n", "length 1e300\n"), AMC),
            "t.asf:20: value '1e300' is out of range, above 1e12 in magnitude (length)"
        );
        assert_eq!(
            err(&ASF.replace("    a b\n", ""), AMC),
            "t.asf:29: bone 'b' has no parent in :hierarchy"
        );
        assert_eq!(
            err(&ASF.replace("    a b\n", "    a q\n"), AMC),
            "t.asf:45: unknown bone 'q' in :hierarchy"
        );
        assert_eq!(
            err(&ASF.replace("root a\n", "root a\n    c a\n"), AMC),
            "t.asf:45: bone 'a' is given a second parent"
        );
        assert_eq!(
            err(&ASF.replace("root a\n", "root\n    c a\n"), AMC),
            "t.asf:18: bone 'a' does not hang from the root (its :hierarchy parents form a loop)"
        );
        assert_eq!(
            err(&ASF.replace("dof rx\n", "dof rx l\n"), AMC),
            "t.asf:40: dof 'l' (a bone that stretches) is not supported"
        );
        assert_eq!(
            err(
                &ASF.replace("axis 0 0 90 XYZ\n    dof", "axis 0 0 90 XYX\n    dof"),
                AMC
            ),
            "t.asf:39: rotation order 'XYX' is not three distinct axes such as XYZ"
        );
        assert_eq!(
            err(&ASF.replace("name b", "name a"), AMC),
            "t.asf:29: bone 'a' is defined twice (first at line 18)"
        );
        assert_eq!(
            err(&ASF.replace("name c\n", ""), AMC),
            "t.asf:34: bone has no 'name' (block ends at line 40)"
        );
    }

    #[test]
    fn cut_short_anywhere_is_an_error_not_a_panic() {
        for cut in 0..ASF.len() {
            let _ = load_str(&ASF[..cut], AMC);
        }
        for cut in 0..AMC.len() {
            if let Err(e) = load_str(ASF, &AMC[..cut]) {
                assert!(!e.to_string().contains('\n'));
            }
        }
    }

    #[test]
    fn declared_units_that_contradict_the_height_are_warned() {
        // Bones of a person's size in metres: 1.5 across.
        let asf = ASF
            .replace("length 2\n", "length 1.2\n")
            .replace("length 3\n", "length 0.5\n")
            .replace("length 0.45", "length 0.01");
        let clip = load_str(&asf, AMC).unwrap();
        assert_eq!(clip.warnings.len(), 2, "{:?}", clip.warnings);
        assert!(
            clip.warnings[1].starts_with("units: the ASF (line 6) declares 'length 0.01'"),
            "{}",
            clip.warnings[1]
        );
        assert!(
            clip.warnings[1].ends_with("--units auto goes by the height and takes m (1.50 m)"),
            "{}",
            clip.warnings[1]
        );
    }

    #[test]
    fn bad_frame_rates_are_refused() {
        for fps in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let e = parse(
                ASF.as_bytes(),
                Path::new("t.asf"),
                AMC.as_bytes(),
                Path::new("t.amc"),
                fps,
            );
            assert!(matches!(e, Err(Error::Config(_))), "{fps}");
        }
    }

    #[test]
    fn the_skeleton_is_found_beside_the_motion() {
        let dir = tempfile::tempdir().unwrap();
        let touch = |name: &str| std::fs::write(dir.path().join(name), "").unwrap();
        touch("02.asf");
        touch("walk.asf");
        let at = |name: &str| skeleton_beside(&dir.path().join(name));
        assert_eq!(at("02_01.amc"), Some(dir.path().join("02.asf")));
        assert_eq!(at("walk.amc"), Some(dir.path().join("walk.asf")));
        assert_eq!(at("walk_2.amc"), Some(dir.path().join("walk.asf")));
        assert_eq!(at("run_2.amc"), None);
        touch("02_01.asf");
        assert_eq!(at("02_01.amc"), Some(dir.path().join("02_01.asf")));
        assert!(is_amc(Path::new("x.AMC")) && is_asf(Path::new("a/b.asf")));
        assert!(!is_amc(Path::new("x.bvh")) && !is_asf(Path::new("asf")));
    }
}
