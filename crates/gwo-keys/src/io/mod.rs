//! Files in and out: clip formats (one folder each: BVH today), format
//! recognition, the one reader every command reads through, the one writer
//! every output goes through, and escaping names for where they are shown.
//! [`load_clip`] is where every command gets its clip: from a file of any
//! format it reads, or from standard input.

pub mod bvh;
pub mod escape;
pub mod format;
#[cfg(feature = "gltf")]
pub mod gltf;
pub mod input;
pub mod output;

use std::io::Read;
use std::path::{Path, PathBuf};

use crate::clip::Clip;
use crate::error::{Error, Result};
use format::{Format, Recognised};

/// How a clip is read, beyond its path.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ReadOptions {
    /// The format, when the file's bytes and name should not decide
    /// (`--format`; needed for standard input only where the bytes do not tell).
    pub format: Option<Format>,
    /// The ASF skeleton of an AMC motion (`--skeleton`), instead of the one
    /// found beside it.
    pub skeleton: Option<PathBuf>,
    /// Frames per second of a format that does not store it (AMC; 120, the
    /// CMU rate, when not given).
    pub fps: Option<f64>,
}

/// The path that names standard input.
pub fn is_stdin(path: &Path) -> bool {
    path.as_os_str() == "-"
}

/// The clip at `path` (`-`: standard input), in whichever format it is.
pub fn load_clip(path: &Path, options: &ReadOptions) -> Result<Clip> {
    let bytes = if is_stdin(path) {
        let mut bytes = Vec::new();
        std::io::stdin()
            .lock()
            .read_to_end(&mut bytes)
            .map_err(|e| Error::read(Path::new("standard input"), &e))?;
        bytes
    } else {
        input::read(path, input::Kind::Clip, None)?
    };
    parse_clip(&bytes, path, options)
}

/// [`load_clip`] of bytes already read (`path` names them in messages).
pub fn parse_clip(bytes: &[u8], path: &Path, options: &ReadOptions) -> Result<Clip> {
    let format = match options.format {
        Some(format) => Recognised::Read(format),
        None => format::recognise(bytes, path),
    };
    match format {
        Recognised::Read(Format::Bvh) | Recognised::Unknown => bvh::parse(bytes, path),
        Recognised::Foreign(foreign) => Err(Error::format(path, None, foreign.advice())),
        Recognised::Read(Format::Asf) => Err(Error::format(
            path,
            None,
            "is an ASF skeleton, which holds no motion: give its AMC motion (gwo-keys extract \
             SKELETON.asf MOTION.amc, or --skeleton SKELETON.asf with the AMC)",
        )),
        Recognised::Read(Format::Amc) => Err(Error::format(
            path,
            None,
            "is an AMC motion; this build of gwo-keys reads BVH only so far",
        )),
        Recognised::Read(Format::Gltf) => Err(Error::format(
            path,
            None,
            "is a glTF file; this build of gwo-keys reads BVH only so far",
        )),
    }
}
