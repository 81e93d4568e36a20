//! Interpolation error of one segment between two keys, in O(channels).
//!
//! The paper's error (eq. 12) is a sum over frames of |F(n) - F'(n)|^2 where
//! F' interpolates linearly between consecutive keys, so it splits into a sum
//! over segments. For a segment from key `i` to key `j` (L = j - i, interior
//! frames n = i+1..j-1, t = (n-i)/L, A = F(i), B = F(j)) expanding the square
//! gives
//!
//! ```text
//! cost(i,j) = sum |F(n)|^2 - 2 [A.U + (B-A).W / L] + s2 (|A|^2 + |B|^2) + 2 (s1 - s2) A.B
//! U = sum F(n),  W = sum (n-i) F(n),  s1 = sum t = (L-1)/2,  s2 = sum t^2 = (L-1)(2L-1)/(6L)
//! ```
//!
//! and U, W and sum |F|^2 are differences of prefix sums of F, n*F and |F|^2.
//! Channels that never change are dropped (they add nothing to any segment),
//! and the rest are centred on their mean to keep the prefix sums small.

use crate::motion::Motion;

/// Prefix sums of a motion, answering `cost(i, j)` in O(channels).
#[derive(Debug, Clone)]
pub struct SegmentCosts {
    frames: usize,
    width: usize,
    /// Centred values of the varying channels, `frames x width`.
    centred: Vec<f64>,
    /// |F(n)|^2 of the centred values.
    norms: Vec<f64>,
    /// Prefix sums: row k holds sum_{n<k} F(n).
    sum: Vec<f64>,
    /// Prefix sums: row k holds sum_{n<k} n F(n).
    moment: Vec<f64>,
    /// Prefix sums of |F(n)|^2.
    sum_sq: Vec<f64>,
}

/// Four-wide accumulators let the compiler use SIMD without reassociating floats.
const LANES: usize = 4;

impl SegmentCosts {
    /// Precomputes prefix sums for `motion` (O(frames x channels)).
    pub fn new(motion: &Motion) -> Self {
        let frames = motion.frames();
        let varying: Vec<usize> = (0..motion.channels())
            .filter(|&c| {
                if frames == 0 {
                    return false;
                }
                let first = motion.frame(0)[c];
                motion.rows().any(|row| row[c] != first)
            })
            .collect();
        let mut mean = vec![0.0; varying.len()];
        for row in motion.rows() {
            for (m, &c) in mean.iter_mut().zip(&varying) {
                *m += row[c];
            }
        }
        for m in &mut mean {
            *m /= frames as f64;
        }
        // Pad the width to a multiple of LANES with zero channels.
        let width = varying.len().div_ceil(LANES) * LANES;
        let mut centred = vec![0.0; frames * width];
        for (n, row) in motion.rows().enumerate() {
            let out = &mut centred[n * width..n * width + varying.len()];
            for ((o, &c), m) in out.iter_mut().zip(&varying).zip(&mean) {
                *o = row[c] - m;
            }
        }
        let mut norms = Vec::with_capacity(frames);
        let mut sum = vec![0.0; (frames + 1) * width];
        let mut moment = vec![0.0; (frames + 1) * width];
        let mut sum_sq = vec![0.0; frames + 1];
        for n in 0..frames {
            let f = &centred[n * width..(n + 1) * width];
            let norm: f64 = f.iter().map(|v| v * v).sum();
            norms.push(norm);
            sum_sq[n + 1] = sum_sq[n] + norm;
            let (done, next) = sum.split_at_mut((n + 1) * width);
            let (done_m, next_m) = moment.split_at_mut((n + 1) * width);
            let prev = &done[n * width..];
            let prev_m = &done_m[n * width..];
            for k in 0..width {
                next[k] = prev[k] + f[k];
                next_m[k] = prev_m[k] + n as f64 * f[k];
            }
        }
        SegmentCosts {
            frames,
            width,
            centred,
            norms,
            sum,
            moment,
            sum_sq,
        }
    }

    /// Number of frames N.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Number of channels that vary over the clip (the ones that cost anything).
    pub fn varying_channels(&self) -> usize {
        self.width
    }

    /// Sum over the interior frames of `i..j` of the squared distance to the
    /// straight line from F(i) to F(j). Requires `i < j < frames`.
    #[inline]
    pub fn cost(&self, i: usize, j: usize) -> f64 {
        debug_assert!(i < j && j < self.frames);
        if j - i < 2 {
            return 0.0;
        }
        let w = self.width;
        let a = &self.centred[i * w..(i + 1) * w];
        let b = &self.centred[j * w..(j + 1) * w];
        let s_lo = &self.sum[(i + 1) * w..(i + 2) * w];
        let s_hi = &self.sum[j * w..(j + 1) * w];
        let m_lo = &self.moment[(i + 1) * w..(i + 2) * w];
        let m_hi = &self.moment[j * w..(j + 1) * w];
        let fi = i as f64;
        let mut au = [0.0; LANES];
        let mut dw = [0.0; LANES];
        let mut ab = [0.0; LANES];
        for k0 in (0..w).step_by(LANES) {
            for l in 0..LANES {
                let k = k0 + l;
                let u = s_hi[k] - s_lo[k];
                let wv = (m_hi[k] - m_lo[k]) - fi * u;
                au[l] += a[k] * u;
                dw[l] += (b[k] - a[k]) * wv;
                ab[l] += a[k] * b[k];
            }
        }
        let au: f64 = au.iter().sum();
        let dw: f64 = dw.iter().sum();
        let ab: f64 = ab.iter().sum();
        let len = (j - i) as f64;
        let s1 = (len - 1.0) / 2.0;
        let s2 = (len - 1.0) * (2.0 * len - 1.0) / (6.0 * len);
        let interior_sq = self.sum_sq[j] - self.sum_sq[i + 1];
        let fit = s2 * (self.norms[i] + self.norms[j]) + 2.0 * (s1 - s2) * ab;
        (interior_sq - 2.0 * (au + dw / len) + fit).max(0.0)
    }

    /// Sum of segment costs over consecutive keys (sorted, at least one).
    pub fn total(&self, keys: &[usize]) -> f64 {
        keys.windows(2).map(|w| self.cost(w[0], w[1])).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn direct(m: &Motion, i: usize, j: usize) -> f64 {
        let mut total = 0.0;
        for n in i + 1..j {
            let t = (n - i) as f64 / (j - i) as f64;
            for c in 0..m.channels() {
                let lerp = m.frame(i)[c] + t * (m.frame(j)[c] - m.frame(i)[c]);
                total += (m.frame(n)[c] - lerp).powi(2);
            }
        }
        total
    }

    #[test]
    fn matches_direct_sum_on_every_segment() {
        let frames = 23;
        let channels = 5;
        let values: Vec<f64> = (0..frames * channels)
            .map(|k| ((k * 37 % 101) as f64 - 50.0) * 0.3 + (k / channels) as f64)
            .collect();
        let m = Motion::from_rows(frames, channels, values);
        let costs = SegmentCosts::new(&m);
        for i in 0..frames {
            for j in i + 1..frames {
                let d = direct(&m, i, j);
                let p = costs.cost(i, j);
                assert!((d - p).abs() <= 1e-9 * d.max(1.0), "{i}..{j}: {d} vs {p}");
            }
        }
    }

    #[test]
    fn straight_lines_cost_nothing_and_constant_channels_are_dropped() {
        let m = Motion::from_rows(4, 2, vec![0.0, 7.0, 1.0, 7.0, 2.0, 7.0, 3.0, 7.0]);
        let costs = SegmentCosts::new(&m);
        assert!(costs.cost(0, 3) < 1e-12);
        assert_eq!(costs.varying_channels(), LANES);
    }
}
