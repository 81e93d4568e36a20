//! Signal tools shared by the classic methods: Gaussian smoothing of a
//! per-frame signal or curve, local extrema ranked by prominence, picking the
//! strongest frames with non-maximum suppression, and principal components of
//! the motion.

use crate::clip::motion::Motion;

/// A discrete Gaussian of standard deviation `sigma` frames, radius 3 sigma, sum 1.
fn kernel(sigma: f64) -> Vec<f64> {
    let radius = (3.0 * sigma).ceil().max(1.0) as usize;
    let w: Vec<f64> = (0..=2 * radius)
        .map(|k| {
            let x = k as f64 - radius as f64;
            (-0.5 * x * x / (sigma * sigma)).exp()
        })
        .collect();
    let total: f64 = w.iter().sum();
    w.into_iter().map(|v| v / total).collect()
}

/// Smooths each of `dims` interleaved columns of `curve` (frames x dims,
/// row-major) with a Gaussian; the ends are extended by repeating the end frames.
pub fn smooth(curve: &[f64], dims: usize, sigma: f64) -> Vec<f64> {
    if sigma <= 0.0 || curve.is_empty() {
        return curve.to_vec();
    }
    let frames = curve.len() / dims;
    let k = kernel(sigma);
    let radius = (k.len() / 2) as isize;
    let mut out = vec![0.0; curve.len()];
    for n in 0..frames {
        for (j, w) in k.iter().enumerate() {
            let src = (n as isize + j as isize - radius).clamp(0, frames as isize - 1) as usize;
            for d in 0..dims {
                out[n * dims + d] += w * curve[src * dims + d];
            }
        }
    }
    out
}

/// Local maxima and minima of `signal` with their prominence (the height
/// above the higher of the two lowest points separating it from a higher
/// peak; minima are peaks of the negated signal). Ends are not extrema.
pub fn extrema_by_prominence(signal: &[f64]) -> Vec<(usize, f64)> {
    let mut out = peaks(signal);
    let negated: Vec<f64> = signal.iter().map(|v| -v).collect();
    out.extend(peaks(&negated));
    out
}

/// Strict local maxima (plateaus counted once, at their first frame) with prominence.
fn peaks(s: &[f64]) -> Vec<(usize, f64)> {
    let n = s.len();
    let mut out = Vec::new();
    let mut i = 1;
    while i + 1 < n {
        if s[i] > s[i - 1] {
            // Walk over a plateau.
            let mut j = i;
            while j + 1 < n && s[j + 1] == s[i] {
                j += 1;
            }
            if j + 1 < n && s[j + 1] < s[i] {
                let h = s[i];
                let mut left_min = h;
                let mut k = i;
                while k > 0 {
                    k -= 1;
                    if s[k] > h {
                        break;
                    }
                    left_min = left_min.min(s[k]);
                }
                let mut right_min = h;
                let mut k = j;
                while k + 1 < n {
                    k += 1;
                    if s[k] > h {
                        break;
                    }
                    right_min = right_min.min(s[k]);
                }
                out.push((i, h - left_min.max(right_min)));
            }
            i = j + 1;
        } else {
            i += 1;
        }
    }
    out
}

/// Up to `count` frames from `scored` (frame, score), strongest first, no two
/// closer than `gap` frames to each other or to `taken`; the gap halves until
/// enough are found. Ties go to the earlier frame.
pub fn pick_strongest(
    mut scored: Vec<(usize, f64)>,
    count: usize,
    gap: usize,
    taken: &[usize],
) -> Vec<usize> {
    scored.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    let mut chosen: Vec<usize> = Vec::new();
    let mut gap = gap;
    loop {
        for &(f, _) in &scored {
            if chosen.len() == count {
                return chosen;
            }
            let clear = |others: &[usize]| others.iter().all(|&c| c.abs_diff(f) >= gap.max(1));
            if clear(&chosen) && clear(taken) {
                chosen.push(f);
            }
        }
        if gap <= 1 || chosen.len() == count {
            return chosen;
        }
        gap /= 2;
    }
}

/// The motion projected on its `dims` leading principal components
/// (frames x dims, row-major), from the channel covariance by Jacobi rotations.
pub fn principal_curve(motion: &Motion, dims: usize) -> (Vec<f64>, usize) {
    let (n, c) = (motion.frames(), motion.channels());
    let mut mean = vec![0.0; c];
    for row in motion.rows() {
        for (m, v) in mean.iter_mut().zip(row) {
            *m += v / n as f64;
        }
    }
    let mut cov = vec![0.0; c * c];
    for row in motion.rows() {
        for a in 0..c {
            let da = row[a] - mean[a];
            for b in a..c {
                cov[a * c + b] += da * (row[b] - mean[b]);
            }
        }
    }
    for a in 0..c {
        for b in 0..a {
            cov[a * c + b] = cov[b * c + a];
        }
    }
    let (values, vectors) = jacobi_eigen(cov, c);
    let mut order: Vec<usize> = (0..c).collect();
    order.sort_by(|&x, &y| values[y].total_cmp(&values[x]).then(x.cmp(&y)));
    let dims = dims.min(c).max(1);
    let mut curve = Vec::with_capacity(n * dims);
    for row in motion.rows() {
        for &e in &order[..dims] {
            curve.push(
                (0..c)
                    .map(|k| (row[k] - mean[k]) * vectors[k * c + e])
                    .sum(),
            );
        }
    }
    (curve, dims)
}

/// Eigenvalues and eigenvectors (columns) of a symmetric c x c matrix.
fn jacobi_eigen(mut a: Vec<f64>, c: usize) -> (Vec<f64>, Vec<f64>) {
    let mut v = vec![0.0; c * c];
    for i in 0..c {
        v[i * c + i] = 1.0;
    }
    for _sweep in 0..60 {
        let off: f64 = (0..c)
            .flat_map(|i| (0..c).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[i * c + j] * a[i * c + j])
            .sum();
        let scale: f64 = (0..c)
            .map(|i| a[i * c + i] * a[i * c + i])
            .sum::<f64>()
            .max(1e-300);
        if off <= 1e-22 * scale {
            break;
        }
        for p in 0..c {
            for q in p + 1..c {
                let apq = a[p * c + q];
                if apq.abs() < 1e-300 {
                    continue;
                }
                let theta = (a[q * c + q] - a[p * c + p]) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let (cs, sn) = (1.0 / (t * t + 1.0).sqrt(), t / (t * t + 1.0).sqrt());
                for k in 0..c {
                    let (akp, akq) = (a[k * c + p], a[k * c + q]);
                    a[k * c + p] = cs * akp - sn * akq;
                    a[k * c + q] = sn * akp + cs * akq;
                }
                for k in 0..c {
                    let (apk, aqk) = (a[p * c + k], a[q * c + k]);
                    a[p * c + k] = cs * apk - sn * aqk;
                    a[q * c + k] = sn * apk + cs * aqk;
                }
                for k in 0..c {
                    let (vkp, vkq) = (v[k * c + p], v[k * c + q]);
                    v[k * c + p] = cs * vkp - sn * vkq;
                    v[k * c + q] = sn * vkp + cs * vkq;
                }
            }
        }
    }
    ((0..c).map(|i| a[i * c + i]).collect(), v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prominence_of_two_peaks() {
        let s = [0.0, 5.0, 1.0, 3.0, 0.0];
        let mut e = extrema_by_prominence(&s);
        e.sort_by_key(|x| x.0);
        // Peak 5 at 1 (prominence 5 - max(0, 0)), valley at 2 (depth 2), peak 3 at 3 (3 - 1).
        assert_eq!(e, vec![(1, 5.0), (2, 2.0), (3, 2.0)]);
    }

    #[test]
    fn suppression_keeps_picks_apart() {
        let scored = vec![(10, 9.0), (11, 8.0), (30, 7.0), (50, 1.0)];
        assert_eq!(pick_strongest(scored.clone(), 2, 5, &[]), vec![10, 30]);
        assert_eq!(pick_strongest(scored, 4, 5, &[]), vec![10, 30, 50, 11]);
    }

    #[test]
    fn principal_curve_finds_the_main_axis() {
        // Points along (1, 2) with a little noise on the other axis.
        let values: Vec<f64> = (0..50)
            .flat_map(|n| {
                let t = n as f64;
                [t, 2.0 * t + if n % 2 == 0 { 0.1 } else { -0.1 }]
            })
            .collect();
        let m = Motion::from_rows(50, 2, values);
        let (curve, dims) = principal_curve(&m, 1);
        assert_eq!(dims, 1);
        let step = (curve[49] - curve[0]).abs() / 49.0;
        assert!((step - 5f64.sqrt()).abs() < 0.02, "{step}");
    }

    #[test]
    fn smoothing_keeps_constants() {
        let s = smooth(&[2.0; 20], 1, 3.0);
        assert!(s.iter().all(|v| (v - 2.0).abs() < 1e-12));
    }
}
