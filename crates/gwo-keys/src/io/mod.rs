//! Files in and out: clip formats (BVH, ASF/AMC and glTF, one folder each),
//! format recognition, the one reader every command reads through, the one
//! writer every output goes through, and escaping names for where they are
//! shown. [`load_clip`] is where every command gets its clip: from a file of
//! any format it reads, or from standard input.

pub mod asfamc;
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
    /// Frames per second: of a format that does not store it (AMC; 120,
    /// the CMU rate, when not given), or to sample a glTF animation at (its
    /// own key spacing, or 30, when not given).
    pub fps: Option<f64>,
    /// The glTF animation to read, by name or index (the first when not given).
    pub animation: Option<String>,
}

/// The path that names standard input.
pub fn is_stdin(path: &Path) -> bool {
    path.as_os_str() == "-"
}

/// The clip at `path` (`-`: standard input), in whichever format it is.
pub fn load_clip(path: &Path, options: &ReadOptions) -> Result<Clip> {
    parse_clip(&read_clip_bytes(path)?, path, options)
}

/// The bytes of the clip file at `path` (`-`: standard input), read as
/// [`input::read`] reads a clip.
pub fn read_clip_bytes(path: &Path) -> Result<Vec<u8>> {
    if is_stdin(path) {
        let mut bytes = Vec::new();
        std::io::stdin()
            .lock()
            .read_to_end(&mut bytes)
            .map_err(|e| Error::read(Path::new("standard input"), &e))?;
        Ok(bytes)
    } else {
        input::read(path, input::Kind::Clip, None)
    }
}

/// The animations of a glTF file's `bytes` (name, seconds, channels), or
/// `None` when they are not one (`path` names them in messages).
pub fn animations(bytes: &[u8], path: &Path) -> Result<Option<Vec<(String, f64, usize)>>> {
    match format::recognise(bytes, path) {
        #[cfg(feature = "gltf")]
        Recognised::Read(Format::Gltf) => gltf::animations(bytes, path).map(Some),
        _ => Ok(None),
    }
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
        Recognised::Read(Format::Amc) => {
            let skeleton = match &options.skeleton {
                Some(asf) => asf.clone(),
                None => asfamc::skeleton_beside(path).ok_or_else(|| {
                    Error::format(
                        path,
                        None,
                        "is an AMC motion with no skeleton beside it (neither its namesake .asf \
                         nor its subject's NN.asf): name it first (gwo-keys extract S.asf M.amc) \
                         or give --skeleton S.asf",
                    )
                })?,
            };
            let asf = input::read(&skeleton, input::Kind::Clip, None)?;
            let fps = options.fps.unwrap_or(asfamc::CMU_FPS);
            asfamc::parse(&asf, &skeleton, bytes, path, fps)
        }
        #[cfg(feature = "gltf")]
        Recognised::Read(Format::Gltf) => {
            gltf::parse(bytes, path, options.animation.as_deref(), options.fps)
        }
        #[cfg(not(feature = "gltf"))]
        Recognised::Read(Format::Gltf) => Err(Error::format(
            path,
            None,
            "is a glTF file, and this build of gwo-keys has no glTF (its gltf feature is off)",
        )),
    }
}
