//! One batch per output: a lock file beside a JSON Lines output (or inside an
//! output folder), held with `flock(2)` for the whole run, so that a second
//! run aimed at the same output refuses instead of interleaving records.
//!
//! The kernel drops the lock when its holder dies, even by SIGKILL, so a lock
//! file left behind by a killed run is stale by construction and the next run
//! simply takes it. A run that ends normally removes the file.

use std::fs::File;
use std::io::{ErrorKind, Read, Write};
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// A held lock; dropping it removes the lock file and releases the lock.
#[derive(Debug)]
pub struct OutputLock {
    /// Held open for the lock's lifetime: closing it releases the lock.
    _file: File,
    path: PathBuf,
}

impl OutputLock {
    /// Takes the lock at `path` for `output`, or says who holds it.
    ///
    /// Creating the lock file is also the first write into the output's
    /// folder, so a folder that cannot be written is refused here, before
    /// any clip is read.
    pub fn acquire(path: &Path, output: &Path) -> Result<OutputLock> {
        loop {
            // Never through a link planted under the lock's name: that
            // would truncate whatever file it points at.
            let mut file = {
                use std::os::unix::fs::OpenOptionsExt;
                std::fs::OpenOptions::new()
                    .read(true)
                    .write(true)
                    .create(true)
                    .truncate(false)
                    .custom_flags(libc::O_NOFOLLOW | libc::O_CLOEXEC)
                    .open(path)
                    .map_err(|e| not_writable(path, &e))?
            };
            if !try_lock(&file).map_err(|e| Error::write(path, &e))? {
                let mut holder = String::new();
                let _ = file.read_to_string(&mut holder);
                let holder = match holder.trim() {
                    "" => String::new(),
                    pid => format!(", pid {pid}"),
                };
                return Err(Error::Config(format!(
                    "{}: another gwo-keys batch is writing it (lock {} is held{holder}); \
                     wait for it to finish",
                    output.display(),
                    path.display()
                )));
            }
            // The run before may have removed the file between our open and
            // our lock; then we hold a lock on a file nobody else can see.
            if !same_file(&file, path) {
                continue;
            }
            if let Err(e) = file
                .set_len(0)
                .and_then(|()| writeln!(file, "{}", std::process::id()))
            {
                // A full disk: no lock is left behind for the next run to find.
                let _ = std::fs::remove_file(path);
                return Err(Error::write(path, &e));
            }
            return Ok(OutputLock {
                _file: file,
                path: path.to_path_buf(),
            });
        }
    }
}

impl Drop for OutputLock {
    fn drop(&mut self) {
        // Removed while still locked, so no other run can lock this inode
        // and then see it vanish (it checks the path after locking).
        let _ = std::fs::remove_file(&self.path);
    }
}

/// The lock file of a JSON Lines output: `<output>.lock`, beside it.
pub fn lock_path(output: &Path) -> PathBuf {
    let mut name = output
        .file_name()
        .map(|n| n.to_os_string())
        .unwrap_or_default();
    name.push(".lock");
    output.with_file_name(name)
}

/// The lock file of an output folder, inside it.
pub fn folder_lock_path(root: &Path) -> PathBuf {
    root.join(".gwo-keys.lock")
}

/// A write error at the lock file, said as what it means for the run.
fn not_writable(path: &Path, err: &std::io::Error) -> Error {
    let message = match err.kind() {
        ErrorKind::PermissionDenied => "is not writable (permission denied)",
        ErrorKind::ReadOnlyFilesystem => "is not writable (read-only file system)",
        ErrorKind::NotFound => "does not exist",
        _ if err.raw_os_error() == Some(libc::ELOOP) => {
            return Error::Write {
                path: path.to_path_buf(),
                message: "is a symbolic link; a lock is never taken through one".into(),
                closed: false,
            };
        }
        _ => return Error::write(path, err),
    };
    let folder = crate::io::output::folder_of(path);
    Error::Write {
        path: folder.to_path_buf(),
        message: format!("the output folder {message}; nothing was run"),
        closed: false,
    }
}

#[cfg(unix)]
fn try_lock(file: &File) -> std::io::Result<bool> {
    use std::os::unix::io::AsRawFd;
    // SAFETY: flock on a descriptor this function borrows; no memory is shared.
    let rc = unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) };
    if rc == 0 {
        return Ok(true);
    }
    let err = std::io::Error::last_os_error();
    if err.kind() == ErrorKind::WouldBlock {
        Ok(false)
    } else {
        Err(err)
    }
}

#[cfg(not(unix))]
fn try_lock(_: &File) -> std::io::Result<bool> {
    Ok(true)
}

#[cfg(unix)]
fn same_file(file: &File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (file.metadata(), std::fs::metadata(path)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn same_file(_: &File, path: &Path) -> bool {
    path.exists()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_lock_is_refused_until_the_first_is_dropped() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("keys.jsonl");
        let path = lock_path(&out);
        let first = OutputLock::acquire(&path, &out).unwrap();
        let err = OutputLock::acquire(&path, &out).unwrap_err().to_string();
        assert!(
            err.contains("another gwo-keys batch is writing it")
                && err.contains(&format!("pid {}", std::process::id())),
            "{err}"
        );
        drop(first);
        assert!(!path.exists());
        let again = OutputLock::acquire(&path, &out).unwrap();
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            format!("{}\n", std::process::id())
        );
        drop(again);
    }

    #[test]
    fn a_missing_output_folder_is_named() {
        let out = Path::new("/nonexistent-dir/keys.jsonl");
        let err = OutputLock::acquire(&lock_path(out), out).unwrap_err();
        assert_eq!(
            err.to_string(),
            "/nonexistent-dir: the output folder does not exist; nothing was run"
        );
    }

    #[test]
    fn a_stale_lock_file_is_taken_over() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("keys.jsonl");
        let path = lock_path(&out);
        std::fs::write(&path, "999999\n").unwrap();
        let lock = OutputLock::acquire(&path, &out).unwrap();
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            format!("{}\n", std::process::id())
        );
        drop(lock);
    }
}
