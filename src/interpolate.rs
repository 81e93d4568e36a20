//! Rebuilding every frame from the keys by per-channel linear interpolation
//! (the F' of eq. 12), and the error measured frame by frame.
//!
//! This is the direct O(frames x channels) route. The optimizers use the
//! prefix-sum form in [`crate::segment`]; reports use this one, so the numbers
//! a user sees do not depend on the algebra that made the search fast.

use crate::motion::Motion;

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
    fn single_frame_clip() {
        let m = Motion::from_rows(1, 2, vec![1.0, 2.0]);
        assert_eq!(reconstruct(&m, &[0]).values(), m.values());
        assert_eq!(squared_error(&m, &[0]), 0.0);
    }
}
