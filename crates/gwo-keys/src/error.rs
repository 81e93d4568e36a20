//! The library's one error type.
//!
//! Every failure a user can cause names the file it came from and, when the
//! loader knows it, the line, so the binary can print
//! `error: walk.bvh:212: expected 96 values, found 95` and map the variant to
//! an exit code (bad input vs. anything else).

use std::fmt;
use std::path::{Path, PathBuf};

/// Everything that can go wrong inside the library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The file could not be read (missing, a directory, no permission...).
    #[error("{}: {message}", path.display())]
    Read {
        /// File that could not be read.
        path: PathBuf,
        /// What the operating system said.
        message: String,
    },
    /// The file was read but its content is not a valid BVH clip.
    #[error("{}{}: {message}", path.display(), LineSuffix(*line))]
    Format {
        /// File with the problem.
        path: PathBuf,
        /// 1-based line of the problem, when known.
        line: Option<usize>,
        /// What is wrong, in a few words.
        message: String,
    },
    /// A setting is out of range or inconsistent with the clip (names the flag).
    #[error("{0}")]
    Config(String),
    /// Writing a result failed.
    #[error("{}: {message}", path.display())]
    Write {
        /// Destination that could not be written.
        path: PathBuf,
        /// What the operating system said.
        message: String,
        /// The reader went away (a pipe into `head`): not worth a word.
        closed: bool,
    },
}

impl Error {
    /// True when the user's input (a file or a flag) is at fault, as opposed
    /// to the environment (a failed write). The CLI exits 2 for these.
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            Error::Read { .. } | Error::Format { .. } | Error::Config(_)
        )
    }

    /// True when output stopped because its reader closed the pipe.
    pub fn is_closed_pipe(&self) -> bool {
        matches!(self, Error::Write { closed: true, .. })
    }

    /// A problem with the content of `path` (at `line`, when known).
    pub fn format(path: &Path, line: Option<usize>, message: impl Into<String>) -> Self {
        Error::Format {
            path: path.to_path_buf(),
            line,
            message: message.into(),
        }
    }

    /// `path` could not be read.
    pub fn read(path: &Path, err: &std::io::Error) -> Self {
        let message = match err.kind() {
            std::io::ErrorKind::NotFound => "no such file".to_string(),
            std::io::ErrorKind::IsADirectory => "is a directory, not a clip file".to_string(),
            std::io::ErrorKind::PermissionDenied => "permission denied".to_string(),
            _ => err.to_string(),
        };
        Error::Read {
            path: path.to_path_buf(),
            message,
        }
    }

    /// `path` could not be written.
    pub fn write(path: &Path, err: &std::io::Error) -> Self {
        Error::Write {
            path: path.to_path_buf(),
            message: err.to_string(),
            closed: err.kind() == std::io::ErrorKind::BrokenPipe,
        }
    }
}

/// Renders `:LINE` when a line is known, nothing otherwise.
struct LineSuffix(Option<usize>);

impl fmt::Display for LineSuffix {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            Some(line) => write!(f, ":{line}"),
            None => Ok(()),
        }
    }
}

/// Result alias used across the library.
pub type Result<T> = std::result::Result<T, Error>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn format_error_names_file_and_line() {
        let err = Error::format(
            Path::new("walk.bvh"),
            Some(212),
            "expected 96 values, found 95",
        );
        assert_eq!(
            err.to_string(),
            "walk.bvh:212: expected 96 values, found 95"
        );
        assert!(err.is_bad_input());
    }

    #[test]
    fn format_error_without_line_omits_it() {
        let err = Error::format(Path::new("a.bvh"), None, "no channels");
        assert_eq!(err.to_string(), "a.bvh: no channels");
    }

    #[test]
    fn write_errors_are_not_bad_input() {
        let io = std::io::Error::other("disk full");
        assert!(!Error::write(Path::new("out.json"), &io).is_bad_input());
    }
}
