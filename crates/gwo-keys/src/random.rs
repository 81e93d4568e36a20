//! Random numbers for the GWO update. Wolf w draws, in a fixed order, from
//! stream w + 1 of `ChaCha8Rng::seed_from_u64(seed)` and from nothing else,
//! so a seed gives the same run on any number of threads even though the
//! wolves move in parallel.
//!
//! The coefficients r1, r2 and the transfer comparisons need little
//! precision, so each 64-bit draw is split into four 16-bit fractions; runs of
//! bits whose flip probability is the same constant are skipped with one
//! geometric draw instead of a Bernoulli draw per bit.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A buffered source of uniform fractions.
#[derive(Clone)]
pub(crate) struct Uniforms {
    rng: ChaCha8Rng,
    /// 16-bit draws not yet handed out, refilled from `rng` in blocks.
    pool: Vec<u16>,
    next: usize,
}

/// 16-bit draws per refill of the pool.
const POOL: usize = 2048;

impl Uniforms {
    /// Stream 0 of the seed (used by tests).
    #[cfg(test)]
    pub(crate) fn new(seed: u64) -> Self {
        Self::stream(seed, 0)
    }

    /// Stream `stream` of `ChaCha8Rng::seed_from_u64(seed)`.
    pub(crate) fn stream(seed: u64, stream: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(stream);
        Uniforms {
            rng,
            pool: vec![0; POOL],
            next: POOL,
        }
    }

    fn refill(&mut self) {
        let mut bytes = [0u8; 2 * POOL];
        self.rng.fill_bytes(&mut bytes);
        for (slot, pair) in self.pool.iter_mut().zip(bytes.chunks_exact(2)) {
            *slot = u16::from_le_bytes([pair[0], pair[1]]);
        }
        self.next = 0;
    }

    /// `K` uniform fractions in (0, 1) on a grid of 2^-16 (midpoints, so never 0 or 1).
    #[inline]
    pub(crate) fn fractions<const K: usize>(&mut self) -> [f64; K] {
        if self.next + K > POOL {
            self.refill();
        }
        let at = self.next;
        self.next += K;
        let pool = &self.pool[at..at + K];
        std::array::from_fn(|k| (f64::from(pool[k]) + 0.5) * (1.0 / 65536.0))
    }

    /// One uniform fraction, as [`Self::fractions`].
    #[inline]
    pub(crate) fn fraction(&mut self) -> f64 {
        self.fractions::<1>()[0]
    }

    /// A uniform in (0, 1] with 53 bits of precision.
    pub(crate) fn fine(&mut self) -> f64 {
        ((self.rng.next_u64() >> 11) + 1) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// A uniform index in 0..len (len > 0).
    pub(crate) fn index(&mut self, len: usize) -> usize {
        ((self.fine() * len as f64) as usize).min(len - 1)
    }

    /// A random key set over `frames` (at least 3): each interior frame a key
    /// with probability `density`, the first and last always.
    pub(crate) fn key_set(&mut self, frames: usize, density: f64) -> Vec<usize> {
        let mut keys = vec![0];
        for n in 1..frames - 1 {
            if self.fine() <= density {
                keys.push(n);
            }
        }
        keys.push(frames - 1);
        keys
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
        let mean = (0..n)
            .map(|_| u.geometric((1.0 - p).ln()) as f64)
            .sum::<f64>()
            / n as f64;
        // E[failures] = (1 - p) / p = 19.
        assert!((mean - 19.0).abs() < 0.8, "mean {mean}");
    }

    #[test]
    fn streams_of_one_seed_differ() {
        let mut a = Uniforms::stream(5, 1);
        let mut b = Uniforms::stream(5, 2);
        let (x, y): (Vec<f64>, Vec<f64>) = (0..8).map(|_| (a.fine(), b.fine())).unzip();
        assert_ne!(x, y);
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
