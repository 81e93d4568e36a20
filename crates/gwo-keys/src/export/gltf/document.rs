//! The glTF document itself: nodes for the skeleton, the skin and its stick
//! mesh, and one animation, with every array in one binary buffer.
//!
//! Nodes come in a fixed order: the BVH joints in file order, then one node
//! per End Site (in the order of their joints), then, when the clip has
//! several roots, one node holding them all (a skin's joints need a common
//! root), and last the stick mesh. A joint node's own translation and rotation
//! are the rest pose: its OFFSET in metres and no rotation. The mesh node is
//! a root of the scene with no transform of its own, as a skinned mesh must
//! be. Each buffer view starts on a 4-byte boundary.

use glam::{DMat4, DVec3};
use gltf_json as json;
use json::validation::{Checked::Valid, USize64};
use serde_json::Value;

use super::sample::Samples;
use super::sticks::Sticks;

/// A document and the binary buffer its accessors read.
#[derive(Debug, Clone)]
pub struct Document {
    /// The JSON part.
    pub root: json::Root,
    /// The buffer's bytes (a multiple of 4 long).
    pub bin: Vec<u8>,
}

impl Document {
    /// Keys stored over every sampler of the animation (a track that never
    /// moves has none): the count of each sampler's input.
    pub fn sampler_keys(&self) -> usize {
        self.root
            .animations
            .iter()
            .flat_map(|a| &a.samplers)
            .map(|s| self.root.accessors[s.input.value()].count.0 as usize)
            .sum()
    }
}

/// What [`assemble`] puts in the document.
pub(crate) struct Parts<'a> {
    /// Node names: joints, then End Sites, then the mesh, then the common root if any.
    pub names: Vec<String>,
    /// Parent of each joint and End Site node (an index into the same list).
    pub parents: Vec<Option<usize>>,
    /// Rest-pose local translation of each joint and End Site node, metres.
    pub rest_local: Vec<DVec3>,
    /// Rest-pose world position of each joint and End Site node, metres.
    pub rest_world: Vec<DVec3>,
    /// The animation's values, per joint.
    pub samples: &'a Samples,
    /// The stick mesh.
    pub sticks: &'a Sticks,
    /// Name of the animation (the clip's file stem).
    pub animation: String,
}

/// The buffer as it fills, and the views and accessors that describe it.
struct Writer {
    root: json::Root,
    bin: Vec<u8>,
}

impl Writer {
    /// Appends `bytes` as a view of its own (with `target`, if any).
    fn view(
        &mut self,
        bytes: &[u8],
        target: Option<json::buffer::Target>,
    ) -> json::Index<json::buffer::View> {
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        self.root.push(json::buffer::View {
            buffer: json::Index::new(0),
            byte_length: USize64::from(bytes.len()),
            byte_offset: Some(USize64::from(offset)),
            byte_stride: None,
            name: None,
            target: target.map(Valid),
            extensions: None,
            extras: Default::default(),
        })
    }

    /// Appends an accessor over a new view of `bytes`.
    fn accessor(
        &mut self,
        bytes: &[u8],
        target: Option<json::buffer::Target>,
        count: usize,
        component: json::accessor::ComponentType,
        kind: json::accessor::Type,
        bounds: Option<(Vec<f32>, Vec<f32>)>,
    ) -> json::Index<json::Accessor> {
        let view = self.view(bytes, target);
        let (min, max) = match bounds {
            Some((lo, hi)) => (Some(floats(&lo)), Some(floats(&hi))),
            None => (None, None),
        };
        self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64::from(count),
            component_type: Valid(json::accessor::GenericComponentType(component)),
            extensions: None,
            extras: Default::default(),
            type_: Valid(kind),
            min,
            max,
            name: None,
            normalized: false,
            sparse: None,
        })
    }

    /// A float accessor of `count` elements at `offset` bytes into `view`.
    fn floats_at(
        &mut self,
        view: json::Index<json::buffer::View>,
        offset: usize,
        count: usize,
        kind: json::accessor::Type,
    ) -> json::Index<json::Accessor> {
        self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: (offset > 0).then(|| USize64::from(offset)),
            count: USize64::from(count),
            component_type: Valid(json::accessor::GenericComponentType(
                json::accessor::ComponentType::F32,
            )),
            extensions: None,
            extras: Default::default(),
            type_: Valid(kind),
            min: None,
            max: None,
            name: None,
            normalized: false,
            sparse: None,
        })
    }

    /// A float accessor of `N`-vectors, with its bounds when `bounded`.
    fn vectors<const N: usize>(
        &mut self,
        values: &[[f32; N]],
        kind: json::accessor::Type,
        target: Option<json::buffer::Target>,
        bounded: bool,
    ) -> json::Index<json::Accessor> {
        let bytes: Vec<u8> = values
            .iter()
            .flatten()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        let bounds = bounded.then(|| bounds(values));
        self.accessor(
            &bytes,
            target,
            values.len(),
            json::accessor::ComponentType::F32,
            kind,
            bounds,
        )
    }
}

/// Component-wise least and greatest of `values`.
fn bounds<const N: usize>(values: &[[f32; N]]) -> (Vec<f32>, Vec<f32>) {
    let mut lo = vec![f32::INFINITY; N];
    let mut hi = vec![f32::NEG_INFINITY; N];
    for v in values {
        for i in 0..N {
            lo[i] = lo[i].min(v[i]);
            hi[i] = hi[i].max(v[i]);
        }
    }
    (lo, hi)
}

/// A JSON array of the exact values of `v` (an f32 widens to f64 without loss).
fn floats(v: &[f32]) -> Value {
    Value::Array(v.iter().map(|&x| Value::from(f64::from(x))).collect())
}

/// Builds the document from its parts.
pub(crate) fn assemble(parts: &Parts<'_>) -> Document {
    use json::accessor::{ComponentType, Type};
    use json::buffer::Target;
    let skinned = parts.parents.len();
    let mut w = Writer {
        root: json::Root {
            asset: json::Asset {
                generator: Some(format!("gwo-keys {}", env!("CARGO_PKG_VERSION"))),
                version: "2.0".into(),
                copyright: None,
                extensions: None,
                extras: Default::default(),
                min_version: None,
            },
            ..Default::default()
        },
        bin: Vec::new(),
    };

    // Nodes: joints and End Sites, in the rest pose. Children in one pass
    // over the parents (a scan per node would be quadratic in the skeleton).
    let mut children: Vec<Vec<json::Index<json::Node>>> = vec![Vec::new(); skinned];
    for (c, parent) in parts.parents.iter().enumerate() {
        if let Some(p) = parent {
            children[*p].push(json::Index::new(c as u32));
        }
    }
    for (i, children) in children.into_iter().enumerate() {
        let t = parts.rest_local[i].as_vec3().to_array();
        w.root.push(json::Node {
            name: Some(parts.names[i].clone()),
            translation: (t != [0.0; 3]).then_some(t),
            children: (!children.is_empty()).then_some(children),
            ..Default::default()
        });
    }
    let roots: Vec<json::Index<json::Node>> = (0..skinned)
        .filter(|&i| parts.parents[i].is_none())
        .map(|i| json::Index::new(i as u32))
        .collect();

    // The stick mesh, skinned.
    let sticks = parts.sticks;
    let positions = w.vectors(
        &sticks.positions,
        Type::Vec3,
        Some(Target::ArrayBuffer),
        true,
    );
    // The smallest components that hold the joint and vertex numbers.
    let (joint_bytes, joint_type): (Vec<u8>, _) = if skinned <= 256 {
        let bytes = sticks
            .joints
            .iter()
            .flat_map(|&j| [j as u8, 0, 0, 0])
            .collect();
        (bytes, ComponentType::U8)
    } else {
        let bytes = sticks
            .joints
            .iter()
            .flat_map(|&j| [j, 0, 0, 0])
            .flat_map(u16::to_le_bytes)
            .collect();
        (bytes, ComponentType::U16)
    };
    let joints = w.accessor(
        &joint_bytes,
        Some(Target::ArrayBuffer),
        sticks.joints.len(),
        joint_type,
        Type::Vec4,
        None,
    );
    // Weights as normalized bytes: 255 is 1.0, a quarter of the size of floats.
    let weight_bytes: Vec<u8> = sticks.joints.iter().flat_map(|_| [255, 0, 0, 0]).collect();
    let weights = w.accessor(
        &weight_bytes,
        Some(Target::ArrayBuffer),
        sticks.joints.len(),
        ComponentType::U8,
        Type::Vec4,
        None,
    );
    w.root.accessors[weights.value()].normalized = true;
    let (index_bytes, index_type): (Vec<u8>, _) = if sticks.positions.len() <= 65536 {
        let bytes = sticks
            .indices
            .iter()
            .flat_map(|&i| (i as u16).to_le_bytes())
            .collect();
        (bytes, ComponentType::U16)
    } else {
        let bytes = sticks
            .indices
            .iter()
            .flat_map(|i| i.to_le_bytes())
            .collect();
        (bytes, ComponentType::U32)
    };
    let indices = w.accessor(
        &index_bytes,
        Some(Target::ElementArrayBuffer),
        sticks.indices.len(),
        index_type,
        Type::Scalar,
        None,
    );
    let attributes = [
        (json::mesh::Semantic::Positions, positions),
        (json::mesh::Semantic::Joints(0), joints),
        (json::mesh::Semantic::Weights(0), weights),
    ]
    .into_iter()
    .map(|(s, a)| (Valid(s), a))
    .collect();
    let mesh = w.root.push(json::Mesh {
        name: Some(parts.names[skinned].clone()),
        primitives: vec![json::mesh::Primitive {
            attributes,
            indices: Some(indices),
            material: None,
            mode: Valid(json::mesh::Mode::Triangles),
            targets: None,
            extensions: None,
            extras: Default::default(),
        }],
        weights: None,
        extensions: None,
        extras: Default::default(),
    });
    // Inverse bind matrices: the rest pose has no rotation, so each is a translation back.
    let ibm_bytes: Vec<u8> = parts
        .rest_world
        .iter()
        .flat_map(|&p| DMat4::from_translation(-p).as_mat4().to_cols_array())
        .flat_map(f32::to_le_bytes)
        .collect();
    let ibm = w.accessor(
        &ibm_bytes,
        None,
        skinned,
        ComponentType::F32,
        Type::Mat4,
        None,
    );
    let skeleton_root = if roots.len() == 1 {
        roots[0]
    } else {
        w.root.push(json::Node {
            name: Some(parts.names[skinned + 1].clone()),
            children: Some(roots.clone()),
            ..Default::default()
        })
    };
    let skin = w.root.push(json::Skin {
        inverse_bind_matrices: Some(ibm),
        joints: (0..skinned).map(|i| json::Index::new(i as u32)).collect(),
        name: None,
        skeleton: Some(skeleton_root),
        extensions: None,
        extras: Default::default(),
    });
    let mesh_node = w.root.push(json::Node {
        name: Some(parts.names[skinned].clone()),
        mesh: Some(mesh),
        skin: Some(skin),
        ..Default::default()
    });
    w.root.push(json::Scene {
        name: None,
        nodes: vec![skeleton_root, mesh_node],
        extensions: None,
        extras: Default::default(),
    });
    w.root.scene = Some(json::Index::new(0));

    // The animation: one input per distinct list of key times (one shared
    // by every sampler when every track is keyed at the same frames).
    let s = parts.samples;
    let mut inputs: Vec<(&[f32], json::Index<json::Accessor>)> = Vec::new();
    for (rotation, translation) in s.rotations.iter().zip(&s.translations) {
        let times = [
            translation.as_ref().map(|t| &t.times),
            rotation.as_ref().map(|r| &r.times),
        ];
        for times in times.into_iter().flatten() {
            if !inputs.iter().any(|(known, _)| *known == times.as_slice()) {
                let scalars: Vec<[f32; 1]> = times.iter().map(|&t| [t]).collect();
                let index = w.vectors(&scalars, Type::Scalar, None, true);
                inputs.push((times, index));
            }
        }
    }
    let input_of = |times: &[f32]| {
        inputs
            .iter()
            .find(|(known, _)| *known == times)
            .map(|&(_, index)| index)
            .expect("every track's times have an input")
    };
    let mut samplers = Vec::new();
    let mut channels = Vec::new();
    let mut animate = |node: usize, input, output, property| {
        let sampler = json::Index::push(
            &mut samplers,
            json::animation::Sampler {
                input,
                interpolation: Valid(json::animation::Interpolation::Linear),
                output,
                extensions: None,
                extras: Default::default(),
            },
        );
        channels.push(json::animation::Channel {
            sampler,
            target: json::animation::Target {
                node: json::Index::new(node as u32),
                path: Valid(property),
                extensions: None,
                extras: Default::default(),
            },
            extensions: None,
            extras: Default::default(),
        });
    };
    // All translations in one view, all rotations in another, each track
    // an accessor at its offset (one view per track would cost more JSON
    // than its numbers).
    let mut moved = Vec::new();
    let mut turned = Vec::new();
    let mut at = Vec::new();
    for (rotations, translations) in s.rotations.iter().zip(&s.translations) {
        let t = translations.as_ref().map(|t| {
            let offset = moved.len();
            moved.extend(t.values.iter().flatten().flat_map(|v| v.to_le_bytes()));
            (offset, t)
        });
        let r = rotations.as_ref().map(|r| {
            let offset = turned.len();
            turned.extend(r.values.iter().flatten().flat_map(|v| v.to_le_bytes()));
            (offset, r)
        });
        at.push((t, r));
    }
    let moved = (!moved.is_empty()).then(|| w.view(&moved, None));
    let turned = (!turned.is_empty()).then(|| w.view(&turned, None));
    for (j, &(t, r)) in at.iter().enumerate() {
        if let (Some((offset, track)), Some(view)) = (t, moved) {
            let output = w.floats_at(view, offset, track.values.len(), Type::Vec3);
            let input = input_of(&track.times);
            animate(j, input, output, json::animation::Property::Translation);
        }
        if let (Some((offset, track)), Some(view)) = (r, turned) {
            let output = w.floats_at(view, offset, track.values.len(), Type::Vec4);
            let input = input_of(&track.times);
            animate(j, input, output, json::animation::Property::Rotation);
        }
    }
    if !channels.is_empty() {
        w.root.push(json::Animation {
            name: Some(parts.animation.clone()),
            channels,
            samplers,
            extensions: None,
            extras: Default::default(),
        });
    }
    w.root.push(json::Buffer {
        byte_length: USize64::from(w.bin.len()),
        name: None,
        uri: None,
        extensions: None,
        extras: Default::default(),
    });
    Document {
        root: w.root,
        bin: w.bin,
    }
}
