//! glTF 2.0 export: a clip's key poses (or every frame) as an animation any
//! engine plays, with the skeleton as a node hierarchy and a skinned stick
//! mesh so a viewer shows the figure as it is.
//!
//! glTF's LINEAR interpolation of a rotation is slerp of quaternions, and of
//! a translation a straight line, which is what `--interp slerp` rebuilds
//! between keys. So a file of the key poses alone plays the rebuild whose
//! error the report states. Lengths are in metres (glTF's unit): the clip's
//! are scaled by its metres per unit. [`build`] makes the document,
//! [`write`] writes it as `.glb` or `.gltf` by the file's extension.

mod container;
mod document;
mod names;
mod sample;
mod sticks;

use std::path::Path;

use glam::DVec3;

pub use container::{CHUNK_BIN, CHUNK_JSON, MAGIC, glb, glb_of, gltf};
pub use document::Document;
pub use sample::TrackKeys;

use crate::clip::Clip;
use crate::clip::kinematics;
use crate::error::{Error, Result};
use crate::io::output::write_atomic;

/// The sticks' half-width, as a share of the standing height.
const STICK_HALF_WIDTH: f64 = 0.008;

/// The two forms of a glTF file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Binary `.glb`.
    Glb,
    /// JSON `.gltf` with the buffer embedded.
    Gltf,
}

impl Format {
    /// The format a file name asks for; `flag` names the option in the error.
    pub fn of(path: &Path, flag: &str) -> Result<Format> {
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
        if ext.eq_ignore_ascii_case("glb") {
            Ok(Format::Glb)
        } else if ext.eq_ignore_ascii_case("gltf") {
            Ok(Format::Gltf)
        } else {
            Err(Error::Config(format!(
                "{flag} {}: a glTF file is named .glb (binary) or .gltf (JSON)",
                path.display()
            )))
        }
    }

    /// The file's bytes in this format.
    pub fn bytes(self, doc: &Document) -> Vec<u8> {
        match self {
            Format::Glb => glb(doc),
            Format::Gltf => gltf(doc),
        }
    }
}

/// What a report says of a glTF file written (kept with the report, so
/// the report does not depend on this module).
pub use crate::report::GltfWritten as Written;

/// How a glTF file plays a report's keys.
#[derive(Debug, Clone)]
pub struct Playback<'c> {
    /// The clip whose poses are sampled (the rebuild, when resampled).
    pub clip: std::borrow::Cow<'c, Clip>,
    /// The frames each track is keyed at.
    pub tracks: TrackKeys,
    /// How the keys were turned into tracks.
    pub form: Form,
}

/// How a file holds a report's keys.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Form {
    /// Whole-pose keys: every track keyed at the key poses.
    KeyPoses,
    /// Per-channel keys whose groups are glTF tracks (a joint's rotation
    /// with slerp, its translation): each sampler keyed at its own group's keys.
    PerTrack,
    /// Every frame of the rebuild: a cubic or per-channel rebuild that no
    /// set of glTF LINEAR samplers plays.
    Resampled,
}

impl Playback<'_> {
    /// The frames that hold a key of any track.
    pub fn frames(&self) -> Vec<usize> {
        let mut all: Vec<usize> = self
            .tracks
            .rotations
            .iter()
            .chain(&self.tracks.translations)
            .flatten()
            .flatten()
            .copied()
            .collect();
        all.sort_unstable();
        all.dedup();
        all
    }
}

/// How a glTF file plays the rebuild of `keys` (file frames of `clip`) as
/// the report measured it:
/// - whole-pose keys rebuilt by straight lines or slerp: the key poses
///   themselves (glTF's LINEAR is slerp between them; for `linear` that is
///   the nearest glTF has);
/// - per-channel keys with slerp, whose groups are exactly glTF tracks (a
///   joint's rotation, a joint's translation): each track keyed at its
///   group's keys, which glTF's LINEAR plays as the rebuild;
/// - any other cubic or per-channel rebuild: every frame of the rebuild
///   (resampled), since a rotation's Catmull-Rom curve in Euler angles, or
///   one Euler channel keyed apart from the others, is no quaternion curve.
///
/// Frames outside the keys' span are kept as they are.
pub fn playback<'c>(
    clip: &'c Clip,
    keys: &[usize],
    channel_keys: Option<&crate::cost::per_channel::ChannelKeys>,
    interp: crate::vocabulary::Interpolation,
) -> Playback<'c> {
    use crate::vocabulary::Interpolation;
    let joints = clip.skeleton.joints.len();
    let borrowed = std::borrow::Cow::Borrowed(clip);
    match channel_keys {
        None if interp != Interpolation::Cubic => Playback {
            clip: borrowed,
            tracks: TrackKeys::shared(joints, keys),
            form: Form::KeyPoses,
        },
        Some(ck) if interp == Interpolation::Slerp => match tracks_of(clip, ck) {
            Some(tracks) => Playback {
                clip: borrowed,
                tracks,
                form: Form::PerTrack,
            },
            None => resampled(clip, keys, channel_keys, interp),
        },
        _ => resampled(clip, keys, channel_keys, interp),
    }
}

/// Every frame of the rebuild of `keys`.
fn resampled<'c>(
    clip: &'c Clip,
    keys: &[usize],
    channel_keys: Option<&crate::cost::per_channel::ChannelKeys>,
    interp: crate::vocabulary::Interpolation,
) -> Playback<'c> {
    let rebuilt = crate::cost::per_channel::rebuild_stored(
        &clip.motion,
        &clip.skeleton,
        keys,
        channel_keys,
        interp,
    );
    let all: Vec<usize> = (0..clip.motion.frames()).collect();
    Playback {
        clip: std::borrow::Cow::Owned(clip.with_motion(rebuilt)),
        tracks: TrackKeys::shared(clip.skeleton.joints.len(), &all),
        form: Form::Resampled,
    }
}

/// The tracks of per-channel keys whose every group is all of one joint's
/// rotation channels or all of its position channels, and whose every
/// animated joint has its groups; `None` otherwise.
fn tracks_of(clip: &Clip, ck: &crate::cost::per_channel::ChannelKeys) -> Option<TrackKeys> {
    let joints = &clip.skeleton.joints;
    let mut tracks = TrackKeys {
        rotations: vec![None; joints.len()],
        translations: vec![None; joints.len()],
    };
    for group in &ck.groups {
        let first = *group.columns.first()?;
        let j = joints.iter().position(|joint| {
            (joint.first_column..joint.first_column + joint.channels.len()).contains(&first)
        })?;
        let joint = &joints[j];
        let columns = |rotation: bool| -> Vec<usize> {
            (0..joint.channels.len())
                .filter(|&k| joint.channels[k].is_rotation() == rotation)
                .map(|k| joint.first_column + k)
                .collect()
        };
        let slot = if group.columns == columns(true) {
            &mut tracks.rotations[j]
        } else if group.columns == columns(false) {
            &mut tracks.translations[j]
        } else {
            return None;
        };
        if slot.replace(group.keys.clone()).is_some() {
            return None;
        }
    }
    let covered = joints.iter().enumerate().all(|(j, joint)| {
        let has = |rotation: bool| joint.channels.iter().any(|c| c.is_rotation() == rotation);
        (!has(true) || tracks.rotations[j].is_some())
            && (!has(false) || tracks.translations[j].is_some())
    });
    covered.then_some(tracks)
}

/// The glTF document that plays `playback`, lengths scaled by `metres_per_unit`.
pub fn build_playback(playback: &Playback<'_>, metres_per_unit: f64) -> Result<Document> {
    let clip = &playback.clip;
    let n = clip.motion.frames();
    let tracks = &playback.tracks;
    let fine = |frames: &Vec<usize>| {
        !frames.is_empty() && frames.windows(2).all(|w| w[0] < w[1]) && frames[frames.len() - 1] < n
    };
    if !tracks
        .rotations
        .iter()
        .chain(&tracks.translations)
        .flatten()
        .all(fine)
    {
        return Err(Error::Config(format!(
            "{}: the frames to export must be increasing and below {n}",
            clip.path.display()
        )));
    }
    if !(metres_per_unit > 0.0 && metres_per_unit.is_finite()) {
        return Err(Error::Config(format!(
            "the scale must be a positive number of metres per unit, got {metres_per_unit}"
        )));
    }
    let samples = sample::sample_tracks(clip, tracks, metres_per_unit);
    assemble(clip, &samples, metres_per_unit, playback.frames().len())
}

/// The glTF document of `clip` at `frames` (sorted, distinct file frames;
/// the first plays at time 0), lengths scaled by `metres_per_unit`.
///
/// `clip` should hold the angles the keys were chosen on (continuous by
/// default); the poses, and so the file, are the same either way.
pub fn build(clip: &Clip, frames: &[usize], metres_per_unit: f64) -> Result<Document> {
    build_playback(
        &Playback {
            clip: std::borrow::Cow::Borrowed(clip),
            tracks: TrackKeys::shared(clip.skeleton.joints.len(), frames),
            form: Form::KeyPoses,
        },
        metres_per_unit,
    )
}

/// The document of `samples` of `clip` (`frames` of them, for the size
/// error), lengths scaled by `metres_per_unit`.
fn assemble(
    clip: &Clip,
    samples: &sample::Samples,
    metres_per_unit: f64,
    frames: usize,
) -> Result<Document> {
    let skeleton = &clip.skeleton;
    let joints = &skeleton.joints;
    let mut names = names::Names::default();
    let mut node_names: Vec<String> = joints
        .iter()
        .enumerate()
        .map(|(j, joint)| names.claim(&joint.name, &format!("joint{j}")))
        .collect();
    let mut parents: Vec<Option<usize>> = joints.iter().map(|j| j.parent).collect();
    let mut rest_local: Vec<DVec3> = joints
        .iter()
        .map(|j| DVec3::from_array(j.offset) * metres_per_unit)
        .collect();
    for (j, joint) in joints.iter().enumerate() {
        if let Some(end) = joint.end_site {
            let name = format!("{}_end", node_names[j]);
            node_names.push(names.claim(&name, &name));
            parents.push(Some(j));
            rest_local.push(DVec3::from_array(end) * metres_per_unit);
        }
    }
    let mut rest_world: Vec<DVec3> = Vec::with_capacity(rest_local.len());
    for (i, &local) in rest_local.iter().enumerate() {
        let at = parents[i].map_or(DVec3::ZERO, |p| rest_world[p]) + local;
        rest_world.push(at);
    }
    node_names.push(names.claim("Sticks", "Sticks"));
    node_names.push(names.claim("Skeleton", "Skeleton"));
    let height = crate::clip::units::standing_height(skeleton) * metres_per_unit;
    let half = if height > 0.0 {
        height * STICK_HALF_WIDTH
    } else {
        0.01
    };
    let sticks = sticks::sticks(&rest_world, &kinematics::bones(skeleton), half).ok_or_else(|| {
        Error::Config(format!(
            "{}: {} joints and {} End Sites: a glTF skin binds a mesh to at most {} joints (JOINTS_0 is unsigned 16-bit)",
            clip.path.display(),
            joints.len(),
            skeleton.end_site_count(),
            sticks::MOST_JOINTS
        ))
    })?;
    let animation = clip
        .path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "clip".into());
    let doc = document::assemble(&document::Parts {
        names: node_names,
        parents,
        rest_local,
        rest_world,
        samples,
        sticks: &sticks,
        animation,
    });
    // A glb stores its lengths as u32.
    if doc.bin.len() > (u32::MAX as usize) / 2 {
        return Err(Error::Config(format!(
            "{}: {} frames make a glTF buffer of {} bytes, over what a .glb can hold",
            clip.path.display(),
            frames,
            doc.bin.len()
        )));
    }
    Ok(doc)
}

/// The bytes of `doc` in `format`.
pub fn encode(doc: &Document, format: Format) -> Vec<u8> {
    format.bytes(doc)
}

/// Writes `doc` to `path` (atomically) in the format its extension names;
/// returns the bytes written.
pub fn write(doc: &Document, path: &Path, flag: &str) -> Result<u64> {
    let bytes = Format::of(path, flag)?.bytes(doc);
    write_atomic(path, &bytes)?;
    Ok(bytes.len() as u64)
}
