//! Key reduction of a glTF file (`gwo-keys reduce`): every animation's
//! rotation and translation tracks keyed afresh, per track, and the rest of
//! the file kept.
//!
//! Each animation is sampled as a clip at its own key spacing (or `--fps`).
//! On that clip, per-channel keys are chosen with slerp and the
//! joint-position metric. Each group is one joint's rotation or translation,
//! which is exactly one glTF track. The chosen frames of each track are then
//! read off the file's own sampler at their times and written as a LINEAR
//! sampler of their own ([`tracks`]). The file is written back around them
//! ([`rewrite`]). A translation or scale track that holds one value is cut
//! to one key. A moving scale, morph weights and targets the clip has no
//! place for are kept as they are. Meshes, skins, materials,
//! images and extensions keep their bytes.
//!
//! The error each animation is reported with is measured, not predicted.
//! The written file is read back by the same glTF reader at the same frames,
//! and every joint and end point is compared with the original's
//! ([`measure`]).

mod json;
mod measure;
mod rewrite;
mod tracks;

use std::path::{Path, PathBuf};

use serde::Serialize;

pub use measure::PointError;

use crate::clip::units::Length;
use crate::error::{Error, Result};
use crate::io::gltf::buffers::{Buffers, container};
use crate::io::gltf::{Pick, document_root, sample_animation};

/// How many keys each animation keeps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Goal {
    /// The fewest keys whose largest joint displacement, at any frame, is at
    /// most this (`--tolerance`, 1 cm by default).
    Tolerance(Length),
    /// This many sampler keys over the tracks rewritten (`--count`).
    Keys(usize),
    /// This share of the keys those tracks held (`--ratio`).
    Ratio(f64),
}

/// What `reduce` is asked for.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Only this animation (a name, or a decimal index) is reduced; the
    /// others are kept as they are (`None`: every animation).
    pub animation: Option<String>,
    /// How many keys each animation keeps.
    pub goal: Goal,
    /// The frame rate each animation is sampled and keyed at (`None`: its
    /// own key spacing when uniform, else 30, as when a glTF clip is read).
    pub fps: Option<f64>,
    /// Rotations as normalised 16-bit integers (core glTF for animation
    /// samplers) instead of 32-bit floats.
    pub short_rotations: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            animation: None,
            goal: Goal::Tolerance(Length::Metres(0.01)),
            fps: None,
            short_rotations: false,
        }
    }
}

/// What one animation became: the JSON line `reduce` prints for it.
#[derive(Debug, Clone, Serialize)]
pub struct AnimationFigures {
    /// The file read.
    pub file: String,
    /// The file written.
    pub output: String,
    /// The animation's index in the file.
    pub index: usize,
    /// Its name (`animation N` when it has none).
    pub animation: String,
    /// Whether its tracks were rewritten (`false`: it moves no joint the
    /// clip holds, and is kept as it was).
    pub reduced: bool,
    /// Frames it was sampled and keyed at.
    pub frames: usize,
    /// Frames per second of that sampling.
    pub fps: f64,
    /// Rotation and translation tracks rewritten.
    pub tracks_rewritten: usize,
    /// Translation and scale tracks that hold one value, cut to one key.
    pub tracks_constant: usize,
    /// Tracks kept as they were (a moving scale, weights, or not a joint's).
    pub tracks_kept: usize,
    /// Sampler keys over every track, before and after.
    pub keys_before: usize,
    /// Sampler keys after.
    pub keys_after: usize,
    /// Of those, keys the rewritten (moving) tracks held before.
    pub rewritten_keys_before: usize,
    /// And hold after.
    pub rewritten_keys_after: usize,
    /// Bytes of the animation's key times and values, before.
    pub bytes_before: u64,
    /// After.
    pub bytes_after: u64,
    /// Joint-position RMSE of the written animation against the original,
    /// every joint and end point at every frame, cm (glTF lengths are metres).
    pub rmse_cm: f64,
    /// The largest joint displacement, cm.
    pub worst_cm: f64,
    /// Where it is: the point.
    pub worst_joint: String,
    /// And the frame.
    pub worst_frame: usize,
    /// The figure's standing height, cm, for scale.
    pub height_cm: f64,
    /// Things to know (a count that could not be met exactly, and the like).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
}

/// A reduced file: its bytes, the buffer files beside it, and the figures
/// of each animation.
#[derive(Debug, Clone)]
pub struct Reduced {
    /// The file's bytes.
    pub document: Vec<u8>,
    /// Buffer files written beside a `.gltf`: name and bytes.
    pub side_files: Vec<(String, Vec<u8>)>,
    /// One entry per animation, in file order.
    pub animations: Vec<AnimationFigures>,
}

impl Reduced {
    /// Bytes of the file and its buffer files.
    pub fn bytes(&self) -> usize {
        self.document.len() + self.side_files.iter().map(|(_, b)| b.len()).sum::<usize>()
    }
}

/// Reduces every animation of the glTF file `bytes` (read from `path`,
/// which locates its buffer files) for writing to `output`, whose name must
/// be of the same container (`.glb` for a GLB, `.gltf` for JSON), or `-`.
pub fn reduce(bytes: &[u8], path: &Path, output: &Path, options: &Options) -> Result<Reduced> {
    use crate::io::format::{Format, Recognised, recognise};
    match recognise(bytes, path) {
        Recognised::Read(Format::Gltf) => {}
        Recognised::Foreign(f) => {
            return Err(Error::format(path, None, f.advice()));
        }
        other => {
            let what = match other {
                Recognised::Read(Format::Bvh) => "a BVH clip",
                Recognised::Read(Format::Asf | Format::Amc) => "an Acclaim ASF/AMC file",
                _ => "not a glTF file",
            };
            return Err(Error::format(
                path,
                None,
                format!(
                    "is {what}; reduce takes glTF (.glb, or .gltf); export a clip to glTF first (gwo-keys export --all-frames)"
                ),
            ));
        }
    }
    let glb = bytes.starts_with(b"glTF");
    let ext = output
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let wanted = if glb { "glb" } else { "gltf" };
    let stdout = output.as_os_str() == "-";
    if ext != wanted && !stdout {
        return Err(Error::Config(format!(
            "{}: reduce writes the container it reads, so the output of this {} file is named .{wanted}, not {}",
            output.display(),
            if glb { "binary .glb" } else { "JSON .gltf" },
            output.display()
        )));
    }
    if let Goal::Ratio(r) = options.goal
        && !(r > 0.0 && r <= 1.0)
    {
        return Err(Error::Config(format!("--ratio must be in (0, 1], got {r}")));
    }
    let parts = container(bytes, path)?;
    let root = document_root(parts.json, path)?;
    if root.animations.is_empty() {
        return Err(Error::format(path, None, "has no animation to reduce"));
    }
    let only = match &options.animation {
        None => None,
        Some(wanted) => Some(crate::io::gltf::choose_animation(
            &root,
            Some(wanted),
            path,
        )?),
    };
    let mut chosen = Vec::with_capacity(root.animations.len());
    for a in 0..root.animations.len() {
        if only.is_some_and(|o| o != a) {
            chosen.push(None);
            continue;
        }
        chosen.push(tracks::choose(
            bytes,
            path,
            &root,
            a,
            options.fps,
            options.goal,
        )?);
    }
    let stem = if stdout { path } else { output }
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("reduced")
        .to_string();
    let storing = rewrite::Storing {
        short_rotations: options.short_rotations,
    };
    let write = |chosen: &[Option<tracks::Chosen>]| {
        let new_tracks: Vec<Option<&[tracks::NewTrack]>> = chosen
            .iter()
            .map(|c| c.as_ref().map(|c| c.tracks.as_slice()))
            .collect();
        let mut buffers = Buffers::new(&root, path, parts.bin);
        rewrite::rewrite(
            parts.json,
            &root,
            &mut buffers,
            &new_tracks,
            &rewrite::Form {
                storing,
                stem: &stem,
                glb,
            },
            path,
        )
    };
    let mut written = write(&chosen)?;
    // An animation its new keys would make larger is kept as it was.
    let mut grew = vec![false; chosen.len()];
    let mut basis = vec![(0, 0.0, 0.0, 0); chosen.len()];
    for (a, c) in chosen.iter_mut().enumerate() {
        if let Some(kept) = c {
            let clip = &kept.sampled.clip;
            basis[a] = (
                clip.motion.frames(),
                1.0 / kept.sampled.step,
                crate::clip::units::standing_height(&clip.skeleton) * 100.0,
                kept.keys_before,
            );
            if written.after[a].1 >= written.before[a].1 {
                *c = None;
                grew[a] = true;
            }
        }
    }
    if grew.iter().any(|&g| g) {
        written = write(&chosen)?;
    }

    let mut animations = Vec::with_capacity(chosen.len());
    for (a, chosen) in chosen.iter().enumerate() {
        let name = crate::io::gltf::animation_name(&root, a);
        let (keys_before, bytes_before) = written.before[a];
        let (keys_after, bytes_after) = written.after[a];
        let channels = root.animations[a].channels.len();
        let mut figures = AnimationFigures {
            file: path.display().to_string(),
            output: output.display().to_string(),
            index: a,
            animation: name,
            reduced: chosen.is_some(),
            frames: basis[a].0,
            fps: basis[a].1,
            tracks_rewritten: 0,
            tracks_constant: 0,
            tracks_kept: channels,
            keys_before,
            keys_after,
            rewritten_keys_before: basis[a].3,
            rewritten_keys_after: basis[a].3,
            bytes_before,
            bytes_after,
            rmse_cm: 0.0,
            worst_cm: 0.0,
            worst_joint: String::new(),
            worst_frame: 0,
            height_cm: basis[a].2,
            notes: if grew[a] {
                vec!["kept as it was: its new keys would take as many bytes or more".to_string()]
            } else {
                Vec::new()
            },
        };
        if let Some(c) = chosen {
            let clip = &c.sampled.clip;
            let again = sample_animation(
                &written.json,
                path,
                Pick::Index(a),
                Some(1.0 / c.sampled.step),
                Some(written.buffers.clone()),
            )?;
            let error = measure::point_error(clip, &again.clip)?;
            figures.tracks_rewritten = c.tracks.iter().filter(|t| !t.constant).count();
            figures.tracks_constant = c.tracks.iter().filter(|t| t.constant).count();
            figures.tracks_kept = channels - c.tracks.len();
            figures.rewritten_keys_after = c
                .tracks
                .iter()
                .filter(|t| !t.constant)
                .map(|t| t.times.len())
                .sum();
            figures.rmse_cm = error.rmse * 100.0;
            figures.worst_cm = error.worst * 100.0;
            figures.worst_joint = error.worst_point;
            figures.worst_frame = error.worst_frame;
            figures.notes = c.notes.clone();
        }
        animations.push(figures);
    }

    let mut side_files = Vec::new();
    let mut bin: &[u8] = &[];
    for (b, file) in written.files.iter().enumerate() {
        match file {
            Some(name) => side_files.push((name.clone(), written.buffers[b].clone())),
            None if glb && b == 0 && root.buffers[0].uri.is_none() => bin = &written.buffers[0],
            None => {}
        }
    }
    let document = if glb {
        crate::export::gltf::glb_of(written.json.clone(), bin)
    } else {
        let mut json = written.json.clone();
        json.push(b'\n');
        json
    };
    Ok(Reduced {
        document,
        side_files,
        animations,
    })
}

/// The figures of `other`, a file made from `original` by any tool (another
/// key reducer, an optimiser), as `reduce` gives its own: each animation of
/// the original matched by name (else by index) in `other`, both sampled
/// at the original's frames (as `reduce` would key them, or at `fps`), every
/// joint and End Site matched by name, and the sampler keys and bytes of
/// each.
pub fn measure_against(
    original: &[u8],
    original_path: &Path,
    other: &[u8],
    other_path: &Path,
    fps: Option<f64>,
) -> Result<Vec<AnimationFigures>> {
    let parts = container(original, original_path)?;
    let root = document_root(parts.json, original_path)?;
    let other_parts = container(other, other_path)?;
    let other_root = document_root(other_parts.json, other_path)?;
    let mut out = Vec::with_capacity(root.animations.len());
    for a in 0..root.animations.len() {
        let name = crate::io::gltf::animation_name(&root, a);
        let b = (0..other_root.animations.len())
            .find(|&b| crate::io::gltf::animation_name(&other_root, b) == name)
            .or_else(|| (a < other_root.animations.len()).then_some(a))
            .ok_or_else(|| Error::format(other_path, None, format!("has no animation '{name}'")))?;
        let mut buffers = Buffers::new(&root, original_path, parts.bin);
        let tracks =
            crate::io::gltf::read_tracks(&root, &mut buffers, a, original_path, &mut Vec::new())?;
        let mut notes = Vec::new();
        let fps = tracks::sampling_fps(&tracks, fps, &mut notes);
        let mine = sample_animation(original, original_path, Pick::Index(a), fps, None)?;
        let theirs = sample_animation(
            other,
            other_path,
            Pick::Index(b),
            Some(1.0 / mine.step),
            None,
        )?;
        let error = measure::point_error(&mine.clip, &theirs.clip)?;
        let samplers = |root: &crate::io::gltf::document::Root, i: usize| {
            rewrite::sampler_figures(
                root,
                root.animations[i]
                    .samplers
                    .iter()
                    .map(|s| (s.input, s.output)),
            )
        };
        let (keys_before, bytes_before) = samplers(&root, a);
        let (keys_after, bytes_after) = samplers(&other_root, b);
        out.push(AnimationFigures {
            file: original_path.display().to_string(),
            output: other_path.display().to_string(),
            index: a,
            animation: name,
            reduced: true,
            frames: mine.clip.motion.frames(),
            fps: 1.0 / mine.step,
            tracks_rewritten: 0,
            tracks_constant: 0,
            tracks_kept: 0,
            keys_before,
            keys_after,
            rewritten_keys_before: keys_before,
            rewritten_keys_after: keys_after,
            bytes_before,
            bytes_after,
            rmse_cm: error.rmse * 100.0,
            worst_cm: error.worst * 100.0,
            worst_joint: error.worst_point,
            worst_frame: error.worst_frame,
            height_cm: crate::clip::units::standing_height(&mine.clip.skeleton) * 100.0,
            notes,
        });
    }
    Ok(out)
}

/// The glTF files of a folder to reduce, sorted: `.glb` and `.gltf`, not
/// below it.
pub fn files_in(folder: &Path) -> Result<Vec<PathBuf>> {
    let entries = std::fs::read_dir(folder).map_err(|e| Error::read(folder, &e))?;
    let mut files = Vec::new();
    for entry in entries {
        let entry = entry.map_err(|e| Error::read(folder, &e))?;
        let path = entry.path();
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        if (ext == "glb" || ext == "gltf") && path.is_file() {
            files.push(path);
        }
    }
    files.sort();
    Ok(files)
}
