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
/// different units; `--units auto` goes by the height.
fn units_warning(asf: &Asf, skeleton: &Skeleton) -> Option<String> {
    let (length, line) = asf.length?;
    let metres = declared_metres(length);
    let guess = Units::resolve(UnitChoice::Auto, skeleton);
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
