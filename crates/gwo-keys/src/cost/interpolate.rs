//! Rebuilding every frame from the keys by per-channel linear interpolation
//! (the F' of eq. 12), and the error measured frame by frame.
//!
//! This is the direct O(frames x channels) route. The optimizers use the
//! prefix-sum form in [`crate::cost::segment`]; reports use this one, so the numbers
//! a user sees do not depend on the algebra that made the search fast.
//!
//! [`Interpolation::Slerp`] rebuilds rotations instead along the shorter arc
//! between the keys' joint quaternions (positions stay linear), and writes
//! them back as Euler angles in each joint's channel order, choosing among
//! equivalent angles the one nearest the linear interpolation.
//! [`Interpolation::Cubic`] draws every channel through its keys as a
//! Catmull-Rom curve ([`crate::cost::cubic`]).

use glam::{DQuat, EulerRot};

use crate::clip::kinematics::{self, Pose};
use crate::clip::motion::Motion;
use crate::clip::skeleton::{Channel, Skeleton};
use crate::vocabulary::{Interpolation, Metric};

/// Whether slerp applies to a joint: its rotation channels name all three
/// axes once. Other joints are interpolated linearly by both routes.
pub(crate) fn slerps(channels: &[Channel]) -> bool {
    euler_order(channels).is_some()
}

/// The Euler order of a joint whose rotation channels name all three axes once.
fn euler_order(channels: &[Channel]) -> Option<(EulerRot, [usize; 3])> {
    let rot: Vec<(usize, Channel)> = channels
        .iter()
        .copied()
        .enumerate()
        .filter(|(_, c)| c.is_rotation())
        .collect();
    if rot.len() != 3 {
        return None;
    }
    let axes: String = rot.iter().map(|(_, c)| &c.name()[..1]).collect();
    let order = match axes.as_str() {
        "XYZ" => EulerRot::XYZ,
        "XZY" => EulerRot::XZY,
        "YXZ" => EulerRot::YXZ,
        "YZX" => EulerRot::YZX,
        "ZXY" => EulerRot::ZXY,
        "ZYX" => EulerRot::ZYX,
        _ => return None,
    };
    Some((order, [rot[0].0, rot[1].0, rot[2].0]))
}

/// `keys` with every frame before the first and after the last a key too,
/// so a rebuild keeps those frames as they are (keys of a range, or of a
/// clip whose T-pose lead-in was left out).
pub fn spanning(keys: &[usize], frames: usize) -> Vec<usize> {
    let (first, last) = (keys[0], keys[keys.len() - 1]);
    (0..first)
        .chain(keys.iter().copied())
        .chain(last + 1..frames)
        .collect()
}

/// The full-length motion rebuilt from `keys` with `interp`. Key frames are
/// copied exactly. Slerp needs the skeleton; joints without three distinct
/// rotation axes are interpolated linearly.
pub fn reconstruct_with(
    motion: &Motion,
    skeleton: &Skeleton,
    keys: &[usize],
    interp: Interpolation,
) -> Motion {
    if interp == Interpolation::Cubic {
        return crate::cost::cubic::reconstruct(motion, keys);
    }
    let mut out = reconstruct(motion, keys);
    if interp == Interpolation::Linear {
        return out;
    }
    let channels = motion.channels();
    let mut values = out.values().to_vec();
    for joint in &skeleton.joints {
        let Some((order, slots)) = euler_order(&joint.channels) else {
            continue;
        };
        let cols = slots.map(|k| joint.first_column + k);
        let quat = |row: &[f64]| {
            let [a, b, c] = cols.map(|col| row[col].to_radians());
            DQuat::from_euler(order, a, b, c)
        };
        for pair in keys.windows(2) {
            let (i, j) = (pair[0], pair[1]);
            let (qa, qb) = (quat(motion.frame(i)), quat(motion.frame(j)));
            // Shorter arc: q and -q are the same rotation.
            let qb = if qa.dot(qb) < 0.0 { -qb } else { qb };
            for n in i + 1..j {
                let t = (n - i) as f64 / (j - i) as f64;
                let (a, b, c) = qa.slerp(qb, t).normalize().to_euler(order);
                for (col, angle) in cols.into_iter().zip([a, b, c]) {
                    let linear = values[n * channels + col];
                    let deg = angle.to_degrees();
                    values[n * channels + col] = deg + 360.0 * ((linear - deg) / 360.0).round();
                }
            }
        }
    }
    out = Motion::from_rows(motion.frames(), channels, values);
    out
}

/// Joint-position error of a rebuilt motion against the original, in file units.
#[derive(Debug, Clone, PartialEq)]
pub struct PositionError {
    /// sqrt of the mean over frames and points of the squared displacement.
    pub rmse: f64,
    /// Mean over frames of the summed squared displacement of all points.
    pub mean_sum_sq: f64,
    /// The largest single displacement.
    pub max: f64,
    /// Frame of the largest displacement.
    pub max_frame: usize,
    /// Point (joint or End Site) of the largest displacement.
    pub max_point: String,
}

/// The largest single-frame error of `rebuilt` against `motion`: the largest
/// joint displacement, or the channel error vector's length.
pub fn largest_frame_error(
    motion: &Motion,
    rebuilt: &Motion,
    skeleton: &Skeleton,
    metric: Metric,
) -> (f64, usize) {
    if metric == Metric::Positions {
        let e = position_error(motion, rebuilt, skeleton);
        return (e.max, e.max_frame);
    }
    let mut best = (0.0, 0);
    for (n, (a, b)) in motion.rows().zip(rebuilt.rows()).enumerate() {
        let e = a
            .iter()
            .zip(b)
            .map(|(x, y)| (x - y) * (x - y))
            .sum::<f64>()
            .sqrt();
        if e > best.0 {
            best = (e, n);
        }
    }
    best
}

/// Compares the world positions of every joint and End Site, frame by frame.
pub fn position_error(original: &Motion, rebuilt: &Motion, skeleton: &Skeleton) -> PositionError {
    let mut acc = PositionAccumulator::default();
    for (n, (a, b)) in original.rows().zip(rebuilt.rows()).enumerate() {
        acc.add(skeleton, n, a, b);
    }
    acc.finish(skeleton, original.frames())
}

/// [`position_error`] of the motion rebuilt from `keys` with `interp`. The
/// linear rebuild is streamed frame by frame, so no second full-length
/// motion is held (slerp rebuilds it first).
pub fn keyed_position_error(
    motion: &Motion,
    skeleton: &Skeleton,
    keys: &[usize],
    interp: Interpolation,
) -> PositionError {
    if interp != Interpolation::Linear {
        let rebuilt = reconstruct_with(motion, skeleton, keys, interp);
        return position_error(motion, &rebuilt, skeleton);
    }
    let mut acc = PositionAccumulator::default();
    for_each_interpolated(motion, keys, |n, row| {
        acc.add(skeleton, n, motion.frame(n), row)
    });
    acc.finish(skeleton, motion.frames())
}

/// Running sums of [`position_error`].
#[derive(Default)]
struct PositionAccumulator {
    total: f64,
    max: f64,
    max_frame: usize,
    max_point: usize,
    points: usize,
}

impl PositionAccumulator {
    fn add(&mut self, skeleton: &Skeleton, n: usize, original: &[f64], rebuilt: &[f64]) {
        let (pa, pb): (Pose, Pose) = (
            kinematics::pose(skeleton, original),
            kinematics::pose(skeleton, rebuilt),
        );
        self.points = pa.len();
        for (k, (x, y)) in pa.iter().zip(&pb).enumerate() {
            let d2 = x.distance_squared(*y);
            self.total += d2;
            if d2.sqrt() > self.max {
                (self.max, self.max_frame, self.max_point) = (d2.sqrt(), n, k);
            }
        }
    }

    fn finish(self, skeleton: &Skeleton, frames: usize) -> PositionError {
        let names = kinematics::point_names(skeleton);
        let frames = frames.max(1) as f64;
        PositionError {
            rmse: (self.total / (frames * self.points.max(1) as f64)).sqrt(),
            mean_sum_sq: self.total / frames,
            max: self.max,
            max_frame: self.max_frame,
            max_point: names.get(self.max_point).cloned().unwrap_or_default(),
        }
    }
}

/// The full-length motion interpolated from `keys` (sorted, first and last frame included).
pub fn reconstruct(motion: &Motion, keys: &[usize]) -> Motion {
    let channels = motion.channels();
    let mut values = Vec::with_capacity(motion.values().len());
    for_each_interpolated(motion, keys, |_, row| values.extend_from_slice(row));
    debug_assert_eq!(values.len(), motion.frames() * channels);
    Motion::from_rows(motion.frames(), channels, values)
}

/// Sum over all frames of |F(n) - F'(n)|^2, i.e. N * E.
pub fn squared_error(motion: &Motion, keys: &[usize]) -> f64 {
    let mut total = 0.0;
    for_each_interpolated(motion, keys, |n, row| {
        total += motion
            .frame(n)
            .iter()
            .zip(row)
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>();
    });
    total
}

/// The largest per-frame channel error |F(n) - F'(n)| and its frame.
pub fn largest_channel_error(motion: &Motion, keys: &[usize]) -> (f64, usize) {
    let (mut largest, mut at) = (0.0, 0);
    for_each_interpolated(motion, keys, |n, row| {
        let e: f64 = motion
            .frame(n)
            .iter()
            .zip(row)
            .map(|(a, b)| (a - b) * (a - b))
            .sum();
        if e > largest {
            (largest, at) = (e, n);
        }
    });
    (largest.sqrt(), at)
}

/// Calls `visit(n, F'(n))` for every frame in order.
fn for_each_interpolated(motion: &Motion, keys: &[usize], mut visit: impl FnMut(usize, &[f64])) {
    debug_assert!(keys.first() == Some(&0) && keys.last() == Some(&(motion.frames() - 1)));
    let mut row = vec![0.0; motion.channels()];
    visit(0, motion.frame(0));
    for pair in keys.windows(2) {
        let (i, j) = (pair[0], pair[1]);
        let (a, b) = (motion.frame(i), motion.frame(j));
        for n in i + 1..j {
            let t = (n - i) as f64 / (j - i) as f64;
            for ((r, &x), &y) in row.iter_mut().zip(a).zip(b) {
                *r = x + t * (y - x);
            }
            visit(n, &row);
        }
        visit(j, b);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_reproduced_and_gaps_are_lerped() {
        let m = Motion::from_rows(3, 1, vec![0.0, 5.0, 2.0]);
        let r = reconstruct(&m, &[0, 2]);
        assert_eq!(r.values(), &[0.0, 1.0, 2.0]);
        assert_eq!(squared_error(&m, &[0, 2]), 16.0);
        assert_eq!(squared_error(&m, &[0, 1, 2]), 0.0);
    }

    #[test]
    fn slerp_takes_the_short_way_round() {
        use crate::clip::skeleton::Joint;
        // One joint turning about Z from 170 to -170 degrees: the short way passes 180.
        let joint = Joint {
            name: "j".into(),
            parent: None,
            offset: [0.0; 3],
            channels: vec![Channel::Zrotation, Channel::Xrotation, Channel::Yrotation],
            first_column: 0,
            end_site: None,
            line: 0,
        };
        let s = Skeleton {
            joints: vec![joint],
        };
        let m = Motion::from_rows(3, 3, vec![170.0, 0.0, 0.0, 0.0, 0.0, 0.0, -170.0, 0.0, 0.0]);
        let lin = reconstruct_with(&m, &s, &[0, 2], Interpolation::Linear);
        assert_eq!(lin.frame(1)[0], 0.0);
        let sl = reconstruct_with(&m, &s, &[0, 2], Interpolation::Slerp);
        let z = sl.frame(1)[0];
        // 180 or -180 (the same rotation), chosen near the linear value 0 -> +-180.
        assert!((z.abs() - 180.0).abs() < 1e-9, "{z}");
        assert!(sl.frame(1)[1].abs() < 1e-9 && sl.frame(1)[2].abs() < 1e-9);
        // Keys are copied exactly.
        assert_eq!(sl.frame(0), m.frame(0));
        assert_eq!(sl.frame(2), m.frame(2));
    }

    #[test]
    fn single_frame_clip() {
        let m = Motion::from_rows(1, 2, vec![1.0, 2.0]);
        assert_eq!(reconstruct(&m, &[0]).values(), m.values());
        assert_eq!(squared_error(&m, &[0]), 0.0);
    }
}
