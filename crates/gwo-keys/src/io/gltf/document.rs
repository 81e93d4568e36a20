//! The part of a glTF 2.0 JSON document an animation needs (nodes, skins, animations, accessors, buffer views, buffers), read with f64 numbers and every index checked before use.
//!
//! Our own small serde types rather than `gltf-json`'s, which keep node
//! transforms as f32 and would lose the precision of a JSON number; fields
//! the reader does not need (meshes, materials, extensions) are ignored.

use serde::Deserialize;

/// The document root.
#[derive(Debug, Deserialize, Default)]
#[serde(default)]
pub(crate) struct Root {
    pub nodes: Vec<Node>,
    pub skins: Vec<Skin>,
    pub animations: Vec<Animation>,
    pub accessors: Vec<Accessor>,
    #[serde(rename = "bufferViews")]
    pub buffer_views: Vec<BufferView>,
    pub buffers: Vec<Buffer>,
}

/// One node: a name, children, and a local transform (TRS or a matrix).
#[derive(Debug, Deserialize, Default)]
#[serde(default)]
pub(crate) struct Node {
    pub name: Option<String>,
    pub children: Vec<usize>,
    pub translation: Option<[f64; 3]>,
    pub rotation: Option<[f64; 4]>,
    pub scale: Option<[f64; 3]>,
    pub matrix: Option<[f64; 16]>,
}

/// A skin: the nodes that are its joints.
#[derive(Debug, Deserialize, Default)]
#[serde(default)]
pub(crate) struct Skin {
    pub joints: Vec<usize>,
}

/// An animation: channels, each driving one node property through a sampler.
#[derive(Debug, Deserialize, Default)]
#[serde(default)]
pub(crate) struct Animation {
    pub name: Option<String>,
    pub channels: Vec<AnimationChannel>,
    pub samplers: Vec<Sampler>,
}

/// Which sampler drives which node property.
#[derive(Debug, Deserialize)]
pub(crate) struct AnimationChannel {
    pub sampler: usize,
    pub target: Target,
}

/// A channel's target: the node (absent when an extension names it) and the property.
#[derive(Debug, Deserialize)]
pub(crate) struct Target {
    pub node: Option<usize>,
    pub path: String,
}

/// Key times (input accessor), values (output accessor) and how to interpolate them.
#[derive(Debug, Deserialize)]
pub(crate) struct Sampler {
    pub input: usize,
    pub output: usize,
    #[serde(default = "linear")]
    pub interpolation: String,
}

fn linear() -> String {
    "LINEAR".to_string()
}

/// A typed view of a buffer view.
#[derive(Debug, Deserialize)]
pub(crate) struct Accessor {
    #[serde(rename = "bufferView")]
    pub buffer_view: Option<usize>,
    #[serde(rename = "byteOffset", default)]
    pub byte_offset: u64,
    #[serde(rename = "componentType")]
    pub component_type: u32,
    #[serde(default)]
    pub normalized: bool,
    pub count: u64,
    #[serde(rename = "type")]
    pub kind: String,
    pub sparse: Option<serde_json::Value>,
}

/// A slice of a buffer.
#[derive(Debug, Deserialize)]
pub(crate) struct BufferView {
    pub buffer: usize,
    #[serde(rename = "byteOffset", default)]
    pub byte_offset: u64,
    #[serde(rename = "byteLength")]
    pub byte_length: u64,
    #[serde(rename = "byteStride")]
    pub byte_stride: Option<u64>,
}

/// A buffer: its length and where its bytes are (none: the GLB's BIN chunk).
#[derive(Debug, Deserialize)]
pub(crate) struct Buffer {
    #[serde(rename = "byteLength")]
    pub byte_length: u64,
    pub uri: Option<String>,
}
