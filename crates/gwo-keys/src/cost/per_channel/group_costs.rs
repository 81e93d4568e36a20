//! Straight-line costs of one group of channels sharing a key set, from
//! prefix sums: the summed weighted squared distance of the frames between
//! two keys from the chord between them, and lower bounds on it (the
//! least-squares residual of the best line through the frames, free or
//! through one of the keys), which let the shortest path stop scanning early
//! and stay exact.

use crate::clip::motion::Motion;

/// The straight-line costs of a group of channels.
///
/// Stored frame-major, so that one segment's sums for every channel of the
/// group sit together: `sums[n * width + c]` holds channel `c`'s Σx, Σx²
/// and Σn·x over frames `0..n`, and `values[n * width + c]` its value at
/// frame `n`, centred on the channel's mean.
#[derive(Debug, Clone)]
pub struct LineCosts {
    columns: Vec<usize>,
    weights: Vec<f64>,
    frames: usize,
    sums: Vec<[f64; 3]>,
    values: Vec<f64>,
    /// A margin for rounding in the sums, taken off every bound: a
    /// millionth of a millionth of the group's weighted energy.
    slack: f64,
}

impl LineCosts {
    /// Costs of `columns` of `motion`, each weighted.
    pub fn new(motion: &Motion, columns: &[usize], weights: &[f64]) -> LineCosts {
        let width = columns.len();
        let frames = motion.frames();
        let means: Vec<f64> = columns
            .iter()
            .map(|&c| motion.rows().map(|r| r[c]).sum::<f64>() / frames.max(1) as f64)
            .collect();
        let mut values = Vec::with_capacity(frames * width);
        for row in motion.rows() {
            values.extend(columns.iter().zip(&means).map(|(&c, m)| row[c] - m));
        }
        let mut sums = Vec::with_capacity((frames + 1) * width);
        sums.extend(std::iter::repeat_n([0.0; 3], width));
        for n in 0..frames {
            for c in 0..width {
                let [x, xx, nx] = sums[n * width + c];
                let v = values[n * width + c];
                sums.push([x + v, xx + v * v, nx + n as f64 * v]);
            }
        }
        let energy: f64 = (0..width)
            .map(|c| weights[c] * sums[frames * width + c][1])
            .sum();
        LineCosts {
            columns: columns.to_vec(),
            weights: weights.to_vec(),
            frames,
            sums,
            values,
            slack: energy * 1e-12,
        }
    }

    /// Frames.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// The columns of the group.
    pub fn columns(&self) -> &[usize] {
        &self.columns
    }

    /// Channel `c`'s (Σx, Σx², Σ u·x) over frames `lo..hi`, with u = n - origin.
    #[inline]
    fn over(&self, c: usize, lo: usize, hi: usize, origin: f64) -> (f64, f64, f64) {
        let width = self.columns.len();
        let [x0, xx0, nx0] = self.sums[lo * width + c];
        let [x1, xx1, nx1] = self.sums[hi * width + c];
        let sx = x1 - x0;
        (sx, xx1 - xx0, (nx1 - nx0) - origin * sx)
    }

    /// The weighted squared error of frames strictly between keys `i < j`
    /// rebuilt by the chord.
    #[inline]
    pub fn cost(&self, i: usize, j: usize) -> f64 {
        if j <= i + 1 {
            return 0.0;
        }
        let width = self.columns.len();
        let len = (j - i) as f64;
        let m = (j - i - 1) as f64;
        // Σu and Σu² for u = 1..len-1.
        let su = m * len / 2.0;
        let suu = m * len * (2.0 * len - 1.0) / 6.0;
        let mut total = 0.0;
        for (c, &w) in self.weights.iter().enumerate() {
            let (sx, sxx, sux) = self.over(c, i + 1, j, i as f64);
            let (a, b) = (self.values[i * width + c], self.values[j * width + c]);
            total += w * chord_error(sx, sxx, sux, a, b, len, m, su, suu).max(0.0);
        }
        total
    }

    /// Channels in the group.
    #[inline]
    pub fn width(&self) -> usize {
        self.columns.len()
    }

    /// One segment `i < j` at once, its sums shared: its [`Self::cost`]
    /// (computed exactly as `cost` computes it), and two lower bounds on the
    /// error of any line through the interior frames that passes through a
    /// point: the least squares residual of the lines through the key at
    /// `i`, and of the lines through the key at `j`. `width` is the group's;
    /// the shortest path passes it as a constant so that the loop over
    /// channels is unrolled.
    #[inline(always)]
    pub fn segment(&self, spans: &Spans, i: usize, j: usize, width: usize) -> Segment {
        debug_assert_eq!(width, self.columns.len());
        if j <= i + 3 {
            return Segment {
                cost: self.cost(i, j),
                from_i: 0.0,
                to_j: 0.0,
            };
        }
        let Span {
            len,
            m,
            su,
            suu,
            per_uu,
            per_tt,
        } = spans.of(j - i);
        let lo = &self.sums[(i + 1) * width..(i + 2) * width];
        let hi = &self.sums[j * width..(j + 1) * width];
        let at_i = &self.values[i * width..(i + 1) * width];
        let at_j = &self.values[j * width..(j + 1) * width];
        let weights = &self.weights[..width];
        let origin = i as f64;
        let (mut cost, mut from_i, mut to_j) = (0.0, 0.0, 0.0);
        for c in 0..width {
            let [x0, xx0, nx0] = lo[c];
            let [x1, xx1, nx1] = hi[c];
            let sx = x1 - x0;
            let (sxx, sux) = (xx1 - xx0, (nx1 - nx0) - origin * sx);
            let (a, b, w) = (at_i[c], at_j[c], weights[c]);
            cost += w * chord_error(sx, sxx, sux, a, b, len, m, su, suu).max(0.0);
            // About the key at i: y = x - a against u.
            let yy = sxx - 2.0 * a * sx + m * a * a;
            let uy = sux - a * su;
            from_i += w * (yy - uy * uy * per_uu).max(0.0);
            // About the key at j: y = x - b against t = u - len.
            let yy = sxx - 2.0 * b * sx + m * b * b;
            let ty = sux - b * su - len * sx + len * m * b;
            to_j += w * (yy - ty * ty * per_tt).max(0.0);
        }
        Segment {
            cost,
            from_i: self.safe(from_i),
            to_j: self.safe(to_j),
        }
    }

    /// A residual made safely lower than its true value despite rounding.
    #[inline]
    fn safe(&self, r: f64) -> f64 {
        (r * (1.0 - 1e-9) - self.slack).max(0.0)
    }

    /// A lower bound on [`Self::cost`] that never decreases as `i` moves
    /// left: the residual of the best-fit line through the interior frames,
    /// which no chord can beat and which more frames can only raise.
    #[inline]
    pub fn bound(&self, i: usize, j: usize) -> f64 {
        self.residual(i + 1, j)
    }

    /// The weighted residual of the best-fit line (least squares, one per
    /// channel) through frames `lo..hi`, less a margin for rounding. It is
    /// at most the error of any line through those frames, and it is
    /// superadditive: the residual over a run of frames is at least the sum
    /// of the residuals over its parts, since the whole run's line is a line
    /// for each part. Fewer than three frames give 0.
    #[inline]
    pub fn residual(&self, lo: usize, hi: usize) -> f64 {
        if hi < lo + 3 {
            return 0.0;
        }
        let m = (hi - lo) as f64;
        // Σu and Σu² for u = 1..=m, centred below.
        let su = m * (m + 1.0) / 2.0;
        let suu = m * (m + 1.0) * (2.0 * m + 1.0) / 6.0;
        let per_m = 1.0 / m;
        let per_var_u = 1.0 / (suu - su * su * per_m);
        let mut total = 0.0;
        for (c, &w) in self.weights.iter().enumerate() {
            let (sx, sxx, sux) = self.over(c, lo, hi, lo as f64 - 1.0);
            let var_x = sxx - sx * sx * per_m;
            let cov = sux - su * sx * per_m;
            let r = var_x - cov * cov * per_var_u;
            total += w * r.max(0.0);
        }
        // Rounding in the sums can put the residual a hair above the
        // chord's; keep the bound safely below.
        self.safe(total)
    }

    /// The weighted squared error of every frame, one line per pair of consecutive `keys`.
    pub fn total(&self, keys: &[usize]) -> f64 {
        keys.windows(2).map(|w| self.cost(w[0], w[1])).sum()
    }
}

/// One channel's squared distance from the chord `a..b` over a segment's
/// `m = len - 1` interior frames, Σ (x - a - slope u)², from its sums Σx,
/// Σx² and Σux and those of u (`su`, `suu`): the one formula of
/// [`LineCosts::cost`] and [`LineCosts::segment`], so that both give the
/// same bits.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn chord_error(
    sx: f64,
    sxx: f64,
    sux: f64,
    a: f64,
    b: f64,
    len: f64,
    m: f64,
    su: f64,
    suu: f64,
) -> f64 {
    let slope = (b - a) / len;
    sxx - 2.0 * a * sx - 2.0 * slope * sux + m * a * a + 2.0 * a * slope * su + slope * slope * suu
}

/// One segment's cost and bounds: [`LineCosts::segment`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// The chord's weighted squared error over the interior.
    pub cost: f64,
    /// At most the error of any line through the key at `i`.
    pub from_i: f64,
    /// At most the error of any line through the key at `j`.
    pub to_j: f64,
}

/// The sums over `u = 1..len` of a segment `len` frames long, which every
/// group's costs of that length share: `Σu`, `Σu²` as [`LineCosts::cost`]
/// computes them, and the reciprocals its bounds need (`1/Σu²` about the
/// first key, `1/Σ(u - len)²` about the last).
#[derive(Debug, Clone, Copy, Default)]
pub struct Span {
    len: f64,
    m: f64,
    su: f64,
    suu: f64,
    per_uu: f64,
    per_tt: f64,
}

/// [`Span`]s of every segment length up to a clip's.
#[derive(Debug, Clone)]
pub struct Spans(Vec<Span>);

impl Spans {
    /// Spans of lengths `0..frames`.
    pub fn new(frames: usize) -> Spans {
        Spans(
            (0..frames)
                .map(|l| {
                    let len = l as f64;
                    let m = len - 1.0;
                    let su = m * len / 2.0;
                    let suu = m * len * (2.0 * len - 1.0) / 6.0;
                    Span {
                        len,
                        m,
                        su,
                        suu,
                        per_uu: 1.0 / suu,
                        per_tt: 1.0 / (suu - 2.0 * len * su + m * len * len),
                    }
                })
                .collect(),
        )
    }

    #[inline]
    fn of(&self, len: usize) -> Span {
        self.0[len]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn motion() -> Motion {
        let frames = 60;
        let values = (0..frames)
            .flat_map(|n| {
                let t = n as f64;
                [(t * 0.2).sin() * 40.0 + 100.0, t * t * 0.01 - 3.0]
            })
            .collect();
        Motion::from_rows(frames, 2, values)
    }

    #[test]
    fn the_cost_is_the_chord_s_error_frame_by_frame() {
        let m = motion();
        let lines = LineCosts::new(&m, &[0, 1], &[2.0, 0.5]);
        for (i, j) in [(0, 59), (3, 17), (10, 12), (20, 21), (5, 40)] {
            let mut naive = 0.0;
            for n in i + 1..j {
                let t = (n - i) as f64 / (j - i) as f64;
                for (c, w) in [(0, 2.0), (1, 0.5)] {
                    let (a, b) = (m.frame(i)[c], m.frame(j)[c]);
                    naive += w * (m.frame(n)[c] - (a + t * (b - a))).powi(2);
                }
            }
            let ours = lines.cost(i, j);
            assert!(
                (ours - naive).abs() <= 1e-9 * naive.max(1.0),
                "{i}..{j}: {ours} vs {naive}"
            );
        }
    }

    #[test]
    fn the_bound_is_below_the_cost_and_grows_leftwards() {
        let m = motion();
        let lines = LineCosts::new(&m, &[0, 1], &[1.0, 3.0]);
        for j in [20usize, 45, 59] {
            let mut last = 0.0f64;
            for i in (0..j).rev() {
                let b = lines.bound(i, j);
                assert!(b <= lines.cost(i, j) + 1e-9, "{i}..{j}");
                assert!(b >= last - 1e-9 * last.max(1.0), "{i}..{j}: {b} < {last}");
                last = b;
            }
        }
    }

    #[test]
    fn a_segment_s_cost_is_the_cost_and_its_bounds_are_below_it() {
        let m = motion();
        let lines = LineCosts::new(&m, &[0, 1], &[1.5, 0.7]);
        let spans = Spans::new(m.frames());
        for j in [4usize, 20, 45, 59] {
            for i in 0..j {
                let s = lines.segment(&spans, i, j, 2);
                assert_eq!(s.cost.to_bits(), lines.cost(i, j).to_bits(), "{i}..{j}");
                assert!(s.from_i <= s.cost && s.to_j <= s.cost, "{i}..{j}: {s:?}");
                assert!(lines.bound(i, j) <= s.cost, "{i}..{j}");
                // Lines through a key fit no better than the free best-fit line.
                if j > i + 3 {
                    let free = lines.residual(i + 1, j);
                    assert!(s.from_i >= free * (1.0 - 1e-6) - 1e-9, "{i}..{j}");
                    assert!(s.to_j >= free * (1.0 - 1e-6) - 1e-9, "{i}..{j}");
                }
            }
        }
        // Superadditive: a run's residual is at least its parts'.
        for (lo, mid, hi) in [(1, 10, 30), (5, 6, 50), (0, 29, 60)] {
            let whole = lines.residual(lo, hi);
            let parts = lines.residual(lo, mid) + lines.residual(mid, hi);
            assert!(
                whole >= parts * (1.0 - 1e-6),
                "{lo}..{mid}..{hi}: {whole} < {parts}"
            );
        }
    }
}
