//! One wolf's move towards the three leaders: eqs. (1)-(7) with a binary transfer.
//!
//! Per bit d and leader l in {alpha, beta, delta}: A = 2a r1 - a, C = 2 r2,
//! D = |C X_l - X| (eqs. 1-2, 5), X_l' = X_l - A D (eq. 6). Then
//! - `bgwo2`: X(t+1) = 1 if U < S((X_alpha' + X_beta' + X_delta') / 3) (eq. 7 averaged),
//! - `bgwo1` (Emary et al. 2016): bstep_l = [U < S(A D)], Y_l = X_l | bstep_l, and
//!   X(t+1) is Y_alpha, Y_beta or Y_delta with probability 1/3 each,
//!
//! with S(x) = 1 / (1 + exp(-10 (x - 0.5))).
//!
//! Where the wolf and all three leaders have a 0, D = 0 for every leader, so
//! both variants set the bit with the same constant probability S(0); such
//! runs are sampled with geometric skips, which gives the same distribution as
//! a draw per bit at a fraction of the cost (keys are sparse). Keys are sorted
//! frame lists; the first and last frame are always set.

use super::Variant;
use crate::random::Uniforms;

/// The transfer function of both variants.
#[inline]
fn transfer(x: f64) -> f64 {
    1.0 / (1.0 + (-10.0 * (x - 0.5)).exp())
}

/// Whether the uniform draw `u` is below transfer(x). Equivalent to
/// u (1 + e^(-10(x - 0.5))) < 1, done in f32 and without a division: u has
/// only 16 bits, so f32 resolves the comparison as finely as it can matter.
#[inline]
fn below_transfer(x: f64, u: f64) -> bool {
    let u = u as f32;
    let e = (-10.0 * (x as f32 - 0.5)).exp();
    u * (1.0 + e) < 1.0
}

/// Probability that a bit that is 0 in the wolf and all leaders becomes 1.
pub(crate) fn idle_flip_probability() -> f64 {
    transfer(0.0)
}

/// Moves `wolf` towards `leaders` with coefficient `a`; writes the new keys into `out`.
pub(crate) fn step(
    variant: Variant,
    wolf: &[usize],
    leaders: [&[usize]; 3],
    a: f64,
    frames: usize,
    random: &mut Uniforms,
    out: &mut Vec<usize>,
) {
    out.clear();
    out.push(0);
    if frames <= 2 {
        if frames == 2 {
            out.push(1);
        }
        return;
    }
    let last = frames - 1;
    let log_q = (1.0 - idle_flip_probability()).ln();
    // Cursors into the four sorted lists. The loop avoids branching on the
    // bits where it can: they are close to random, so such branches would
    // mostly mispredict.
    let lists = [wolf, leaders[0], leaders[1], leaders[2]];
    let mut at = [0usize; 4];
    let mut next_idle = 1usize;
    loop {
        // The next frame where any list has a key.
        let heads: [usize; 4] =
            std::array::from_fn(|l| lists[l].get(at[l]).copied().unwrap_or(usize::MAX));
        let p = heads[0].min(heads[1]).min(heads[2]).min(heads[3]).min(last);
        if p > next_idle {
            sample_idle(next_idle, p, log_q, random, out);
        }
        if p >= last {
            break;
        }
        let mut bits = [0.0; 4];
        for l in 0..4 {
            let hit = heads[l] == p;
            bits[l] = f64::from(u8::from(hit));
            at[l] += usize::from(hit);
        }
        if p > 0 && update_bit(variant, bits, a, random) {
            out.push(p);
        }
        next_idle = p + 1;
    }
    out.push(last);
}

/// Frames in `from..to` where all four bits are 0: each becomes 1 with S(0).
fn sample_idle(from: usize, to: usize, log_q: f64, random: &mut Uniforms, out: &mut Vec<usize>) {
    let mut p = from;
    while p < to {
        p = p.saturating_add(random.geometric(log_q));
        if p < to {
            out.push(p);
            p += 1;
        }
    }
}

/// The new value of one bit; `bits` = [wolf, alpha, beta, delta] as 0.0 or 1.0.
#[inline]
fn update_bit(variant: Variant, bits: [f64; 4], a: f64, random: &mut Uniforms) -> bool {
    let x = bits[0];
    match variant {
        Variant::Bgwo2 => {
            // r1, r2 for each leader, then U for the transfer.
            let r = random.fractions::<7>();
            let mut sum = 0.0;
            for l in 0..3 {
                let leader = bits[l + 1];
                sum += leader - scaled_distance(leader, x, a, r[2 * l], r[2 * l + 1]);
            }
            below_transfer(sum / 3.0, r[6])
        }
        Variant::Bgwo1 => {
            // r1, r2, U for each leader, then the crossover pick.
            let r = random.fractions::<10>();
            let mut y = [false; 3];
            for (l, yl) in y.iter_mut().enumerate() {
                let leader = bits[l + 1];
                let ad = scaled_distance(leader, x, a, r[3 * l], r[3 * l + 1]);
                *yl = leader == 1.0 || below_transfer(ad, r[3 * l + 2]);
            }
            y[((r[9] * 3.0) as usize).min(2)]
        }
    }
}

/// A * D for one leader bit: A = 2a r1 - a, C = 2 r2, D = |C X_l - X| (eqs. 1-2, 5).
#[inline]
fn scaled_distance(leader: f64, x: f64, a: f64, r1: f64, r2: f64) -> f64 {
    let big_a = 2.0 * a * r1 - a;
    let c = 2.0 * r2;
    big_a * (c * leader - x).abs()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ends_are_always_keys_and_output_is_sorted() {
        let mut random = Uniforms::new(1);
        let mut out = Vec::new();
        for variant in [Variant::Bgwo1, Variant::Bgwo2] {
            for _ in 0..50 {
                let lead: [&[usize]; 3] = [&[0, 3, 99], &[0, 50, 99], &[0, 99]];
                step(variant, &[0, 5, 99], lead, 1.3, 100, &mut random, &mut out);
                assert_eq!(out[0], 0);
                assert_eq!(*out.last().unwrap(), 99);
                assert!(out.windows(2).all(|w| w[0] < w[1]), "{out:?}");
            }
        }
    }

    #[test]
    fn idle_bits_flip_at_the_transfer_of_zero() {
        // Everyone idle: the number of interior keys follows Binomial(998, S(0)).
        let mut random = Uniforms::new(9);
        let mut out = Vec::new();
        let trials = 400;
        let mut total = 0usize;
        let idle: &[usize] = &[0, 999];
        for _ in 0..trials {
            step(
                Variant::Bgwo2,
                idle,
                [idle, idle, idle],
                1.0,
                1000,
                &mut random,
                &mut out,
            );
            total += out.len() - 2;
        }
        let mean = total as f64 / trials as f64;
        let expected = 998.0 * idle_flip_probability();
        assert!((mean - expected).abs() < 0.5, "{mean} vs {expected}");
    }

    #[test]
    fn unanimous_leaders_are_followed_in_bgwo1() {
        // With all leaders keyed at 40, bgwo1 always keeps 40.
        let mut random = Uniforms::new(2);
        let mut out = Vec::new();
        let lead: &[usize] = &[0, 40, 99];
        for _ in 0..100 {
            step(
                Variant::Bgwo1,
                &[0, 99],
                [lead, lead, lead],
                2.0,
                100,
                &mut random,
                &mut out,
            );
            assert!(out.contains(&40));
        }
    }

    #[test]
    fn transfer_comparison_matches_the_sigmoid() {
        for k in 0..200 {
            let x = -1.0 + k as f64 * 0.01;
            let p = transfer(x);
            // Far enough from the threshold, the f32 form decides the same way.
            for u in [p * 0.99, p * 1.01] {
                if u > 0.0 && u < 1.0 {
                    assert_eq!(below_transfer(x, u), u < p, "x {x} u {u} p {p}");
                }
            }
        }
    }
}
