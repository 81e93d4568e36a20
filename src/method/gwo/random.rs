//! Random numbers for the GWO update, drawn in a fixed order from one
//! `ChaCha8Rng` so that a seed gives the same run on any number of threads.
//!
//! The coefficients r1, r2 and the transfer comparisons need little
//! precision, so each 64-bit draw is split into four 16-bit fractions; runs of
//! bits whose flip probability is the same constant are skipped with one
//! geometric draw instead of a Bernoulli draw per bit.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A buffered source of uniform fractions.
pub(crate) struct Uniforms {
    rng: ChaCha8Rng,
    buffer: u64,
    left: u32,
}

impl Uniforms {
    pub(crate) fn new(seed: u64) -> Self {
        Uniforms {
            rng: ChaCha8Rng::seed_from_u64(seed),
            buffer: 0,
            left: 0,
        }
    }

    /// A uniform fraction in (0, 1) on a grid of 2^-16 (midpoints, so never 0 or 1).
    #[inline]
    pub(crate) fn fraction(&mut self) -> f64 {
        if self.left == 0 {
            self.buffer = self.rng.next_u64();
            self.left = 4;
        }
        let bits = (self.buffer & 0xFFFF) as f64;
        self.buffer >>= 16;
        self.left -= 1;
        (bits + 0.5) * (1.0 / 65536.0)
    }

    /// A uniform in (0, 1] with 53 bits of precision.
    pub(crate) fn fine(&mut self) -> f64 {
        ((self.rng.next_u64() >> 11) + 1) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Number of failures before the first success of Bernoulli(p) trials,
    /// with `log_q` = ln(1 - p) precomputed (negative).
    pub(crate) fn geometric(&mut self, log_q: f64) -> usize {
        let g = self.fine().ln() / log_q;
        if g >= usize::MAX as f64 {
            usize::MAX
        } else {
            g as usize
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fractions_are_in_the_open_unit_interval_and_average_a_half() {
        let mut u = Uniforms::new(3);
        let draws: Vec<f64> = (0..40_000).map(|_| u.fraction()).collect();
        assert!(draws.iter().all(|&x| x > 0.0 && x < 1.0));
        let mean = draws.iter().sum::<f64>() / draws.len() as f64;
        assert!((mean - 0.5).abs() < 0.01, "mean {mean}");
    }

    #[test]
    fn geometric_skips_have_the_right_mean() {
        let p: f64 = 0.05;
        let mut u = Uniforms::new(11);
        let n = 20_000;
        let mean = (0..n).map(|_| u.geometric((1.0 - p).ln()) as f64).sum::<f64>() / n as f64;
        // E[failures] = (1 - p) / p = 19.
        assert!((mean - 19.0).abs() < 0.8, "mean {mean}");
    }

    #[test]
    fn same_seed_same_stream() {
        let mut a = Uniforms::new(5);
        let mut b = Uniforms::new(5);
        for _ in 0..100 {
            assert_eq!(a.fraction(), b.fraction());
        }
    }
}
