//! Writing a glTF file back with new animation samplers and nothing else
//! changed.
//!
//! Indices are what other objects hold, so none of the file's objects is
//! renumbered. The accessors the dropped samplers alone used are freed, and
//! the new key times and values take their slots first (then slots past the
//! end). A freed slot left over at the end of the array is cut off. One left
//! over in the middle keeps its old accessor, unused, so nothing after it
//! moves. Buffer views go the same way. All the new data sits in one new
//! view at the end of buffer 0.
//!
//! Each buffer is rebuilt from the views that stay. Their bytes are copied
//! unchanged, in their old order; overlapping views are copied once. Each
//! view keeps its old offset modulo 4, so every accessor inside it stays
//! aligned. Bytes that no view covers are dropped.
//!
//! The JSON members the rewrite does not change keep their text (see
//! [`super::json`]): `asset`, `nodes`, `meshes`, `skins`, `materials`,
//! `extensions`, `extras`, and the untouched accessors, views, samplers
//! and channels.
//!
//! Accessor references outside the animations are found by name, wherever
//! they sit: the values of an `attributes` object or of a `targets` array
//! (mesh primitives, and extensions that use the same words), `indices`, and
//! `inverseBindMatrices`. A view reference is any `bufferView` member.

use std::collections::{BTreeSet, HashMap};
use std::path::Path;

use base64::Engine;
use serde_json::Value;
use serde_json::value::RawValue;

use super::json::{RawObject, to_raw, value};
use super::tracks::NewTrack;
use crate::error::{Error, Result};
use crate::io::gltf::buffers::{Buffers, component_size, components};
use crate::io::gltf::document::Root;

/// glTF's component type of a 32-bit float.
const FLOAT: u32 = 5126;
/// glTF's component type of a signed 16-bit integer.
const SHORT: u32 = 5122;

/// How the new tracks are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Storing {
    /// Rotations as normalised signed 16-bit integers (core glTF for
    /// animation outputs) instead of floats.
    pub short_rotations: bool,
}

/// The file to write: its container and how it stores the new tracks.
pub(crate) struct Form<'a> {
    /// How the new tracks are stored.
    pub storing: Storing,
    /// Names the buffer files of a `.gltf` (`STEM.bin`).
    pub stem: &'a str,
    /// A GLB (buffer 0 is its BIN chunk), or JSON.
    pub glb: bool,
}

/// The file as rewritten.
pub(crate) struct Rewritten {
    /// The JSON text (for a GLB: its JSON chunk, unpadded).
    pub json: Vec<u8>,
    /// Every buffer's bytes, in order.
    pub buffers: Vec<Vec<u8>>,
    /// Per buffer: the file it is written to beside the document (`None`:
    /// the GLB's BIN chunk or a `data:` URI).
    pub files: Vec<Option<String>>,
    /// Per animation: sampler keys and the bytes of their accessors, after.
    pub after: Vec<(usize, u64)>,
    /// Per animation: the same, before.
    pub before: Vec<(usize, u64)>,
}

/// One accessor in the final array.
enum AccessorSlot {
    Original(usize),
    New(usize),
    /// A freed slot nothing took, before slots that stay: an accessor of
    /// one zero and no view, which costs no byte.
    Placeholder,
}

/// One view in the final array.
enum ViewSlot {
    Original(usize),
    /// Part `g` of the new data.
    New(usize),
    /// A freed slot nothing took, before slots that stay: four bytes of
    /// buffer 0 that some other view holds too.
    Placeholder,
}

/// The new accessors: their JSON (with the view left to fill in) and where
/// their bytes sit in the new data.
struct Fresh {
    accessors: Vec<Value>,
    data: Vec<u8>,
}

impl Fresh {
    fn push(&mut self, bytes: &[u8], mut accessor: Value) -> usize {
        while !self.data.len().is_multiple_of(4) {
            self.data.push(0);
        }
        accessor["byteOffset"] = Value::from(self.data.len());
        self.data.extend_from_slice(bytes);
        self.accessors.push(accessor);
        self.accessors.len() - 1
    }
}

/// The rewrite of one file: `chosen[a]` the new tracks of animation `a`
/// (`None`: left as it is).
pub(crate) fn rewrite(
    json: &[u8],
    root: &Root,
    buffers: &mut Buffers<'_>,
    chosen: &[Option<&[NewTrack]>],
    form: &Form<'_>,
    path: &Path,
) -> Result<Rewritten> {
    let Form { storing, stem, glb } = *form;
    let err = |msg: String| Error::format(path, None, msg);
    let top: RawObject =
        serde_json::from_slice(json).map_err(|e| err(format!("not a glTF JSON document: {e}")))?;
    let array = |key: &str| -> Result<Vec<Box<RawValue>>> {
        match top.get(key) {
            None => Ok(Vec::new()),
            Some(raw) => serde_json::from_str(raw.get())
                .map_err(|e| err(format!("'{key}' is not an array: {e}"))),
        }
    };
    let accessors = array("accessors")?;
    let views = array("bufferViews")?;
    let buffer_list = array("buffers")?;
    let mut animations: Vec<RawObject> = array("animations")?
        .iter()
        .map(|raw| serde_json::from_str(raw.get()))
        .collect::<std::result::Result<_, _>>()
        .map_err(|e| err(format!("an animation is not an object: {e}")))?;
    if buffer_list.is_empty() {
        return Err(err("has no buffer".to_string()));
    }
    let mut bytes: Vec<Vec<u8>> = Vec::with_capacity(buffer_list.len());
    for b in 0..buffer_list.len() {
        bytes.push(buffers.get(root, b)?.to_vec());
    }

    // The samplers each animation keeps, and the new ones.
    let mut fresh = Fresh {
        accessors: Vec::new(),
        data: Vec::new(),
    };
    let mut times_seen: HashMap<Vec<u32>, usize> = HashMap::new();
    let mut kept_accessors = BTreeSet::new();
    let mut dropped_accessors = BTreeSet::new();
    // Per changed animation: its new samplers (original index, or new input and output).
    let mut new_samplers: Vec<Option<(Vec<Sampler>, Vec<usize>)>> =
        Vec::with_capacity(animations.len());
    for (a, animation) in root.animations.iter().enumerate() {
        let Some(tracks) = chosen.get(a).copied().flatten() else {
            for s in &animation.samplers {
                kept_accessors.extend([s.input, s.output]);
            }
            new_samplers.push(None);
            continue;
        };
        let by_channel: HashMap<usize, &NewTrack> = tracks.iter().map(|t| (t.channel, t)).collect();
        let mut samplers = Vec::new();
        let mut kept_index: HashMap<usize, usize> = HashMap::new();
        let mut of_channel = Vec::with_capacity(animation.channels.len());
        for (c, channel) in animation.channels.iter().enumerate() {
            if let Some(track) = by_channel.get(&c) {
                let input = times_accessor(&mut fresh, &mut times_seen, &track.times);
                let output = values_accessor(&mut fresh, track, storing);
                of_channel.push(samplers.len());
                samplers.push(Sampler::New { input, output });
            } else if let Some(&at) = kept_index.get(&channel.sampler) {
                of_channel.push(at);
            } else if channel.sampler >= animation.samplers.len() {
                return Err(err(format!(
                    "animation {a} channel {c} uses sampler {}, which does not exist ({} samplers)",
                    channel.sampler,
                    animation.samplers.len()
                )));
            } else {
                kept_index.insert(channel.sampler, samplers.len());
                of_channel.push(samplers.len());
                samplers.push(Sampler::Kept(channel.sampler));
            }
        }
        for (s, sampler) in animation.samplers.iter().enumerate() {
            if kept_index.contains_key(&s) {
                kept_accessors.extend([sampler.input, sampler.output]);
            } else {
                dropped_accessors.extend([sampler.input, sampler.output]);
            }
        }
        new_samplers.push(Some((samplers, of_channel)));
    }
    for (key, raw) in top.members() {
        if key != "accessors" && key != "animations" {
            accessor_refs(&value(raw), &mut kept_accessors);
        }
    }
    // Animation members other than samplers and channels (extensions, extras).
    for animation in &animations {
        for (key, raw) in animation.members() {
            if key != "samplers" && key != "channels" {
                accessor_refs(&value(raw), &mut kept_accessors);
            }
        }
    }
    let freed: Vec<usize> = dropped_accessors
        .difference(&kept_accessors)
        .copied()
        .filter(|&i| i < accessors.len())
        .collect();
    let accessor_slots = allocate(accessors.len(), &freed, fresh.accessors.len());
    let accessor_slots: Vec<AccessorSlot> = accessor_slots
        .into_iter()
        .map(|s| match s {
            Slot::Kept(i) => AccessorSlot::Original(i),
            Slot::New(k) => AccessorSlot::New(k),
            Slot::Placeholder => AccessorSlot::Placeholder,
        })
        .collect();
    let new_accessor_index: Vec<usize> = {
        let mut at = vec![0; fresh.accessors.len()];
        for (i, s) in accessor_slots.iter().enumerate() {
            if let AccessorSlot::New(k) = s {
                at[*k] = i;
            }
        }
        at
    };

    // Views: those of accessors that stay, and any referenced elsewhere, stay.
    let mut kept_views = BTreeSet::new();
    let mut dropped_views = BTreeSet::new();
    let stays: BTreeSet<usize> = accessor_slots
        .iter()
        .filter_map(|s| match s {
            AccessorSlot::Original(i) => Some(*i),
            _ => None,
        })
        .collect();
    for (i, raw) in accessors.iter().enumerate() {
        let mut refs = BTreeSet::new();
        view_refs(&value(raw), &mut refs);
        if stays.contains(&i) {
            kept_views.extend(refs);
        } else {
            dropped_views.extend(refs);
        }
    }
    for (key, raw) in top.members() {
        if key != "accessors" && key != "bufferViews" {
            view_refs(&value(raw), &mut kept_views);
        }
    }
    let freed_views: Vec<usize> = dropped_views
        .difference(&kept_views)
        .copied()
        .filter(|&i| i < views.len())
        .collect();
    // The new data is cut into as many views as there are freed slots
    // (each holding whole accessors), so no freed slot is left unused.
    let parts = if fresh.accessors.is_empty() {
        0
    } else {
        freed_views.len().clamp(1, fresh.accessors.len())
    };
    let part_of = |k: usize| k * parts / fresh.accessors.len().max(1);
    let offset_of = |k: usize| fresh.accessors[k]["byteOffset"].as_u64().unwrap_or(0) as usize;
    // Where each part starts and ends in the new data.
    let part_spans: Vec<(usize, usize)> = (0..parts)
        .map(|g| {
            let first = (0..fresh.accessors.len())
                .find(|&k| part_of(k) == g)
                .expect("every part has an accessor");
            let end = (first..fresh.accessors.len())
                .find(|&k| part_of(k) > g)
                .map_or(fresh.data.len(), offset_of);
            (offset_of(first), end)
        })
        .collect();
    let wanted = parts;
    let view_slots: Vec<ViewSlot> = allocate(views.len(), &freed_views, wanted)
        .into_iter()
        .map(|s| match s {
            Slot::Kept(i) => ViewSlot::Original(i),
            Slot::New(g) => ViewSlot::New(g),
            Slot::Placeholder => ViewSlot::Placeholder,
        })
        .collect();
    let view_of_part: Vec<usize> = (0..parts)
        .map(|g| {
            view_slots
                .iter()
                .position(|s| matches!(s, ViewSlot::New(h) if *h == g))
                .expect("every part has a slot")
        })
        .collect();

    // The buffers, rebuilt from the views that stay.
    let mut placed: HashMap<usize, u64> = HashMap::new(); // original view -> new byteOffset
    let mut rebuilt: Vec<Vec<u8>> = vec![Vec::new(); bytes.len()];
    for (b, out) in rebuilt.iter_mut().enumerate() {
        let mut spans: Vec<(u64, u64, usize)> = view_slots
            .iter()
            .filter_map(|s| match s {
                ViewSlot::Original(i) if root.buffer_views[*i].buffer == b => {
                    let v = &root.buffer_views[*i];
                    Some((
                        v.byte_offset,
                        v.byte_offset.saturating_add(v.byte_length),
                        *i,
                    ))
                }
                _ => None,
            })
            .collect();
        spans.sort_unstable();
        let mut k = 0;
        while k < spans.len() {
            let (start, mut end, _) = spans[k];
            let mut last = k;
            while last + 1 < spans.len() && spans[last + 1].0 < end {
                last += 1;
                end = end.max(spans[last].1);
            }
            let source = bytes[b].get(start as usize..end as usize).ok_or_else(|| {
                err(format!(
                    "bufferView {} runs past the end of buffer {b}",
                    spans[k].2
                ))
            })?;
            while out.len() % 4 != (start % 4) as usize {
                out.push(0);
            }
            let at = out.len() as u64;
            out.extend_from_slice(source);
            for &(s, _, i) in &spans[k..=last] {
                placed.insert(i, at + (s - start));
            }
            k = last + 1;
        }
    }
    let new_view_offset = if parts > 0 {
        let out = &mut rebuilt[0];
        while !out.len().is_multiple_of(4) {
            out.push(0);
        }
        let at = out.len();
        out.extend_from_slice(&fresh.data);
        at
    } else {
        0
    };

    // The JSON arrays.
    let accessors_out: Vec<Box<RawValue>> = accessor_slots
        .iter()
        .map(|s| match s {
            AccessorSlot::Original(i) => accessors[*i].clone(),
            AccessorSlot::New(k) => {
                let mut a = fresh.accessors[*k].clone();
                let g = part_of(*k);
                a["bufferView"] = Value::from(view_of_part[g]);
                a["byteOffset"] = Value::from(offset_of(*k) - part_spans[g].0);
                to_raw(&a)
            }
            AccessorSlot::Placeholder => to_raw(&serde_json::json!({
                "componentType": FLOAT,
                "count": 1,
                "type": "SCALAR",
            })),
        })
        .collect();
    let mut views_out: Vec<Box<RawValue>> = Vec::with_capacity(view_slots.len());
    for s in &view_slots {
        match s {
            ViewSlot::Original(i) => {
                let old = root.buffer_views[*i].byte_offset;
                let new = placed.get(i).copied().unwrap_or(old);
                if new == old {
                    views_out.push(views[*i].clone());
                } else {
                    let mut object: RawObject = serde_json::from_str(views[*i].get())
                        .map_err(|e| err(format!("bufferView {i} is not an object: {e}")))?;
                    object.set("byteOffset", &new);
                    views_out.push(to_raw(&object));
                }
            }
            ViewSlot::Placeholder => views_out.push(to_raw(&serde_json::json!({
                "buffer": 0,
                "byteLength": rebuilt[0].len().clamp(1, 4),
            }))),
            ViewSlot::New(g) => views_out.push(to_raw(&serde_json::json!({
                "buffer": 0,
                "byteOffset": new_view_offset + part_spans[*g].0,
                "byteLength": part_spans[*g].1 - part_spans[*g].0,
            }))),
        }
    }
    let externals = buffer_list
        .iter()
        .zip(&root.buffers)
        .filter(|(_, b)| b.uri.as_deref().is_some_and(|u| !u.starts_with("data:")))
        .count();
    let mut files = Vec::with_capacity(buffer_list.len());
    let mut buffers_out = Vec::with_capacity(buffer_list.len());
    for (b, raw) in buffer_list.iter().enumerate() {
        let mut object: RawObject = serde_json::from_str(raw.get())
            .map_err(|e| err(format!("buffer {b} is not an object: {e}")))?;
        object.set("byteLength", &rebuilt[b].len());
        match root.buffers[b].uri.as_deref() {
            None if glb && b == 0 => files.push(None),
            None => {
                return Err(err(format!(
                    "buffer {b} has no uri, so it can only be a GLB's BIN chunk"
                )));
            }
            Some(uri) if uri.starts_with("data:") => {
                let data = base64::engine::general_purpose::STANDARD.encode(&rebuilt[b]);
                object.set(
                    "uri",
                    &format!("data:application/octet-stream;base64,{data}"),
                );
                files.push(None);
            }
            Some(_) => {
                let name = if externals == 1 {
                    format!("{stem}.bin")
                } else {
                    format!("{stem}_{b}.bin")
                };
                object.set("uri", &percent_encode(&name));
                files.push(Some(name));
            }
        }
        buffers_out.push(to_raw(&object));
    }
    for (a, samplers) in new_samplers.iter().enumerate() {
        let Some((samplers, of_channel)) = samplers else {
            continue;
        };
        let animation = &mut animations[a];
        let old_samplers: Vec<Box<RawValue>> = animation.parse("samplers").unwrap_or_default();
        let mut out: Vec<Box<RawValue>> = Vec::with_capacity(samplers.len());
        for s in samplers {
            match *s {
                Sampler::Kept(old) => out.push(old_samplers[old].clone()),
                Sampler::New { input, output } => out.push(to_raw(&serde_json::json!({
                    "input": new_accessor_index[input],
                    "interpolation": "LINEAR",
                    "output": new_accessor_index[output],
                }))),
            }
        }
        let channels: Vec<RawObject> = animation.parse("channels").unwrap_or_default();
        let mut channels_out = Vec::with_capacity(channels.len());
        for (mut channel, &sampler) in channels.into_iter().zip(of_channel) {
            channel.set("sampler", &sampler);
            channels_out.push(channel);
        }
        animation.set("channels", &channels_out);
        animation.set("samplers", &out);
    }

    let mut document = RawObject::default();
    for (key, raw) in top.members() {
        match key {
            "accessors" => document.set(key, &accessors_out),
            "bufferViews" => document.set(key, &views_out),
            "buffers" => document.set(key, &buffers_out),
            "animations" => document.set(key, &animations),
            _ => document.set(key, raw),
        }
    }
    if top.get("accessors").is_none() && !accessors_out.is_empty() {
        document.set("accessors", &accessors_out);
    }
    if top.get("bufferViews").is_none() && !views_out.is_empty() {
        document.set("bufferViews", &views_out);
    }
    let json_out = serde_json::to_vec(&document).expect("the document serialises");

    // Keys and bytes, before and after, from the documents themselves.
    let before = root
        .animations
        .iter()
        .map(|a| sampler_figures(root, a.samplers.iter().map(|s| (s.input, s.output))))
        .collect();
    let after_root: Root = serde_json::from_slice(&json_out)
        .map_err(|e| err(format!("the rewritten document does not read back: {e}")))?;
    let after = after_root
        .animations
        .iter()
        .map(|a| sampler_figures(&after_root, a.samplers.iter().map(|s| (s.input, s.output))))
        .collect();
    Ok(Rewritten {
        json: json_out,
        buffers: rebuilt,
        files,
        after,
        before,
    })
}

/// A sampler of a rewritten animation.
enum Sampler {
    /// The file's sampler of this index, unchanged.
    Kept(usize),
    /// New key times and values (indices into the new accessors).
    New { input: usize, output: usize },
}

/// A slot of an array after allocation.
enum Slot {
    Kept(usize),
    New(usize),
    Placeholder,
}

/// The array after `wanted` new objects take the `freed` slots of an array
/// of `len`: first the lowest freed slots, then slots past the end; freed
/// slots left over at the end are cut off, others hold a placeholder.
fn allocate(len: usize, freed: &[usize], wanted: usize) -> Vec<Slot> {
    let mut slots: Vec<Slot> = (0..len).map(Slot::Kept).collect();
    let mut next = 0;
    for &f in freed.iter().take(wanted) {
        slots[f] = Slot::New(next);
        next += 1;
    }
    while next < wanted {
        slots.push(Slot::New(next));
        next += 1;
    }
    let leftover: BTreeSet<usize> = freed.iter().skip(wanted).copied().collect();
    while !slots.is_empty() && leftover.contains(&(slots.len() - 1)) {
        slots.pop();
    }
    for &f in &leftover {
        if f < slots.len() {
            slots[f] = Slot::Placeholder;
        }
    }
    slots
}

/// The accessor of `times`, shared by every track keyed at the same times.
fn times_accessor(fresh: &mut Fresh, seen: &mut HashMap<Vec<u32>, usize>, times: &[f32]) -> usize {
    let bits: Vec<u32> = times.iter().map(|t| t.to_bits()).collect();
    if let Some(&k) = seen.get(&bits) {
        return k;
    }
    let bytes: Vec<u8> = times.iter().flat_map(|t| t.to_le_bytes()).collect();
    let k = fresh.push(
        &bytes,
        serde_json::json!({
            "componentType": FLOAT,
            "count": times.len(),
            "max": [times[times.len() - 1]],
            "min": [times[0]],
            "type": "SCALAR",
        }),
    );
    seen.insert(bits, k);
    k
}

/// The accessor of a track's values.
fn values_accessor(fresh: &mut Fresh, track: &NewTrack, storing: Storing) -> usize {
    let kind = if track.width == 4 { "VEC4" } else { "VEC3" };
    let count = track.values.len() / track.width;
    if track.width == 4 && storing.short_rotations {
        let bytes: Vec<u8> = track
            .values
            .iter()
            .flat_map(|&v| short(v).to_le_bytes())
            .collect();
        return fresh.push(
            &bytes,
            serde_json::json!({
                "componentType": SHORT,
                "count": count,
                "normalized": true,
                "type": kind,
            }),
        );
    }
    let bytes: Vec<u8> = track.values.iter().flat_map(|v| v.to_le_bytes()).collect();
    fresh.push(
        &bytes,
        serde_json::json!({
            "componentType": FLOAT,
            "count": count,
            "type": kind,
        }),
    )
}

/// A value in [-1, 1] as a normalised signed 16-bit integer.
pub(crate) fn short(v: f32) -> i16 {
    (v.clamp(-1.0, 1.0) * 32767.0).round() as i16
}

/// Sampler keys (the inputs' counts) and the bytes of the inputs and
/// outputs of `samplers`, each accessor counted once.
pub(crate) fn sampler_figures(
    root: &Root,
    samplers: impl Iterator<Item = (usize, usize)>,
) -> (usize, u64) {
    let mut keys = 0;
    let mut seen = BTreeSet::new();
    for (input, output) in samplers {
        keys += root.accessors.get(input).map_or(0, |a| a.count as usize);
        seen.extend([input, output]);
    }
    let bytes = seen
        .iter()
        .filter_map(|&i| root.accessors.get(i))
        .map(|a| {
            let width = components(&a.kind).unwrap_or(0) as u64;
            let size = component_size(a.component_type).unwrap_or(0) as u64;
            a.count * width * size
        })
        .sum();
    (keys, bytes)
}

/// Accessor indices referenced in `v` outside animation samplers.
fn accessor_refs(v: &Value, out: &mut BTreeSet<usize>) {
    match v {
        Value::Object(map) => {
            for (key, x) in map {
                match key.as_str() {
                    "attributes" => {
                        if let Value::Object(attrs) = x {
                            out.extend(attrs.values().filter_map(index));
                        }
                    }
                    "targets" => {
                        if let Value::Array(targets) = x {
                            for t in targets {
                                if let Value::Object(attrs) = t {
                                    out.extend(attrs.values().filter_map(index));
                                }
                            }
                        }
                    }
                    "indices" | "inverseBindMatrices" => out.extend(index(x)),
                    _ => accessor_refs(x, out),
                }
            }
        }
        Value::Array(items) => items.iter().for_each(|x| accessor_refs(x, out)),
        _ => {}
    }
}

/// Buffer view indices referenced in `v`: every `bufferView` member.
fn view_refs(v: &Value, out: &mut BTreeSet<usize>) {
    match v {
        Value::Object(map) => {
            for (key, x) in map {
                if key == "bufferView" {
                    out.extend(index(x));
                } else {
                    view_refs(x, out);
                }
            }
        }
        Value::Array(items) => items.iter().for_each(|x| view_refs(x, out)),
        _ => {}
    }
}

fn index(v: &Value) -> Option<usize> {
    v.as_u64().and_then(|i| usize::try_from(i).ok())
}

/// A file name as a relative URI: every byte outside the unreserved set percent-encoded.
fn percent_encode(name: &str) -> String {
    let mut out = String::with_capacity(name.len());
    for b in name.bytes() {
        if b.is_ascii_alphanumeric() || b"-._~".contains(&b) {
            out.push(b as char);
        } else {
            out.push_str(&format!("%{b:02X}"));
        }
    }
    out
}
