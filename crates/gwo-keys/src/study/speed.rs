//! Pose speed along a clip, the stretch where it is fastest, and how many of
//! each method's keys fall there (the paper's Figure 2: where PSO and GA put
//! keys on a fast kick).
//!
//! A frame's pose speed is the speed of its fastest point (joint or End
//! Site), a central difference in file units per frame, as the plots draw it.
//! The fastest stretch is the window of a third of the frames (rounded up)
//! whose summed pose speed is largest. Keys that follow the motion should be
//! denser there than elsewhere; how much denser, the exact optimum at the
//! same count says.

use crate::clip::Clip;
use crate::clip::kinematics::{self, Pose};
use crate::clip::prepare::{Preparation, Prepared};
use crate::error::{Error, Result};
use crate::study::compare::FileComparison;
pub use crate::study::compare::{FastStretch, KeysInStretch};

/// Per frame: the speed of the fastest point, file units per frame.
pub fn pose_speed(poses: &[Pose]) -> Vec<f64> {
    let n = poses.len();
    (0..n)
        .map(|f| {
            let (a, b) = (f.saturating_sub(1), (f + 1).min(n - 1));
            let frames = (b - a).max(1) as f64;
            poses[a]
                .iter()
                .zip(&poses[b])
                .map(|(p, q)| p.distance(*q))
                .fold(0.0, f64::max)
                / frames
        })
        .collect()
}

/// The first frame and the last of the `len`-frame window with the largest
/// summed `speed` (the earliest of equal ones); the whole clip when it is shorter.
pub fn fastest_window(speed: &[f64], len: usize) -> (usize, usize) {
    let n = speed.len();
    if n == 0 {
        return (0, 0);
    }
    let len = len.clamp(1, n);
    let mut sum: f64 = speed[..len].iter().sum();
    let (mut best, mut best_start) = (sum, 0);
    for start in 1..=n - len {
        sum += speed[start + len - 1] - speed[start - 1];
        if sum > best {
            (best, best_start) = (sum, start);
        }
    }
    (best_start, best_start + len - 1)
}

/// How many of `keys` lie in `first..=last`.
pub fn keys_within(keys: &[usize], first: usize, last: usize) -> usize {
    keys.iter()
        .filter(|&&k| (first..=last).contains(&k))
        .count()
}

/// Keys per frame in `first..=last` over keys per frame in the rest of the
/// `n` frames from `offset` (infinite with no key outside, 0 with no frame outside).
fn density_ratio(keys: &[usize], first: usize, last: usize, n: usize, offset: usize) -> f64 {
    let len = last + 1 - first;
    if len >= n {
        return 0.0;
    }
    let inside = keys_within(keys, first, last) as f64 / len as f64;
    let outside = keys_within(keys, offset, offset + n - 1) as f64 - inside * len as f64;
    let per_frame = outside / (n - len) as f64;
    if per_frame > 0.0 {
        inside / per_frame
    } else {
        f64::INFINITY
    }
}

/// The fastest third of `clip` (prepared as `prepare` says) and the keys
/// every method of `file` (its comparison) puts in it.
pub fn fastest_third(
    clip: &Clip,
    file: &FileComparison,
    prepare: &Preparation,
) -> Result<FastStretch> {
    let prepared = Prepared::new(clip, prepare)?;
    let poses: Vec<Pose> = prepared
        .clip
        .motion
        .rows()
        .map(|row| kinematics::pose(&prepared.clip.skeleton, row))
        .collect();
    let speed = pose_speed(&poses);
    let n = speed.len();
    if n == 0 {
        return Err(Error::Config(format!(
            "{}: no frames to compare",
            file.file
        )));
    }
    let (a, b) = fastest_window(&speed, n.div_ceil(3));
    let total: f64 = speed.iter().sum();
    let inside: f64 = speed[a..=b].iter().sum();
    let offset = prepared.span.start.0;
    let (first, last) = (a + offset, b + offset);
    let methods = file
        .methods
        .iter()
        .map(|m| {
            let runs = m.runs.len().max(1) as f64;
            let mean = |f: &dyn Fn(&[usize]) -> f64| {
                m.runs.iter().map(|r| f(&r.keyframes)).sum::<f64>() / runs
            };
            KeysInStretch {
                method: m.method.clone(),
                keys: mean(&|k| k.len() as f64),
                inside: mean(&|k| keys_within(k, first, last) as f64),
                share: mean(&|k| keys_within(k, first, last) as f64 / k.len().max(1) as f64),
                density_ratio: mean(&|k| density_ratio(k, first, last, n, offset)),
            }
        })
        .collect();
    Ok(FastStretch {
        file: file.file.clone(),
        first,
        last,
        frame_share: (b + 1 - a) as f64 / n.max(1) as f64,
        speed_share: if total > 0.0 { inside / total } else { 0.0 },
        methods,
        speed,
        offset,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn the_fastest_window_holds_the_burst() {
        let speed = [1.0, 1.0, 5.0, 6.0, 1.0, 1.0, 4.0, 1.0, 1.0];
        // 1 + 5 + 6 and 5 + 6 + 1 tie: the earliest wins.
        assert_eq!(fastest_window(&speed, 3), (1, 3));
        assert_eq!(fastest_window(&speed, 5), (2, 6));
        assert_eq!(fastest_window(&speed, 2), (2, 3));
        assert_eq!(fastest_window(&speed, 20), (0, 8));
        // Ties go to the earliest window.
        assert_eq!(fastest_window(&[1.0; 5], 2), (0, 1));
        assert_eq!(fastest_window(&[], 2), (0, 0));
    }

    #[test]
    fn keys_are_counted_with_both_ends_of_the_window() {
        let keys = [0, 3, 4, 7, 9, 12];
        assert_eq!(keys_within(&keys, 3, 9), 4);
        assert_eq!(keys_within(&keys, 5, 6), 0);
        assert_eq!(keys_within(&keys, 0, 12), 6);
    }

    #[test]
    fn density_inside_over_outside() {
        // Frames 0..10, stretch 2..=4: 2 keys in 3 frames against 2 keys in 7.
        let ratio = density_ratio(&[0, 2, 4, 9], 2, 4, 10, 0);
        assert!((ratio - (2.0 / 3.0) / (2.0 / 7.0)).abs() < 1e-12);
        // The same frames counted from file frame 5.
        assert_eq!(density_ratio(&[5, 7, 9, 14], 7, 9, 10, 5), ratio);
        assert_eq!(density_ratio(&[3], 2, 4, 10, 0), f64::INFINITY);
        assert_eq!(density_ratio(&[0, 9], 0, 9, 10, 0), 0.0);
    }

    #[test]
    fn speed_is_the_fastest_point_by_central_difference() {
        // Two points: one still, one moving 1, 1, then 4 units a frame.
        let xs = [0.0, 1.0, 2.0, 6.0];
        let poses: Vec<Pose> = xs
            .iter()
            .map(|&x| vec![DVec3::ZERO, DVec3::new(x, 0.0, 0.0)])
            .collect();
        assert_eq!(pose_speed(&poses), vec![1.0, 1.0, 2.5, 4.0]);
    }
}
