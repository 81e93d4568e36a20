//! The figure a viewer draws without any set-up: a stick mesh of one thin
//! box per bone, skinned to the skeleton.
//!
//! Every bone runs from a joint to a child joint or End Site. Its box is laid
//! out in the rest pose (OFFSETs, no rotation), and each of its vertices is
//! bound wholly to the bone's parent joint, so the box turns rigidly with
//! that joint. A clip with no bone of any length (a lone root) gets a small
//! cube at each joint instead, so there is always something to see.

use glam::DVec3;

/// The stick mesh's vertex data.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Sticks {
    /// Vertex positions in the rest pose, metres.
    pub positions: Vec<[f32; 3]>,
    /// Per vertex, the skin joint it follows.
    pub joints: Vec<u16>,
    /// Triangles, three vertex indices each, counter-clockwise seen from outside.
    pub indices: Vec<u32>,
}

/// The most skin joints a vertex can follow: glTF stores a vertex's joint
/// numbers (`JOINTS_0`) as unsigned bytes or shorts, so 0 to 65,535.
pub(crate) const MOST_JOINTS: usize = 1 << 16;

/// Boxes of half-width `half` (m) over `bones` (pairs of points of `rest`,
/// the rest-pose positions of the skin's joints); `None` when a box would
/// follow a joint numbered [`MOST_JOINTS`] or more.
pub(crate) fn sticks(rest: &[DVec3], bones: &[(usize, usize)], half: f64) -> Option<Sticks> {
    let mut mesh = Sticks {
        positions: Vec::new(),
        joints: Vec::new(),
        indices: Vec::new(),
    };
    let long = |&&(a, b): &&(usize, usize)| (rest[b] - rest[a]).length() > half * 1e-6;
    let mut any = false;
    for &(a, b) in bones.iter().filter(long) {
        add_box(&mut mesh, rest[a], rest[b], half, a)?;
        any = true;
    }
    if !any {
        for (j, &p) in rest.iter().enumerate() {
            add_box(&mut mesh, p - DVec3::Y * half, p + DVec3::Y * half, half, j)?;
        }
    }
    Some(mesh)
}

/// A box around the segment `a`-`b`, bound to `joint` (`None` when its
/// number does not fit `JOINTS_0`).
fn add_box(mesh: &mut Sticks, a: DVec3, b: DVec3, half: f64, joint: usize) -> Option<()> {
    let joint = u16::try_from(joint).ok()?;
    let along = (b - a).normalize();
    let u = along.any_orthonormal_vector();
    // (u, v, along) is right-handed, so the corners below run
    // counter-clockwise about `along`.
    let v = along.cross(u);
    let base = mesh.positions.len() as u32;
    for end in [a, b] {
        for (s, t) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            let p = end + (u * s + v * t) * half;
            mesh.positions.push(p.as_vec3().to_array());
            mesh.joints.push(joint);
        }
    }
    // The cap at `a` faces -along, the one at `b` faces +along.
    let mut faces = vec![[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7]];
    for k in 0..4 {
        let next = (k + 1) % 4;
        faces.push([k, next, next + 4]);
        faces.push([k, next + 4, k + 4]);
    }
    mesh.indices
        .extend(faces.iter().flatten().map(|&i| base + i as u32));
    Some(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn corner(m: &Sticks, i: u32) -> DVec3 {
        DVec3::from_array(m.positions[i as usize].map(f64::from))
    }

    #[test]
    fn each_bone_is_a_closed_box_facing_outwards() {
        let rest = [
            DVec3::ZERO,
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
        ];
        let m = sticks(&rest, &[(0, 1), (1, 2)], 0.05).unwrap();
        assert_eq!(m.positions.len(), 16);
        assert_eq!(m.indices.len(), 72);
        assert_eq!(&m.joints[..8], &[0; 8]);
        assert_eq!(&m.joints[8..], &[1; 8]);
        for (n, tri) in m.indices.chunks(3).enumerate() {
            let box_centre = (rest[n / 12] + rest[n / 12 + 1]) / 2.0;
            let (p, q, r) = (corner(&m, tri[0]), corner(&m, tri[1]), corner(&m, tri[2]));
            let normal = (q - p).cross(r - p);
            assert!(normal.length() > 0.0);
            let centre = (p + q + r) / 3.0;
            assert!(
                normal.dot(centre - box_centre) > 0.0,
                "triangle {n} faces inwards"
            );
        }
    }

    #[test]
    fn a_lone_root_gets_a_cube() {
        let m = sticks(&[DVec3::new(1.0, 2.0, 3.0)], &[], 0.1).unwrap();
        assert_eq!(m.positions.len(), 8);
        assert!(m.positions.iter().all(|p| (p[1] - 2.0).abs() < 0.1 + 1e-6));
    }

    #[test]
    fn joints_past_what_joints_0_holds_are_refused() {
        let rest: Vec<DVec3> = (0..MOST_JOINTS + 2)
            .map(|k| DVec3::new(0.0, k as f64, 0.0))
            .collect();
        // One bone, from joint j to the next point: its box follows joint j.
        let bound_to = |j: usize| sticks(&rest, &[(j, j + 1)], 0.1);
        assert_eq!(bound_to(MOST_JOINTS - 1).unwrap().joints, [u16::MAX; 8]);
        assert_eq!(bound_to(MOST_JOINTS), None);
        // A lone root's cubes follow every point, End Sites too.
        assert!(sticks(&vec![DVec3::ZERO; MOST_JOINTS], &[], 0.1).is_some());
        assert!(sticks(&vec![DVec3::ZERO; MOST_JOINTS + 1], &[], 0.1).is_none());
    }
}
