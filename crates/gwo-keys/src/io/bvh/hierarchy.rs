//! The HIERARCHY section: joints, offsets, channels and End Sites.
//!
//! Braces are tracked with an explicit stack, so nesting depth is bounded
//! only by memory. Channel columns are numbered in the order the `CHANNELS`
//! lines appear, which is the column order of every MOTION row.

use std::collections::HashMap;
use std::path::Path;

use super::tokens::{Lines, show};
use crate::clip::skeleton::{Channel, Joint, Skeleton};
use crate::error::{Error, Result};

/// What a `{` on the stack belongs to.
enum Open {
    Joint(usize),
    EndSite {
        joint: usize,
        offset: Option<[f64; 3]>,
    },
}

/// Reads from the `HIERARCHY` keyword up to and including the `MOTION` line.
pub(crate) fn parse(lines: &mut Lines<'_>, path: &Path) -> Result<Skeleton> {
    let err = |line: usize, msg: String| Error::format(path, Some(line), msg);
    let first = lines
        .next_tokens()
        .ok_or_else(|| Error::format(path, None, "empty file (expected HIERARCHY)"))?;
    if first[0] != b"HIERARCHY" {
        return Err(err(
            lines.number(),
            format!("expected HIERARCHY, found '{}'", show(first[0])),
        ));
    }
    if first.len() > 1 {
        return Err(err(
            lines.number(),
            format!("unexpected '{}' after HIERARCHY", show(first[1])),
        ));
    }

    let mut joints: Vec<Joint> = Vec::new();
    let mut offsets_seen: Vec<bool> = Vec::new();
    let mut channels_seen: Vec<bool> = Vec::new();
    let mut names: HashMap<String, usize> = HashMap::new();
    let mut stack: Vec<Open> = Vec::new();
    let mut awaiting_brace: Option<Open> = None;
    let mut columns = 0usize;

    loop {
        let Some(tokens) = lines.next_tokens() else {
            return Err(err(
                lines.number().max(1),
                "truncated: file ends inside HIERARCHY (no MOTION section)".into(),
            ));
        };
        let line = lines.number();
        let mut i = 0;
        while i < tokens.len() {
            let token = tokens[i];
            if let Some(open) = awaiting_brace.take() {
                if token != b"{" {
                    return Err(err(line, format!("expected '{{', found '{}'", show(token))));
                }
                stack.push(open);
                i += 1;
                continue;
            }
            match token {
                b"ROOT" | b"JOINT" => {
                    let is_root = token == b"ROOT";
                    let parent = match stack.last() {
                        None if is_root => None,
                        Some(Open::Joint(p)) if !is_root => Some(*p),
                        None => return Err(err(line, "JOINT outside of any ROOT".into())),
                        Some(Open::Joint(p)) => {
                            return Err(err(
                                line,
                                format!("ROOT inside joint '{}'", joints[*p].name),
                            ));
                        }
                        Some(Open::EndSite { .. }) => {
                            return Err(err(line, "joint declared inside an End Site".into()));
                        }
                    };
                    let mut end = i + 1;
                    while end < tokens.len() && tokens[end] != b"{" {
                        end += 1;
                    }
                    let name_tokens = &tokens[i + 1..end];
                    if name_tokens.is_empty() {
                        return Err(err(line, format!("{} without a name", show(token))));
                    }
                    let name = name_tokens
                        .iter()
                        .map(|t| std::str::from_utf8(t))
                        .collect::<std::result::Result<Vec<&str>, _>>()
                        .map_err(|_| err(line, "joint name is not valid UTF-8".into()))?
                        .join(" ");
                    if let Some(first) = names.insert(name.clone(), line) {
                        return Err(err(
                            line,
                            format!(
                                "duplicate joint name '{name}' (first declared at line {first})"
                            ),
                        ));
                    }
                    joints.push(Joint {
                        name,
                        parent,
                        offset: [0.0; 3],
                        channels: Vec::new(),
                        first_column: columns,
                        end_site: None,
                        line,
                    });
                    offsets_seen.push(false);
                    channels_seen.push(false);
                    awaiting_brace = Some(Open::Joint(joints.len() - 1));
                    i = end;
                }
                b"End" => {
                    if tokens.get(i + 1) != Some(&&b"Site"[..]) {
                        return Err(err(line, "expected 'End Site'".into()));
                    }
                    let Some(Open::Joint(joint)) = stack.last() else {
                        return Err(err(line, "End Site outside of a joint".into()));
                    };
                    if joints[*joint].end_site.is_some() {
                        return Err(err(
                            line,
                            format!("joint '{}' has a second End Site", joints[*joint].name),
                        ));
                    }
                    awaiting_brace = Some(Open::EndSite {
                        joint: *joint,
                        offset: None,
                    });
                    i += 2;
                }
                b"OFFSET" => {
                    let values =
                        parse_offset(&tokens[i + 1..(i + 4).min(tokens.len())], line, path)?;
                    match stack.last_mut() {
                        Some(Open::Joint(j)) => {
                            if offsets_seen[*j] {
                                return Err(err(
                                    line,
                                    format!("joint '{}' has a second OFFSET", joints[*j].name),
                                ));
                            }
                            offsets_seen[*j] = true;
                            joints[*j].offset = values;
                        }
                        Some(Open::EndSite { offset, .. }) => {
                            if offset.is_some() {
                                return Err(err(line, "End Site has a second OFFSET".into()));
                            }
                            *offset = Some(values);
                        }
                        None => return Err(err(line, "OFFSET outside of any joint".into())),
                    }
                    i += 4;
                }
                b"CHANNELS" => {
                    let Some(Open::Joint(j)) = stack.last() else {
                        return Err(err(line, "CHANNELS outside of a joint".into()));
                    };
                    let j = *j;
                    if channels_seen[j] {
                        return Err(err(
                            line,
                            format!("joint '{}' has a second CHANNELS line", joints[j].name),
                        ));
                    }
                    channels_seen[j] = true;
                    let declared_token = tokens
                        .get(i + 1)
                        .ok_or_else(|| err(line, "CHANNELS without a count".into()))?;
                    let declared: usize = std::str::from_utf8(declared_token)
                        .ok()
                        .and_then(|s| s.parse().ok())
                        .ok_or_else(|| {
                            err(
                                line,
                                format!(
                                    "CHANNELS count '{}' is not a whole number",
                                    show(declared_token)
                                ),
                            )
                        })?;
                    let named = &tokens[i + 2..];
                    if named.len() != declared {
                        return Err(err(
                            line,
                            format!(
                                "CHANNELS declares {declared} channels but names {}",
                                named.len()
                            ),
                        ));
                    }
                    let mut channels = Vec::with_capacity(declared);
                    for name in named {
                        let channel = std::str::from_utf8(name)
                            .ok()
                            .and_then(Channel::parse)
                            .ok_or_else(|| {
                                err(line, format!("unknown channel '{}'", show(name)))
                            })?;
                        // Rotations compose in the order written, so one axis may
                        // come back (a fixed pre-rotation written as three more
                        // channels, or proper Euler angles such as ZXZ); a
                        // position names one coordinate and may not.
                        if !channel.is_rotation() && channels.contains(&channel) {
                            return Err(err(
                                line,
                                format!("channel {channel} appears twice in one joint"),
                            ));
                        }
                        channels.push(channel);
                    }
                    joints[j].first_column = columns;
                    columns += channels.len();
                    joints[j].channels = channels;
                    i = tokens.len();
                }
                b"}" => {
                    match stack.pop() {
                        Some(Open::Joint(j)) => {
                            if !offsets_seen[j] {
                                return Err(err(
                                    line,
                                    format!("joint '{}' has no OFFSET", joints[j].name),
                                ));
                            }
                        }
                        Some(Open::EndSite { joint, offset }) => {
                            let offset =
                                offset.ok_or_else(|| err(line, "End Site has no OFFSET".into()))?;
                            joints[joint].end_site = Some(offset);
                        }
                        None => return Err(err(line, "unmatched '}'".into())),
                    }
                    i += 1;
                }
                b"MOTION" => {
                    if let Some(open) = stack.last() {
                        let j = match open {
                            Open::Joint(j) | Open::EndSite { joint: j, .. } => *j,
                        };
                        return Err(err(
                            line,
                            format!(
                                "MOTION inside joint '{}' opened at line {} (missing '}}')",
                                joints[j].name, joints[j].line
                            ),
                        ));
                    }
                    if joints.is_empty() {
                        return Err(err(line, "HIERARCHY has no ROOT".into()));
                    }
                    if columns == 0 {
                        return Err(err(line, "the skeleton has no channels".into()));
                    }
                    if tokens.len() > i + 1 {
                        return Err(err(
                            line,
                            format!("unexpected '{}' after MOTION", show(tokens[i + 1])),
                        ));
                    }
                    return Ok(Skeleton { joints });
                }
                other => {
                    return Err(err(
                        line,
                        format!("unexpected '{}' in HIERARCHY", show(other)),
                    ));
                }
            }
        }
    }
}

fn parse_offset(tokens: &[&[u8]], line: usize, path: &Path) -> Result<[f64; 3]> {
    if tokens.len() != 3 {
        return Err(Error::format(
            path,
            Some(line),
            format!("OFFSET needs 3 numbers, found {}", tokens.len()),
        ));
    }
    let mut values = [0.0; 3];
    for (value, token) in values.iter_mut().zip(tokens) {
        *value = std::str::from_utf8(token)
            .ok()
            .and_then(|s| s.parse::<f64>().ok())
            .filter(|v| v.abs() <= super::MAX_ABS_VALUE)
            .ok_or_else(|| {
                Error::format(
                    path,
                    Some(line),
                    format!(
                        "OFFSET value '{}' is not a number of magnitude at most 1e12",
                        show(token)
                    ),
                )
            })?;
    }
    Ok(values)
}
