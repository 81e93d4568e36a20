//! Which clips a batch runs: discovery below folders, shards of the sorted
//! list, and where each clip's record goes with `--out-dir`.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// One clip to process.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub struct Input {
    /// Path as it will appear in records.
    pub path: PathBuf,
    /// Folder the path was found under (for mirroring into `--out-dir`).
    pub base: PathBuf,
    /// The ASF skeleton named before an AMC motion (`extract S.asf M.amc`).
    pub skeleton: Option<PathBuf>,
}

impl Input {
    /// `read` with this input's own skeleton, when it was named before it.
    pub fn read_options(&self, read: &crate::io::ReadOptions) -> crate::io::ReadOptions {
        crate::io::ReadOptions {
            skeleton: self.skeleton.clone().or_else(|| read.skeleton.clone()),
            ..read.clone()
        }
    }
}

/// The clips a folder's discovery picks up: BVH, AMC motions (each read
/// with the ASF skeleton beside it) and glTF files.
pub const CLIP_EXTENSIONS: [&str; 4] = ["bvh", "amc", "glb", "gltf"];

/// Every clip file (see [`CLIP_EXTENSIONS`]) named or found below the named folders (with
/// `recursive`), sorted and deduplicated. A named `.asf` is the skeleton of
/// the `.amc` files named after it, up to the next `.asf`.
pub fn discover(paths: &[PathBuf], recursive: bool) -> Result<Vec<Input>> {
    let mut out = Vec::new();
    let mut skeleton: Option<&PathBuf> = None;
    for path in paths {
        if has_extension(path, "asf") {
            skeleton = Some(path);
            continue;
        }
        if path.is_dir() {
            if !recursive {
                return Err(Error::Config(format!(
                    "{}: is a directory (use -r to extract every clip below it)",
                    path.display()
                )));
            }
            let mut stack = vec![path.clone()];
            while let Some(dir) = stack.pop() {
                let entries = std::fs::read_dir(&dir).map_err(|e| Error::read(&dir, &e))?;
                for entry in entries {
                    let entry = entry.map_err(|e| Error::read(&dir, &e))?;
                    let p = entry.path();
                    let kind = entry.file_type().map_err(|e| Error::read(&p, &e))?;
                    if kind.is_dir() {
                        // Symbolic links to folders are not followed, so a loop cannot recur.
                        stack.push(p);
                    } else if CLIP_EXTENSIONS.iter().any(|e| has_extension(&p, e))
                        && regular_or_link(&p, &kind)
                    {
                        out.push(Input {
                            path: p,
                            base: path.clone(),
                            skeleton: None,
                        });
                    }
                }
            }
        } else {
            let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
            out.push(Input {
                path: path.clone(),
                base,
                skeleton: skeleton.filter(|_| has_extension(path, "amc")).cloned(),
            });
        }
    }
    if let Some(asf) = skeleton
        && !out.iter().any(|i| i.skeleton.as_ref() == Some(asf))
    {
        return Err(Error::Config(format!(
            "{}: an ASF skeleton is named, but no AMC motion after it",
            asf.display()
        )));
    }
    out.sort();
    out.dedup_by(|a, b| a.path == b.path);
    Ok(out)
}

/// Whether `path` ends in `.ext` (any case).
fn has_extension(path: &Path, ext: &str) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case(ext))
}

/// Whether a file found in a folder is one to read: a regular file, or a
/// symbolic link that does not lead to a named pipe, socket or device (a
/// broken link is kept, so that its record says what is wrong). Such special
/// files are left out at discovery; named on the command line, they become
/// failure records when loaded.
fn regular_or_link(path: &Path, kind: &std::fs::FileType) -> bool {
    if kind.is_file() {
        return true;
    }
    kind.is_symlink() && std::fs::metadata(path).map_or(true, |m| m.is_file() || m.is_dir())
}

/// Shard `index` of `count` (1-based): every `count`-th input of the sorted list, starting at `index`.
pub fn shard(inputs: Vec<Input>, index: usize, count: usize) -> Vec<Input> {
    inputs
        .into_iter()
        .enumerate()
        .filter(|(k, _)| k % count == index - 1)
        .map(|(_, i)| i)
        .collect()
}

/// Parses `I/N` for `--shard`.
pub fn parse_shard(text: &str) -> Result<(usize, usize)> {
    let bad = || {
        Error::Config(format!(
            "--shard must be I/N with 1 <= I <= N, got '{text}'"
        ))
    };
    let (i, n) = text.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) = (i.parse().map_err(|_| bad())?, n.parse().map_err(|_| bad())?);
    if i == 0 || n == 0 || i > n {
        return Err(bad());
    }
    Ok((i, n))
}

/// The `.keys.json` path of `input` below `root`.
pub fn folder_path(root: &Path, input: &Input) -> PathBuf {
    folder_file(root, input, "keys")
}

/// The `.failed.json` path of `input` below `root`: its failure record.
pub fn failure_path(root: &Path, input: &Input) -> PathBuf {
    folder_file(root, input, "failed")
}

fn folder_file(root: &Path, input: &Input, kind: &str) -> PathBuf {
    let relative = input.path.strip_prefix(&input.base).unwrap_or(&input.path);
    let mut out = root.join(relative);
    // The stem as it is, bytes and all: a name that is not UTF-8 keeps
    // them, so two such clips never share a record.
    let mut name = out.file_stem().map(OsStr::to_os_string).unwrap_or_default();
    name.push(format!(".{kind}.json"));
    out.set_file_name(name);
    out
}

/// Refuses `--out-dir` layouts where two clips would write the same file.
pub fn check_folder_collisions(root: &Path, inputs: &[Input]) -> Result<()> {
    let mut seen: std::collections::HashMap<String, &Path> = std::collections::HashMap::new();
    for input in inputs {
        let target = folder_path(root, input);
        // Case folded, as a case-insensitive file system would; by the
        // escaped form, where the lossy one would fold distinct names into one.
        let key = crate::io::escape::path_text(target.as_os_str())
            .0
            .to_lowercase();
        if let Some(other) = seen.insert(key, &input.path) {
            return Err(Error::Config(format!(
                "--out-dir: {} and {} would both write {}",
                other.display(),
                input.path.display(),
                target.display()
            )));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inputs(n: usize) -> Vec<Input> {
        (0..n)
            .map(|k| Input {
                path: format!("c{k:02}.bvh").into(),
                base: PathBuf::new(),
                skeleton: None,
            })
            .collect()
    }

    #[test]
    fn shards_partition_the_list() {
        for n in 1..=5 {
            let mut all: Vec<PathBuf> = (1..=n)
                .flat_map(|i| shard(inputs(13), i, n))
                .map(|i| i.path)
                .collect();
            all.sort();
            assert_eq!(
                all,
                inputs(13).into_iter().map(|i| i.path).collect::<Vec<_>>(),
                "n = {n}"
            );
        }
        assert_eq!(parse_shard("3/16").unwrap(), (3, 16));
        assert!(
            parse_shard("0/4").is_err() && parse_shard("5/4").is_err() && parse_shard("x").is_err()
        );
    }

    #[test]
    fn folder_paths_mirror_the_tree() {
        let input = Input {
            path: "cmu/02/02_01.bvh".into(),
            base: "cmu".into(),
            skeleton: None,
        };
        assert_eq!(
            folder_path(Path::new("keys"), &input),
            PathBuf::from("keys/02/02_01.keys.json")
        );
    }
}
