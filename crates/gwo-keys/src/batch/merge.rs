//! Merging the JSON Lines parts of a sharded batch (`gwo-keys merge`) into
//! one file in the batch's own order, refusing a clip recorded twice and,
//! against the input folders, naming the clips no part records.
//!
//! Lines are kept byte for byte, so the merged file of a complete set of
//! shards is the file one machine would have written (timings aside).

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use super::inputs::Input;
use super::records::{identity, is_failure, recorded_file};
use crate::error::{Error, Result};

/// Clips named when some are missing; the rest are counted.
const NAMED_MISSING: usize = 3;

/// The merged records.
#[derive(Debug, Clone, PartialEq)]
pub struct Merged {
    /// The JSON Lines, each line as its part had it.
    pub text: Vec<u8>,
    /// Records merged.
    pub records: usize,
    /// Records of clips that failed.
    pub failed: usize,
}

/// One record and where it was found.
struct Line<'a> {
    /// The clip, as the record names it (escaped, when `path` is not UTF-8).
    file: String,
    /// The clip's path.
    path: PathBuf,
    part: &'a Path,
    number: usize,
    bytes: &'a [u8],
}

/// Merges the records of `parts`: in the order of `inputs` when given (and
/// then every input must have exactly one record, and every record an
/// input), else in the sorted order of the files they name, which is the
/// order a batch over the same clips writes.
pub fn merge(parts: &[PathBuf], inputs: Option<&[Input]>) -> Result<Merged> {
    let contents: Vec<Vec<u8>> = parts
        .iter()
        .map(|p| crate::io::input::read(p, crate::io::input::Kind::Records, None))
        .collect::<Result<_>>()?;
    merge_contents(parts, &contents, inputs)
}

/// [`merge`] of parts already read: `contents[k]` is the text of `parts[k]`
/// (which names it in errors).
pub fn merge_contents(
    parts: &[PathBuf],
    contents: &[Vec<u8>],
    inputs: Option<&[Input]>,
) -> Result<Merged> {
    let mut lines: Vec<(PathBuf, Line)> = Vec::new();
    let mut seen: HashMap<PathBuf, usize> = HashMap::new();
    for (part, bytes) in parts.iter().zip(contents) {
        for line in parse_part(part, bytes)? {
            let key = identity(&line.path);
            if let Some(&k) = seen.get(&key) {
                let first = &lines[k].1;
                return Err(Error::format(
                    part,
                    Some(line.number),
                    format!(
                        "{} is recorded twice: in {}:{} and here",
                        line.file,
                        first.part.display(),
                        first.number
                    ),
                ));
            }
            seen.insert(key.clone(), lines.len());
            lines.push((key, line));
        }
    }
    match inputs {
        Some(inputs) => order_by_inputs(&mut lines, inputs)?,
        None => lines.sort_by(|a, b| a.1.path.cmp(&b.1.path)),
    }
    let mut text = Vec::with_capacity(contents.iter().map(Vec::len).sum());
    let mut failed = 0;
    for (_, line) in &lines {
        let value: serde_json::Value =
            serde_json::from_slice(line.bytes).expect("parsed when read");
        failed += usize::from(is_failure(&value));
        text.extend_from_slice(line.bytes);
        text.push(b'\n');
    }
    Ok(Merged {
        text,
        records: lines.len(),
        failed,
    })
}

/// The records of one part, each with the clip it names.
fn parse_part<'a>(part: &'a Path, bytes: &'a [u8]) -> Result<Vec<Line<'a>>> {
    let mut out = Vec::new();
    let count = bytes.split(|&b| b == b'\n').count();
    for (k, line) in bytes.split(|&b| b == b'\n').enumerate() {
        let number = k + 1;
        if line.is_empty() {
            continue;
        }
        if number == count {
            return Err(Error::format(
                part,
                Some(number),
                "the last record is cut short (was its run stopped? finish it with --resume)",
            ));
        }
        let value: serde_json::Value = serde_json::from_slice(line).map_err(|e| {
            Error::format(
                part,
                Some(number),
                format!("not a gwo-keys JSON Lines record ({e})"),
            )
        })?;
        let Some(file) = value.get("file").and_then(|f| f.as_str()) else {
            return Err(Error::format(
                part,
                Some(number),
                "not a gwo-keys record (it names no \"file\")",
            ));
        };
        let Some(path) = recorded_file(&value) else {
            return Err(Error::format(
                part,
                Some(number),
                format!("\"file_escaped\" says {file} is escaped, but it does not decode"),
            ));
        };
        out.push(Line {
            file: file.to_string(),
            path,
            part,
            number,
            bytes: line,
        });
    }
    Ok(out)
}

/// Puts `lines` in the order of `inputs`, or says which clips have no
/// record and which records name no input.
fn order_by_inputs(lines: &mut Vec<(PathBuf, Line)>, inputs: &[Input]) -> Result<()> {
    let rank: HashMap<PathBuf, usize> = inputs
        .iter()
        .enumerate()
        .map(|(k, i)| (identity(&i.path), k))
        .collect();
    if let Some((_, stray)) = lines.iter().find(|(key, _)| !rank.contains_key(key)) {
        let strays = lines.iter().filter(|(k, _)| !rank.contains_key(k)).count();
        return Err(Error::format(
            stray.part,
            Some(stray.number),
            format!(
                "{} is not among the inputs ({strays} record{} name clips outside them)",
                stray.file,
                if strays == 1 { "" } else { "s" }
            ),
        ));
    }
    if lines.len() < inputs.len() {
        let recorded: std::collections::HashSet<&PathBuf> = lines.iter().map(|(k, _)| k).collect();
        let missing: Vec<String> = inputs
            .iter()
            .filter(|i| !recorded.contains(&identity(&i.path)))
            .map(|i| {
                crate::io::escape::path_text(i.path.as_os_str())
                    .0
                    .into_owned()
            })
            .collect();
        let named = missing[..missing.len().min(NAMED_MISSING)].join(", ");
        let more = if missing.len() > NAMED_MISSING {
            ", ..."
        } else {
            ""
        };
        return Err(Error::Config(format!(
            "{} of {} clips have no record: {named}{more} (rerun their shards with --resume); nothing written",
            missing.len(),
            inputs.len()
        )));
    }
    lines.sort_by_key(|(key, _)| rank[key]);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn part(dir: &Path, name: &str, files: &[&str]) -> PathBuf {
        let path = dir.join(name);
        let text: String = files
            .iter()
            .map(|f| format!("{{\"file\":\"{f}\",\"keyframes\":[0]}}\n"))
            .collect();
        std::fs::write(&path, text).unwrap();
        path
    }

    fn order(m: &Merged) -> Vec<String> {
        String::from_utf8(m.text.clone())
            .unwrap()
            .lines()
            .map(|l| {
                let v: serde_json::Value = serde_json::from_str(l).unwrap();
                v["file"].as_str().unwrap().to_string()
            })
            .collect()
    }

    #[test]
    fn parts_merge_in_path_order_as_a_batch_sorts() {
        let dir = tempfile::tempdir().unwrap();
        // Component order, not string order: "a/b" comes before "a-b".
        let a = part(dir.path(), "p1.jsonl", &["a-b.bvh", "c.bvh"]);
        let b = part(dir.path(), "p2.jsonl", &["a/b.bvh"]);
        let merged = merge(&[a, b], None).unwrap();
        assert_eq!(order(&merged), ["a/b.bvh", "a-b.bvh", "c.bvh"]);
        assert_eq!((merged.records, merged.failed), (3, 0));
    }

    #[test]
    fn a_clip_recorded_twice_is_refused_naming_both_places() {
        let dir = tempfile::tempdir().unwrap();
        let a = part(dir.path(), "p1.jsonl", &["x.bvh", "y.bvh"]);
        let b = part(dir.path(), "p2.jsonl", &["z.bvh", "y.bvh"]);
        let err = merge(&[a.clone(), b.clone()], None).unwrap_err();
        assert_eq!(
            err.to_string(),
            format!(
                "{}:2: y.bvh is recorded twice: in {}:2 and here",
                b.display(),
                a.display()
            )
        );
    }

    #[test]
    fn a_cut_short_part_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("p.jsonl");
        std::fs::write(&a, "{\"file\":\"x.bvh\"}\n{\"file\":\"y.b").unwrap();
        let err = merge(std::slice::from_ref(&a), None)
            .unwrap_err()
            .to_string();
        assert!(err.starts_with(&format!("{}:2: the last record is cut short", a.display())));
    }
}
