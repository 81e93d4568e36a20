//! One wolf's move towards the three leaders: eqs. (1)-(7) with a binary transfer.
//!
//! Per bit d and leader l in {alpha, beta, delta}: A = 2a r1 - a, C = 2 r2,
//! D = |C X_l - X| (eqs. 1-2, 5), X_l' = X_l - A D (eq. 6). Then
//! - `bgwo2`: X(t+1) = 1 if U < S((X_alpha' + X_beta' + X_delta') / 3) (eq. 7 averaged),
//! - `bgwo1` (Emary et al. 2016): bstep_l = [U < S(A D)], Y_l = X_l | bstep_l, and
//!   X(t+1) is Y_alpha, Y_beta or Y_delta with probability 1/3 each,
//! with S(x) = 1 / (1 + exp(-10 (x - 0.5))).
//!
//! Where the wolf and all three leaders have a 0, D = 0 for every leader, so
//! both variants set the bit with the same constant probability S(0); such
//! runs are sampled with geometric skips, which gives the same distribution as
//! a draw per bit at a fraction of the cost (keys are sparse). Keys are sorted
//! frame lists; the first and last frame are always set.

use super::random::Uniforms;
use super::Variant;

/// The transfer function of both variants.
#[inline]
fn transfer(x: f64) -> f64 {
    1.0 / (1.0 + (-10.0 * (x - 0.5)).exp())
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
    // Cursors into the four sorted lists.
    let lists = [wolf, leaders[0], leaders[1], leaders[2]];
    let mut at = [0usize; 4];
    let mut next_idle = 1usize;
    loop {
        // The next frame where any list has a key.
        let mut p = usize::MAX;
        for (list, &i) in lists.iter().zip(&at) {
            if let Some(&k) = list.get(i) {
                p = p.min(k);
            }
        }
        let p = p.min(last);
        sample_idle(next_idle, p, log_q, random, out);
        if p >= last {
            break;
        }
        let mut bits = [false; 4];
        for ((list, i), bit) in lists.iter().zip(&mut at).zip(&mut bits) {
            if list.get(*i) == Some(&p) {
                *bit = true;
                *i += 1;
            }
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

/// The new value of one bit; `bits` = [wolf, alpha, beta, delta].
#[inline]
fn update_bit(variant: Variant, bits: [bool; 4], a: f64, random: &mut Uniforms) -> bool {
    let x = if bits[0] { 1.0 } else { 0.0 };
    match variant {
        Variant::Bgwo2 => {
            let mut sum = 0.0;
            for &leader in &bits[1..] {
                sum += moved(leader, x, a, random);
            }
            random.fraction() < transfer(sum / 3.0)
        }
        Variant::Bgwo1 => {
            let mut y = [false; 3];
            for (yl, &leader) in y.iter_mut().zip(&bits[1..]) {
                let ad = scaled_distance(leader, x, a, random);
                let bstep = random.fraction() < transfer(ad);
                *yl = leader || bstep;
            }
            let pick = random.fraction();
            if pick < 1.0 / 3.0 {
                y[0]
            } else if pick < 2.0 / 3.0 {
                y[1]
            } else {
                y[2]
            }
        }
    }
}

/// A * D for one leader bit (eqs. 1-2, 5), drawing r1 and r2 only when they matter.
#[inline]
fn scaled_distance(leader: bool, x: f64, a: f64, random: &mut Uniforms) -> f64 {
    let l = if leader { 1.0 } else { 0.0 };
    if !leader && x == 0.0 {
        return 0.0;
    }
    let big_a = 2.0 * a * random.fraction() - a;
    let d = if leader {
        (2.0 * random.fraction() * l - x).abs()
    } else {
        x
    };
    big_a * d
}

/// X_l - A D (eq. 6) for one leader bit.
#[inline]
fn moved(leader: bool, x: f64, a: f64, random: &mut Uniforms) -> f64 {
    let l = if leader { 1.0 } else { 0.0 };
    l - scaled_distance(leader, x, a, random)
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
                step(variant, &[0, 5, 99], [&[0, 3, 99], &[0, 50, 99], &[0, 99]], 1.3, 100, &mut random, &mut out);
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
        for _ in 0..trials {
            step(Variant::Bgwo2, &[0, 999], [&[0, 999], &[0, 999], &[0, 999]], 1.0, 1000, &mut random, &mut out);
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
        for _ in 0..100 {
            step(Variant::Bgwo1, &[0, 99], [&[0, 40, 99], &[0, 40, 99], &[0, 40, 99]], 2.0, 100, &mut random, &mut out);
            assert!(out.contains(&40));
        }
    }
}
