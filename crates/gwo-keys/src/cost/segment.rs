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
//!
//! The per-channel prefix sums are kept at even rows only: an odd row is the
//! even row before it plus one frame, the same addition that built it, so the
//! values are bit-identical and memory is two half-size arrays beside the
//! centred motion (what lets a 100,000-frame clip fit in 300 MB).

use crate::clip::motion::Motion;

/// Prefix sums of a motion, answering `cost(i, j)` in O(channels).
#[derive(Debug, Clone)]
pub struct SegmentCosts {
    frames: usize,
    width: usize,
    /// Centred values of the varying channels, `frames x width`.
    centred: Vec<f64>,
    /// |F(n)|^2 of the centred values.
    norms: Vec<f64>,
    /// Prefix sums at even rows: row r holds sum_{n<2r} F(n).
    sum: Vec<f64>,
    /// Prefix sums at even rows: row r holds sum_{n<2r} n F(n).
    moment: Vec<f64>,
    /// A row of zeros: the correction an even prefix row needs.
    zeros: Vec<f64>,
    /// Prefix sums of |F(n)|^2.
    sum_sq: Vec<f64>,
    /// The input columns kept (those that vary), and their means.
    varying: Vec<usize>,
    mean: Vec<f64>,
    /// Whether this CPU has AVX2 (same arithmetic, four lanes per instruction).
    avx2: bool,
    /// Longest allowed segment; longer ones cost infinity (`--max-gap`).
    gap: usize,
    /// cost(i, i + len) for len in 2..=SHORT, at `(len - 2) * frames + i`,
    /// summed frame by frame: dense key sets are mostly short segments, and
    /// short segments of smooth motion cost little, which is where the
    /// expanded prefix-sum form loses the most digits to cancellation.
    short: Vec<f64>,
}

/// Longest segment whose cost is tabulated.
const SHORT: usize = 8;

/// Eight accumulator lanes: SIMD without reassociating floats, and short dependency chains.
const LANES: usize = 8;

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
        let rows = frames / 2 + 1;
        let mut sum = vec![0.0; rows * width];
        let mut moment = vec![0.0; rows * width];
        let mut sum_sq = vec![0.0; frames + 1];
        // The running prefix row k (sum over n < k), kept at even k.
        let mut run = vec![0.0; width];
        let mut run_m = vec![0.0; width];
        for n in 0..frames {
            let f = &centred[n * width..(n + 1) * width];
            let norm: f64 = f.iter().map(|v| v * v).sum();
            norms.push(norm);
            sum_sq[n + 1] = sum_sq[n] + norm;
            for k in 0..width {
                run[k] += f[k];
                run_m[k] += n as f64 * f[k];
            }
            // Prefix row n + 1 is complete; keep it when even.
            let row = n + 1;
            if row.is_multiple_of(2) {
                let r = row / 2;
                sum[r * width..(r + 1) * width].copy_from_slice(&run);
                moment[r * width..(r + 1) * width].copy_from_slice(&run_m);
            }
        }
        SegmentCosts {
            frames,
            width,
            centred,
            norms,
            sum,
            moment,
            zeros: vec![0.0; width],
            sum_sq,
            varying,
            mean,
            avx2: crate::cpu::has_avx2(),
            short: Vec::new(),
            gap: usize::MAX,
        }
        .with_short_table()
    }

    fn with_short_table(mut self) -> Self {
        let n = self.frames;
        let mut short = vec![0.0; (SHORT - 1) * n];
        for len in 2..=SHORT {
            for i in 0..n.saturating_sub(len) {
                short[(len - 2) * n + i] = self.cost_direct(i, i + len);
            }
        }
        self.short = short;
        self
    }

    /// Number of frames N.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Forbids segments longer than `gap` frames (they cost infinity).
    pub fn with_max_gap(mut self, gap: usize) -> Self {
        self.gap = gap.max(1);
        self
    }

    /// Longest allowed segment (`usize::MAX`: no limit).
    pub fn max_gap(&self) -> usize {
        self.gap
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
        let len = j - i;
        if len < 2 {
            return 0.0;
        }
        if len > self.gap {
            return f64::INFINITY;
        }
        if len <= SHORT {
            return self.short[(len - 2) * self.frames + i];
        }
        self.cost_computed(i, j)
    }

    /// Prefix row k as (even sum row, even moment row, frame to add, its index):
    /// sum_{n<k} F(n) = sum + frame and sum_{n<k} n F(n) = moment + index * frame.
    #[inline(always)]
    fn prefix(&self, k: usize) -> (&[f64], &[f64], &[f64], f64) {
        let w = self.width;
        let r = k / 2;
        let (s, m) = (
            &self.sum[r * w..(r + 1) * w],
            &self.moment[r * w..(r + 1) * w],
        );
        if k.is_multiple_of(2) {
            (s, m, &self.zeros, 0.0)
        } else {
            (s, m, &self.centred[(k - 1) * w..k * w], (k - 1) as f64)
        }
    }

    #[inline]
    fn cost_computed(&self, i: usize, j: usize) -> f64 {
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: `avx2` is true only when the CPU was detected to support AVX2.
            return unsafe { self.cost_avx2(i, j) };
        }
        self.cost_portable(i, j)
    }

    /// [`Self::cost`] with AVX2 intrinsics: two four-lane accumulators per sum,
    /// the same operations in the same order as the portable path, so the
    /// results are bit-identical (no FMA).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn cost_avx2(&self, i: usize, j: usize) -> f64 {
        use std::arch::x86_64::*;
        debug_assert!(i < j && j < self.frames);
        if j - i < 2 {
            return 0.0;
        }
        let w = self.width;
        let a = self.centred[i * w..(i + 1) * w].as_ptr();
        let b = self.centred[j * w..(j + 1) * w].as_ptr();
        let (s_lo, m_lo, f_lo, n_lo) = self.prefix(i + 1);
        let (s_hi, m_hi, f_hi, n_hi) = self.prefix(j);
        let (s_lo, m_lo, f_lo) = (s_lo.as_ptr(), m_lo.as_ptr(), f_lo.as_ptr());
        let (s_hi, m_hi, f_hi) = (s_hi.as_ptr(), m_hi.as_ptr(), f_hi.as_ptr());
        // SAFETY: every pointer addresses `w` valid f64s (the slices above),
        // `w` is a multiple of LANES = 8, and unaligned loads are used.
        unsafe {
            let fi = _mm256_set1_pd(i as f64);
            let (nl, nh) = (_mm256_set1_pd(n_lo), _mm256_set1_pd(n_hi));
            // Prefix row: even row plus the odd row's frame (times its index).
            let row = |s: *const f64, m: *const f64, f: *const f64, n: __m256d, k: usize| {
                let fv = _mm256_loadu_pd(f.add(k));
                (
                    _mm256_add_pd(_mm256_loadu_pd(s.add(k)), fv),
                    _mm256_add_pd(_mm256_loadu_pd(m.add(k)), _mm256_mul_pd(n, fv)),
                )
            };
            let zero = _mm256_setzero_pd();
            let (mut au0, mut au1, mut dw0, mut dw1, mut ab0, mut ab1) =
                (zero, zero, zero, zero, zero, zero);
            let mut k = 0;
            while k < w {
                let half = |k: usize, au: &mut __m256d, dw: &mut __m256d, ab: &mut __m256d| {
                    let av = _mm256_loadu_pd(a.add(k));
                    let bv = _mm256_loadu_pd(b.add(k));
                    let (sh, mh) = row(s_hi, m_hi, f_hi, nh, k);
                    let (sl, ml) = row(s_lo, m_lo, f_lo, nl, k);
                    let u = _mm256_sub_pd(sh, sl);
                    let m = _mm256_sub_pd(mh, ml);
                    let wv = _mm256_sub_pd(m, _mm256_mul_pd(fi, u));
                    *au = _mm256_add_pd(*au, _mm256_mul_pd(av, u));
                    *dw = _mm256_add_pd(*dw, _mm256_mul_pd(_mm256_sub_pd(bv, av), wv));
                    *ab = _mm256_add_pd(*ab, _mm256_mul_pd(av, bv));
                };
                half(k, &mut au0, &mut dw0, &mut ab0);
                half(k + 4, &mut au1, &mut dw1, &mut ab1);
                k += LANES;
            }
            let lanes = |lo: __m256d, hi: __m256d| {
                let mut out = [0.0; LANES];
                _mm256_storeu_pd(out.as_mut_ptr(), lo);
                _mm256_storeu_pd(out.as_mut_ptr().add(4), hi);
                out
            };
            self.finish(i, j, lanes(au0, au1), lanes(dw0, dw1), lanes(ab0, ab1))
        }
    }

    #[inline(always)]
    fn cost_portable(&self, i: usize, j: usize) -> f64 {
        debug_assert!(i < j && j < self.frames);
        if j - i < 2 {
            return 0.0;
        }
        let w = self.width;
        let a = &self.centred[i * w..(i + 1) * w];
        let b = &self.centred[j * w..(j + 1) * w];
        let (s_lo, m_lo, f_lo, n_lo) = self.prefix(i + 1);
        let (s_hi, m_hi, f_hi, n_hi) = self.prefix(j);
        let fi = i as f64;
        let mut au = [0.0; LANES];
        let mut dw = [0.0; LANES];
        let mut ab = [0.0; LANES];
        for k in (0..w).step_by(LANES) {
            let a = &a[k..k + LANES];
            let b = &b[k..k + LANES];
            for l in 0..LANES {
                let c = k + l;
                let u = (s_hi[c] + f_hi[c]) - (s_lo[c] + f_lo[c]);
                let wv = ((m_hi[c] + n_hi * f_hi[c]) - (m_lo[c] + n_lo * f_lo[c])) - fi * u;
                au[l] += a[l] * u;
                dw[l] += (b[l] - a[l]) * wv;
                ab[l] += a[l] * b[l];
            }
        }
        self.finish(i, j, au, dw, ab)
    }

    /// Combines the per-lane dot products into the segment cost.
    #[inline(always)]
    fn finish(
        &self,
        i: usize,
        j: usize,
        au: [f64; LANES],
        dw: [f64; LANES],
        ab: [f64; LANES],
    ) -> f64 {
        let total = |x: [f64; LANES]| x.iter().fold(0.0, |s, v| s + v);
        let (au, dw, ab) = (total(au), total(dw), total(ab));
        let len = (j - i) as f64;
        let s1 = (len - 1.0) / 2.0;
        let s2 = (len - 1.0) * (2.0 * len - 1.0) / (6.0 * len);
        let interior_sq = self.sum_sq[j] - self.sum_sq[i + 1];
        let fit = s2 * (self.norms[i] + self.norms[j]) + 2.0 * (s1 - s2) * ab;
        (interior_sq - 2.0 * (au + dw / len) + fit).max(0.0)
    }

    /// |F(n) - F'(n)|^2 for frame n rebuilt between keys i and j, O(channels).
    pub fn frame_error(&self, i: usize, j: usize, n: usize) -> f64 {
        let w = self.width;
        let a = &self.centred[i * w..(i + 1) * w];
        let b = &self.centred[j * w..(j + 1) * w];
        let f = &self.centred[n * w..(n + 1) * w];
        let t = (n - i) as f64 / (j - i) as f64;
        f.iter()
            .zip(a.iter().zip(b))
            .map(|(&v, (&x, &y))| {
                let d = v - (x + t * (y - x));
                d * d
            })
            .sum()
    }

    /// Width of a centred row (the varying channels, padded).
    pub fn width(&self) -> usize {
        self.width
    }

    /// `row` (all channels, as the motion has them) in the table's centred
    /// coordinates, written to `out` (of [`Self::width`]): constant channels
    /// are left out, so a cost against it can only be lower.
    pub fn centre(&self, row: &[f64], out: &mut [f64]) {
        out.fill(0.0);
        for ((o, &c), m) in out.iter_mut().zip(&self.varying).zip(&self.mean) {
            *o = row[c] - m;
        }
    }

    /// Row i + t (j - i) of the straight line from F(i) to F(j), centred, written to `out`.
    pub fn lerp_centred(&self, i: usize, j: usize, t: f64, out: &mut [f64]) {
        let w = self.width;
        let (a, b) = (
            &self.centred[i * w..(i + 1) * w],
            &self.centred[j * w..(j + 1) * w],
        );
        for ((o, &x), &y) in out.iter_mut().zip(a).zip(b) {
            *o = x + t * (y - x);
        }
    }

    /// Sum over the interior frames of i..j of the squared distance from
    /// F(n) to the straight line from `a` to `b` (centred rows, as
    /// [`Self::centre`] writes them): the cost of i..j against endpoints
    /// other than the frames' own. O(channels), from the prefix sums.
    pub fn cost_against(&self, i: usize, j: usize, a: &[f64], b: &[f64]) -> f64 {
        if j - i < 2 {
            return 0.0;
        }
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: `avx2` is true only when the CPU was detected to support AVX2.
            return unsafe { self.cost_against_avx2(i, j, a, b) };
        }
        self.cost_against_lanes(i, j, a, b)
    }

    /// [`Self::cost_against`] compiled for AVX2: the same operations, so the
    /// same bits.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn cost_against_avx2(&self, i: usize, j: usize, a: &[f64], b: &[f64]) -> f64 {
        self.cost_against_lanes(i, j, a, b)
    }

    #[inline(always)]
    fn cost_against_lanes(&self, i: usize, j: usize, a: &[f64], b: &[f64]) -> f64 {
        let (s_lo, m_lo, f_lo, n_lo) = self.prefix(i + 1);
        let (s_hi, m_hi, f_hi, n_hi) = self.prefix(j);
        let fi = i as f64;
        let mut au = [0.0; LANES];
        let mut dw = [0.0; LANES];
        let mut ab = [0.0; LANES];
        let mut aa = [0.0; LANES];
        let mut bb = [0.0; LANES];
        for k in (0..self.width).step_by(LANES) {
            for l in 0..LANES {
                let c = k + l;
                let u = (s_hi[c] + f_hi[c]) - (s_lo[c] + f_lo[c]);
                let wv = ((m_hi[c] + n_hi * f_hi[c]) - (m_lo[c] + n_lo * f_lo[c])) - fi * u;
                au[l] += a[c] * u;
                dw[l] += (b[c] - a[c]) * wv;
                ab[l] += a[c] * b[c];
                aa[l] += a[c] * a[c];
                bb[l] += b[c] * b[c];
            }
        }
        let total = |x: [f64; LANES]| x.iter().fold(0.0, |s, v| s + v);
        let (au, dw, ab, aa, bb) = (total(au), total(dw), total(ab), total(aa), total(bb));
        let len = (j - i) as f64;
        let s1 = (len - 1.0) / 2.0;
        let s2 = (len - 1.0) * (2.0 * len - 1.0) / (6.0 * len);
        let interior_sq = self.sum_sq[j] - self.sum_sq[i + 1];
        // sum |a + t (b - a)|^2 = (L-1)|a|^2 + 2 s1 a.(b - a) + s2 |b - a|^2
        let line = (len - 1.0) * aa + 2.0 * s1 * (ab - aa) + s2 * (aa - 2.0 * ab + bb);
        (interior_sq - 2.0 * (au + dw / len) + line).max(0.0)
    }

    /// Sum of |F(n)|^2 (centred) over frames i..=j: the scale of the
    /// rounding in a segment's cost.
    pub fn interior_energy(&self, i: usize, j: usize) -> f64 {
        self.sum_sq[j + 1] - self.sum_sq[i]
    }

    /// The largest magnitude of a centred value: the scale of rounding.
    pub fn largest_value(&self) -> f64 {
        self.centred.iter().fold(0.0f64, |m, v| m.max(v.abs()))
    }

    /// The segment cost summed frame by frame, O((j - i) x channels).
    fn cost_direct(&self, i: usize, j: usize) -> f64 {
        let w = self.width;
        let a = &self.centred[i * w..(i + 1) * w];
        let b = &self.centred[j * w..(j + 1) * w];
        let len = (j - i) as f64;
        let mut total = 0.0;
        for n in i + 1..j {
            let t = (n - i) as f64 / len;
            let f = &self.centred[n * w..(n + 1) * w];
            for ((&fv, &av), &bv) in f.iter().zip(a).zip(b) {
                let d = fv - (av + t * (bv - av));
                total += d * d;
            }
        }
        total
    }

    /// Mean over frames of |F(n) - mean F|^2: the clip's total variance.
    pub fn variance(&self) -> f64 {
        if self.frames == 0 {
            0.0
        } else {
            self.sum_sq[self.frames] / self.frames as f64
        }
    }
}

/// The interior offsets 1..len of a segment, the middle first, then the
/// quarters, and so on.
pub fn coarse_to_fine(len: usize) -> impl Iterator<Item = usize> {
    let top = len.next_power_of_two() / 2;
    std::iter::successors((top > 0).then_some(top), |&s| (s > 1).then_some(s / 2)).flat_map(
        move |stride| {
            let step = if stride == top { stride } else { 2 * stride };
            (stride..len).step_by(step.max(1))
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coarse_to_fine_visits_every_interior_offset_once() {
        for len in 0..40 {
            let mut seen: Vec<usize> = coarse_to_fine(len).collect();
            if len >= 2 {
                assert_eq!(seen[0], len.next_power_of_two() / 2, "{len}");
            }
            seen.sort_unstable();
            assert_eq!(seen, (1..len).collect::<Vec<_>>(), "{len}");
        }
    }

    #[test]
    fn costs_against_other_endpoints_match_direct_sums() {
        let values: Vec<f64> = (0..60)
            .map(|k| ((k * 7 % 11) as f64).sin() * 3.0 + k as f64 * 0.1)
            .collect();
        let m = Motion::from_rows(20, 3, values);
        let table = SegmentCosts::new(&m);
        let (mut a, mut b) = (vec![0.0; table.width()], vec![0.0; table.width()]);
        for (i, j) in [(0, 19), (3, 9), (5, 7), (2, 17)] {
            // Against the frames' own ends it is the cost.
            table.centre(m.frame(i), &mut a);
            table.centre(m.frame(j), &mut b);
            let own = table.cost_against(i, j, &a, &b);
            assert!(
                (own - table.cost(i, j)).abs() <= 1e-9 * (1.0 + own),
                "{i}..{j}"
            );
            // Against other ends: the direct sum.
            let (pa, pb) = ([1.0, -2.0, 0.5], [0.0, 3.0, -1.0]);
            table.centre(&pa, &mut a);
            table.centre(&pb, &mut b);
            let direct: f64 = (i + 1..j)
                .map(|n| {
                    let t = (n - i) as f64 / (j - i) as f64;
                    (0..3)
                        .map(|c| {
                            let d = m.frame(n)[c] - (pa[c] + t * (pb[c] - pa[c]));
                            d * d
                        })
                        .sum::<f64>()
                })
                .sum();
            let got = table.cost_against(i, j, &a, &b);
            assert!(
                (got - direct).abs() <= 1e-9 * (1.0 + direct),
                "{i}..{j}: {got} vs {direct}"
            );
        }
    }

    #[test]
    fn simd_and_portable_paths_agree_bit_for_bit() {
        let frames = 40;
        let channels = 13;
        let values: Vec<f64> = (0..frames * channels)
            .map(|k| ((k * 7919 % 1009) as f64).sqrt() * 3.1 - (k % 17) as f64)
            .collect();
        let costs = SegmentCosts::new(&Motion::from_rows(frames, channels, values));
        for i in 0..frames {
            for j in i + 1..frames {
                assert_eq!(
                    costs.cost_computed(i, j).to_bits(),
                    costs.cost_portable(i, j).to_bits()
                );
            }
        }
    }

    #[test]
    fn odd_prefix_rows_are_rebuilt_bit_for_bit() {
        let (frames, channels) = (21, 9);
        let values: Vec<f64> = (0..frames * channels)
            .map(|k| ((k * 131 % 97) as f64).ln_1p() * 1.7 - (k % 11) as f64 * 0.3)
            .collect();
        let costs = SegmentCosts::new(&Motion::from_rows(frames, channels, values));
        let w = costs.width;
        let (mut run, mut run_m) = (vec![0.0f64; w], vec![0.0f64; w]);
        for k in 0..=frames {
            let (s, m, f, n) = costs.prefix(k);
            for c in 0..w {
                assert_eq!((s[c] + f[c]).to_bits(), run[c].to_bits(), "sum row {k}");
                assert_eq!(
                    (m[c] + n * f[c]).to_bits(),
                    run_m[c].to_bits(),
                    "moment row {k}"
                );
            }
            if k < frames {
                for c in 0..w {
                    run[c] += costs.centred[k * w + c];
                    run_m[c] += k as f64 * costs.centred[k * w + c];
                }
            }
        }
    }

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
