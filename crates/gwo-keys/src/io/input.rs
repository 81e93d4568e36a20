//! Reading input files safely: every file a command reads (clips, keys
//! files, merge parts, `--resume` records) comes through [`read`], which
//! refuses directories, devices, named pipes and sockets with one-line
//! errors, and reads no more than the format can need.
//!
//! A named pipe or device is refused rather than read: opening one could
//! wait for ever for a writer, and a device such as `/dev/zero` never ends.
//! The file is opened without blocking and its type checked on the open
//! handle before any byte is read, so a file swapped after the check by name
//! is caught too.

use std::io::Read;
use std::path::Path;

use crate::error::{Error, Result};

/// What a command expects a file to be, for its messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A motion clip (BVH, ASF/AMC).
    Clip,
    /// Stored keys: an extract report or a JSON array of frames.
    Keys,
    /// JSON Lines records of a batch (a merge part or a `--resume` output).
    Records,
}

impl Kind {
    /// The words for it: "a clip file", "a keys file", ...
    pub fn name(self) -> &'static str {
        match self {
            Kind::Clip => "a clip file",
            Kind::Keys => "a keys file",
            Kind::Records => "a JSON Lines file of records",
        }
    }
}

/// The bytes of the regular file at `path`, which should be a `kind`; at
/// most `limit` bytes when a limit is given (more is an error saying so).
pub fn read(path: &Path, kind: Kind, limit: Option<u64>) -> Result<Vec<u8>> {
    // Checked first by name for the clearest message (a socket cannot even
    // be opened), and again on the open handle in case the file changed.
    if let Ok(meta) = std::fs::metadata(path)
        && !meta.is_file()
    {
        return Err(not_regular(path, &meta.file_type(), kind));
    }
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NONBLOCK | libc::O_CLOEXEC);
    }
    let file = options.open(path).map_err(|e| Error::read(path, &e))?;
    let meta = file.metadata().map_err(|e| Error::read(path, &e))?;
    if !meta.is_file() {
        return Err(not_regular(path, &meta.file_type(), kind));
    }
    let too_big = |size: u64, limit: u64| {
        Error::format(
            path,
            None,
            format!(
                "{} is larger than {} can need here ({} at most)",
                bytes_in_words(size),
                kind.name(),
                bytes_in_words(limit)
            ),
        )
    };
    if let Some(limit) = limit
        && meta.len() > limit
    {
        return Err(too_big(meta.len(), limit));
    }
    let cap = limit.unwrap_or(u64::MAX);
    let mut bytes = Vec::with_capacity(meta.len().min(cap) as usize);
    file.take(cap.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(|e| Error::read(path, &e))?;
    if let Some(limit) = limit
        && bytes.len() as u64 > limit
    {
        return Err(too_big(bytes.len() as u64, limit));
    }
    Ok(bytes)
}

/// The one-line refusal of a file that is not a regular file.
fn not_regular(path: &Path, kind: &std::fs::FileType, expected: Kind) -> Error {
    Error::Read {
        path: path.to_path_buf(),
        message: format!("is {}, not {}", file_kind(kind), expected.name()),
    }
}

/// What a file that is not a regular file is, in words.
fn file_kind(kind: &std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if kind.is_fifo() {
        "a named pipe"
    } else if kind.is_socket() {
        "a socket"
    } else if kind.is_block_device() || kind.is_char_device() {
        "a device"
    } else if kind.is_dir() {
        "a directory"
    } else {
        "something other than a regular file"
    }
}

/// A byte count as a person reads it: `512 bytes`, `3.2 MB`.
fn bytes_in_words(n: u64) -> String {
    if n < 10_000 {
        format!("{n} bytes")
    } else if n < 10_000_000 {
        format!("{:.1} kB", n as f64 / 1e3)
    } else {
        format!("{:.1} MB", n as f64 / 1e6)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_what_is_not_a_regular_file() {
        let dir = tempfile::tempdir().unwrap();
        let err = read(dir.path(), Kind::Keys, None).unwrap_err().to_string();
        assert!(err.ends_with(": is a directory, not a keys file"), "{err}");
        let fifo = dir.path().join("pipe");
        let c = std::ffi::CString::new(fifo.as_os_str().as_encoded_bytes()).unwrap();
        // SAFETY: mkfifo on a NUL-terminated path this test owns.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
        let err = read(&fifo, Kind::Records, None).unwrap_err().to_string();
        assert!(
            err.ends_with("is a named pipe, not a JSON Lines file of records"),
            "{err}"
        );
    }

    #[test]
    fn bounds_what_it_reads() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("k.json");
        std::fs::write(&path, vec![b' '; 20_000]).unwrap();
        let err = read(&path, Kind::Keys, Some(100)).unwrap_err();
        assert!(err.is_bad_input());
        assert!(
            err.to_string()
                .contains("20.0 kB is larger than a keys file can need"),
            "{err}"
        );
        assert_eq!(read(&path, Kind::Keys, Some(20_000)).unwrap().len(), 20_000);
        assert_eq!(read(&path, Kind::Keys, None).unwrap().len(), 20_000);
    }
}
