//! Rebuilding four frames of a segment at once: the same arithmetic as
//! [`Model::frame_errors`], operation for operation (glam's quaternion and
//! vector formulas written out, no FMA), on four lanes, so that AVX2 does
//! four frames per instruction and every frame's error has the same bits
//! as when it is rebuilt alone.

use glam::{DQuat, DVec3};

use super::Workspace;
use super::model::Model;
use crate::clip::skeleton::Channel;

/// Frames rebuilt together.
pub(super) const LANES: usize = 4;

type Lanes = [f64; LANES];

/// Four quaternions, coordinate by coordinate.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Quats {
    x: Lanes,
    y: Lanes,
    z: Lanes,
    w: Lanes,
}

/// Four vectors, coordinate by coordinate.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Vecs {
    x: Lanes,
    y: Lanes,
    z: Lanes,
}

/// Applies `f` lane by lane.
#[inline(always)]
fn each(f: impl Fn(usize) -> f64) -> Lanes {
    [f(0), f(1), f(2), f(3)]
}

impl Quats {
    const IDENTITY: Quats = Quats {
        x: [0.0; LANES],
        y: [0.0; LANES],
        z: [0.0; LANES],
        w: [1.0; LANES],
    };

    fn set(&mut self, l: usize, q: DQuat) {
        (self.x[l], self.y[l], self.z[l], self.w[l]) = (q.x, q.y, q.z, q.w);
    }

    /// `self * rhs`, as `DQuat::mul_quat`.
    #[inline(always)]
    fn mul(&self, r: &Quats) -> Quats {
        let (a, b) = (self, r);
        Quats {
            x: each(|l| a.w[l] * b.x[l] + a.x[l] * b.w[l] + a.y[l] * b.z[l] - a.z[l] * b.y[l]),
            y: each(|l| a.w[l] * b.y[l] - a.x[l] * b.z[l] + a.y[l] * b.w[l] + a.z[l] * b.x[l]),
            z: each(|l| a.w[l] * b.z[l] + a.x[l] * b.y[l] - a.y[l] * b.x[l] + a.z[l] * b.w[l]),
            w: each(|l| a.w[l] * b.w[l] - a.x[l] * b.x[l] - a.y[l] * b.y[l] - a.z[l] * b.z[l]),
        }
    }

    /// `self * v`, as `DQuat::mul_vec3`.
    #[inline(always)]
    fn rotate(&self, v: &Vecs) -> Vecs {
        let q = self;
        let b2 = each(|l| (q.x[l] * q.x[l]) + (q.y[l] * q.y[l]) + (q.z[l] * q.z[l]));
        let scale = each(|l| q.w[l] * q.w[l] - b2[l]);
        let dot = each(|l| ((v.x[l] * q.x[l]) + (v.y[l] * q.y[l]) + (v.z[l] * q.z[l])) * 2.0);
        let w2 = each(|l| q.w[l] * 2.0);
        // b x v, as DVec3::cross.
        let cx = each(|l| q.y[l] * v.z[l] - v.y[l] * q.z[l]);
        let cy = each(|l| q.z[l] * v.x[l] - v.z[l] * q.x[l]);
        let cz = each(|l| q.x[l] * v.y[l] - v.x[l] * q.y[l]);
        Vecs {
            x: each(|l| v.x[l] * scale[l] + q.x[l] * dot[l] + cx[l] * w2[l]),
            y: each(|l| v.y[l] * scale[l] + q.y[l] * dot[l] + cy[l] * w2[l]),
            z: each(|l| v.z[l] * scale[l] + q.z[l] * dot[l] + cz[l] * w2[l]),
        }
    }

    /// `self` times the rotation about the channel's axis with half-angle
    /// sines `s` and cosines `c`, as the single-frame rebuild's one-axis turn.
    #[inline(always)]
    fn turn(&self, channel: Channel, s: &Lanes, c: &Lanes) -> Quats {
        let q = self;
        match channel {
            Channel::Xrotation => Quats {
                x: each(|l| q.x[l] * c[l] + q.w[l] * s[l]),
                y: each(|l| q.y[l] * c[l] + q.z[l] * s[l]),
                z: each(|l| q.z[l] * c[l] - q.y[l] * s[l]),
                w: each(|l| q.w[l] * c[l] - q.x[l] * s[l]),
            },
            Channel::Yrotation => Quats {
                x: each(|l| q.x[l] * c[l] - q.z[l] * s[l]),
                y: each(|l| q.y[l] * c[l] + q.w[l] * s[l]),
                z: each(|l| q.z[l] * c[l] + q.x[l] * s[l]),
                w: each(|l| q.w[l] * c[l] - q.y[l] * s[l]),
            },
            Channel::Zrotation => Quats {
                x: each(|l| q.x[l] * c[l] + q.y[l] * s[l]),
                y: each(|l| q.y[l] * c[l] - q.x[l] * s[l]),
                z: each(|l| q.z[l] * c[l] + q.w[l] * s[l]),
                w: each(|l| q.w[l] * c[l] - q.z[l] * s[l]),
            },
            _ => *q,
        }
    }
}

impl Vecs {
    #[inline(always)]
    fn add(&self, r: &Vecs) -> Vecs {
        Vecs {
            x: each(|l| self.x[l] + r.x[l]),
            y: each(|l| self.y[l] + r.y[l]),
            z: each(|l| self.z[l] + r.z[l]),
        }
    }

    /// Lane l's squared distance from `p`, as `DVec3::distance_squared`.
    #[inline(always)]
    fn distance_squared(&self, l: usize, p: DVec3) -> f64 {
        let (dx, dy, dz) = (self.x[l] - p.x, self.y[l] - p.y, self.z[l] - p.z);
        (dx * dx) + (dy * dy) + (dz * dz)
    }

    fn get(&self, l: usize) -> DVec3 {
        DVec3::new(self.x[l], self.y[l], self.z[l])
    }
}

/// The four-lane buffers of one thread.
#[derive(Debug, Default)]
pub(super) struct Batch {
    half: Vec<f64>,
    sines: Vec<f64>,
    cosines: Vec<f64>,
    rot: Vec<Quats>,
    pos: Vec<Vecs>,
    /// The End Sites' rebuilt points, in pose order.
    ends: Vec<Vecs>,
}

impl Model {
    /// Sum over the interior frames of i..j of the squared point distances, in frame order.
    pub(super) fn segment(&self, i: usize, j: usize, work: &mut Workspace) -> f64 {
        let len = j - i;
        if len < 2 {
            return 0.0;
        }
        if work.errors.len() < len + 1 {
            work.errors.resize(len + 1, 0.0);
        }
        for first in (1..len).step_by(LANES) {
            let group: [usize; LANES] = std::array::from_fn(|l| first + l);
            let count = (len - first).min(LANES);
            self.rebuild_batch(i, j, &group[..count], false, work);
        }
        work.errors[1..len].iter().sum()
    }

    /// Rebuilds the frames at `offsets` (one to four) of segment i..j
    /// together, writing each one's summed squared error to
    /// `w.errors[offset]` and, with `keep`, keeping its rebuilt points for
    /// the chord bounds ([`Model::keep_points`]): what
    /// [`Model::frame_error`] gives frame by frame, to the bit.
    pub(super) fn rebuild_batch(
        &self,
        i: usize,
        j: usize,
        offsets: &[usize],
        keep: bool,
        w: &mut Workspace,
    ) {
        debug_assert!(!offsets.is_empty() && offsets.len() <= LANES);
        #[cfg(target_arch = "x86_64")]
        if w.avx2 {
            // SAFETY: `avx2` is set only when the CPU was detected to support AVX2.
            unsafe { self.rebuild_batch_avx2(i, j, offsets, keep, w) };
            return;
        }
        self.rebuild_batch_lanes(i, j, offsets, keep, w);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn rebuild_batch_avx2(
        &self,
        i: usize,
        j: usize,
        offsets: &[usize],
        keep: bool,
        w: &mut Workspace,
    ) {
        self.rebuild_batch_lanes(i, j, offsets, keep, w);
    }

    #[inline(always)]
    fn rebuild_batch_lanes(
        &self,
        i: usize,
        j: usize,
        offsets: &[usize],
        keep: bool,
        w: &mut Workspace,
    ) {
        let joints = self.joints;
        // Lanes past the last offset repeat it.
        let lane_offset = each(|l| offsets[l.min(offsets.len() - 1)] as f64);
        let t = each(|l| lane_offset[l] / (j - i) as f64);
        let (fa, fb) = (self.motion.frame(i), self.motion.frame(j));
        let b = &mut w.batch;
        let count = self.euler.len();
        b.half.resize(count * LANES, 0.0);
        b.sines.resize(count * LANES, 0.0);
        b.cosines.resize(count * LANES, 0.0);
        for (half, &(col, _)) in b.half.chunks_exact_mut(LANES).zip(&self.euler) {
            for (h, tl) in half.iter_mut().zip(t) {
                *h = 0.5 * (fa[col] + tl * (fb[col] - fa[col])).to_radians();
            }
        }
        super::trig::sin_cos_many(&b.half, &mut b.sines, &mut b.cosines);
        b.rot.resize(joints, Quats::IDENTITY);
        b.pos.resize(joints, Vecs::default());
        b.ends.clear();
        let mut errors = [0.0; LANES];
        for (k, joint) in self.skeleton.joints.iter().enumerate() {
            let (ta, tb) = (
                self.translations[i * joints + k],
                self.translations[j * joints + k],
            );
            let local_pos = Vecs {
                x: each(|l| ta.x + (tb.x - ta.x) * t[l]),
                y: each(|l| ta.y + (tb.y - ta.y) * t[l]),
                z: each(|l| ta.z + (tb.z - ta.z) * t[l]),
            };
            let (first, last) = self.euler_joint[k];
            let local_rot = if first == usize::MAX {
                let (ra, rb) = (
                    self.rotations[i * joints + k],
                    self.rotations[j * joints + k],
                );
                let rb = if ra.dot(rb) < 0.0 { -rb } else { rb };
                let mut q = Quats::IDENTITY;
                for (l, &tl) in t.iter().enumerate() {
                    q.set(l, ra.slerp(rb, tl));
                }
                q
            } else {
                let mut q = Quats::IDENTITY;
                for e in first..last {
                    let at = e * LANES;
                    let s: &Lanes = b.sines[at..at + LANES].try_into().expect("four lanes");
                    let c: &Lanes = b.cosines[at..at + LANES].try_into().expect("four lanes");
                    q = q.turn(self.euler[e].1, s, c);
                }
                q
            };
            let (r, p) = match joint.parent {
                None => (local_rot, local_pos),
                Some(parent) => (
                    b.rot[parent].mul(&local_rot),
                    b.pos[parent].add(&b.rot[parent].rotate(&local_pos)),
                ),
            };
            b.rot[k] = r;
            b.pos[k] = p;
        }
        for &(k, e) in &self.end_sites {
            let offset = Vecs {
                x: [e.x; LANES],
                y: [e.y; LANES],
                z: [e.z; LANES],
            };
            b.ends.push(b.pos[k].add(&b.rot[k].rotate(&offset)));
        }
        // Summed in the order frame_errors sums: joints, then End Sites.
        // With `keep`, each point's squared errors are also added to
        // `w.point_errors` (for a bound known point by point).
        if keep && w.point_errors.len() < self.points {
            w.point_errors.resize(self.points, 0.0);
        }
        for (l, error) in errors.iter_mut().enumerate().take(offsets.len()) {
            let original = &self.poses[(i + offsets[l]) * self.points..];
            let mut total = 0.0;
            let points = b.pos.iter().chain(&b.ends);
            for (k, p) in points.enumerate() {
                let d = p.distance_squared(l, original[k]);
                total += d;
                if keep {
                    w.point_errors[k] += d;
                }
            }
            *error = total;
        }
        for (l, &offset) in offsets.iter().enumerate() {
            w.errors[offset] = errors[l];
            if !keep {
                continue;
            }
            let b = &w.batch;
            let points = b.pos.iter().chain(&b.ends).map(|v| v.get(l));
            self.keep_points(offset, points, &mut w.rebuilt);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::PositionCosts;
    use super::super::tests::clip;
    use crate::vocabulary::Interpolation;

    /// Every frame rebuilt in a batch has the error, and keeps the points,
    /// that rebuilding it alone gives, to the bit, with lerped and slerped
    /// rotations and batches of one to four frames.
    #[test]
    fn batches_rebuild_what_single_frames_do() {
        for name in ["wave.bvh", "six_channels.bvh"] {
            let clip = clip(name);
            let n = clip.motion.frames();
            for interp in [Interpolation::Linear, Interpolation::Slerp] {
                let costs = PositionCosts::new(&clip.motion, &clip.skeleton, interp, None);
                let model = &costs.model;
                let (mut one, mut many) = (model.workspace(), model.workspace());
                for (i, j) in [(0, n - 1), (3, 40), (10, 17), (20, 23)] {
                    let len = j - i;
                    one.errors.resize(len + 1, 0.0);
                    many.errors.resize(len + 1, 0.0);
                    let offsets: Vec<usize> = (1..len).collect();
                    for group in offsets.chunks(3).chain(offsets.chunks(4)) {
                        model.rebuild_batch(i, j, group, true, &mut many);
                        for &offset in group {
                            let e = model.frame_error(i, j, i + offset, &mut one);
                            model.keep_rebuilt(offset, &mut one);
                            assert_eq!(
                                e.to_bits(),
                                many.errors[offset].to_bits(),
                                "{name} {i}..{j} at {offset}"
                            );
                            let row = 3 * model.chord_width();
                            let at = offset * row..(offset + 1) * row;
                            assert_eq!(
                                one.rebuilt[at.clone()],
                                many.rebuilt[at],
                                "{name} {i}..{j} at {offset}"
                            );
                        }
                    }
                }
            }
        }
    }
}
