//! The node tree of a glTF document: each node's parent (a child of two parents or a cycle refused), its rest transform (TRS, or a matrix decomposed), and which nodes become the clip's joints, parents first.

use std::path::Path;

use glam::{DMat4, DQuat, DVec3};

use super::document::Root;
use crate::error::{Error, Result};

/// A node's rest transform.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Rest {
    pub translation: DVec3,
    pub rotation: DQuat,
    pub scale: DVec3,
}

/// The tree: parents and rest transforms of every node.
pub(crate) struct Tree {
    pub parent: Vec<Option<usize>>,
    pub rest: Vec<Rest>,
    pub names: Vec<String>,
}

fn finite(values: &[f64]) -> bool {
    values.iter().all(|v| v.is_finite())
}

impl Tree {
    /// Reads the tree, refusing out-of-range children, a node with two
    /// parents, cycles and transforms that are not finite; `warnings` gets a
    /// word for each matrix that is not a plain rotation and uniform scale.
    pub fn read(root: &Root, path: &Path, warnings: &mut Vec<String>) -> Result<Tree> {
        let n = root.nodes.len();
        let err = |msg: String| Error::format(path, None, msg);
        let mut parent: Vec<Option<usize>> = vec![None; n];
        for (p, node) in root.nodes.iter().enumerate() {
            for &c in &node.children {
                if c >= n {
                    return Err(err(format!(
                        "node {p} has child {c}, which does not exist ({n} nodes)"
                    )));
                }
                if let Some(other) = parent[c] {
                    return Err(err(format!(
                        "node {c} is a child of both node {other} and node {p}"
                    )));
                }
                parent[c] = Some(p);
            }
        }
        // With one parent each, a cycle is a walk up that comes back to a
        // node of the same walk; each node is walked over once (0: not yet,
        // 1: on this walk, 2: known to reach a root).
        let mut state = vec![0u8; n];
        for start in 0..n {
            let mut walk = Vec::new();
            let mut at = Some(start);
            while let Some(node) = at {
                match state[node] {
                    2 => break,
                    1 => {
                        return Err(err(format!(
                            "the node tree has a cycle through node {node}"
                        )));
                    }
                    _ => {
                        state[node] = 1;
                        walk.push(node);
                        at = parent[node];
                    }
                }
            }
            for node in walk {
                state[node] = 2;
            }
        }
        let mut names = Vec::with_capacity(n);
        let mut rest = Vec::with_capacity(n);
        for (i, node) in root.nodes.iter().enumerate() {
            let name = node
                .name
                .clone()
                .filter(|s| !s.trim().is_empty())
                .unwrap_or_else(|| format!("node{i}"));
            let bad = |what: &str| {
                err(format!(
                    "node {i} ('{}') has a {what} that is not finite",
                    name.escape_debug()
                ))
            };
            let r = match node.matrix {
                Some(m)
                    if node.translation.is_none()
                        && node.rotation.is_none()
                        && node.scale.is_none() =>
                {
                    if !finite(&m) {
                        return Err(bad("matrix"));
                    }
                    let m = DMat4::from_cols_array(&m);
                    let (scale, rotation, translation) = m.to_scale_rotation_translation();
                    let plain = m.row(3).abs_diff_eq(glam::DVec4::W, 1e-9)
                        && m.determinant() > 0.0
                        && (scale.max_element() - scale.min_element()).abs()
                            <= 1e-6 * scale.max_element();
                    if !plain || !finite(&rotation.to_array()) {
                        warnings.push(format!(
                            "node '{name}' has a matrix that is not a rotation, uniform scale and translation; only its translation and nearest rotation are kept"
                        ));
                    }
                    let rotation = if finite(&rotation.to_array()) && rotation.length() > 0.5 {
                        rotation.normalize()
                    } else {
                        DQuat::IDENTITY
                    };
                    Rest {
                        translation,
                        rotation,
                        scale: if plain { scale } else { DVec3::ONE },
                    }
                }
                _ => {
                    let t = node.translation.unwrap_or([0.0; 3]);
                    let q = node.rotation.unwrap_or([0.0, 0.0, 0.0, 1.0]);
                    let s = node.scale.unwrap_or([1.0; 3]);
                    if !finite(&t) {
                        return Err(bad("translation"));
                    }
                    if !finite(&q) {
                        return Err(bad("rotation"));
                    }
                    if !finite(&s) {
                        return Err(bad("scale"));
                    }
                    let q = DQuat::from_array(q);
                    if q.length() < 1e-6 {
                        return Err(err(format!(
                            "node {i} ('{}') has a rotation of zero length",
                            name.escape_debug()
                        )));
                    }
                    Rest {
                        translation: DVec3::from_array(t),
                        rotation: q.normalize(),
                        scale: DVec3::from_array(s),
                    }
                }
            };
            names.push(name);
            rest.push(r);
        }
        Ok(Tree {
            parent,
            rest,
            names,
        })
    }

    /// The joints for an animation that drives `targets`: the joints of the
    /// skin holding most of them (with any target outside it) when there is
    /// one, joined by the nodes on the way between any two; else the targets
    /// and all their ancestors. Parents come before children, and otherwise
    /// nodes keep their order in the document.
    pub fn joints(&self, root: &Root, targets: &[usize], path: &Path) -> Result<Vec<usize>> {
        let n = self.parent.len();
        let mut member = vec![false; n];
        for &t in targets {
            member[t] = true;
        }
        let skin = root
            .skins
            .iter()
            .enumerate()
            .map(|(i, s)| (i, s.joints.iter().filter(|&&j| j < n && member[j]).count()))
            .filter(|&(_, hits)| hits > 0)
            .max_by_key(|&(i, hits)| (hits, std::cmp::Reverse(i)))
            .map(|(i, _)| i);
        if let Some(s) = skin {
            for &j in &root.skins[s].joints {
                if j >= n {
                    return Err(Error::format(
                        path,
                        None,
                        format!("skin {s} names joint node {j}, which does not exist ({n} nodes)"),
                    ));
                }
                member[j] = true;
            }
            // Nodes between two members join (their transforms are on the way).
            let base = member.clone();
            for start in 0..n {
                if !base[start] {
                    continue;
                }
                let mut between = Vec::new();
                let mut at = self.parent[start];
                while let Some(p) = at {
                    if base[p] {
                        for &b in &between {
                            member[b] = true;
                        }
                        break;
                    }
                    between.push(p);
                    at = self.parent[p];
                }
            }
        } else {
            for &t in targets {
                let mut at = self.parent[t];
                while let Some(p) = at {
                    member[p] = true;
                    at = self.parent[p];
                }
            }
        }
        let mut order = Vec::new();
        let mut placed = vec![false; n];
        for node in 0..n {
            if !member[node] || placed[node] {
                continue;
            }
            // The chain of unplaced member ancestors, root-most first.
            // A placed node's ancestors are all placed, so the walk stops there.
            let mut chain = vec![node];
            let mut at = self.parent[node];
            while let Some(p) = at {
                if placed[p] {
                    break;
                }
                if member[p] {
                    chain.push(p);
                }
                at = self.parent[p];
            }
            for &c in chain.iter().rev() {
                placed[c] = true;
                order.push(c);
            }
        }
        Ok(order)
    }

    /// The nearest ancestor of `node` that is in `is_joint`.
    pub fn joint_parent(&self, node: usize, is_joint: &[bool]) -> Option<usize> {
        let mut at = self.parent[node];
        while let Some(p) = at {
            if is_joint[p] {
                return Some(p);
            }
            at = self.parent[p];
        }
        None
    }
}
