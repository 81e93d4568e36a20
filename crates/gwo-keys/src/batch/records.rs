//! One JSON line per clip: the extract report, or a failure record, and
//! reading back what an earlier run recorded (for `--resume`).

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use super::inputs::Input;
use crate::error::{Error, Result};
use crate::pipeline::config::ExtractConfig;
use crate::report::extract;

/// The outcome of one clip.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// The JSON line (without its newline).
    pub line: String,
    /// Frames of the clip when it was extracted.
    pub frames: Option<usize>,
    /// Why it failed, when it did.
    pub failure: Option<String>,
}

impl Record {
    /// The record of `file` failing with `message`.
    pub fn failed(file: &Path, message: String) -> Record {
        Record {
            line: failure_line(file, &message),
            frames: None,
            failure: Some(message),
        }
    }
}

/// The one-line record of one clip: the extract report, or the error.
/// A panic inside the method is caught and recorded as an internal error,
/// so one clip cannot end the batch.
pub fn record(input: &Input, config: &ExtractConfig) -> Record {
    let run = || {
        crate::io::load_clip(&input.path, &input.read_options(&config.read)).and_then(|clip| {
            let frames = clip.motion.frames();
            extract(&clip, config).map(|r| (r, frames))
        })
    };
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(run)).unwrap_or_else(|_| {
        Err(Error::format(
            &input.path,
            None,
            "internal error: the method panicked (please report it)",
        ))
    });
    match result {
        Ok((report, frames)) => Record {
            line: serde_json::to_string(&report).expect("reports serialise"),
            frames: Some(frames),
            failure: None,
        },
        Err(e) => Record::failed(&input.path, e.to_string()),
    }
}

/// The record of a clip that failed: `file` named as a report names it.
pub fn failure_line(file: &Path, failure: &str) -> String {
    #[derive(serde::Serialize)]
    struct Failure<'a> {
        file: &'a str,
        #[serde(skip_serializing_if = "std::ops::Not::not")]
        file_escaped: bool,
        failure: &'a str,
    }
    let (file, file_escaped) = crate::io::escape::path_text(file.as_os_str());
    serde_json::to_string(&Failure {
        file: &file,
        file_escaped,
        failure,
    })
    .expect("failures serialise")
}

/// The clip a record names: its `file`, read back through the escape
/// `file_escaped` says it is in. `None` when the record names no file, or an
/// escaped one that does not decode.
pub fn recorded_file(record: &serde_json::Value) -> Option<PathBuf> {
    let file = record.get("file")?.as_str()?;
    let escaped = record
        .get("file_escaped")
        .and_then(serde_json::Value::as_bool)
        .unwrap_or(false);
    crate::io::escape::unescape_path(file, escaped)
}

/// Whether a record says its clip failed: it has `failure` (or, as written
/// before version 0.2, a string `error`).
pub fn is_failure(record: &serde_json::Value) -> bool {
    record.get("failure").is_some()
        || record
            .get("error")
            .is_some_and(serde_json::Value::is_string)
}

/// A path made comparable however it was spelled (`data/x.bvh`, `./data/x.bvh`, absolute).
/// Whether a record is a clip's report: it names its file and holds keys.
fn is_report(record: &serde_json::Value) -> bool {
    record.get("file").is_some_and(serde_json::Value::is_string)
        && record
            .get("keyframes")
            .is_some_and(serde_json::Value::is_array)
}

pub(super) fn identity(path: &Path) -> PathBuf {
    std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf())
}

/// What complete records of a JSON Lines file say (for `--resume`).
#[derive(Debug, Clone, PartialEq)]
pub struct Recorded {
    /// The clips recorded as done, by identity.
    pub done: HashSet<PathBuf>,
    /// The complete lines of those clips (failures are left out, to be retried).
    pub kept: Vec<u8>,
    /// Whether anything else was there (a failure, or a trailing partial line).
    pub dropped: bool,
}

pub(super) fn read_recorded(path: &Path) -> Result<Option<Recorded>> {
    if std::fs::symlink_metadata(path).is_err() {
        return Ok(None);
    }
    let bytes = crate::io::input::read(path, crate::io::input::Kind::Records, None)?;
    parse_recorded(&bytes, path).map(Some)
}

/// What the JSON Lines `bytes` of an earlier run record (`path` names them
/// in errors): a complete line that is not JSON is an error, a partial last
/// line is dropped, and so is a line that is no record of a clip.
pub fn parse_recorded(bytes: &[u8], path: &Path) -> Result<Recorded> {
    let complete = match bytes.iter().rposition(|&b| b == b'\n') {
        Some(end) => &bytes[..=end],
        None => &[][..],
    };
    let mut rec = Recorded {
        done: HashSet::new(),
        kept: Vec::with_capacity(complete.len()),
        dropped: complete.len() != bytes.len(),
    };
    // Numbered before blank lines are skipped, so errors name the file's own line.
    for (k, line) in complete
        .split(|&b| b == b'\n')
        .enumerate()
        .filter(|(_, l)| !l.is_empty())
    {
        let v: serde_json::Value = serde_json::from_slice(line).map_err(|e| {
            Error::format(
                path,
                Some(k + 1),
                format!("not a gwo-keys JSON Lines record ({e})"),
            )
        })?;
        // Failures are retried; a line that is no record of a clip (no file
        // name, or no keys) is dropped, so merge never meets it later.
        if is_failure(&v) || !is_report(&v) {
            rec.dropped = true;
            continue;
        }
        if let Some(f) = recorded_file(&v) {
            rec.done.insert(identity(&f));
        }
        rec.kept.extend_from_slice(line);
        rec.kept.push(b'\n');
    }
    Ok(rec)
}

/// Rewrites the JSON Lines file at `path` with its records in the order of
/// `inputs`. Its first `earlier` lines (an earlier run's, for `--resume`)
/// are placed by the file they name, those of other files keep their order
/// after all others; each line after them is the record of the input at
/// `placed[k]`, as the batch wrote it.
pub(super) fn reorder(
    path: &Path,
    inputs: &[Input],
    earlier: usize,
    placed: &[usize],
) -> Result<()> {
    let text = crate::io::input::read(path, crate::io::input::Kind::Records, None)?;
    let lines: Vec<&[u8]> = text
        .split(|&b| b == b'\n')
        .filter(|l| !l.is_empty())
        .collect();
    if lines.len() != earlier + placed.len() {
        return Err(Error::Write {
            path: path.to_path_buf(),
            message: format!(
                "holds {} records where this run wrote {}: changed by something else while \
                 the batch ran; rerun with --resume",
                lines.len(),
                earlier + placed.len()
            ),
            closed: false,
        });
    }
    let rank: std::collections::HashMap<PathBuf, usize> = if earlier > 0 {
        inputs
            .iter()
            .enumerate()
            .map(|(k, i)| (identity(&i.path), k))
            .collect()
    } else {
        std::collections::HashMap::new()
    };
    let mut ranked: Vec<(usize, &[u8])> = lines
        .iter()
        .enumerate()
        .map(|(n, &line)| {
            let at = match n.checked_sub(earlier) {
                Some(k) => placed[k],
                None => serde_json::from_slice::<serde_json::Value>(line)
                    .ok()
                    .and_then(|v| recorded_file(&v))
                    .and_then(|f| rank.get(&identity(&f)).copied())
                    .unwrap_or(usize::MAX),
            };
            (at, line)
        })
        .collect();
    // Stable: lines of one rank (other files') keep their order.
    ranked.sort_by_key(|(at, _)| *at);
    let mut out = Vec::with_capacity(text.len());
    for (_, line) in ranked {
        out.extend_from_slice(line);
        out.push(b'\n');
    }
    crate::io::output::write_atomic(path, &out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resumed_records_name_the_file_s_own_line_past_blank_lines() {
        let p = Path::new("out.jsonl");
        let text = b"{\"file\":\"a.bvh\",\"keyframes\":[0,2]}\n\n{\"file\":\"b.bvh\",\"failure\":\"x\"}\n{\"frames\":3}\n{oops\n{\"file\":";
        let err = parse_recorded(text, p).unwrap_err().to_string();
        assert!(
            err.starts_with("out.jsonl:5: not a gwo-keys JSON Lines record"),
            "{err}"
        );
        let good = &text[..text.len() - 14];
        let rec = parse_recorded(good, p).unwrap();
        assert_eq!(rec.kept, b"{\"file\":\"a.bvh\",\"keyframes\":[0,2]}\n");
        assert_eq!(rec.done.len(), 1);
        // The failure is dropped, to be retried, and the line that is no record too.
        assert!(rec.dropped);
    }
}
