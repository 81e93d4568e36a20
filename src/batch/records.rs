//! One JSON line per clip: the extract report, or a failure record, and
//! reading back what an earlier run recorded (for `--resume`).

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use super::inputs::Input;
use crate::bvh;
use crate::error::{Error, Result};
use crate::extract::{ExtractConfig, extract};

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
            line: failure_line(&file.display().to_string(), &message),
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
        bvh::load(&input.path).and_then(|clip| {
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

/// The record of a clip that failed.
pub fn failure_line(file: &str, failure: &str) -> String {
    #[derive(serde::Serialize)]
    struct Failure<'a> {
        file: &'a str,
        failure: &'a str,
    }
    serde_json::to_string(&Failure { file, failure }).expect("failures serialise")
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
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(Error::read(path, &e)),
    };
    parse_recorded(&bytes, path).map(Some)
}

/// What the JSON Lines `bytes` of an earlier run record (`path` names them
/// in errors): a complete line that is not JSON is an error, a partial last
/// line is dropped.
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
        if is_failure(&v) {
            rec.dropped = true;
            continue;
        }
        if let Some(f) = v.get("file").and_then(|f| f.as_str()) {
            rec.done.insert(identity(Path::new(f)));
        }
        rec.kept.extend_from_slice(line);
        rec.kept.push(b'\n');
    }
    Ok(rec)
}

/// Rewrites the JSON Lines file at `path` with its records in the order of
/// `inputs` (records of other files keep their order, after them).
pub(super) fn reorder(path: &Path, inputs: &[Input]) -> Result<()> {
    let text = std::fs::read(path).map_err(|e| Error::read(path, &e))?;
    let rank: std::collections::HashMap<PathBuf, usize> = inputs
        .iter()
        .enumerate()
        .map(|(k, i)| (identity(&i.path), k))
        .collect();
    let mut lines: Vec<(usize, &[u8])> = text
        .split(|&b| b == b'\n')
        .filter(|l| !l.is_empty())
        .map(|line| {
            let file = serde_json::from_slice::<serde_json::Value>(line)
                .ok()
                .and_then(|v| v.get("file").and_then(|f| f.as_str()).map(PathBuf::from));
            let at = file
                .and_then(|f| rank.get(&identity(&f)).copied())
                .unwrap_or(usize::MAX);
            (at, line)
        })
        .collect();
    lines.sort_by_key(|(at, _)| *at);
    let mut out = Vec::with_capacity(text.len());
    for (_, line) in lines {
        out.extend_from_slice(line);
        out.push(b'\n');
    }
    crate::output::write_atomic(path, &out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resumed_records_name_the_file_s_own_line_past_blank_lines() {
        let p = Path::new("out.jsonl");
        let text = b"{\"file\":\"a.bvh\",\"count\":3}\n\n{\"file\":\"b.bvh\",\"failure\":\"x\"}\n{oops\n{\"file\":";
        let err = parse_recorded(text, p).unwrap_err().to_string();
        assert!(
            err.starts_with("out.jsonl:4: not a gwo-keys JSON Lines record"),
            "{err}"
        );
        let good = &text[..text.len() - 14];
        let rec = parse_recorded(good, p).unwrap();
        assert_eq!(rec.kept, b"{\"file\":\"a.bvh\",\"count\":3}\n");
        assert_eq!(rec.done.len(), 1);
        // The failure is dropped, to be retried.
        assert!(rec.dropped);
    }
}
