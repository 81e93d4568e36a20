//! The MOTION section: `Frames:`, `Frame Time:` and one row of values per frame.
//!
//! Rows are counted as they are read, never trusted from the header, so a
//! header claiming a trillion frames costs nothing. A row with the wrong
//! number of values is an error on its line; a short *last* row and fewer
//! rows than the header are reported as truncation; more complete rows than
//! the header are kept, with a warning.

use std::path::Path;

use super::tokens::{Lines, show, tokens};
use crate::clip::motion::Motion;
use crate::clip::skeleton::Skeleton;
use crate::error::{Error, Result};

pub(crate) struct Section {
    pub(crate) motion: Motion,
    pub(crate) frame_time: f64,
    pub(crate) header_frames: u64,
    pub(crate) warnings: Vec<String>,
}

/// Reads everything after the `MOTION` line.
pub(crate) fn parse(lines: &mut Lines<'_>, skeleton: &Skeleton, path: &Path) -> Result<Section> {
    let err = |line: usize, msg: String| Error::format(path, Some(line), msg);
    let channels = skeleton.channel_count();

    let (header_frames, frames_line) = parse_frames(lines, path)?;
    let frame_time = parse_frame_time(lines, path)?;

    // Reserve by what the file can hold, not by what the header claims.
    let fits = lines.remaining_len() / (2 * channels).max(1) + 1;
    let capacity = (header_frames.min(fits as u64) as usize).saturating_mul(channels);
    let mut values: Vec<f64> = Vec::with_capacity(capacity);
    let mut rows = 0usize;
    while let Some(line_bytes) = lines.next_line() {
        let line = lines.number();
        let before = values.len();
        let mut found = 0usize;
        for token in tokens(line_bytes) {
            found += 1;
            if found > channels {
                continue;
            }
            let column = found - 1;
            let value = std::str::from_utf8(token)
                .ok()
                .and_then(|s| s.parse::<f64>().ok())
                .ok_or_else(|| {
                    err(
                        line,
                        format!(
                            "value '{}' is not a number ({})",
                            show(token),
                            describe_column(skeleton, column)
                        ),
                    )
                })?;
            if !value.is_finite() {
                return Err(err(
                    line,
                    format!(
                        "value '{}' is not a finite number ({})",
                        show(token),
                        describe_column(skeleton, column)
                    ),
                ));
            }
            if value.abs() > super::MAX_ABS_VALUE {
                return Err(err(
                    line,
                    format!(
                        "value '{}' is out of range, above 1e12 in magnitude ({})",
                        show(token),
                        describe_column(skeleton, column)
                    ),
                ));
            }
            values.push(value);
        }
        if found == 0 {
            continue;
        }
        if found != channels {
            values.truncate(before);
            if found < channels && lines.rest_is_blank() {
                return Err(err(
                    line,
                    format!("truncated: last row has {found} of {channels} values"),
                ));
            }
            return Err(err(
                line,
                format!("expected {channels} values, found {found}"),
            ));
        }
        rows += 1;
    }

    let mut warnings = Vec::new();
    if (rows as u64) < header_frames {
        return Err(err(
            frames_line,
            format!("truncated: Frames: says {header_frames} but {rows} rows follow"),
        ));
    }
    if rows == 0 {
        return Err(err(frames_line, "the clip has no frames".into()));
    }
    if rows as u64 > header_frames {
        warnings.push(format!(
            "Frames: says {header_frames} but {rows} complete rows follow; using all {rows}"
        ));
    }
    Ok(Section {
        motion: Motion::from_rows(rows, channels, values),
        frame_time,
        header_frames,
        warnings,
    })
}

/// `Frames: N` (also `Frames:N` and `Frames : N`). Returns the count and its line.
fn parse_frames(lines: &mut Lines<'_>, path: &Path) -> Result<(u64, usize)> {
    let (value, line) = header_value(
        lines,
        path,
        b"Frames:",
        "Frames:",
        "MOTION without a Frames: line",
    )?;
    let count = std::str::from_utf8(&value)
        .ok()
        .and_then(|s| s.parse::<u64>().ok())
        .ok_or_else(|| {
            Error::format(
                path,
                Some(line),
                format!("Frames: '{}' is not a whole number of frames", show(&value)),
            )
        })?;
    Ok((count, line))
}

/// `Frame Time: T` in seconds, which must be positive and finite.
fn parse_frame_time(lines: &mut Lines<'_>, path: &Path) -> Result<f64> {
    let (value, line) = header_value(
        lines,
        path,
        b"FrameTime:",
        "Frame Time:",
        "no Frame Time: line",
    )?;
    std::str::from_utf8(&value)
        .ok()
        .and_then(|s| s.parse::<f64>().ok())
        .filter(|t| t.is_finite() && *t > 0.0)
        .ok_or_else(|| {
            Error::format(
                path,
                Some(line),
                format!(
                    "frame time must be a positive number of seconds, found '{}'",
                    show(&value)
                ),
            )
        })
}

/// The next non-blank line, which must start with `keyword` once its spaces
/// are removed; returns what follows the keyword and the line number.
fn header_value(
    lines: &mut Lines<'_>,
    path: &Path,
    keyword: &[u8],
    shown: &str,
    missing: &str,
) -> Result<(Vec<u8>, usize)> {
    let tokens = lines.next_tokens().ok_or_else(|| {
        Error::format(path, Some(lines.number()), format!("truncated: {missing}"))
    })?;
    let line = lines.number();
    // The keyword may be split by spaces ("Frame Time:", "Frames :") or
    // glued to the value ("Frames:120"); exactly one value must follow.
    let mut joined: Vec<u8> = Vec::new();
    for (k, token) in tokens.iter().enumerate() {
        joined.extend_from_slice(token);
        if joined.len() < keyword.len() {
            if !keyword.starts_with(&joined) {
                break;
            }
            continue;
        }
        let Some(glued) = joined.strip_prefix(keyword) else {
            break;
        };
        let mut values: Vec<&[u8]> = tokens[k + 1..].to_vec();
        if !glued.is_empty() {
            values.insert(0, glued);
        }
        return match values.as_slice() {
            [value] => Ok((value.to_vec(), line)),
            [] => Err(Error::format(
                path,
                Some(line),
                format!("no value after '{shown}'"),
            )),
            _ => Err(Error::format(
                path,
                Some(line),
                format!("expected one value after '{shown}', found {}", values.len()),
            )),
        };
    }
    Err(Error::format(
        path,
        Some(line),
        format!("expected '{shown}', found '{}'", show(tokens[0])),
    ))
}

/// "column 4, Hips Zrotation": which joint channel a 0-based column belongs to.
fn describe_column(skeleton: &Skeleton, column: usize) -> String {
    skeleton
        .joints
        .iter()
        .find(|j| column >= j.first_column && column < j.first_column + j.channels.len())
        .map(|j| {
            format!(
                "column {}, {} {}",
                column + 1,
                j.name,
                j.channels[column - j.first_column]
            )
        })
        .unwrap_or_else(|| format!("column {}", column + 1))
}
