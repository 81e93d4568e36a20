//! What a viewer page carries about its clip: a JSON header (the skeleton,
//! the keys, the report's figures) and the motion itself as binary f32
//! rows, the original and the rebuilt, so the page's forward kinematics
//! draws both. A linear rebuild is left for the page to lerp between the
//! keys (header `rebuilt: "linear"`, half the size); a slerp rebuild, whose
//! Euler angles come back from quaternions, travels as rows
//! (`rebuilt: "rows"`). Packed as
//! `[u32 header length][header JSON][padding to 4][original][rebuilt?][error]`,
//! little endian, then gzip'd and base64'd into the page. Each block of f32
//! is channel by channel (a channel's frames in a row) and split into four
//! byte planes (every value's first byte, then every second byte, ...):
//! neighbouring frames then share their high bytes, and gzip packs the
//! blocks about a fifth smaller than as plain rows.

use std::io::Write;

use base64::Engine;
use serde_json::{Value, json};

use crate::clip::Clip;
use crate::clip::figure::Figure;
use crate::clip::motion::Motion;
use crate::clip::units::Units;

/// The per-frame figures a page plots, besides the motion.
#[derive(Debug, Clone)]
pub struct Figures {
    /// The worst joint displacement of each frame, centimetres.
    pub error_cm: Vec<f64>,
}

/// The packed payload, gzip'd and base64'd; `rebuilt` is `None` when the
/// page lerps it.
pub fn encode(
    clip: &Clip,
    rebuilt: Option<&Motion>,
    figures: &Figures,
    mut header: Value,
) -> String {
    header["rebuilt"] = Value::from(if rebuilt.is_some() { "rows" } else { "linear" });
    let mut bytes = Vec::new();
    let text = header.to_string();
    bytes.extend((text.len() as u32).to_le_bytes());
    bytes.extend(text.as_bytes());
    while bytes.len() % 4 != 0 {
        bytes.push(b' ');
    }
    for motion in std::iter::once(&clip.motion).chain(rebuilt) {
        let (n, c) = (motion.frames(), motion.channels());
        let values = motion.values();
        planes(
            &mut bytes,
            (0..c).flat_map(|k| (0..n).map(move |f| values[f * c + k])),
        );
    }
    planes(&mut bytes, figures.error_cm.iter().copied());
    base64::engine::general_purpose::STANDARD.encode(gzip(&bytes))
}

/// Appends `values` as f32, split into four byte planes.
fn planes(bytes: &mut Vec<u8>, values: impl Iterator<Item = f64>) {
    let words: Vec<[u8; 4]> = values.map(|v| (v as f32).to_le_bytes()).collect();
    for b in 0..4 {
        bytes.extend(words.iter().map(|w| w[b]));
    }
}

/// `bytes` gzip'd at the default level.
pub fn gzip(bytes: &[u8]) -> Vec<u8> {
    let mut z = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    z.write_all(bytes).expect("writing to memory cannot fail");
    z.finish().expect("writing to memory cannot fail")
}

/// The skeleton as the page's forward kinematics reads it.
pub fn skeleton_json(clip: &Clip) -> Value {
    let joints: Vec<Value> = clip
        .skeleton
        .joints
        .iter()
        .map(|j| {
            json!({
                "name": j.name,
                "parent": j.parent,
                "offset": j.offset,
                "channels": j.channels.iter().map(|c| c.name()).collect::<Vec<_>>(),
                "first": j.first_column,
                "end": j.end_site,
            })
        })
        .collect();
    json!(joints)
}

/// The part of the header every page has: clip, skeleton and units.
pub fn clip_header(clip: &Clip, units: &Units) -> Value {
    let figure = Figure::of(clip);
    json!({
        "file": clip.path.display().to_string(),
        "frames": clip.motion.frames(),
        "channels": clip.motion.channels(),
        "frame_time": clip.frame_time,
        "skeleton": skeleton_json(clip),
        "bones": figure.bones,
        "figure_root": figure.root,
        "drawn": figure.drawn,
        "units": units.unit.name(),
        "units_guessed": units.guessed,
        "metres_per_unit": units.metres_per_unit(),
        "height_m": units.height_m(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read;

    #[test]
    fn the_payload_unpacks_to_header_and_rows() {
        let path = format!(
            "{}/../../fixtures/two_frames.bvh",
            env!("CARGO_MANIFEST_DIR")
        );
        let clip = crate::io::bvh::load(std::path::Path::new(&path)).unwrap();
        let figures = Figures {
            error_cm: vec![0.0; clip.motion.frames()],
        };
        let text = encode(&clip, Some(&clip.motion), &figures, json!({"k": 1}));
        let packed = base64::engine::general_purpose::STANDARD
            .decode(text)
            .unwrap();
        let mut bytes = Vec::new();
        flate2::read::GzDecoder::new(&packed[..])
            .read_to_end(&mut bytes)
            .unwrap();
        let len = u32::from_le_bytes(bytes[..4].try_into().unwrap()) as usize;
        let header: Value = serde_json::from_slice(&bytes[4..4 + len]).unwrap();
        assert_eq!(header, json!({"k": 1, "rebuilt": "rows"}));
        let start = (4 + len).div_ceil(4) * 4;
        let floats = (bytes.len() - start) / 4;
        let m = &clip.motion;
        let count = m.values().len();
        assert_eq!(floats, 2 * count + m.frames());
        // Value (frame f, channel k) is word k*frames + f, its bytes one plane apart.
        let word =
            |i: usize| f32::from_le_bytes([0, 1, 2, 3].map(|b| bytes[start + b * count + i]));
        for f in 0..m.frames() {
            for k in 0..m.channels() {
                assert_eq!(
                    word(k * m.frames() + f),
                    m.values()[f * m.channels() + k] as f32
                );
            }
        }
    }
}
