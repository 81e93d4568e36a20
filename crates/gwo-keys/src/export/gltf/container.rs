//! The two files a document can be written as: `.glb`, one binary file of a
//! JSON chunk and a BIN chunk, and `.gltf`, JSON with the buffer embedded as
//! a base64 `data:` URI.
//!
//! A `.glb` starts with a 12-byte header (`glTF`, version 2, total length);
//! each chunk has its length and type before it and is padded to a multiple
//! of 4 bytes, the JSON with spaces and the BIN with zeros, as the glTF 2.0
//! specification requires.

use base64::Engine;

use super::document::Document;

/// Chunk type of the JSON chunk (`JSON` in ASCII, little-endian).
pub const CHUNK_JSON: u32 = 0x4E4F_534A;
/// Chunk type of the binary chunk (`BIN\0`).
pub const CHUNK_BIN: u32 = 0x004E_4942;
/// The file's magic number, `glTF`.
pub const MAGIC: u32 = 0x4654_6C67;

/// The document as a `.glb` file.
pub fn glb(doc: &Document) -> Vec<u8> {
    let json = serde_json::to_vec(&doc.root).expect("documents serialise");
    glb_of(json, &doc.bin)
}

/// A `.glb` file of a JSON chunk's text and a BIN chunk's bytes (none when empty).
pub fn glb_of(mut json: Vec<u8>, bin: &[u8]) -> Vec<u8> {
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    let mut bin = bin.to_vec();
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let total = 12 + 8 + json.len() + if bin.is_empty() { 0 } else { 8 + bin.len() };
    let mut out = Vec::with_capacity(total);
    for word in [MAGIC, 2, len32(total)] {
        out.extend_from_slice(&word.to_le_bytes());
    }
    out.extend_from_slice(&len32(json.len()).to_le_bytes());
    out.extend_from_slice(&CHUNK_JSON.to_le_bytes());
    out.extend_from_slice(&json);
    if !bin.is_empty() {
        out.extend_from_slice(&len32(bin.len()).to_le_bytes());
        out.extend_from_slice(&CHUNK_BIN.to_le_bytes());
        out.extend_from_slice(&bin);
    }
    out
}

/// The document as a `.gltf` file, its buffer a `data:` URI.
pub fn gltf(doc: &Document) -> Vec<u8> {
    let mut root = doc.root.clone();
    let data = base64::engine::general_purpose::STANDARD.encode(&doc.bin);
    if let Some(buffer) = root.buffers.first_mut() {
        buffer.uri = Some(format!("data:application/octet-stream;base64,{data}"));
    }
    let mut out = serde_json::to_vec(&root).expect("documents serialise");
    out.push(b'\n');
    out
}

/// A length as the u32 the container stores.
fn len32(n: usize) -> u32 {
    u32::try_from(n).expect("a glb file is under 4 GiB (checked before writing)")
}
