//! Choosing each track's keys for one animation: the animation sampled as a
//! clip, per-channel keys with slerp chosen on it (each group one joint's
//! rotation or translation, exactly one glTF track), and each track's kept
//! frames read back off the file's own sampler at their times.

use std::path::Path;

use glam::DQuat;

use crate::error::{Error, Result};
use crate::io::gltf::document::Root;
use crate::io::gltf::sample::Track;
use crate::io::gltf::{self as reader, Pick, Sampled};
use crate::method::MethodKind;
use crate::pipeline::{self, ExtractConfig};
use crate::vocabulary::{Interpolation, Metric, Storage, Target};

use super::Goal;

/// Keys a constant track must hold to be cut to one: below it, the new
/// accessor's JSON (some 70 bytes) outweighs the key times and values saved.
const MIN_CONSTANT_KEYS: usize = 8;

/// The new keys of one animation channel (a LINEAR sampler of its own).
#[derive(Debug, Clone)]
pub(crate) struct NewTrack {
    /// The channel's index in its animation.
    pub channel: usize,
    /// Key times, seconds.
    pub times: Vec<f32>,
    /// Values, `width` per key.
    pub values: Vec<f32>,
    /// 4 for a rotation, 3 for a translation or a scale.
    pub width: usize,
    /// A track that never moves, cut to one key (or its two end keys when
    /// it outlasts the frames): exactly as it played.
    pub constant: bool,
}

/// One animation's new tracks, with the sampling they were chosen on.
pub(crate) struct Chosen {
    /// The animation as a clip, and where its frames and joints come from.
    pub sampled: Sampled,
    /// The channels given new keys; every other channel keeps its sampler.
    pub tracks: Vec<NewTrack>,
    /// Keys the rewritten channels held before.
    pub keys_before: usize,
    /// What the selection said (a budget it could not meet, and the like).
    pub notes: Vec<String>,
}

/// What the reducer does with each channel of an animation.
enum Plan {
    /// A joint's rotation or translation track, rewritten from the keys of clip joint `joint`.
    Rewrite { joint: usize, rotation: bool },
    /// A translation that holds one value, or a scale within
    /// [`reader::SCALE_TOLERANCE`] of one: one key.
    Constant { rotation: bool, scale: bool },
    /// Left as it is (a moving scale, weights, a second channel on one
    /// property, a target the clip has no place for).
    Keep,
}

/// The new tracks of animation `index` of the file, chosen for `goal`; `None`
/// when the animation moves no joint the clip can hold (it is kept as it is).
pub(crate) fn choose(
    bytes: &[u8],
    path: &Path,
    root: &Root,
    index: usize,
    fps: Option<f64>,
    goal: Goal,
) -> Result<Option<Chosen>> {
    let animation = &root.animations[index];
    let moves = animation.channels.iter().any(|c| {
        c.target.node.is_some() && matches!(c.target.path.as_str(), "rotation" | "translation")
    });
    if !moves {
        return Ok(None);
    }
    let container = crate::io::gltf::buffers::container(bytes, path)?;
    let mut buffers = crate::io::gltf::buffers::Buffers::new(root, path, container.bin);
    let tracks = reader::read_tracks(root, &mut buffers, index, path, &mut Vec::new())?;
    let mut notes = Vec::new();
    let fps = sampling_fps(&tracks, fps, &mut notes);
    let sampled = match reader::sample_animation(bytes, path, Pick::Index(index), fps, None) {
        Ok(s) => s,
        // Only constant translations, say: nothing the clip can hold moves.
        Err(Error::Format { message, .. }) if message.contains("moves no joint") => {
            return Ok(None);
        }
        Err(e) => return Err(e),
    };
    let clip = &sampled.clip;
    let joints = &clip.skeleton.joints;

    // Which channels are rewritten: the first channel of each property, on a joint with its channels.
    let mut seen = std::collections::HashSet::new();
    let plans: Vec<Plan> = animation
        .channels
        .iter()
        .map(|channel| {
            let Some(node) = channel.target.node else {
                return Plan::Keep;
            };
            let rotation = match channel.target.path.as_str() {
                "rotation" => true,
                "translation" => false,
                "scale" => {
                    let first = !seen.contains(&(node, "scale"));
                    seen.insert((node, "scale"));
                    return match &tracks.scale[node] {
                        // Within the reader's tolerance of one value (exporters
                        // write 1 as floats a few ulps off): held at its first key.
                        Some(t)
                            if first
                                && t.times.len() >= MIN_CONSTANT_KEYS
                                && t.is_constant(reader::SCALE_TOLERANCE) =>
                        {
                            Plan::Constant {
                                rotation: false,
                                scale: true,
                            }
                        }
                        _ => Plan::Keep,
                    };
                }
                _ => return Plan::Keep,
            };
            if !seen.insert((node, channel.target.path.as_str())) {
                return Plan::Keep;
            }
            let Some(joint) = sampled.joint_nodes.iter().position(|&n| n == node) else {
                return Plan::Keep;
            };
            let has = joints[joint]
                .channels
                .iter()
                .any(|c| c.is_rotation() == rotation);
            let track = if rotation {
                &tracks.rotation[node]
            } else {
                &tracks.translation[node]
            };
            match track {
                Some(_) if has => Plan::Rewrite { joint, rotation },
                Some(t) if t.times.len() >= MIN_CONSTANT_KEYS && t.is_constant(0.0) => {
                    Plan::Constant {
                        rotation,
                        scale: false,
                    }
                }
                _ => Plan::Keep,
            }
        })
        .collect();
    let rewritten = plans
        .iter()
        .filter(|p| matches!(p, Plan::Rewrite { .. }))
        .count();
    if rewritten == 0 || clip.motion.frames() < 2 {
        return Ok(None);
    }
    let keys_before: usize = plans
        .iter()
        .zip(&animation.channels)
        .filter(|(p, _)| matches!(p, Plan::Rewrite { .. }))
        .map(|(_, c)| match c.target.path.as_str() {
            "rotation" => tracks.rotation[c.target.node.unwrap_or(0)]
                .as_ref()
                .map_or(0, |t| t.times.len()),
            _ => tracks.translation[c.target.node.unwrap_or(0)]
                .as_ref()
                .map_or(0, |t| t.times.len()),
        })
        .sum();

    // Groups the clip has but the file holds no track for (a fixed rest rotation) keep their two end keys.
    let groups: usize = joints
        .iter()
        .map(|j| {
            usize::from(j.channels.iter().any(|c| c.is_rotation()))
                + usize::from(j.channels.iter().any(|c| !c.is_rotation()))
        })
        .sum();
    let unwritten = groups - rewritten;
    let points_for = |keys: usize| -> Result<Target> {
        if keys < 2 * rewritten {
            return Err(Error::Config(format!(
                "animation '{}': {keys} keys are fewer than 2 for each of its {rewritten} tracks",
                reader::animation_name(root, index)
            )));
        }
        Ok(Target::Count(3 * (keys + 2 * unwritten)))
    };
    let target = match goal {
        Goal::Tolerance(t) => Target::Tolerance(t),
        Goal::Keys(k) => points_for(k)?,
        Goal::Ratio(r) => {
            points_for(((r * keys_before as f64).round() as usize).max(2 * rewritten))?
        }
    };
    let mut config = ExtractConfig::new(MethodKind::Gwo);
    config.storage = Storage::PerChannel;
    config.interp = Interpolation::Slerp;
    config.metric = Metric::Positions;
    config.target = target;
    config.stable = true;
    config.prepare.keep_tpose = true;
    config.validate()?;
    let extraction = pipeline::run(clip, &config)?;
    let keys = extraction.key_indices();
    let playback = crate::export::gltf::playback(
        clip,
        &keys,
        extraction.channel_keys.as_ref(),
        Interpolation::Slerp,
    );
    if playback.form != crate::export::gltf::Form::PerTrack {
        return Err(Error::Config(format!(
            "{}: animation '{}' did not give per-track keys",
            path.display(),
            reader::animation_name(root, index)
        )));
    }

    let frames_end =
        f64::from((sampled.start + (clip.motion.frames() - 1) as f64 * sampled.step) as f32);
    let mut out = Vec::new();
    for (channel, plan) in plans.iter().enumerate() {
        let (joint, rotation) = match *plan {
            Plan::Rewrite { joint, rotation } => (joint, rotation),
            Plan::Constant { rotation, scale } => {
                let node = animation.channels[channel]
                    .target
                    .node
                    .expect("planned on it");
                let track = match (rotation, scale) {
                    (_, true) => &tracks.scale[node],
                    (true, _) => &tracks.rotation[node],
                    _ => &tracks.translation[node],
                };
                let track = track.as_ref().expect("planned on it");
                let (first, last) = track.span();
                let value: Vec<f32> = track.key(0).iter().map(|&v| v as f32).collect();
                // One key holds its value at every time. A track that ends
                // after the frames keeps its last key too, so the
                // animation's length does not change.
                let (times, values) = if last <= frames_end {
                    (vec![first as f32], value)
                } else {
                    (
                        vec![first as f32, last as f32],
                        [value.clone(), value].concat(),
                    )
                };
                out.push(NewTrack {
                    channel,
                    times,
                    values,
                    width: track.width,
                    constant: true,
                });
                continue;
            }
            Plan::Keep => continue,
        };
        let node = sampled.joint_nodes[joint];
        let (frames, track): (&Option<Vec<usize>>, &Track) = if rotation {
            (
                &playback.tracks.rotations[joint],
                tracks.rotation[node].as_ref().expect("planned on it"),
            )
        } else {
            (
                &playback.tracks.translations[joint],
                tracks.translation[node].as_ref().expect("planned on it"),
            )
        };
        let last = clip.motion.frames() - 1;
        let frames: Vec<usize> = frames.clone().unwrap_or_else(|| vec![0, last]);
        out.push(new_track(channel, &frames, track, &sampled, rotation));
    }
    notes.extend(
        extraction
            .warnings
            .iter()
            .filter(|w| w.starts_with("--per-channel") || w.starts_with("--tolerance"))
            .cloned(),
    );
    Ok(Some(Chosen {
        sampled,
        tracks: out,
        keys_before,
        notes,
    }))
}

/// Most frames an unevenly keyed animation is sampled to, for each key it
/// holds (and a floor for short ones): the finest spacing of a file made
/// to ask for millions of frames from a handful of keys would otherwise
/// take the per-track solve hours.
const FRAMES_PER_KEY: f64 = 4.0;
/// The floor of that bound, in frames.
const FRAMES_FLOOR: f64 = 1000.0;

/// The frame rate an animation is keyed at: `asked`, else none (the
/// reader's choice: its own key spacing when uniform), else for unevenly
/// spaced keys the finest spacing, so most keys fall on frames, but no more
/// than [`FRAMES_PER_KEY`] frames per key of the animation (at least
/// [`FRAMES_FLOOR`] frames), which a real export never comes near.
pub(crate) fn sampling_fps(
    tracks: &reader::Tracks,
    asked: Option<f64>,
    notes: &mut Vec<String>,
) -> Option<f64> {
    asked.or_else(|| {
        let all: Vec<&Track> = tracks.all().collect();
        reader::common_step(&all).err()?;
        let finest = all
            .iter()
            .filter(|t| !t.is_constant(reader::STEP_TOLERANCE))
            .flat_map(|t| t.times.windows(2).map(|w| w[1] - w[0]))
            .filter(|&g| g > reader::STEP_TOLERANCE)
            .fold(f64::INFINITY, f64::min);
        let keys: usize = all.iter().map(|t| t.times.len()).sum();
        let (first, last) = all
            .iter()
            .filter_map(|t| Some((*t.times.first()?, *t.times.last()?)))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), (f, l)| {
                (a.min(f), b.max(l))
            });
        let span = last - first;
        let most = (FRAMES_PER_KEY * keys as f64).max(FRAMES_FLOOR);
        if span.is_finite() && span > 0.0 && (!finest.is_finite() || span / finest > most) {
            let fps = (most - 1.0) / span;
            notes.push(format!(
                "keys are unevenly spaced: sampled at {fps:.6} fps, {most:.0} frames at most for \
                 the animation's {keys} keys (--fps sets the rate)"
            ));
            return Some(fps);
        }
        finest.is_finite().then(|| {
            notes.push(format!(
                "keys are unevenly spaced: sampled at {:.6} fps, the finest spacing; keys off those frames are rebuilt from the frames",
                1.0 / finest
            ));
            1.0 / finest
        })
    })
}

/// The track's values at `frames`, read off its own sampler; rotations are
/// given the sign nearer the key before, so glTF's slerp takes the arc the
/// clip's slerp measured.
fn new_track(
    channel: usize,
    frames: &[usize],
    track: &Track,
    sampled: &Sampled,
    rotation: bool,
) -> NewTrack {
    let width = if rotation { 4 } else { 3 };
    let mut times = Vec::with_capacity(frames.len());
    let mut values = Vec::with_capacity(frames.len() * width);
    let mut previous: Option<DQuat> = None;
    for &f in frames {
        let t = sampled.start + f as f64 * sampled.step;
        times.push(t as f32);
        let v = track.at(t);
        if rotation {
            let mut q = DQuat::from_xyzw(v[0], v[1], v[2], v[3]);
            if previous.is_some_and(|p| p.dot(q) < 0.0) {
                q = -q;
            }
            previous = Some(q);
            values.extend([q.x as f32, q.y as f32, q.z as f32, q.w as f32]);
        } else {
            values.extend(v.iter().map(|&x| x as f32));
        }
    }
    NewTrack {
        channel,
        times,
        values,
        width,
        constant: false,
    }
}
