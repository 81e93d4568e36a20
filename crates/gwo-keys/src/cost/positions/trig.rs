//! Sine and cosine together, for the many half-angles a rebuilt pose needs.
//!
//! Rebuilding a frame turns every rotation channel into a quaternion, and
//! the library call computing sine and cosine was a fifth of the exact
//! solver's time. Here both come from one range reduction (x less the
//! nearest multiple of pi/2, with pi/2 split in three parts so that the
//! subtraction is exact for |x| below 2^20) and the Taylor series of both on
//! [-pi/4, pi/4], to degree 17 and 18, where the next terms are below 1e-17.
//! The result is within a few units in the last place of the library's;
//! every positions cost uses this one function, so the table, the bounded
//! and the on-demand costs agree bit for bit.

/// pi/2 in three parts: the first two hold 33 bits each, so k times them is
/// exact for |k| < 2^20.
const PIO2_1: f64 = 1.570_796_326_734_125_6;
const PIO2_2: f64 = 6.077_100_506_506_192e-11;
const PIO2_3: f64 = 2.022_266_248_711_166_5e-21;
const TWO_OVER_PI: f64 = std::f64::consts::FRAC_2_PI;

/// Beyond this the reduction loses digits; the library does the rest.
const REDUCED_RANGE: f64 = 1.0e6;

/// Adding and subtracting this rounds a double below 2^51 to an integer,
/// which then sits in the low bits of the sum.
const ROUND: f64 = 6_755_399_441_055_744.0; // 1.5 * 2^52

/// (sin x, cos x).
#[inline(always)]
fn one(x: f64) -> (f64, f64) {
    let shifted = x * TWO_OVER_PI + ROUND;
    let quadrant = shifted.to_bits() & 3;
    let k = shifted - ROUND;
    let r = ((x - k * PIO2_1) - k * PIO2_2) - k * PIO2_3;
    let r2 = r * r;
    // sin r = r (1 - r^2/3! + r^4/5! - ...), cos r = 1 - r^2/2! + r^4/4! - ...
    let s = r
        * (1.0
            + r2 * (-1.0 / 6.0
                + r2 * (1.0 / 120.0
                    + r2 * (-1.0 / 5040.0
                        + r2 * (1.0 / 362_880.0
                            + r2 * (-1.0 / 39_916_800.0
                                + r2 * (1.0 / 6_227_020_800.0
                                    + r2 * (-1.0 / 1_307_674_368_000.0
                                        + r2 * (1.0 / 355_687_428_096_000.0)))))))));
    let c = 1.0
        + r2 * (-0.5
            + r2 * (1.0 / 24.0
                + r2 * (-1.0 / 720.0
                    + r2 * (1.0 / 40_320.0
                        + r2 * (-1.0 / 3_628_800.0
                            + r2 * (1.0 / 479_001_600.0
                                + r2 * (-1.0 / 87_178_291_200.0
                                    + r2 * (1.0 / 20_922_789_888_000.0
                                        + r2 * (-1.0 / 6_402_373_705_728_000.0)))))))));
    // Quadrant q: (sin, cos) of x = rotate (s, c) by q quarter turns.
    let (a, b) = if quadrant & 1 == 0 { (s, c) } else { (c, s) };
    let sin_sign = if quadrant & 2 == 0 { 1.0 } else { -1.0 };
    let cos_sign = if (quadrant + 1) & 2 == 0 { 1.0 } else { -1.0 };
    (sin_sign * a, cos_sign * b)
}

/// (sin x, cos x) of one angle.
#[cfg(test)]
pub(super) fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() < REDUCED_RANGE {
        one(x)
    } else {
        x.sin_cos()
    }
}

/// sin and cos of every `x`, into `sines` and `cosines` (as long as `x`).
/// Written so the compiler can do several lanes at once; the AVX2 build of
/// the same operations (no FMA) gives bit-identical results.
pub(super) fn sin_cos_many(x: &[f64], sines: &mut [f64], cosines: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU was just found to support AVX2.
        unsafe { many_avx2(x, sines, cosines) };
        return;
    }
    many(x, sines, cosines);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn many_avx2(x: &[f64], sines: &mut [f64], cosines: &mut [f64]) {
    many(x, sines, cosines);
}

#[inline(always)]
fn many(x: &[f64], sines: &mut [f64], cosines: &mut [f64]) {
    for ((&v, s), c) in x.iter().zip(sines.iter_mut()).zip(cosines.iter_mut()) {
        (*s, *c) = one(v);
    }
    // The rare angle too large for the reduction.
    for ((&v, s), c) in x.iter().zip(sines.iter_mut()).zip(cosines.iter_mut()) {
        if v.abs() >= REDUCED_RANGE || v.is_nan() {
            (*s, *c) = v.sin_cos();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn agrees_with_the_library_to_a_few_ulps() {
        let mut worst: f64 = 0.0;
        let mut x = -2.0e5;
        while x < 2.0e5 {
            for d in [0.0, 1e-9, 0.3, 0.785, 1.57] {
                let v = x + d;
                let (s, c) = sin_cos(v);
                let (ls, lc) = v.sin_cos();
                worst = worst.max((s - ls).abs()).max((c - lc).abs());
            }
            x += 97.31;
        }
        assert!(worst < 1e-15, "worst difference {worst:e}");
        let xs = [
            0.0,
            -0.0,
            1e-300,
            std::f64::consts::FRAC_PI_4,
            3.0e6,
            -7.5e7,
            2.5,
            -1.0,
        ];
        let (mut s, mut c) = ([0.0; 8], [0.0; 8]);
        sin_cos_many(&xs, &mut s, &mut c);
        for (k, v) in xs.iter().enumerate() {
            let (ls, lc) = v.sin_cos();
            assert!(
                (s[k] - ls).abs() < 1e-15 && (c[k] - lc).abs() < 1e-15,
                "{v}"
            );
            assert_eq!((s[k], c[k]), sin_cos(*v), "one and many agree: {v}");
        }
    }
}
