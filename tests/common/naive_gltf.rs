//! A naive glTF animation player, written apart from the library's reader:
//! a GLB's chunks, accessors (floats and normalised integers, strided),
//! node TRS, channels sampled at a time (STEP, LINEAR with a
//! shortest-arc slerp, CUBICSPLINE), and world positions by 4x4 matrices
//! multiplied down from the scene roots.

#![allow(dead_code)]

use serde_json::Value;

/// A GLB file: its JSON and BIN chunk.
pub struct Glb {
    pub json: Value,
    pub bin: Vec<u8>,
}

fn u32_at(b: &[u8], at: usize) -> usize {
    u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]]) as usize
}

impl Glb {
    pub fn parse(bytes: &[u8]) -> Glb {
        assert_eq!(&bytes[0..4], b"glTF");
        let json_len = u32_at(bytes, 12);
        let json = serde_json::from_slice(&bytes[20..20 + json_len]).unwrap();
        let at = 20 + json_len;
        let bin = if at + 8 <= bytes.len() {
            let len = u32_at(bytes, at);
            bytes[at + 8..at + 8 + len].to_vec()
        } else {
            Vec::new()
        };
        Glb { json, bin }
    }

    /// Accessor `i`: one Vec per element.
    pub fn accessor(&self, i: usize) -> Vec<Vec<f64>> {
        let a = &self.json["accessors"][i];
        let width = match a["type"].as_str().unwrap() {
            "SCALAR" => 1,
            "VEC2" => 2,
            "VEC3" => 3,
            "VEC4" => 4,
            "MAT4" => 16,
            other => panic!("type {other}"),
        };
        let kind = a["componentType"].as_u64().unwrap();
        let size = match kind {
            5120 | 5121 => 1,
            5122 | 5123 => 2,
            _ => 4,
        };
        let normalized = a["normalized"].as_bool().unwrap_or(false);
        let count = a["count"].as_u64().unwrap() as usize;
        let Some(view) = a["bufferView"].as_u64() else {
            return vec![vec![0.0; width]; count];
        };
        let v = &self.json["bufferViews"][view as usize];
        assert_eq!(v["buffer"].as_u64().unwrap_or(0), 0);
        let start = v["byteOffset"].as_u64().unwrap_or(0) as usize
            + a["byteOffset"].as_u64().unwrap_or(0) as usize;
        let stride = v["byteStride"]
            .as_u64()
            .map_or(width * size, |s| s as usize);
        (0..count)
            .map(|k| {
                (0..width)
                    .map(|c| {
                        let p = start + k * stride + c * size;
                        let b = &self.bin[p..p + size];
                        let raw = match kind {
                            5120 => b[0] as i8 as f64,
                            5121 => b[0] as f64,
                            5122 => i16::from_le_bytes([b[0], b[1]]) as f64,
                            5123 => u16::from_le_bytes([b[0], b[1]]) as f64,
                            5125 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
                            _ => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
                        };
                        match (normalized, kind) {
                            (false, _) => raw,
                            (true, 5120) => (raw / 127.0).max(-1.0),
                            (true, 5121) => raw / 255.0,
                            (true, 5122) => (raw / 32767.0).max(-1.0),
                            (true, 5123) => raw / 65535.0,
                            _ => raw,
                        }
                    })
                    .collect()
            })
            .collect()
    }

    fn nodes(&self) -> &Vec<Value> {
        self.json["nodes"].as_array().unwrap()
    }

    /// Every node's local (translation, rotation xyzw, scale) at time `t` of animation `a`.
    pub fn trs_at(&self, a: usize, t: f64) -> Vec<([f64; 3], [f64; 4], [f64; 3])> {
        let arr = |v: &Value, d: &[f64]| -> Vec<f64> {
            v.as_array().map_or(d.to_vec(), |x| {
                x.iter().map(|y| y.as_f64().unwrap()).collect()
            })
        };
        let mut trs: Vec<([f64; 3], [f64; 4], [f64; 3])> = self
            .nodes()
            .iter()
            .map(|n| {
                assert!(
                    n.get("matrix").is_none(),
                    "the naive player takes TRS nodes"
                );
                let t = arr(&n["translation"], &[0.0; 3]);
                let r = arr(&n["rotation"], &[0.0, 0.0, 0.0, 1.0]);
                let s = arr(&n["scale"], &[1.0; 3]);
                (
                    [t[0], t[1], t[2]],
                    [r[0], r[1], r[2], r[3]],
                    [s[0], s[1], s[2]],
                )
            })
            .collect();
        let animation = &self.json["animations"][a];
        for channel in animation["channels"].as_array().unwrap() {
            let Some(node) = channel["target"]["node"].as_u64() else {
                continue;
            };
            let sampler = &animation["samplers"][channel["sampler"].as_u64().unwrap() as usize];
            let times: Vec<f64> = self
                .accessor(sampler["input"].as_u64().unwrap() as usize)
                .into_iter()
                .map(|v| v[0])
                .collect();
            let values = self.accessor(sampler["output"].as_u64().unwrap() as usize);
            let mode = sampler["interpolation"].as_str().unwrap_or("LINEAR");
            let path = channel["target"]["path"].as_str().unwrap();
            let v = sample(&times, &values, mode, path == "rotation", t);
            let n = node as usize;
            match path {
                "translation" => trs[n].0 = [v[0], v[1], v[2]],
                "rotation" => trs[n].1 = [v[0], v[1], v[2], v[3]],
                "scale" => trs[n].2 = [v[0], v[1], v[2]],
                _ => {}
            }
        }
        trs
    }

    /// World positions of every node for local transforms `trs`.
    pub fn world(&self, trs: &[([f64; 3], [f64; 4], [f64; 3])]) -> Vec<[f64; 3]> {
        let n = self.nodes().len();
        let mut parent = vec![None; n];
        for (p, node) in self.nodes().iter().enumerate() {
            for c in node["children"].as_array().into_iter().flatten() {
                parent[c.as_u64().unwrap() as usize] = Some(p);
            }
        }
        let local: Vec<M4> = trs.iter().map(|(t, r, s)| compose(*t, *r, *s)).collect();
        let mut world: Vec<Option<M4>> = vec![None; n];
        fn resolve(
            i: usize,
            parent: &[Option<usize>],
            local: &[M4],
            world: &mut [Option<M4>],
        ) -> M4 {
            if let Some(m) = world[i] {
                return m;
            }
            let m = match parent[i] {
                None => local[i],
                Some(p) => mat_mul(&resolve(p, parent, local, world), &local[i]),
            };
            world[i] = Some(m);
            m
        }
        (0..n)
            .map(|i| {
                let m = resolve(i, &parent, &local, &mut world);
                [m[0][3], m[1][3], m[2][3]]
            })
            .collect()
    }

    /// Indices of the nodes that hold a mesh.
    pub fn mesh_nodes(&self) -> Vec<usize> {
        self.nodes()
            .iter()
            .enumerate()
            .filter(|(_, n)| n.get("mesh").is_some())
            .map(|(i, _)| i)
            .collect()
    }
}

type M4 = [[f64; 4]; 4];

fn mat_mul(a: &M4, b: &M4) -> M4 {
    let mut c = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            c[i][j] = (0..4).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

/// T * R * S as a matrix, rotation from a unit quaternion (normalised here).
fn compose(t: [f64; 3], q: [f64; 4], s: [f64; 3]) -> M4 {
    let l = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    let [x, y, z, w] = q.map(|v| v / l);
    let r = [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - z * w),
            2.0 * (x * z + y * w),
        ],
        [
            2.0 * (x * y + z * w),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - x * w),
        ],
        [
            2.0 * (x * z - y * w),
            2.0 * (y * z + x * w),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ];
    let mut m = [[0.0; 4]; 4];
    for i in 0..3 {
        for j in 0..3 {
            m[i][j] = r[i][j] * s[j];
        }
        m[i][3] = t[i];
    }
    m[3][3] = 1.0;
    m
}

fn slerp(a: &[f64], b: &[f64], s: f64) -> Vec<f64> {
    let mut b = b.to_vec();
    let mut d: f64 = (0..4).map(|i| a[i] * b[i]).sum();
    if d < 0.0 {
        d = -d;
        b.iter_mut().for_each(|v| *v = -*v);
    }
    let (wa, wb) = if d > 1.0 - 1e-12 {
        (1.0 - s, s)
    } else {
        let th = d.min(1.0).acos();
        (((1.0 - s) * th).sin() / th.sin(), (s * th).sin() / th.sin())
    };
    let q: Vec<f64> = (0..4).map(|i| wa * a[i] + wb * b[i]).collect();
    let l = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    q.into_iter().map(|v| v / l).collect()
}

/// One channel's value at `t` (held before its first key and after its last).
pub fn sample(times: &[f64], values: &[Vec<f64>], mode: &str, rotation: bool, t: f64) -> Vec<f64> {
    let cubic = mode == "CUBICSPLINE";
    let key = |k: usize| -> &Vec<f64> {
        if cubic {
            &values[3 * k + 1]
        } else {
            &values[k]
        }
    };
    let n = times.len();
    if t <= times[0] {
        return key(0).clone();
    }
    if t >= times[n - 1] {
        return key(n - 1).clone();
    }
    let k = (0..n - 1).find(|&k| t < times[k + 1]).unwrap();
    let dt = times[k + 1] - times[k];
    let s = (t - times[k]) / dt;
    match mode {
        "STEP" => key(k).clone(),
        "CUBICSPLINE" => {
            let (v0, b0, a1, v1) = (
                &values[3 * k + 1],
                &values[3 * k + 2],
                &values[3 * k + 3],
                &values[3 * k + 4],
            );
            let (s2, s3) = (s * s, s * s * s);
            (0..v0.len())
                .map(|c| {
                    (2.0 * s3 - 3.0 * s2 + 1.0) * v0[c]
                        + (s3 - 2.0 * s2 + s) * dt * b0[c]
                        + (-2.0 * s3 + 3.0 * s2) * v1[c]
                        + (s3 - s2) * dt * a1[c]
                })
                .collect()
        }
        _ if rotation => slerp(key(k), key(k + 1), s),
        _ => key(k)
            .iter()
            .zip(key(k + 1))
            .map(|(a, b)| a + (b - a) * s)
            .collect(),
    }
}
