//! The AMC motion file: header keywords, then frames, each a frame number
//! line followed by one line per bone with a value for each of its dof.
//!
//! Bone lines may come in any order within a frame (endorphin writes them
//! alphabetically), every bone with a dof must have one, and frame numbers
//! must count up by one. Values are kept as written, one row per frame, the
//! bones' dof in ASF order; rotations are in degrees after `:RADIANS` files
//! are converted.

use std::collections::HashMap;
use std::path::Path;

use super::asf::Asf;
use super::text::Text;
use crate::error::Result;
use crate::io::bvh::tokens::show;

/// The motion as read: `frames` rows of `width` values.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Amc {
    pub frames: usize,
    /// Values per row: the dof count of every bone (root first).
    pub width: usize,
    /// Column of each bone's first dof in a row, by ASF bone index.
    pub columns: Vec<usize>,
    pub values: Vec<f64>,
}

/// A frame being read.
struct Frame {
    number: u64,
    line: usize,
    seen: Vec<bool>,
}

/// Parses AMC text against its skeleton; `path` names the file in errors.
pub(crate) fn parse(bytes: &[u8], path: &Path, asf: &Asf) -> Result<Amc> {
    let mut text = Text::new(bytes, path);
    let mut columns = Vec::with_capacity(asf.bones.len());
    let mut width = 0;
    for bone in &asf.bones {
        columns.push(width);
        width += bone.dof.len();
    }
    let names: HashMap<&str, usize> = asf
        .bones
        .iter()
        .enumerate()
        .map(|(b, bone)| (bone.name.as_str(), b))
        .collect();
    let mut radians = asf.radians;
    let mut values: Vec<f64> = Vec::new();
    let mut row = vec![0.0; width];
    let mut frame: Option<Frame> = None;
    let mut frames = 0usize;

    while let Some((line, tokens)) = text.next() {
        if tokens[0].first() == Some(&b':') {
            if frame.is_some() {
                return Err(
                    text.error(line, format!("'{}' after the first frame", show(tokens[0])))
                );
            }
            match tokens[0].to_ascii_uppercase().as_slice() {
                b":DEGREES" => radians = false,
                b":RADIANS" => radians = true,
                // :FULLY-SPECIFIED and any other flag change nothing here.
                _ => {}
            }
            continue;
        }
        if tokens.len() == 1 && tokens[0].iter().all(u8::is_ascii_digit) {
            let number = std::str::from_utf8(tokens[0])
                .ok()
                .and_then(|s| s.parse::<u64>().ok())
                .ok_or_else(|| {
                    text.error(
                        line,
                        format!("frame number '{}' is too large", show(tokens[0])),
                    )
                })?;
            if let Some(done) = frame.take() {
                complete(&text, &done, asf, false)?;
                if number != done.number + 1 {
                    return Err(text.error(
                        line,
                        format!(
                            "frame {number} follows frame {} (frame numbers must count up by one)",
                            done.number
                        ),
                    ));
                }
                values.extend_from_slice(&row);
                frames += 1;
            }
            frame = Some(Frame {
                number,
                line,
                seen: vec![false; asf.bones.len()],
            });
            continue;
        }
        let Some(current) = frame.as_mut() else {
            return Err(text.error(
                line,
                format!("expected a frame number, found '{}'", show(tokens[0])),
            ));
        };
        let name = String::from_utf8_lossy(tokens[0]);
        let Some(&b) = names.get(name.as_ref()) else {
            return Err(text.error(
                line,
                format!("unknown bone '{}' (not in the ASF)", show(tokens[0])),
            ));
        };
        if current.seen[b] {
            return Err(text.error(
                line,
                format!(
                    "bone '{}' appears twice in frame {}",
                    show(tokens[0]),
                    current.number
                ),
            ));
        }
        current.seen[b] = true;
        let dof = &asf.bones[b].dof;
        if tokens.len() - 1 != dof.len() {
            return Err(text.error(
                line,
                format!(
                    "expected {} value{} for bone '{}', found {}",
                    dof.len(),
                    if dof.len() == 1 { "" } else { "s" },
                    show(tokens[0]),
                    tokens.len() - 1
                ),
            ));
        }
        for (k, (&token, d)) in tokens[1..].iter().zip(dof).enumerate() {
            let what = format!("{} {}", show(tokens[0]), format!("{d:?}").to_lowercase());
            let mut v = text.number_at(line, token, &what)?;
            if radians && d.is_rotation() {
                v = v.to_degrees();
            }
            row[columns[b] + k] = v;
        }
    }
    let Some(last) = frame else {
        return Err(text.error(
            text.number().max(1),
            "no frames (expected a frame number line)",
        ));
    };
    complete(&text, &last, asf, true)?;
    values.extend_from_slice(&row);
    frames += 1;
    Ok(Amc {
        frames,
        width,
        columns,
        values,
    })
}

/// Checks that `frame` gave every bone with a dof a line.
fn complete(text: &Text<'_>, frame: &Frame, asf: &Asf, last: bool) -> Result<()> {
    let missing = asf
        .bones
        .iter()
        .zip(&frame.seen)
        .find(|(bone, seen)| !bone.dof.is_empty() && !**seen);
    match missing {
        None => Ok(()),
        Some((bone, _)) => Err(text.error(
            frame.line,
            format!(
                "frame {} has no line for bone '{}'{}",
                frame.number,
                show(bone.name.as_bytes()),
                if last { " (file truncated?)" } else { "" }
            ),
        )),
    }
}
