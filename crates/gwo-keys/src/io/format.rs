//! Recognising a clip file's format from its first bytes (and, where the
//! bytes do not tell, its extension): the formats gwo-keys reads, and the
//! motion formats it knows but does not read, each refused in one line that
//! says what the file is and what to convert it with.

use std::path::Path;

/// A format gwo-keys reads a clip from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Biovision hierarchy.
    Bvh,
    /// Acclaim skeleton (`.asf`): a skeleton without motion.
    Asf,
    /// Acclaim motion (`.amc`), read with its skeleton.
    Amc,
    /// glTF 2.0, JSON (`.gltf`) or binary (`.glb`).
    Gltf,
}

impl Format {
    /// The format `--format` names (`gltf` and `glb` are one format).
    pub fn parse(name: &str) -> Option<Format> {
        match name.to_ascii_lowercase().as_str() {
            "bvh" => Some(Format::Bvh),
            "asf" => Some(Format::Asf),
            "amc" => Some(Format::Amc),
            "glb" | "gltf" => Some(Format::Gltf),
            _ => None,
        }
    }

    /// Every name `--format` takes.
    pub const NAMES: [&'static str; 4] = ["bvh", "amc", "glb", "gltf"];
}

/// A motion or scene format gwo-keys knows but does not read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Foreign {
    /// Autodesk FBX, binary.
    FbxBinary,
    /// Autodesk FBX, ASCII.
    FbxAscii,
    /// C3D marker data.
    C3d,
    /// COLLADA (`.dae`).
    Collada,
    /// Pixar USD, binary crate or ASCII.
    Usd,
    /// Wavefront OBJ or another mesh without motion.
    Mesh,
    /// A zip archive (an `.fbx` or `.bvh` collection, or a `.usdz`).
    Zip,
}

impl Foreign {
    /// One line: what the file is, and how to get a format gwo-keys reads.
    pub fn advice(self) -> &'static str {
        match self {
            Foreign::FbxBinary => {
                "is an FBX file (binary, Kaydara); gwo-keys reads BVH, ASF/AMC and glTF: \
                 convert it with Blender (File > Import > FBX, then File > Export > glTF 2.0 or \
                 Motion Capture (.bvh)) or FBX2glTF"
            }
            Foreign::FbxAscii => {
                "is an FBX file (ASCII); gwo-keys reads BVH, ASF/AMC and glTF: convert it with \
                 Blender (File > Import > FBX, then File > Export > glTF 2.0 or Motion Capture \
                 (.bvh))"
            }
            Foreign::C3d => {
                "is a C3D file (marker positions, no skeleton); gwo-keys reads joint \
                 rotations (BVH, ASF/AMC, glTF): solve a skeleton from the markers first, for \
                 example with Blender's C3D importer and a retargeting add-on, or OpenSim"
            }
            Foreign::Collada => {
                "is a COLLADA file; gwo-keys reads BVH, ASF/AMC and glTF: convert it with \
                 Blender (File > Import > Collada, then File > Export > glTF 2.0) or COLLADA2GLTF"
            }
            Foreign::Usd => {
                "is a USD file; gwo-keys reads BVH, ASF/AMC and glTF: convert it with Blender \
                 (File > Import > Universal Scene Description, then File > Export > glTF 2.0)"
            }
            Foreign::Mesh => "is a mesh without motion (OBJ); there are no keys to extract from it",
            Foreign::Zip => {
                "is a zip archive; unpack it and give the clips inside (gwo-keys extract -r \
                 FOLDER reads a whole folder)"
            }
        }
    }
}

/// What a file is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Recognised {
    /// A format gwo-keys reads.
    Read(Format),
    /// A format it knows but does not read.
    Foreign(Foreign),
    /// Nothing it knows: read as BVH, whose parser says what is wrong.
    Unknown,
}

/// The format of `bytes`, read from `path` (its extension decides only
/// where the bytes do not: a plain text file named `.amc`, say).
pub fn recognise(bytes: &[u8], path: &Path) -> Recognised {
    let text = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    let head = &text[..text.len().min(4096)];
    let starts = |prefix: &[u8]| head.starts_with(prefix);
    let first_word = head
        .split(|b| b.is_ascii_whitespace())
        .find(|w| !w.is_empty())
        .unwrap_or_default();
    let extension = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    if starts(b"Kaydara FBX Binary") {
        return Recognised::Foreign(Foreign::FbxBinary);
    }
    if starts(b"glTF") {
        return Recognised::Read(Format::Gltf);
    }
    if starts(b"PK\x03\x04") {
        return Recognised::Foreign(Foreign::Zip);
    }
    if starts(b"PXR-USDC") || starts(b"#usda") {
        return Recognised::Foreign(Foreign::Usd);
    }
    // C3D: the first byte is the parameter block's number (a small one, never
    // a printable character), the second the key byte 0x50.
    if head.len() >= 512 && head[1] == 0x50 && (1..=0x10).contains(&head[0]) {
        return Recognised::Foreign(Foreign::C3d);
    }
    if first_word.eq_ignore_ascii_case(b"HIERARCHY") {
        return Recognised::Read(Format::Bvh);
    }
    let ascii_head = String::from_utf8_lossy(head);
    if ascii_head.starts_with("; FBX")
        || extension == "fbx" && ascii_head.contains("FBXHeaderExtension")
    {
        return Recognised::Foreign(Foreign::FbxAscii);
    }
    if ascii_head.contains("<COLLADA") {
        return Recognised::Foreign(Foreign::Collada);
    }
    let lines = || {
        ascii_head
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty() && !l.starts_with('#'))
    };
    let keyword = |word: &str| lines().any(|l| l.to_ascii_lowercase().starts_with(word));
    if keyword(":bonedata") || keyword(":root") || (keyword(":version") && keyword(":units")) {
        return Recognised::Read(Format::Asf);
    }
    if keyword(":fully-specified") || keyword(":degrees") || keyword(":radians") {
        return Recognised::Read(Format::Amc);
    }
    if ascii_head.trim_start().starts_with('{') && ascii_head.contains("\"asset\"") {
        return Recognised::Read(Format::Gltf);
    }
    match extension.as_str() {
        "asf" => Recognised::Read(Format::Asf),
        "amc" => Recognised::Read(Format::Amc),
        "gltf" | "glb" => Recognised::Read(Format::Gltf),
        "fbx" => Recognised::Foreign(Foreign::FbxAscii),
        "c3d" => Recognised::Foreign(Foreign::C3d),
        "dae" => Recognised::Foreign(Foreign::Collada),
        "usd" | "usda" | "usdc" | "usdz" => Recognised::Foreign(Foreign::Usd),
        "obj" => Recognised::Foreign(Foreign::Mesh),
        _ => Recognised::Unknown,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn of(bytes: &[u8], name: &str) -> Recognised {
        recognise(bytes, Path::new(name))
    }

    #[test]
    fn readable_formats_are_told_by_their_bytes() {
        assert_eq!(
            of(b"HIERARCHY\nROOT Hips\n", "x.txt"),
            Recognised::Read(Format::Bvh)
        );
        assert_eq!(
            of(b"\xEF\xBB\xBFhierarchy\r\n", "x"),
            Recognised::Read(Format::Bvh)
        );
        let asf = b"# a comment\n:version 1.10\n:name VICON\n:units\n  mass 1.0\n:root\n";
        assert_eq!(of(asf, "02.dat"), Recognised::Read(Format::Asf));
        let amc = b"#!OML:ASF F:\\x.asf\n:FULLY-SPECIFIED\n:DEGREES\n1\nroot 0 0 0 0 0 0\n";
        assert_eq!(of(amc, "02_01.txt"), Recognised::Read(Format::Amc));
        assert_eq!(
            of(b"glTF\x02\0\0\0", "a.bin"),
            Recognised::Read(Format::Gltf)
        );
        assert_eq!(
            of(br#"{"asset":{"version":"2.0"}}"#, "a.json"),
            Recognised::Read(Format::Gltf)
        );
    }

    #[test]
    fn foreign_formats_are_named_with_a_way_to_convert_them() {
        let fbx = b"Kaydara FBX Binary  \0\x1a\0\xe8\x1c\0\0";
        assert_eq!(of(fbx, "walk.bvh"), Recognised::Foreign(Foreign::FbxBinary));
        let ascii = b"; FBX 7.4.0 project file\n; ----\nFBXHeaderExtension:  {\n";
        assert_eq!(
            of(ascii, "walk.fbx"),
            Recognised::Foreign(Foreign::FbxAscii)
        );
        let mut c3d = vec![0u8; 512];
        c3d[0] = 2;
        c3d[1] = 0x50;
        assert_eq!(of(&c3d, "trial.c3d"), Recognised::Foreign(Foreign::C3d));
        assert_eq!(
            of(b"<?xml version=\"1.0\"?>\n<COLLADA xmlns=", "a.dae"),
            Recognised::Foreign(Foreign::Collada)
        );
        assert_eq!(
            of(b"PK\x03\x04....", "clips.zip"),
            Recognised::Foreign(Foreign::Zip)
        );
        assert!(Foreign::FbxBinary.advice().contains("Blender"));
    }

    #[test]
    fn what_is_not_known_is_left_to_the_bvh_parser() {
        assert_eq!(of(b"garbage\n", "x.bvh"), Recognised::Unknown);
        assert_eq!(of(b"", "x.bvh"), Recognised::Unknown);
        // The extension decides for text that says nothing itself.
        assert_eq!(
            of(b"1\nroot 0 0 0\n", "x.amc"),
            Recognised::Read(Format::Amc)
        );
    }
}
