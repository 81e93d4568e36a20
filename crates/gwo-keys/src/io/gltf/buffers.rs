//! The bytes behind a glTF document: the GLB container's JSON and BIN chunks, buffers (the BIN chunk, base64 `data:` URIs, or files beside the document) and accessors read as f64 values.
//!
//! Every length, offset and count comes from the file, so each is checked
//! against the bytes it claims before anything is allocated from it, with
//! checked arithmetic throughout: a malformed file is an error, never a
//! panic or a huge allocation.

use std::path::Path;

use base64::Engine;

use super::document::Root;
use crate::error::{Error, Result};

const GLB_MAGIC: &[u8; 4] = b"glTF";
const CHUNK_JSON: u32 = 0x4E4F_534A;
const CHUNK_BIN: u32 = 0x004E_4942;

/// The JSON text of a document and, for a GLB, its BIN chunk.
pub(crate) struct Container<'a> {
    pub json: &'a [u8],
    pub bin: Option<&'a [u8]>,
}

fn u32_at(bytes: &[u8], at: usize) -> Option<u32> {
    let b = bytes.get(at..at.checked_add(4)?)?;
    Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

/// Splits a GLB into its chunks; any other bytes are taken as JSON text.
pub(crate) fn container<'a>(bytes: &'a [u8], path: &Path) -> Result<Container<'a>> {
    if !bytes.starts_with(GLB_MAGIC) {
        let json = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
        return Ok(Container { json, bin: None });
    }
    let bad = |msg: String| Error::format(path, None, format!("GLB container: {msg}"));
    let (Some(version), Some(length)) = (u32_at(bytes, 4), u32_at(bytes, 8)) else {
        return Err(bad(format!(
            "truncated: {} bytes, shorter than the 12-byte header",
            bytes.len()
        )));
    };
    if version != 2 {
        return Err(bad(format!("version {version}, only glTF 2 is read")));
    }
    let length = length as usize;
    if length > bytes.len() {
        return Err(bad(format!(
            "truncated: the header says {length} bytes, the file has {}",
            bytes.len()
        )));
    }
    let body = &bytes[..length];
    let mut at = 12usize;
    let mut json = None;
    let mut bin = None;
    while at < body.len() {
        let (Some(chunk_len), Some(kind)) = (u32_at(body, at), u32_at(body, at + 4)) else {
            return Err(bad(format!("truncated chunk header at byte {at}")));
        };
        let start = at + 8;
        let end = start
            .checked_add(chunk_len as usize)
            .filter(|&e| e <= body.len())
            .ok_or_else(|| {
                bad(format!(
                    "truncated: a chunk at byte {at} claims {chunk_len} bytes, {} remain",
                    body.len().saturating_sub(start)
                ))
            })?;
        let data = &body[start..end];
        match kind {
            CHUNK_JSON if json.is_none() => json = Some(data),
            CHUNK_BIN if json.is_some() && bin.is_none() => bin = Some(data),
            CHUNK_JSON | CHUNK_BIN => {
                return Err(bad(format!(
                    "unexpected chunk at byte {at} (a second JSON or BIN chunk, or BIN before JSON)"
                )));
            }
            _ => {} // unknown chunk types are skipped, as the spec says
        }
        at = end;
    }
    let json = json.ok_or_else(|| bad("no JSON chunk".to_string()))?;
    Ok(Container { json, bin })
}

/// Buffers, read when an accessor first needs them (a mesh's missing file
/// does not stop an animation from loading).
pub(crate) struct Buffers<'a> {
    path: &'a Path,
    bin: Option<&'a [u8]>,
    loaded: Vec<Option<Vec<u8>>>,
}

impl<'a> Buffers<'a> {
    pub fn new(root: &Root, path: &'a Path, bin: Option<&'a [u8]>) -> Self {
        Buffers {
            path,
            bin,
            loaded: root.buffers.iter().map(|_| None).collect(),
        }
    }

    /// Takes every buffer's bytes as given (in order), instead of reading them.
    pub fn preload(&mut self, buffers: Vec<Vec<u8>>) {
        for (slot, bytes) in self.loaded.iter_mut().zip(buffers) {
            *slot = Some(bytes);
        }
    }

    fn err(&self, msg: String) -> Error {
        Error::format(self.path, None, msg)
    }

    /// The bytes of buffer `index`, at least its `byteLength`, and no more.
    pub fn get(&mut self, root: &Root, index: usize) -> Result<&[u8]> {
        let buffer = root.buffers.get(index).ok_or_else(|| {
            self.err(format!(
                "buffer {index} does not exist ({} buffers)",
                root.buffers.len()
            ))
        })?;
        if self.loaded[index].is_none() {
            let bytes = match buffer.uri.as_deref() {
                None => {
                    if index != 0 {
                        return Err(self.err(format!(
                            "buffer {index} has no uri (only buffer 0 of a GLB may use the BIN chunk)"
                        )));
                    }
                    self.bin
                        .ok_or_else(|| {
                            self.err(
                                "buffer 0 has no uri and the file has no GLB BIN chunk".to_string(),
                            )
                        })?
                        .to_vec()
                }
                Some(uri) => self.fetch(index, uri)?,
            };
            let need = buffer.byte_length;
            if (bytes.len() as u64) < need {
                return Err(self.err(format!(
                    "buffer {index} holds {} bytes, byteLength says {need}",
                    bytes.len()
                )));
            }
            let mut bytes = bytes;
            bytes.truncate(need as usize);
            self.loaded[index] = Some(bytes);
        }
        Ok(self.loaded[index].as_deref().expect("loaded just above"))
    }

    /// A buffer's bytes from its URI: base64 `data:`, or a relative file.
    fn fetch(&self, index: usize, uri: &str) -> Result<Vec<u8>> {
        if let Some(rest) = uri.strip_prefix("data:") {
            let (_, data) = rest.split_once(";base64,").ok_or_else(|| {
                self.err(format!(
                    "buffer {index}: a data: URI that is not base64 is not supported"
                ))
            })?;
            return base64::engine::general_purpose::STANDARD
                .decode(data.trim())
                .map_err(|e| {
                    self.err(format!("buffer {index}: bad base64 in its data: URI ({e})"))
                });
        }
        // A scheme is letters, digits, + - . before the first ':'; a relative
        // reference has none (or a '/' before any ':').
        if let Some(colon) = uri.find(':')
            && !uri[..colon].contains('/')
        {
            return Err(self.err(format!(
                "buffer {index}: uri '{}' uses the '{}:' scheme; only data: URIs and files beside the document are read",
                uri.escape_debug(),
                uri[..colon].escape_debug()
            )));
        }
        let relative = percent_decode(uri).ok_or_else(|| {
            self.err(format!(
                "buffer {index}: bad percent-encoding in uri '{}'",
                uri.escape_debug()
            ))
        })?;
        let folder = self.path.parent().unwrap_or(Path::new(""));
        let file = folder.join(relative);
        crate::io::input::read(&file, crate::io::input::Kind::Clip, None)
            .map_err(|e| self.err(format!("buffer {index} ('{}'): {e}", uri.escape_debug())))
    }
}

/// `%XX` escapes of a URI decoded to its UTF-8 text.
fn percent_decode(uri: &str) -> Option<String> {
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = std::str::from_utf8(bytes.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

/// Components per element of an accessor type.
pub(crate) fn components(kind: &str) -> Option<usize> {
    Some(match kind {
        "SCALAR" => 1,
        "VEC2" => 2,
        "VEC3" => 3,
        "VEC4" => 4,
        "MAT2" => 4,
        "MAT3" => 9,
        "MAT4" => 16,
        _ => return None,
    })
}

/// Bytes per component of a component type.
pub(crate) fn component_size(component_type: u32) -> Option<usize> {
    Some(match component_type {
        5120 | 5121 => 1,
        5122 | 5123 => 2,
        5125 | 5126 => 4,
        _ => return None,
    })
}

/// One component as f64 (normalized integers mapped to [-1, 1] or [0, 1]).
fn component(b: &[u8], component_type: u32, normalized: bool) -> f64 {
    let raw = match component_type {
        5120 => b[0] as i8 as f64,
        5121 => b[0] as f64,
        5122 => i16::from_le_bytes([b[0], b[1]]) as f64,
        5123 => u16::from_le_bytes([b[0], b[1]]) as f64,
        5125 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
        _ => return f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
    };
    if !normalized {
        return raw;
    }
    match component_type {
        5120 => (raw / 127.0).max(-1.0),
        5121 => raw / 255.0,
        5122 => (raw / 32767.0).max(-1.0),
        5123 => raw / 65535.0,
        _ => raw / u32::MAX as f64,
    }
}

/// The values of an accessor: `count` elements of `width` components, flat.
pub(crate) struct Values {
    pub width: usize,
    pub data: Vec<f64>,
}

impl Values {
    /// Number of elements.
    pub fn count(&self) -> usize {
        self.data.len() / self.width
    }
}

/// Reads accessor `index` as f64 values, every one finite.
pub(crate) fn read_accessor(
    root: &Root,
    buffers: &mut Buffers<'_>,
    index: usize,
) -> Result<Values> {
    let path = buffers.path;
    let err = |msg: String| buffers_err(path, index, msg);
    let accessor = root.accessors.get(index).ok_or_else(|| {
        Error::format(
            path,
            None,
            format!(
                "accessor {index} does not exist ({} accessors)",
                root.accessors.len()
            ),
        )
    })?;
    if accessor.sparse.is_some() {
        return Err(err("sparse accessors are not supported".to_string()));
    }
    let width = components(&accessor.kind)
        .ok_or_else(|| err(format!("unknown type '{}'", accessor.kind.escape_debug())))?;
    let size = component_size(accessor.component_type)
        .ok_or_else(|| err(format!("unknown componentType {}", accessor.component_type)))?;
    let view_index = accessor.buffer_view.ok_or_else(|| {
        err("has no bufferView (all zeros); not supported for animation data".to_string())
    })?;
    let view = root.buffer_views.get(view_index).ok_or_else(|| {
        err(format!(
            "bufferView {view_index} does not exist ({} bufferViews)",
            root.buffer_views.len()
        ))
    })?;
    let element = (width * size) as u64;
    let stride = match view.byte_stride {
        None => element,
        Some(s) if s >= element && s <= 252 => s,
        Some(s) => {
            return Err(err(format!(
                "bufferView {view_index} byteStride {s} is smaller than its {element}-byte element or above 252"
            )));
        }
    };
    let count = accessor.count;
    // Bytes the accessor reaches inside its view, with checked arithmetic.
    let reach = if count == 0 {
        Some(0)
    } else {
        (count - 1)
            .checked_mul(stride)
            .and_then(|b| b.checked_add(element))
            .and_then(|b| b.checked_add(accessor.byte_offset))
    };
    match reach {
        Some(r) if r <= view.byte_length => {}
        _ => {
            return Err(err(format!(
                "{count} elements of {element} bytes (stride {stride}) from byte {} run past its bufferView {view_index} of {} bytes",
                accessor.byte_offset, view.byte_length
            )));
        }
    }
    let bytes = buffers.get(root, view.buffer)?;
    let view_end = view
        .byte_offset
        .checked_add(view.byte_length)
        .filter(|&e| e <= bytes.len() as u64)
        .ok_or_else(|| {
            Error::format(
                path,
                None,
                format!(
                    "bufferView {view_index} ({} bytes from byte {}) runs past buffer {} of {} bytes",
                    view.byte_length,
                    view.byte_offset,
                    view.buffer,
                    bytes.len()
                ),
            )
        })?;
    let view_bytes = &bytes[view.byte_offset as usize..view_end as usize];
    // count elements fit in the view (checked above), so this is bounded by the file.
    let count = count as usize;
    let mut data = Vec::with_capacity(count * width);
    for i in 0..count {
        let at = accessor.byte_offset as usize + i * stride as usize;
        for c in 0..width {
            let from = at + c * size;
            let v = component(
                &view_bytes[from..from + size],
                accessor.component_type,
                accessor.normalized,
            );
            if !v.is_finite() {
                return Err(buffers_err(
                    path,
                    index,
                    format!("element {i} holds a value that is not a finite number"),
                ));
            }
            data.push(v);
        }
    }
    Ok(Values { width, data })
}

fn buffers_err(path: &Path, accessor: usize, msg: String) -> Error {
    Error::format(path, None, format!("accessor {accessor}: {msg}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normalized_integers_map_to_unit_range() {
        assert_eq!(component(&[127], 5120, true), 1.0);
        assert_eq!(component(&[0x80], 5120, true), -1.0);
        assert_eq!(component(&[255], 5121, true), 1.0);
        assert_eq!(component(&0x7fffi16.to_le_bytes(), 5122, true), 1.0);
        assert_eq!(component(&(-32768i16).to_le_bytes(), 5122, true), -1.0);
        assert_eq!(component(&[0xff, 0xff], 5123, true), 1.0);
        assert_eq!(component(&1.5f32.to_le_bytes(), 5126, false), 1.5);
    }

    #[test]
    fn percent_escapes_decode() {
        assert_eq!(percent_decode("a%20b.bin").as_deref(), Some("a b.bin"));
        assert_eq!(percent_decode("a%2"), None);
    }

    #[test]
    fn glb_chunks_are_bounded() {
        let p = Path::new("t.glb");
        let mut glb = b"glTF".to_vec();
        glb.extend(2u32.to_le_bytes());
        glb.extend(40u32.to_le_bytes());
        glb.extend(100u32.to_le_bytes());
        glb.extend(CHUNK_JSON.to_le_bytes());
        glb.extend(b"{}      ");
        glb.extend([0u8; 12]);
        let e = container(&glb, p).err().unwrap().to_string();
        assert!(
            e.starts_with("t.glb: GLB container: truncated: a chunk at byte 12 claims 100"),
            "{e}"
        );
        let e = container(&glb[..20], p).err().unwrap().to_string();
        assert!(
            e.starts_with("t.glb: GLB container: truncated: the header says 40"),
            "{e}"
        );
    }
}
