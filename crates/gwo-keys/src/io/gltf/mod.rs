//! Reading an animated glTF 2.0 file (`.glb`, or `.gltf` with embedded or external buffers) as a [`Clip`]: one animation sampled at a fixed frame rate onto a BVH-like skeleton.
//!
//! The joints are the nodes of the skin the animation drives (else every
//! node it drives, with their ancestors), parents first. A joint's offset is
//! its node's rest translation; an animated translation becomes
//! `Xposition Yposition Zposition` channels (the offset stays the rest
//! translation, which the channels replace), and a
//! rotation that is animated or not the identity at rest becomes
//! `Zrotation Yrotation Xrotation` (Rz * Ry * Rx, degrees). A constant
//! uniform scale is folded into the offsets below it; any other scale is
//! left out with a warning, as the clip has no scale channel. Lengths are
//! metres, which the clip declares ([`Clip::unit`]).

pub(crate) mod buffers;
pub(crate) mod document;
mod nodes;
pub(crate) mod sample;

use std::path::Path;

use glam::{DQuat, DVec3};

use crate::clip::Clip;
use crate::clip::motion::Motion;
use crate::clip::skeleton::{Channel, Joint, Skeleton};
use crate::clip::units::Unit;
use crate::error::{Error, Result};
use buffers::Buffers;
use document::Root;
use sample::{Interpolation, Track};

/// Key spacings that differ by less than this (seconds) are the same step.
pub(crate) const STEP_TOLERANCE: f64 = 1e-6;
/// Scales within this (relative) of each other are one uniform scale, and a
/// scale track within it of its first key is constant: exporters write 1 as
/// f32 values a few ulps off.
pub(crate) const SCALE_TOLERANCE: f64 = 1e-5;
/// The frame rate when the keys do not give one.
const DEFAULT_FPS: f64 = 30.0;
/// At most this many frames, and this many values in the motion matrix.
const MAX_FRAMES: usize = 10_000_000;
const MAX_VALUES: usize = 1 << 28;

/// The animations of the glTF file: each one's name (`animation N` when it
/// has none), the seconds from its earliest key to its latest, and its
/// channel count.
pub fn animations(bytes: &[u8], path: &Path) -> Result<Vec<(String, f64, usize)>> {
    let container = buffers::container(bytes, path)?;
    let root = document_root(container.json, path)?;
    let mut buffers = Buffers::new(&root, path, container.bin);
    let mut out = Vec::with_capacity(root.animations.len());
    for (i, animation) in root.animations.iter().enumerate() {
        let mut span: Option<(f64, f64)> = None;
        for channel in &animation.channels {
            let sampler = sampler(&root, i, channel.sampler, path)?;
            let times = key_times(&root, &mut buffers, sampler.input, path)?;
            if let (Some(&a), Some(&b)) = (times.first(), times.last()) {
                span = Some(match span {
                    None => (a, b),
                    Some((lo, hi)) => (lo.min(a), hi.max(b)),
                });
            }
        }
        let seconds = span.map_or(0.0, |(a, b)| b - a);
        out.push((animation_name(&root, i), seconds, animation.channels.len()));
    }
    Ok(out)
}

/// Reads one animation of a glTF file as a clip: `animation` is its name or
/// its decimal index (the first when `None`), sampled at `fps` frames per
/// second (when `None`: the keys' own spacing when every channel is keyed
/// at one common step, else 30). `path` names the file in messages and
/// locates external buffers.
pub fn parse(bytes: &[u8], path: &Path, animation: Option<&str>, fps: Option<f64>) -> Result<Clip> {
    sample_animation(bytes, path, Pick::Named(animation), fps, None).map(|s| s.clip)
}

/// Which animation of a file to sample.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Pick<'a> {
    /// By name or decimal index, as `--animation` takes it (the first when `None`).
    Named(Option<&'a str>),
    /// By index.
    Index(usize),
}

/// One animation sampled as a clip, with where its joints and frames come
/// from: what a key reducer needs to write keys back onto the file's nodes.
pub(crate) struct Sampled {
    /// The clip.
    pub clip: Clip,
    /// The node of each joint of the clip.
    pub joint_nodes: Vec<usize>,
    /// The time of frame 0, seconds.
    pub start: f64,
    /// Seconds between frames.
    pub step: f64,
}

/// [`parse`], keeping the node of each joint and the frames' times;
/// `loaded` gives every buffer's bytes instead of reading them (a file not
/// yet written).
pub(crate) fn sample_animation(
    bytes: &[u8],
    path: &Path,
    pick: Pick<'_>,
    fps: Option<f64>,
    loaded: Option<Vec<Vec<u8>>>,
) -> Result<Sampled> {
    let err = |msg: String| Error::format(path, None, msg);
    if let Some(f) = fps
        && !(f.is_finite() && f > 0.0)
    {
        return Err(Error::Config(format!(
            "--fps must be a positive number, got {f}"
        )));
    }
    let container = buffers::container(bytes, path)?;
    let root = document_root(container.json, path)?;
    let mut buffers = Buffers::new(&root, path, container.bin);
    if let Some(loaded) = loaded {
        buffers.preload(loaded);
    }
    let index = match pick {
        Pick::Named(animation) => choose_animation(&root, animation, path)?,
        Pick::Index(i) if i < root.animations.len() => i,
        Pick::Index(i) => {
            return Err(err(format!(
                "has no animation {i} ({} animations)",
                root.animations.len()
            )));
        }
    };
    let name = animation_name(&root, index);
    let mut warnings = Vec::new();
    let tree = nodes::Tree::read(&root, path, &mut warnings)?;
    let tracks = read_tracks(&root, &mut buffers, index, path, &mut warnings)?;
    let targets: Vec<usize> = (0..root.nodes.len())
        .filter(|&n| {
            tracks.translation[n].is_some()
                || tracks.rotation[n].is_some()
                || tracks.scale[n].is_some()
        })
        .collect();
    if targets.is_empty() {
        return Err(err(format!(
            "animation '{name}' moves no node (no translation, rotation or scale channel)"
        )));
    }
    let order = tree.joints(&root, &targets, path)?;
    let mut is_joint = vec![false; root.nodes.len()];
    for &j in &order {
        is_joint[j] = true;
    }
    let position_of: Vec<Option<usize>> = {
        let mut p = vec![None; root.nodes.len()];
        for (k, &j) in order.iter().enumerate() {
            p[j] = Some(k);
        }
        p
    };

    // Nodes above the joints are left out; say so when they move anything.
    for &j in &order {
        if tree.joint_parent(j, &is_joint).is_none() {
            let mut at = tree.parent[j];
            while let Some(a) = at {
                let r = tree.rest[a];
                if r.translation.length() > 1e-9
                    || r.rotation.angle_between(DQuat::IDENTITY) > 1e-9
                    || (r.scale - DVec3::ONE).abs().max_element() > 1e-9
                {
                    warnings.push(format!(
                        "node '{}' above the skeleton has a transform of its own, which the clip leaves out (the skeleton is in its space)",
                        tree.names[a]
                    ));
                }
                at = tree.parent[a];
            }
        }
    }
    warnings.dedup();

    // The uniform scale each joint passes to its children (1 when it cannot).
    let mut folded = vec![1.0f64; root.nodes.len()];
    for &j in &order {
        let rest = tree.rest[j].scale;
        let (scale, moves) = match &tracks.scale[j] {
            Some(t) if t.is_constant(SCALE_TOLERANCE) => (DVec3::from_slice(t.key(0)), false),
            Some(_) => (rest, true),
            None => (rest, false),
        };
        let uniform = (scale.max_element() - scale.min_element()).abs()
            <= SCALE_TOLERANCE * scale.abs().max_element().max(1.0);
        if moves {
            warnings.push(format!("node '{}' has an animated scale, which the clip leaves out (it has no scale channel)", tree.names[j]));
        } else if !uniform {
            warnings.push(format!(
                "node '{}' has a non-uniform scale {:?}, which the clip leaves out",
                tree.names[j],
                scale.to_array()
            ));
        } else if scale.x <= 0.0 {
            warnings.push(format!(
                "node '{}' has a scale of {} (not positive), which the clip leaves out",
                tree.names[j], scale.x
            ));
        } else {
            folded[j] = (scale.x + scale.y + scale.z) / 3.0;
        }
    }
    // What lengths below each joint are multiplied by: its ancestors' scales.
    let mut above = vec![1.0f64; root.nodes.len()];
    for &j in &order {
        if let Some(p) = tree.joint_parent(j, &is_joint) {
            above[j] = above[p] * folded[p];
        }
    }

    // Skeleton: channels, offsets, end sites.
    let mut joints = Vec::with_capacity(order.len());
    let mut sources = Vec::with_capacity(order.len());
    let mut names = std::collections::BTreeSet::new();
    let mut column = 0;
    for &j in &order {
        let rest = tree.rest[j];
        // A translation keyed to one value all along is a rest translation.
        let (moving, still) = match &tracks.translation[j] {
            Some(t) if !t.is_constant(0.0) => (Some(t), DVec3::ZERO),
            Some(t) => (None, DVec3::from_slice(t.key(0))),
            None => (None, rest.translation),
        };
        let rotation = match &tracks.rotation[j] {
            Some(t) => Some(Source::Track(t)),
            None if rest.rotation.angle_between(DQuat::IDENTITY) > 1e-12 => {
                Some(Source::Fixed(rest.rotation))
            }
            None => None,
        };
        let mut channels = Vec::new();
        // Position channels stand in for the offset, which stays the rest
        // translation: the rest pose (the standing height, a picture of it)
        // is the node tree's.
        let offset = if moving.is_some() {
            channels.extend([Channel::Xposition, Channel::Yposition, Channel::Zposition]);
            (rest.translation * above[j]).to_array()
        } else {
            (still * above[j]).to_array()
        };
        if rotation.is_some() {
            channels.extend([Channel::Zrotation, Channel::Yrotation, Channel::Xrotation]);
        }
        let has_joint_child = root.nodes[j].children.iter().any(|&c| is_joint[c]);
        let end_site = if has_joint_child {
            None
        } else {
            root.nodes[j]
                .children
                .iter()
                .find(|&&c| !is_joint[c])
                .map(|&c| (tree.rest[c].translation * above[j] * folded[j]).to_array())
        };
        let mut joint_name = tree.names[j].clone();
        if !names.insert(joint_name.clone()) {
            joint_name = format!("{joint_name}.node{j}");
            names.insert(joint_name.clone());
        }
        let width = channels.len();
        joints.push(Joint {
            name: joint_name,
            parent: tree.joint_parent(j, &is_joint).and_then(|p| position_of[p]),
            offset,
            channels,
            first_column: column,
            end_site,
            line: 0,
        });
        column += width;
        sources.push((j, moving, rotation));
    }
    let skeleton = Skeleton { joints };
    let width = skeleton.channel_count();
    if width == 0 {
        return Err(err(format!(
            "animation '{name}' moves no joint's translation or rotation"
        )));
    }

    // Timing.
    let all: Vec<&Track> = tracks.all().collect();
    let start = all.iter().map(|t| t.span().0).fold(f64::INFINITY, f64::min);
    let end = all
        .iter()
        .map(|t| t.span().1)
        .fold(f64::NEG_INFINITY, f64::max);
    let (step, why) = match fps {
        Some(f) => (1.0 / f, format!("{f} fps, as asked")),
        None => match common_step(&all) {
            Ok(step) => (
                step,
                format!(
                    "{:.6} fps, the animation's own key spacing ({step:.6} s)",
                    1.0 / step
                ),
            ),
            Err(reason) => (
                1.0 / DEFAULT_FPS,
                format!("{DEFAULT_FPS} fps, the default, as {reason}"),
            ),
        },
    };
    let span = end - start;
    let steps = (span / step + 1e-6).floor();
    if !(steps.is_finite() && steps >= 0.0 && steps < MAX_FRAMES as f64) {
        return Err(err(format!(
            "animation '{name}' lasts {span} s, which at {} fps is more than {MAX_FRAMES} frames",
            1.0 / step
        )));
    }
    let frames = steps as usize + 1;
    if frames.saturating_mul(width) > MAX_VALUES {
        return Err(err(format!(
            "animation '{name}' would need {frames} frames of {width} channels, more than {MAX_VALUES} values"
        )));
    }
    warnings.push(format!(
        "glTF animation '{name}': {frames} frames from {start:.6} s to {end:.6} s, sampled at {why}"
    ));

    // Motion.
    let mut values = Vec::with_capacity(frames * width);
    for f in 0..frames {
        let t = start + f as f64 * step;
        for (k, (j, translation, rotation)) in sources.iter().enumerate() {
            if let Some(track) = translation {
                let v = track.at(t);
                values.extend(v.iter().map(|x| x * above[*j]));
            }
            let q = match rotation {
                Some(Source::Track(track)) => Some(sample::quat(&track.at(t))),
                Some(Source::Fixed(q)) => Some(*q),
                _ => None,
            };
            if let Some(q) = q {
                let (z, y, x) = sample::zyx_angles(q);
                values.extend([z.to_degrees(), y.to_degrees(), x.to_degrees()]);
            }
            debug_assert_eq!(
                values.len(),
                f * width + skeleton.joints[k].first_column + skeleton.joints[k].channels.len()
            );
        }
    }
    let limit = crate::io::bvh::MAX_ABS_VALUE;
    for (i, v) in values.iter().enumerate() {
        if !v.is_finite() || v.abs() > limit {
            let (f, c) = (i / width, i % width);
            return Err(err(format!(
                "animation '{name}' frame {f} column {c}: value {v} is out of range, above 1e12 in magnitude"
            )));
        }
    }
    for joint in &skeleton.joints {
        let e = joint.end_site.unwrap_or([0.0; 3]);
        if joint
            .offset
            .iter()
            .chain(&e)
            .any(|v| !v.is_finite() || v.abs() > limit)
        {
            return Err(err(format!(
                "joint '{}' has an offset above 1e12 in magnitude",
                joint.name
            )));
        }
    }
    let clip = Clip {
        path: path.to_path_buf(),
        skeleton,
        motion: Motion::from_rows(frames, width, values),
        frame_time: step,
        header_frames: frames as u64,
        warnings,
        unit: Some(Unit::Metre),
    };
    Ok(Sampled {
        clip,
        joint_nodes: order,
        start,
        step,
    })
}

/// Where a joint's rotation comes from.
enum Source<'a> {
    Track(&'a Track),
    Fixed(DQuat),
}

/// The step every moving track is keyed at (every track, when none
/// moves), or why there is none.
pub(crate) fn common_step(tracks: &[&Track]) -> std::result::Result<f64, String> {
    // A channel that never moves (Blender keys those as two STEP keys at the
    // ends) says nothing about the spacing.
    let moving: Vec<&Track> = tracks
        .iter()
        .copied()
        .filter(|t| !t.is_constant(STEP_TOLERANCE))
        .collect();
    if moving.iter().any(|t| t.times.len() >= 2) {
        step_of(&moving)
    } else {
        step_of(tracks)
    }
}

fn step_of(tracks: &[&Track]) -> std::result::Result<f64, String> {
    let mut best: Option<(usize, f64)> = None; // keys, step of the longest track
    let mut first: Option<f64> = None;
    // A channel that never moves (Blender keys those as two STEP keys at the
    // ends) says nothing about the spacing.
    for t in tracks.iter().filter(|t| t.times.len() >= 2) {
        let gaps: Vec<f64> = t.times.windows(2).map(|w| w[1] - w[0]).collect();
        let step = gaps[0];
        if gaps.iter().any(|g| (g - step).abs() > STEP_TOLERANCE) {
            let (lo, hi) = gaps.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &g| {
                (lo.min(g), hi.max(g))
            });
            return Err(format!(
                "a channel's keys are unevenly spaced ({lo:.6} s to {hi:.6} s apart)"
            ));
        }
        match first {
            None => first = Some(step),
            Some(s) if (s - step).abs() > STEP_TOLERANCE => {
                return Err(format!(
                    "channels are keyed at different steps ({s:.6} s and {step:.6} s)"
                ));
            }
            _ => {}
        }
        let mean = (t.times[t.times.len() - 1] - t.times[0]) / (t.times.len() - 1) as f64;
        if best.is_none_or(|(n, _)| t.times.len() > n) {
            best = Some((t.times.len(), mean));
        }
    }
    match best {
        Some((_, step)) if step > 0.0 => Ok(step),
        _ => Err("no channel has two keys".to_string()),
    }
}

/// Every node's tracks, by property (the first channel driving each).
pub(crate) struct Tracks {
    pub translation: Vec<Option<Track>>,
    pub rotation: Vec<Option<Track>>,
    pub scale: Vec<Option<Track>>,
}

impl Tracks {
    pub(crate) fn all(&self) -> impl Iterator<Item = &Track> {
        self.translation
            .iter()
            .chain(&self.rotation)
            .chain(&self.scale)
            .flatten()
    }
}

pub(crate) fn read_tracks(
    root: &Root,
    buffers: &mut Buffers<'_>,
    index: usize,
    path: &Path,
    warnings: &mut Vec<String>,
) -> Result<Tracks> {
    let err = |msg: String| Error::format(path, None, msg);
    let n = root.nodes.len();
    let mut tracks = Tracks {
        translation: (0..n).map(|_| None).collect(),
        rotation: (0..n).map(|_| None).collect(),
        scale: (0..n).map(|_| None).collect(),
    };
    let animation = &root.animations[index];
    let mut weights = false;
    for (c, channel) in animation.channels.iter().enumerate() {
        let Some(node) = channel.target.node else {
            warnings.push(format!("animation channel {c} targets no node; skipped"));
            continue;
        };
        if node >= n {
            return Err(err(format!(
                "animation channel {c} targets node {node}, which does not exist ({n} nodes)"
            )));
        }
        let (slot, width, rotation) = match channel.target.path.as_str() {
            "translation" => (&mut tracks.translation, 3, false),
            "rotation" => (&mut tracks.rotation, 4, true),
            "scale" => (&mut tracks.scale, 3, false),
            "weights" => {
                weights = true;
                continue;
            }
            other => {
                warnings.push(format!(
                    "animation channel {c} drives '{}', which the clip has no place for; skipped",
                    other.escape_debug()
                ));
                continue;
            }
        };
        if slot[node].is_some() {
            warnings.push(format!("animation channel {c} drives node {node}'s {} a second time; the first channel is used", channel.target.path));
            continue;
        }
        let sampler = sampler(root, index, channel.sampler, path)?;
        let interpolation = Interpolation::parse(&sampler.interpolation).ok_or_else(|| {
            err(format!(
                "animation sampler {}: unknown interpolation '{}'",
                channel.sampler,
                sampler.interpolation.escape_debug()
            ))
        })?;
        let times = key_times(root, buffers, sampler.input, path)?;
        if times.is_empty() {
            return Err(err(format!(
                "animation sampler {}: no keys",
                channel.sampler
            )));
        }
        let output = buffers::read_accessor(root, buffers, sampler.output)?;
        let per_key = if interpolation == Interpolation::CubicSpline {
            3
        } else {
            1
        };
        if output.width != width || output.count() != times.len() * per_key {
            return Err(err(format!(
                "animation sampler {}: {} keys need {} {}-component values for {} ({:?}), accessor {} has {} of {}",
                channel.sampler,
                times.len(),
                times.len() * per_key,
                width,
                channel.target.path,
                interpolation,
                sampler.output,
                output.count(),
                output.width
            )));
        }
        slot[node] = Some(Track {
            times,
            values: output.data,
            width,
            interpolation,
            rotation,
        });
    }
    if weights {
        warnings
            .push("morph target weights are animated too; the clip leaves them out".to_string());
    }
    Ok(tracks)
}

fn sampler<'r>(
    root: &'r Root,
    animation: usize,
    index: usize,
    path: &Path,
) -> Result<&'r document::Sampler> {
    let samplers = &root.animations[animation].samplers;
    samplers.get(index).ok_or_else(|| {
        Error::format(
            path,
            None,
            format!(
                "animation {animation} uses sampler {index}, which does not exist ({} samplers)",
                samplers.len()
            ),
        )
    })
}

/// A sampler's key times: scalars, finite, never decreasing.
fn key_times(
    root: &Root,
    buffers: &mut Buffers<'_>,
    accessor: usize,
    path: &Path,
) -> Result<Vec<f64>> {
    let values = buffers::read_accessor(root, buffers, accessor)?;
    if values.width != 1 {
        return Err(Error::format(
            path,
            None,
            format!(
                "accessor {accessor}: key times must be scalars, it has {} components",
                values.width
            ),
        ));
    }
    if let Some(k) = values.data.windows(2).position(|w| w[1] < w[0]) {
        return Err(Error::format(
            path,
            None,
            format!(
                "accessor {accessor}: key times go backwards at key {} ({} after {})",
                k + 1,
                values.data[k + 1],
                values.data[k]
            ),
        ));
    }
    Ok(values.data)
}

pub(crate) fn document_root(json: &[u8], path: &Path) -> Result<Root> {
    serde_json::from_slice(json)
        .map_err(|e| Error::format(path, None, format!("not a glTF JSON document: {e}")))
}

pub(crate) fn animation_name(root: &Root, index: usize) -> String {
    root.animations[index]
        .name
        .clone()
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| format!("animation {index}"))
}

pub(crate) fn choose_animation(root: &Root, wanted: Option<&str>, path: &Path) -> Result<usize> {
    let count = root.animations.len();
    if count == 0 {
        return Err(Error::format(path, None, "has no animation"));
    }
    let Some(wanted) = wanted else {
        return Ok(0);
    };
    if let Some(i) = (0..count).find(|&i| animation_name(root, i) == wanted) {
        return Ok(i);
    }
    if let Ok(i) = wanted.parse::<usize>()
        && i < count
    {
        return Ok(i);
    }
    let names: Vec<String> = (0..count)
        .map(|i| format!("{i}: {}", animation_name(root, i)))
        .collect();
    Err(Error::format(
        path,
        None,
        format!(
            "has no animation '{}' (it has {})",
            wanted.escape_debug(),
            names.join(", ")
        ),
    ))
}
