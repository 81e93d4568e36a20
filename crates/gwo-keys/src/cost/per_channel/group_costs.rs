//! Straight-line costs of one group of channels sharing a key set, from
//! prefix sums: the summed weighted squared distance of the frames between
//! two keys from the chord between them, and a lower bound on it that only
//! grows as the segment grows (the best-fit line's residual), which lets the
//! shortest path stop scanning early and stay exact.

use crate::clip::motion::Motion;

/// Prefix sums of one channel: Σx, Σx², Σn·x over frames `0..n`.
#[derive(Debug, Clone)]
struct Sums {
    x: Vec<f64>,
    xx: Vec<f64>,
    nx: Vec<f64>,
}

impl Sums {
    fn new(values: impl Iterator<Item = f64>) -> Sums {
        let (mut x, mut xx, mut nx) = (vec![0.0], vec![0.0], vec![0.0]);
        for (n, v) in values.enumerate() {
            x.push(x[n] + v);
            xx.push(xx[n] + v * v);
            nx.push(nx[n] + n as f64 * v);
        }
        Sums { x, xx, nx }
    }

    /// (Σx, Σx², Σ u·x) over frames `lo..hi`, with u = n - origin.
    #[inline]
    fn over(&self, lo: usize, hi: usize, origin: usize) -> (f64, f64, f64) {
        let sx = self.x[hi] - self.x[lo];
        let sxx = self.xx[hi] - self.xx[lo];
        let snx = self.nx[hi] - self.nx[lo];
        (sx, sxx, snx - origin as f64 * sx)
    }
}

/// The straight-line costs of a group of channels.
#[derive(Debug, Clone)]
pub struct LineCosts {
    columns: Vec<usize>,
    weights: Vec<f64>,
    sums: Vec<Sums>,
    /// Every channel's values, centred on its mean (for the key values).
    values: Vec<Vec<f64>>,
}

impl LineCosts {
    /// Costs of `columns` of `motion`, each weighted.
    pub fn new(motion: &Motion, columns: &[usize], weights: &[f64]) -> LineCosts {
        let values: Vec<Vec<f64>> = columns
            .iter()
            .map(|&c| {
                let raw: Vec<f64> = motion.rows().map(|r| r[c]).collect();
                let mean = raw.iter().sum::<f64>() / raw.len().max(1) as f64;
                raw.iter().map(|v| v - mean).collect()
            })
            .collect();
        let sums = values
            .iter()
            .map(|v| Sums::new(v.iter().copied()))
            .collect();
        LineCosts {
            columns: columns.to_vec(),
            weights: weights.to_vec(),
            sums,
            values,
        }
    }

    /// Frames.
    pub fn frames(&self) -> usize {
        self.values.first().map_or(0, Vec::len)
    }

    /// The columns of the group.
    pub fn columns(&self) -> &[usize] {
        &self.columns
    }

    /// The weighted squared error of frames strictly between keys `i < j`
    /// rebuilt by the chord.
    #[inline]
    pub fn cost(&self, i: usize, j: usize) -> f64 {
        if j <= i + 1 {
            return 0.0;
        }
        let len = (j - i) as f64;
        let m = (j - i - 1) as f64;
        // Σu and Σu² for u = 1..len-1.
        let su = m * len / 2.0;
        let suu = m * len * (2.0 * len - 1.0) / 6.0;
        let mut total = 0.0;
        for ((sums, values), &w) in self.sums.iter().zip(&self.values).zip(&self.weights) {
            let (sx, sxx, sux) = sums.over(i + 1, j, i);
            let a = values[i];
            let slope = (values[j] - a) / len;
            // Σ (x - a - slope u)²
            let r = sxx - 2.0 * a * sx - 2.0 * slope * sux
                + m * a * a
                + 2.0 * a * slope * su
                + slope * slope * suu;
            total += w * r.max(0.0);
        }
        total
    }

    /// A lower bound on [`Self::cost`] that never decreases as `i` moves
    /// left: the residual of the best-fit line through the interior frames,
    /// which no chord can beat and which more frames can only raise.
    #[inline]
    pub fn bound(&self, i: usize, j: usize) -> f64 {
        if j <= i + 3 {
            return 0.0;
        }
        let m = (j - i - 1) as f64;
        let len = (j - i) as f64;
        let su = m * len / 2.0;
        let suu = m * len * (2.0 * len - 1.0) / 6.0;
        // Centred moments of u over the interior.
        let var_u = suu - su * su / m;
        let mut total = 0.0;
        for (sums, &w) in self.sums.iter().zip(&self.weights) {
            let (sx, sxx, sux) = sums.over(i + 1, j, i);
            let var_x = sxx - sx * sx / m;
            let cov = sux - su * sx / m;
            let r = var_x - cov * cov / var_u;
            total += w * r.max(0.0);
        }
        // Rounding in the sums can put the residual a hair above the
        // chord's; keep the bound safely below.
        total * (1.0 - 1e-9)
    }

    /// The weighted squared error of every frame, one line per pair of consecutive `keys`.
    pub fn total(&self, keys: &[usize]) -> f64 {
        keys.windows(2).map(|w| self.cost(w[0], w[1])).sum()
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
}
