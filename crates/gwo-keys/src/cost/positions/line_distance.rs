//! Each point's distance from a straight line, over any stretch of frames,
//! from prefix sums: what the chord bounds need point by point.
//!
//! For one point with centred positions c(n), a stretch from frame s to
//! frame e (h = e - s, interior n = s+1..e-1, u = (n - s) / h) and a line
//! from A to B,
//!
//! ```text
//! sum |c(n) - A - u (B - A)|^2 = sum |c|^2 - 2 [A.U + (B - A).W / h]
//!                                + (h - 1) |A|^2 + 2 s1 A.(B - A) + s2 |B - A|^2
//! U = sum c(n),  W = sum (n - s) c(n),  s1 = sum u = (h - 1) / 2,  s2 = sum u^2 = (h - 1)(2h - 1) / (6h)
//! ```
//!
//! the same expansion as the channels' segment cost ([`crate::cost::segment`]),
//! kept per point so that a bound can weigh each point against its own
//! share of the rebuild's deviation. Rows hold the points coordinate by
//! coordinate (all x, then all y, ...), padded with still points to a
//! multiple of four, so the sums over points run four at a time.

use glam::DVec3;

/// Points taken together by one instruction (four f64 with AVX2).
const LANES: usize = 4;

/// Relative margin for the rounding of the expanded prefix-sum form: it
/// loses about 1e-16 of the stretch's energy per operation.
const ENERGY_MARGIN: f64 = 1e-11;

/// What [`Lines::bound`] also writes point by point.
pub(super) enum Keep<'a> {
    #[cfg(test)]
    Nothing,
    /// Each point's root of its share of the bound, less its rounding:
    /// what a carried bound needs point by point ([`super::carry`]).
    Roots(&'a mut [f64]),
    /// Each point's share added to a sum: a stretch's part of a bound
    /// known point by point.
    Shares(&'a mut [f64]),
}

/// [`Keep`] as the constant the arithmetic is compiled for.
const NONE: u8 = 0;
const ROOTS: u8 = 1;
const SHARES: u8 = 2;

/// Per-point prefix sums of the original points, each centred on its mean.
#[derive(Debug)]
pub(super) struct Lines {
    /// Points per pose, and per row once padded.
    points: usize,
    width: usize,
    mean: Vec<DVec3>,
    /// Frame n's points, centred, at `n * 3 width`: x of every point, then y, then z.
    centred: Vec<f64>,
    /// Row k at `k * 7 width`: the sums over frames n < k of c(n) (x, y, z),
    /// of n c(n) (x, y, z) and of |c(n)|^2, each `width` long.
    rows: Vec<f64>,
    avx2: bool,
}

/// What [`Lines::bound`] finds over a stretch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct LineBound {
    /// The lower bound on the rebuild's cost over the stretch, summed over points.
    pub(super) low: f64,
    /// The largest one point's share of `low`.
    pub(super) largest: f64,
}

/// A stretch of frames s..e of a segment of `len`, for [`Lines::bound`].
#[derive(Debug, Clone, Copy)]
pub(super) struct Stretch {
    pub(super) s: usize,
    pub(super) e: usize,
    /// Per unit of a point's bend, how far the rebuild can stray from the
    /// line over the stretch (root of the summed squares over its interior).
    pub(super) scale: f64,
    /// How far rounding alone can put a rebuilt point (summed likewise).
    pub(super) floor: f64,
}

impl Lines {
    /// The sums of `poses` (`points` per frame, `frames` frames).
    pub(super) fn new(poses: &[DVec3], points: usize, frames: usize) -> Self {
        let width = points.div_ceil(LANES) * LANES;
        let mut mean = vec![DVec3::ZERO; points];
        for pose in poses.chunks(points.max(1)).take(frames) {
            for (m, p) in mean.iter_mut().zip(pose) {
                *m += *p;
            }
        }
        for m in &mut mean {
            *m /= frames.max(1) as f64;
        }
        let mut centred = vec![0.0; frames * 3 * width];
        let mut rows = vec![0.0; (frames + 1) * 7 * width];
        for n in 0..frames {
            let (done, next) = rows.split_at_mut((n + 1) * 7 * width);
            let (before, after) = (&done[n * 7 * width..], &mut next[..7 * width]);
            for p in 0..points {
                let c = poses[n * points + p] - mean[p];
                for (axis, v) in c.to_array().into_iter().enumerate() {
                    centred[n * 3 * width + axis * width + p] = v;
                    let at = axis * width + p;
                    after[at] = before[at] + v;
                    let at = (3 + axis) * width + p;
                    after[at] = before[at] + v * n as f64;
                }
                let at = 6 * width + p;
                after[at] = before[at] + c.length_squared();
            }
        }
        Lines {
            points,
            width,
            mean,
            centred,
            rows,
            avx2: crate::cpu::has_avx2(),
        }
    }

    /// Length of a padded row of one coordinate (a multiple of four).
    pub(super) fn width(&self) -> usize {
        self.width
    }

    /// Frame n's points, centred, in the rows' layout (3 x width).
    #[inline]
    pub(super) fn frame(&self, n: usize) -> &[f64] {
        &self.centred[n * 3 * self.width..(n + 1) * 3 * self.width]
    }

    /// Writes `points` (one per point, uncentred) centred in the rows' layout to `out`.
    pub(super) fn centre(&self, points: impl Iterator<Item = DVec3>, out: &mut [f64]) {
        let width = self.width;
        for (p, v) in points.take(self.points).enumerate() {
            let c = v - self.mean[p];
            out[p] = c.x;
            out[width + p] = c.y;
            out[2 * width + p] = c.z;
        }
    }

    /// Over the interior of the stretch, the lower bound on the rebuild's
    /// cost: point by point, the root of the point's squared distance from
    /// its line from `from` to `to` (centred, in the rows' layout, less its
    /// rounding margin) less the point's deviation bound (`bends` x scale +
    /// floor), squared where positive, summed (Minkowski's inequality for
    /// each point). `keep` says what is also written point by point (each
    /// padded row at least `width` long).
    pub(super) fn bound(
        &self,
        stretch: Stretch,
        from: &[f64],
        to: &[f64],
        bends: &[f64],
        keep: Keep<'_>,
    ) -> LineBound {
        let (mode, out) = match keep {
            #[cfg(test)]
            Keep::Nothing => (NONE, &mut [][..]),
            Keep::Roots(out) => (ROOTS, out),
            Keep::Shares(out) => (SHARES, out),
        };
        assert!(mode == NONE || out.len() >= self.width);
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: `avx2` is true only when the CPU was detected to support AVX2.
            return unsafe {
                match mode {
                    ROOTS => self.bound_avx2::<ROOTS>(stretch, from, to, bends, out),
                    SHARES => self.bound_avx2::<SHARES>(stretch, from, to, bends, out),
                    _ => self.bound_avx2::<NONE>(stretch, from, to, bends, out),
                }
            };
        }
        match mode {
            ROOTS => self.bound_lanes::<ROOTS>(stretch, from, to, bends, out),
            SHARES => self.bound_lanes::<SHARES>(stretch, from, to, bends, out),
            _ => self.bound_lanes::<NONE>(stretch, from, to, bends, out),
        }
    }

    /// [`Self::bound`] with AVX2 intrinsics, four points at a time: the
    /// same operations in the same order as [`Self::bound_lanes`] (no
    /// FMA), so the same bits.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn bound_avx2<const KEEP: u8>(
        &self,
        stretch: Stretch,
        from: &[f64],
        to: &[f64],
        bends: &[f64],
        roots: &mut [f64],
    ) -> LineBound {
        use std::arch::x86_64::*;
        let c = self.constants(stretch);
        let width = self.width;
        let (lo, hi, first, last) = self.ends(stretch);
        assert!(from.len() >= 3 * width && to.len() >= 3 * width && bends.len() >= width);
        // SAFETY: every load reads 4 f64 at p + k width with p + 4 <= width
        // and k < 7 (rows) or k < 3 (poses), within the slices checked above.
        unsafe {
            let load = |v: &[f64], at: usize| _mm256_loadu_pd(v.as_ptr().add(at));
            let diff = |at: usize| _mm256_sub_pd(load(hi, at), load(lo, at));
            let splat = _mm256_set1_pd;
            let zero = _mm256_setzero_pd();
            let (mut low, mut largest) = (zero, zero);
            for p in (0..width).step_by(LANES) {
                let (x, y, z) = (p, width + p, 2 * width + p);
                let (ux, uy, uz) = (diff(x), diff(y), diff(z));
                let start = splat(c.start);
                let wx = _mm256_sub_pd(diff(3 * width + p), _mm256_mul_pd(ux, start));
                let wy = _mm256_sub_pd(diff(4 * width + p), _mm256_mul_pd(uy, start));
                let wz = _mm256_sub_pd(diff(5 * width + p), _mm256_mul_pd(uz, start));
                let q = 6 * width + p;
                let interior = diff(q);
                let energy = _mm256_sub_pd(load(last, q), load(first, q));
                let (ax, ay, az) = (load(from, x), load(from, y), load(from, z));
                let dx = _mm256_sub_pd(load(to, x), ax);
                let dy = _mm256_sub_pd(load(to, y), ay);
                let dz = _mm256_sub_pd(load(to, z), az);
                let dot = |a: [__m256d; 3], b: [__m256d; 3]| {
                    _mm256_add_pd(
                        _mm256_add_pd(_mm256_mul_pd(a[0], b[0]), _mm256_mul_pd(a[1], b[1])),
                        _mm256_mul_pd(a[2], b[2]),
                    )
                };
                let (a3, d3) = ([ax, ay, az], [dx, dy, dz]);
                let aa = dot(a3, a3);
                let ad = dot(a3, d3);
                let dd = dot(d3, d3);
                let au = dot(a3, [ux, uy, uz]);
                let dw = dot(d3, [wx, wy, wz]);
                let line = _mm256_add_pd(
                    _mm256_add_pd(
                        _mm256_mul_pd(splat(c.inner), aa),
                        _mm256_mul_pd(_mm256_mul_pd(splat(2.0), splat(c.s1)), ad),
                    ),
                    _mm256_mul_pd(splat(c.s2), dd),
                );
                let fit = _mm256_mul_pd(
                    splat(2.0),
                    _mm256_add_pd(au, _mm256_mul_pd(dw, splat(c.per))),
                );
                let residual =
                    _mm256_max_pd(_mm256_add_pd(_mm256_sub_pd(interior, fit), line), zero);
                let margin = _mm256_mul_pd(splat(ENERGY_MARGIN), energy);
                let kept = _mm256_max_pd(_mm256_sub_pd(residual, margin), zero);
                let reach = _mm256_add_pd(
                    _mm256_mul_pd(load(bends, p), splat(stretch.scale)),
                    splat(stretch.floor),
                );
                let gap = _mm256_max_pd(_mm256_sub_pd(_mm256_sqrt_pd(kept), reach), zero);
                let share = _mm256_mul_pd(gap, gap);
                // In bounds: `roots` is at least `width` long (checked by the caller).
                if KEEP == ROOTS {
                    let kept = _mm256_mul_pd(gap, splat(1.0 - 1e-9));
                    _mm256_storeu_pd(roots.as_mut_ptr().add(p), kept);
                } else if KEEP == SHARES {
                    let sum = _mm256_add_pd(load(roots, p), share);
                    _mm256_storeu_pd(roots.as_mut_ptr().add(p), sum);
                }
                low = _mm256_add_pd(low, share);
                largest = _mm256_max_pd(largest, share);
            }
            let lanes = |v: __m256d| {
                let mut out = [0.0; LANES];
                _mm256_storeu_pd(out.as_mut_ptr(), v);
                out
            };
            LineBound {
                low: total(lanes(low)) * (1.0 - 1e-9),
                largest: most(lanes(largest)) * (1.0 - 1e-9),
            }
        }
    }

    /// Point p's squared distance from the line from `from` to `to`
    /// (centred, in the rows' layout) summed over the interior of s..e,
    /// less its rounding margin: its exact share of the cost when the
    /// rebuild keeps it on that line (a root, which is lerped).
    pub(super) fn point_residual(
        &self,
        p: usize,
        s: usize,
        e: usize,
        from: &[f64],
        to: &[f64],
    ) -> f64 {
        let stretch = Stretch {
            s,
            e,
            scale: 0.0,
            floor: 0.0,
        };
        let (c, rows) = (self.constants(stretch), self.ends(stretch));
        let (residual, energy) = self.residual(p, &c, rows, from, to);
        (residual - ENERGY_MARGIN * energy).max(0.0) * (1.0 - 1e-9)
    }

    /// Point p's residual from its line over a stretch (at least 0) and
    /// the energy of the stretch's frames, from the stretch's constants and
    /// prefix rows ([`Self::constants`], [`Self::ends`]): the portable
    /// arithmetic [`Self::bound_avx2`] repeats four points at a time.
    #[inline(always)]
    fn residual(
        &self,
        p: usize,
        c: &Constants,
        (lo, hi, first, last): (&[f64], &[f64], &[f64], &[f64]),
        from: &[f64],
        to: &[f64],
    ) -> (f64, f64) {
        let width = self.width;
        let (x, y, z) = (p, width + p, 2 * width + p);
        let (ux, uy, uz) = (hi[x] - lo[x], hi[y] - lo[y], hi[z] - lo[z]);
        let (mx, my, mz) = (3 * width + p, 4 * width + p, 5 * width + p);
        let wx = (hi[mx] - lo[mx]) - ux * c.start;
        let wy = (hi[my] - lo[my]) - uy * c.start;
        let wz = (hi[mz] - lo[mz]) - uz * c.start;
        let q = 6 * width + p;
        let interior = hi[q] - lo[q];
        let energy = last[q] - first[q];
        let (ax, ay, az) = (from[x], from[y], from[z]);
        let (dx, dy, dz) = (to[x] - ax, to[y] - ay, to[z] - az);
        let aa = (ax * ax + ay * ay) + az * az;
        let ad = (ax * dx + ay * dy) + az * dz;
        let dd = (dx * dx + dy * dy) + dz * dz;
        let au = (ax * ux + ay * uy) + az * uz;
        let dw = (dx * wx + dy * wy) + dz * wz;
        let line = (c.inner * aa + 2.0 * c.s1 * ad) + c.s2 * dd;
        let residual = ((interior - 2.0 * (au + dw * c.per)) + line).max(0.0);
        (residual, energy)
    }

    /// The prefix rows a stretch reads: its interior's ends (s + 1 and e)
    /// and its own ends (s and e + 1, for the energy).
    #[inline(always)]
    fn ends(&self, stretch: Stretch) -> (&[f64], &[f64], &[f64], &[f64]) {
        let size = 7 * self.width;
        let row = |k: usize| &self.rows[k * size..(k + 1) * size];
        let Stretch { s, e, .. } = stretch;
        (row(s + 1), row(e), row(s), row(e + 1))
    }

    /// The stretch's constants of the expansion.
    #[inline(always)]
    fn constants(&self, stretch: Stretch) -> Constants {
        let h = (stretch.e - stretch.s) as f64;
        Constants {
            inner: h - 1.0,
            per: 1.0 / h,
            s1: (h - 1.0) / 2.0,
            s2: (h - 1.0) * (2.0 * h - 1.0) / (6.0 * h),
            start: stretch.s as f64,
        }
    }

    /// [`Self::bound`] one point at a time, four running sums.
    fn bound_lanes<const KEEP: u8>(
        &self,
        stretch: Stretch,
        from: &[f64],
        to: &[f64],
        bends: &[f64],
        roots: &mut [f64],
    ) -> LineBound {
        let (c, rows) = (self.constants(stretch), self.ends(stretch));
        let mut low = [0.0; LANES];
        let mut largest = [0.0f64; LANES];
        for base in (0..self.width).step_by(LANES) {
            for l in 0..LANES {
                let p = base + l;
                let (residual, energy) = self.residual(p, &c, rows, from, to);
                let kept = (residual - ENERGY_MARGIN * energy).max(0.0);
                let reach = bends[p] * stretch.scale + stretch.floor;
                let gap = (kept.sqrt() - reach).max(0.0);
                let share = gap * gap;
                if KEEP == ROOTS {
                    roots[p] = gap * (1.0 - 1e-9);
                } else if KEEP == SHARES {
                    roots[p] += share;
                }
                low[l] += share;
                largest[l] = largest[l].max(share);
            }
        }
        LineBound {
            low: total(low) * (1.0 - 1e-9),
            largest: most(largest) * (1.0 - 1e-9),
        }
    }
}

/// The constants of one stretch's expansion (see the module docs).
struct Constants {
    inner: f64,
    per: f64,
    s1: f64,
    s2: f64,
    start: f64,
}

/// The largest of the lanes.
fn most(x: [f64; LANES]) -> f64 {
    x.iter().fold(0.0, |m, v| m.max(*v))
}

/// The lanes' running sums, added in lane order.
fn total(x: [f64; LANES]) -> f64 {
    x.iter().fold(0.0, |s, v| s + v)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Point p of frame n of a small made-up clip.
    fn point(n: usize, p: usize) -> DVec3 {
        let t = n as f64;
        DVec3::new(
            (0.3 * t + p as f64).sin() * 40.0,
            t * t * 0.01 - p as f64,
            (0.1 * t).cos() * (10.0 + p as f64),
        )
    }

    /// With no deviation allowed, the bound is the sum of the residuals
    /// (less the rounding margins), and both match the sums frame by frame,
    /// point by point; a deviation lowers each point's share as its root.
    #[test]
    fn residuals_and_bounds_match_the_frame_by_frame_sums() {
        let (frames, points) = (60, 5);
        let poses: Vec<DVec3> = (0..frames)
            .flat_map(|n| (0..points).map(move |p| point(n, p)))
            .collect();
        let lines = Lines::new(&poses, points, frames);
        let width = lines.width();
        let shifted = |n: usize, by: DVec3| {
            let mut out = vec![0.0; 3 * width];
            lines.centre((0..points).map(|p| point(n, p) + by), &mut out);
            out
        };
        for (s, e) in [(0, 59), (3, 5), (10, 47), (20, 22), (31, 58)] {
            let (from, to) = (shifted(s, DVec3::X), shifted(e, -DVec3::Y));
            let mut per_point = vec![0.0; points];
            for (p, sum) in per_point.iter_mut().enumerate() {
                let (a, b) = (point(s, p) + DVec3::X, point(e, p) - DVec3::Y);
                for n in s + 1..e {
                    let u = (n - s) as f64 / (e - s) as f64;
                    *sum += point(n, p).distance_squared(a + (b - a) * u);
                }
            }
            let direct: f64 = per_point.iter().sum();
            let exact = Stretch {
                s,
                e,
                scale: 0.0,
                floor: 0.0,
            };
            let chord = lines.bound(exact, &from, &to, &vec![0.0; width], Keep::Nothing);
            // The SIMD path (where the CPU has it) and the portable one agree to the bit.
            let portable = lines.bound_lanes::<NONE>(exact, &from, &to, &vec![0.0; width], &mut []);
            assert_eq!(chord, portable, "{s}..{e}");
            let low = chord.low;
            // The expansion's residuals, summed: the frame-by-frame sum.
            let (c, rows) = (lines.constants(exact), lines.ends(exact));
            let residuals: f64 = (0..points)
                .map(|p| lines.residual(p, &c, rows, &from, &to).0)
                .sum();
            for (p, &sum) in per_point.iter().enumerate() {
                let one = lines.point_residual(p, s, e, &from, &to);
                assert!(
                    one <= sum && one >= sum * (1.0 - 1e-8) - 1e-6,
                    "{p} {s}..{e}"
                );
            }
            let largest = per_point.iter().fold(0.0f64, |m, v| m.max(*v));
            assert!(chord.largest <= largest && chord.largest >= largest * (1.0 - 1e-8) - 1e-6);
            assert!(
                (residuals - direct).abs() <= 1e-9 * direct,
                "{s}..{e}: {residuals} vs {direct}"
            );
            // Less only by the rounding margin (1e-11 of the energy, about 1e4 here).
            assert!(
                low <= direct && low >= direct * (1.0 - 1e-8) - 1e-6,
                "{s}..{e}"
            );
            // A deviation of 1 for point 0 alone.
            let mut bends = vec![0.0; width];
            bends[0] = 1.0;
            let loose = Stretch {
                scale: 1.0,
                ..exact
            };
            let lower = lines.bound(loose, &from, &to, &bends, Keep::Nothing).low;
            let mut roots = vec![f64::NAN; width];
            let kept = lines.bound(loose, &from, &to, &bends, Keep::Roots(&mut roots));
            assert_eq!(lower, kept.low);
            let mut portable = vec![f64::NAN; width];
            let lanes = lines.bound_lanes::<ROOTS>(loose, &from, &to, &bends, &mut portable);
            assert_eq!(lower, lanes.low);
            assert_eq!(roots, portable, "{s}..{e}");
            // Each point's root squared is its share, a little less.
            for (p, &sum) in per_point.iter().enumerate() {
                let allowed = if p == 0 { 1.0 } else { 0.0 };
                let share = (sum.sqrt() - allowed).max(0.0).powi(2);
                let root = roots[p];
                assert!(
                    root * root <= share && root * root >= share * (1.0 - 1e-8) - 1e-6,
                    "{s}..{e} point {p}: {root} vs {share}"
                );
            }
            let expected: f64 =
                per_point[1..].iter().sum::<f64>() + (per_point[0].sqrt() - 1.0).max(0.0).powi(2);
            assert!(
                (lower - expected).abs() <= 1e-8 * expected + 1e-6,
                "{s}..{e}: {lower} vs {expected}"
            );
        }
    }
}
