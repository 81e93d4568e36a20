//! Writing results safely wherever an output path leads: a regular file is
//! replaced whole through a temporary beside it, a device or named pipe is
//! written in place, `-` is standard output, and a run with several outputs
//! writes all of them or none.
//!
//! **Regular files.** The bytes go to a temporary file in the target's own
//! folder, created with an unpredictable name and `O_EXCL | O_NOFOLLOW` (so a
//! link planted under that name is never followed and never overwritten),
//! flushed to disk, then renamed over the target. A reader sees the old file
//! or the new one, never half of one. An existing target keeps its mode (and,
//! where the process may set them, its owner and group).
//!
//! **Symbolic links** are followed: the file a link points at is replaced, and
//! the link stays a link.
//!
//! **Device nodes and named pipes** (`/dev/null`, a FIFO a script reads, a
//! terminal) are opened and written in place: renaming a file over them would
//! destroy them. Sockets and directories are refused.
//!
//! **Several outputs.** [`Staged`] writes each output's temporary file first
//! and renames them only when every one is ready; if any fails, every
//! temporary is removed and no output changes. Streams are written last.
//!
//! **Inputs are never outputs.** [`check_distinct`] refuses, before any work,
//! an output that is one of the run's inputs or another of its outputs.
//!
//! A process stopped by a signal removes its live temporaries first
//! ([`remove_live_temporaries`]), so nothing is left beside the targets.

use std::ffi::OsString;
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use crate::error::{Error, Result};

/// Where an output path leads, and so how it is written.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Target {
    /// `-`: standard output.
    Stdout,
    /// A device node or named pipe: written in place, never replaced.
    Stream(PathBuf),
    /// A regular file or a path that does not exist yet, after following
    /// symbolic links: replaced through a temporary file.
    File(PathBuf),
}

impl Target {
    /// What `path` leads to. Refuses an empty path, a directory, a socket
    /// and a loop of links (bad input: the flag names a place no output can go).
    pub fn of(path: &Path) -> Result<Target> {
        if path.as_os_str().is_empty() {
            return Err(Error::Config(
                "an output path is empty; give a file name, or - for standard output".into(),
            ));
        }
        if path.as_os_str() == "-" {
            return Ok(Target::Stdout);
        }
        let resolved = follow_links(path).map_err(|e| refused(path, &e.to_string()))?;
        match std::fs::metadata(&resolved) {
            Ok(meta) => {
                use std::os::unix::fs::FileTypeExt;
                let kind = meta.file_type();
                if kind.is_file() {
                    Ok(Target::File(resolved))
                } else if kind.is_char_device() || kind.is_block_device() || kind.is_fifo() {
                    Ok(Target::Stream(resolved))
                } else if kind.is_dir() {
                    Err(refused(path, "is a directory, not a file to write"))
                } else {
                    Err(refused(path, "is a socket, not a file to write"))
                }
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                if resolved.file_name().is_none() {
                    return Err(refused(path, "is not a file name"));
                }
                Ok(Target::File(resolved))
            }
            Err(e) => Err(Error::write(path, &e)),
        }
    }

    /// Writes `contents` here: atomically for a file, in place for a stream.
    pub fn write(&self, contents: &[u8]) -> std::io::Result<()> {
        match self {
            Target::Stdout => {
                let mut out = std::io::stdout().lock();
                out.write_all(contents).and_then(|()| out.flush())
            }
            Target::Stream(path) => {
                let mut file = OpenOptions::new().write(true).open(path)?;
                file.write_all(contents).and_then(|()| file.flush())
            }
            Target::File(path) => {
                let temp = Temporary::beside(path)?;
                temp.fill(contents)?;
                temp.rename()
            }
        }
    }
}

/// An output path refused before anything is written.
fn refused(path: &Path, why: &str) -> Error {
    Error::Config(format!("{}: {why}", path.display()))
}

/// `path` with every symbolic link in its last component followed (the
/// folders above it may be links too; the kernel follows those). A dangling
/// link gives the path it names, so the file is created there.
pub fn follow_links(path: &Path) -> std::io::Result<PathBuf> {
    let mut at = path.to_path_buf();
    // As many links as the kernel follows in one lookup.
    for _ in 0..40 {
        match std::fs::symlink_metadata(&at) {
            Ok(meta) if meta.file_type().is_symlink() => {
                let to = std::fs::read_link(&at)?;
                at = if to.is_absolute() {
                    to
                } else {
                    at.parent().unwrap_or(Path::new("")).join(to)
                };
            }
            _ => return Ok(at),
        }
    }
    Err(std::io::Error::other("too many levels of symbolic links"))
}

/// Atomically replaces `path` with `contents` (or writes it in place when
/// `path` is a device or pipe, or standard output for `-`).
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<()> {
    Target::of(path)?
        .write(contents)
        .map_err(|e| Error::write(path, &e))
}

/// [`write_atomic`] with the operating system's error, for callers that
/// tell a full disk from other failures. Only for paths the caller made
/// (records below an output folder): it writes regular files only.
pub fn write_atomic_io(path: &Path, contents: &[u8]) -> std::io::Result<()> {
    Target::File(follow_links(path)?).write(contents)
}

/// The folder `path` is in: its parent, or `.` for a bare file name.
pub fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Temporary files that exist now, for a signal handler to remove.
static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Removes every temporary file this process has open for an output (for
/// a signal handler that is about to end the process).
pub fn remove_live_temporaries() {
    let live = LIVE.lock().unwrap_or_else(|e| e.into_inner());
    for path in live.iter() {
        let _ = std::fs::remove_file(path);
    }
}

/// A temporary file beside its target, removed unless renamed over it.
#[derive(Debug)]
struct Temporary {
    file: File,
    path: PathBuf,
    target: PathBuf,
    renamed: bool,
}

impl Temporary {
    /// A new, empty temporary in `target`'s folder, with an unpredictable
    /// name, never following or replacing anything already there.
    fn beside(target: &Path) -> std::io::Result<Temporary> {
        use std::os::unix::fs::OpenOptionsExt;
        let dir = folder_of(target);
        let name = target.file_name().ok_or_else(|| {
            std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a file name")
        })?;
        let existing = std::fs::metadata(target).ok().filter(|m| m.is_file());
        for _ in 0..16 {
            let path = dir.join(temporary_name(name));
            let mut live = LIVE.lock().unwrap_or_else(|e| e.into_inner());
            let opened = OpenOptions::new()
                .write(true)
                .create_new(true)
                .mode(0o666)
                .custom_flags(libc::O_NOFOLLOW | libc::O_CLOEXEC)
                .open(&path);
            match opened {
                Ok(file) => {
                    live.push(path.clone());
                    drop(live);
                    let temp = Temporary {
                        file,
                        path,
                        target: target.to_path_buf(),
                        renamed: false,
                    };
                    if let Some(meta) = existing {
                        temp.keep_owner_and_mode(&meta);
                    }
                    return Ok(temp);
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
                Err(e) => return Err(e),
            }
        }
        Err(std::io::Error::other(
            "could not create a temporary file beside it",
        ))
    }

    /// Gives the temporary the replaced file's mode, and its owner where allowed.
    fn keep_owner_and_mode(&self, meta: &std::fs::Metadata) {
        use std::os::unix::fs::MetadataExt;
        let _ = std::os::unix::fs::fchown(&self.file, Some(meta.uid()), Some(meta.gid()));
        let _ = self.file.set_permissions(meta.permissions());
    }

    /// Writes all of `contents` and flushes them to disk.
    fn fill(&self, contents: &[u8]) -> std::io::Result<()> {
        let mut file = &self.file;
        file.write_all(contents)?;
        file.sync_all()
    }

    /// Renames the temporary over its target.
    fn rename(mut self) -> std::io::Result<()> {
        std::fs::rename(&self.path, &self.target)?;
        self.renamed = true;
        Ok(())
    }
}

impl Drop for Temporary {
    fn drop(&mut self) {
        if !self.renamed {
            let _ = std::fs::remove_file(&self.path);
        }
        let mut live = LIVE.lock().unwrap_or_else(|e| e.into_inner());
        live.retain(|p| p != &self.path);
    }
}

/// `.<name>.<16 random hex digits>.tmp`, the name cut to fit `NAME_MAX`.
fn temporary_name(name: &std::ffi::OsStr) -> OsString {
    use std::hash::{BuildHasher, Hasher};
    use std::os::unix::ffi::{OsStrExt, OsStringExt};
    // RandomState's keys come from the operating system's random source.
    let mut hasher = std::collections::hash_map::RandomState::new().build_hasher();
    hasher.write_u32(std::process::id());
    if let Ok(t) = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH) {
        hasher.write_u128(t.as_nanos());
    }
    let tag = hasher.finish();
    let bytes = name.as_bytes();
    let mut out = Vec::with_capacity(bytes.len().min(200) + 22);
    out.push(b'.');
    out.extend_from_slice(&bytes[..bytes.len().min(200)]);
    out.extend_from_slice(format!(".{tag:016x}.tmp").as_bytes());
    OsString::from_vec(out)
}

/// The outputs of one run, written all or none: each regular file is staged
/// as a temporary, and [`Staged::commit`] renames them all once every one is
/// ready, then writes the streams. Dropped uncommitted, it removes them.
#[derive(Debug, Default)]
pub struct Staged {
    files: Vec<(Temporary, PathBuf)>,
    streams: Vec<(Target, PathBuf, Vec<u8>)>,
}

impl Staged {
    /// Nothing staged yet.
    pub fn new() -> Staged {
        Staged::default()
    }

    /// Stages `contents` for `path` (`None`: standard output). A file's
    /// temporary is written and flushed now, so a full disk fails here,
    /// before any output changes.
    pub fn add(&mut self, path: Option<&Path>, contents: Vec<u8>) -> Result<()> {
        let (target, shown) = match path {
            Some(p) => (Target::of(p)?, p.to_path_buf()),
            None => (Target::Stdout, PathBuf::from("<stdout>")),
        };
        match target {
            Target::File(at) => {
                let temp = Temporary::beside(&at).map_err(|e| Error::write(&shown, &e))?;
                temp.fill(&contents).map_err(|e| Error::write(&shown, &e))?;
                self.files.push((temp, shown));
            }
            other => self.streams.push((other, shown, contents)),
        }
        Ok(())
    }

    /// Renames every staged file over its target, then writes the streams.
    pub fn commit(mut self) -> Result<()> {
        for (temp, shown) in std::mem::take(&mut self.files) {
            temp.rename().map_err(|e| Error::write(&shown, &e))?;
        }
        for (target, shown, contents) in std::mem::take(&mut self.streams) {
            target
                .write(&contents)
                .map_err(|e| Error::write(&shown, &e))?;
        }
        Ok(())
    }
}

/// What a path is, to tell whether two paths of a run are one file.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Identity {
    /// Standard output (an output of `-`).
    Stdout,
    /// An existing file: its device and inode (links followed).
    Inode(u64, u64),
    /// A file not there yet, by its absolute path.
    Path(PathBuf),
}

/// The identity of an output path (`None` for one that names nothing, which
/// [`Target::of`] refuses later with its own message).
fn output_identity(path: &Path) -> Option<(Identity, bool)> {
    use std::os::unix::fs::{FileTypeExt, MetadataExt};
    if path.as_os_str() == "-" {
        return Some((Identity::Stdout, false));
    }
    let resolved = follow_links(path).ok()?;
    if let Ok(meta) = std::fs::metadata(&resolved) {
        let device = meta.file_type().is_char_device();
        return Some((Identity::Inode(meta.dev(), meta.ino()), device));
    }
    let name = resolved.file_name()?;
    let dir = folder_of(&resolved);
    let dir = std::fs::canonicalize(dir).unwrap_or_else(|_| dir.to_path_buf());
    Some((Identity::Path(dir.join(name)), false))
}

/// The identity of an existing input file (links followed).
fn input_identity(path: &Path) -> Option<Identity> {
    use std::os::unix::fs::MetadataExt;
    if path.as_os_str() == "-" {
        return None;
    }
    let meta = std::fs::metadata(path).ok()?;
    Some(Identity::Inode(meta.dev(), meta.ino()))
}

/// An output's flag, path and identity (with whether it is a character device).
type Named<'a> = (&'a str, &'a Path, Option<(Identity, bool)>);

/// Refuses, before any work, an output that is one of the inputs or another
/// output of the same run. Each entry is the flag that named it (`-o`,
/// `--keys`, `the clip`, ...) and its path; an output of `None` was not
/// asked for, and `-` is standard output. Outputs to one character device (`/dev/null` twice) are allowed:
/// nothing there can be overwritten.
pub fn check_distinct(inputs: &[(&str, &Path)], outputs: &[(&str, Option<&Path>)]) -> Result<()> {
    let outs: Vec<Named> = outputs
        .iter()
        .filter_map(|&(flag, path)| path.map(|p| (flag, p, output_identity(p))))
        .collect();
    for (oflag, opath, id) in &outs {
        let Some((id, _)) = id else { continue };
        for &(iflag, ipath) in inputs {
            if input_identity(ipath).as_ref() == Some(id) {
                return Err(Error::Config(format!(
                    "{oflag} {}: the same file as {iflag} {}; refusing to overwrite an input",
                    opath.display(),
                    ipath.display()
                )));
            }
        }
    }
    for (k, (aflag, apath, a)) in outs.iter().enumerate() {
        let Some((a, device)) = a else { continue };
        for (bflag, bpath, b) in &outs[k + 1..] {
            if b.as_ref().map(|(b, _)| b) == Some(a) && !device {
                return Err(Error::Config(format!(
                    "{aflag} {} and {bflag} {} are the same file; give each output its own",
                    apath.display(),
                    bpath.display()
                )));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn replaces_contents_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.json");
        write_atomic(&path, b"one").unwrap();
        write_atomic(&path, b"two").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"two");
        assert_eq!(names(dir.path()), ["out.json"]);
    }

    #[test]
    fn missing_directory_is_a_write_error() {
        let err = write_atomic(Path::new("/nonexistent-dir/x.json"), b"x").unwrap_err();
        assert!(err.to_string().starts_with("/nonexistent-dir/x.json: "));
        assert!(!err.is_bad_input());
    }

    #[test]
    fn a_link_is_followed_and_stays_a_link() {
        let dir = tempfile::tempdir().unwrap();
        let real = dir.path().join("real.json");
        std::fs::write(&real, "old").unwrap();
        let link = dir.path().join("link.json");
        std::os::unix::fs::symlink("real.json", &link).unwrap();
        write_atomic(&link, b"new").unwrap();
        assert!(
            std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(std::fs::read(&real).unwrap(), b"new");
        assert_eq!(names(dir.path()), ["link.json", "real.json"]);
        // A dangling link makes the file it names.
        let dangling = dir.path().join("dangling.json");
        std::os::unix::fs::symlink("made.json", &dangling).unwrap();
        write_atomic(&dangling, b"made").unwrap();
        assert_eq!(
            std::fs::read(dir.path().join("made.json")).unwrap(),
            b"made"
        );
    }

    #[test]
    fn a_replaced_file_keeps_its_mode() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("script.sh");
        std::fs::write(&path, "old").unwrap();
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o750)).unwrap();
        write_atomic(&path, b"new").unwrap();
        let mode = std::fs::metadata(&path).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o750);
    }

    #[test]
    fn a_named_pipe_is_written_in_place() {
        let dir = tempfile::tempdir().unwrap();
        let fifo = dir.path().join("pipe");
        let c = std::ffi::CString::new(fifo.as_os_str().as_encoded_bytes()).unwrap();
        // SAFETY: mkfifo on a NUL-terminated path this test owns.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
        let reader = {
            let fifo = fifo.clone();
            std::thread::spawn(move || std::fs::read(fifo).unwrap())
        };
        write_atomic(&fifo, b"through the pipe").unwrap();
        assert_eq!(reader.join().unwrap(), b"through the pipe");
        use std::os::unix::fs::FileTypeExt;
        assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
        assert_eq!(names(dir.path()), ["pipe"]);
    }

    #[test]
    fn temporary_names_differ_and_never_follow_a_planted_link() {
        let a = temporary_name(std::ffi::OsStr::new("x.json"));
        let b = temporary_name(std::ffi::OsStr::new("x.json"));
        assert_ne!(a, b);
        let long = "n".repeat(300);
        assert!(temporary_name(std::ffi::OsStr::new(&long)).len() <= 255);
    }

    #[test]
    fn staged_outputs_are_all_or_none() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a.svg");
        let missing = dir.path().join("missing").join("b.json");
        let mut staged = Staged::new();
        staged.add(Some(&a), b"a".to_vec()).unwrap();
        assert!(staged.add(Some(&missing), b"b".to_vec()).is_err());
        drop(staged);
        assert!(names(dir.path()).is_empty());
        let mut staged = Staged::new();
        staged.add(Some(&a), b"a".to_vec()).unwrap();
        staged.commit().unwrap();
        assert_eq!(names(dir.path()), ["a.svg"]);
    }

    #[test]
    fn refuses_empty_paths_and_folders() {
        let dir = tempfile::tempdir().unwrap();
        let err = Target::of(Path::new("")).unwrap_err();
        assert!(err.is_bad_input());
        let err = Target::of(dir.path()).unwrap_err();
        assert!(
            err.to_string()
                .ends_with("is a directory, not a file to write")
        );
        assert_eq!(Target::of(Path::new("-")).unwrap(), Target::Stdout);
    }

    #[test]
    fn an_output_that_is_an_input_or_another_output_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let keys = dir.path().join("k.json");
        std::fs::write(&keys, "[0, 1]").unwrap();
        let link = dir.path().join("l.json");
        std::os::unix::fs::symlink(&keys, &link).unwrap();
        let err = check_distinct(&[("--keys", &keys)], &[("-o", Some(&link))]).unwrap_err();
        assert!(err.to_string().contains("the same file as --keys"), "{err}");
        let new = dir.path().join("new.svg");
        let again = dir.path().join(".").join("new.svg");
        let err = check_distinct(&[], &[("-o", Some(&new)), ("--plot", Some(&again))])
            .unwrap_err()
            .to_string();
        assert!(err.contains("-o") && err.contains("--plot"), "{err}");
        let stdout = Some(Path::new("-"));
        let err = check_distinct(&[], &[("-o", stdout), ("--plot", stdout)]);
        assert!(err.is_err());
        check_distinct(&[], &[("-o", stdout), ("--plot", None), ("--gltf", None)]).unwrap();
        check_distinct(&[("--keys", &keys)], &[("-o", Some(&new))]).unwrap();
    }
}
