//! Consistency of keys across similar motions (the paper's Figure 1): whether
//! a method keys walks at the same phases of their gait cycles.
//!
//! Each clip's gait comes from [`crate::study::gait`]. Every key strictly inside the
//! range extracted from (the two ends are keys by rule, not by choice) that
//! falls in a gait cycle is mapped to its phase in [0, 1). For two clips a and
//! b, D(a, b) is the mean, over a's key phases, of the circular distance to
//! the nearest of b's key phases (at most 0.5 of a cycle). A method's spread is
//! the mean of D over all ordered pairs of different clips; 0 means every key
//! of every clip has a key at the same phase in every other clip.
//!
//! Nearest distances shrink as b holds more keys, and evenly spread keys
//! are near any phase, whatever the method, so each D(a, b) is also divided
//! by what b's keys give a point that ignores the gait: the mean distance
//! from a uniform phase to b's nearest, which is the sum of b's circular gaps
//! squared over 4 (a gap g holds points at most g/2 from its ends, g²/4 in
//! all). That is the expected D(a, b) if b's phases were all turned by one
//! random offset, so the ratio is about 1 for keys that do not follow the
//! gait, evenly spaced or not, and 0 for perfectly consistent ones. (For m
//! phases drawn uniformly it averages 1 / (2 (m + 1)).) Random keys (as many
//! as the clip's K, seeded) are measured beside the methods as the empirical
//! "no consistency" row.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::clip::Clip;
use crate::clip::prepare::{Preparation, Prepared};
use crate::error::Result;
use crate::study::compare::Comparison;
pub use crate::study::compare::{ClipGait, Consistency, MethodSpread};
use crate::study::gait::Gait;

/// The name of the random-keys baseline row.
pub const RANDOM: &str = "random keys";

/// The circular distance between two phases, in [0, 0.5].
pub fn circular_distance(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(1.0);
    d.min(1.0 - d)
}

/// The mean distance from a uniform phase to the nearest of `phases` (not
/// empty): the sum of the circular gaps between them, squared, over 4.
pub fn chance_distance(phases: &[f64]) -> f64 {
    let mut sorted: Vec<f64> = phases.iter().map(|p| p.rem_euclid(1.0)).collect();
    sorted.sort_by(f64::total_cmp);
    let wrap = sorted[0] + 1.0 - sorted[sorted.len() - 1];
    let inner: f64 = sorted.windows(2).map(|w| (w[1] - w[0]).powi(2)).sum();
    (inner + wrap * wrap) / 4.0
}

/// The spread of phase sets (one per clip): the mean over ordered pairs of
/// different sets of D(a, b), and the mean of D(a, b) over chance. Pairs with
/// an empty set are left out; `None` when no pair is left.
pub fn spread(sets: &[Vec<f64>]) -> Option<(f64, f64)> {
    let mut raw = 0.0;
    let mut ratio = 0.0;
    let mut pairs = 0usize;
    for (i, a) in sets.iter().enumerate() {
        for (j, b) in sets.iter().enumerate() {
            if i == j || a.is_empty() || b.is_empty() {
                continue;
            }
            let d = a
                .iter()
                .map(|&p| {
                    b.iter()
                        .map(|&q| circular_distance(p, q))
                        .fold(f64::INFINITY, f64::min)
                })
                .sum::<f64>()
                / a.len() as f64;
            raw += d;
            ratio += d / chance_distance(b);
            pairs += 1;
        }
    }
    (pairs > 0).then(|| (raw / pairs as f64, ratio / pairs as f64))
}

/// One clip's gait on the frames compared, with the file frame its range starts at.
struct Walk {
    gait: Gait,
    start: usize,
    end: usize,
    count: usize,
}

impl Walk {
    /// The phases of `keys` (file frames) strictly inside the range and within a cycle.
    fn phases(&self, keys: &[usize]) -> Vec<f64> {
        keys.iter()
            .filter(|&&k| k > self.start && k < self.end)
            .filter_map(|&k| self.gait.phase(k - self.start))
            .collect()
    }
}

/// `count` random keys (both ends included) over file frames `start..=end`.
fn random_keys(start: usize, end: usize, count: usize, seed: u64) -> Vec<usize> {
    let mut frames: Vec<usize> = (start + 1..end).collect();
    let inner = count.saturating_sub(2).min(frames.len());
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    // A partial Fisher-Yates shuffle: the first `inner` frames are the draw.
    for i in 0..inner {
        let j = i + (rng.next_u64() % (frames.len() - i) as u64) as usize;
        frames.swap(i, j);
    }
    let mut keys: Vec<usize> = frames[..inner].to_vec();
    keys.extend([start, end]);
    keys.sort_unstable();
    keys.dedup();
    keys
}

/// Measures every method of `comparison` (made of `clips`, prepared as
/// `prepare` says) for consistency of key phases.
pub fn across_cycles(
    clips: &[Clip],
    comparison: &Comparison,
    prepare: &Preparation,
) -> Result<Consistency> {
    let mut gaits = Vec::new();
    let mut walks: Vec<(usize, Walk)> = Vec::new();
    for (c, (clip, file)) in clips.iter().zip(&comparison.files).enumerate() {
        let prepared = Prepared::new(clip, prepare)?;
        let (start, end) = (prepared.span.start.0, prepared.span.end.0);
        match Gait::of(&prepared.clip) {
            Ok(gait) => {
                gaits.push(ClipGait {
                    file: file.file.clone(),
                    foot: Some(gait.foot.clone()),
                    strikes: gait.strikes.len(),
                    cycles: gait.cycles.len(),
                    mean_cycle_frames: gait.mean_cycle(),
                    no_gait: None,
                });
                walks.push((
                    c,
                    Walk {
                        gait,
                        start,
                        end,
                        count: file.count,
                    },
                ));
            }
            Err(why) => gaits.push(ClipGait {
                file: file.file.clone(),
                foot: None,
                strikes: 0,
                cycles: 0,
                mean_cycle_frames: 0.0,
                no_gait: Some(why.to_string()),
            }),
        }
    }
    let mut methods = Vec::new();
    if walks.len() >= 2 {
        for (m, name) in comparison.methods.iter().enumerate() {
            let runs = walks
                .iter()
                .map(|(c, _)| comparison.files[*c].methods[m].runs.len())
                .min()
                .unwrap_or(0);
            let per_run: Vec<Vec<Vec<f64>>> = (0..runs)
                .map(|r| {
                    walks
                        .iter()
                        .map(|(c, w)| w.phases(&comparison.files[*c].methods[m].runs[r].keyframes))
                        .collect()
                })
                .collect();
            methods.extend(summarise(name, &per_run));
        }
        let per_run: Vec<Vec<Vec<f64>>> = (0..comparison.seeds)
            .map(|seed| {
                walks
                    .iter()
                    .map(|(_, w)| w.phases(&random_keys(w.start, w.end, w.count, seed)))
                    .collect()
            })
            .collect();
        methods.extend(summarise(RANDOM, &per_run));
    }
    Ok(Consistency {
        clips: gaits,
        methods,
    })
}

/// A method's row from its phase sets, run by run; `None` when no run has a pair to compare.
fn summarise(name: &str, per_run: &[Vec<Vec<f64>>]) -> Option<MethodSpread> {
    let measured: Vec<(f64, f64, usize)> = per_run
        .iter()
        .filter_map(|sets| {
            spread(sets).map(|(raw, ratio)| (raw, ratio, sets.iter().map(Vec::len).sum()))
        })
        .collect();
    if measured.is_empty() {
        return None;
    }
    let n = measured.len() as f64;
    Some(MethodSpread {
        method: name.to_string(),
        phased_keys: measured.iter().map(|m| m.2 as f64).sum::<f64>() / n,
        spread: measured.iter().map(|m| m.0).sum::<f64>() / n,
        vs_chance: measured.iter().map(|m| m.1).sum::<f64>() / n,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances_wrap_around_the_cycle() {
        assert!((circular_distance(0.05, 0.95) - 0.1).abs() < 1e-12);
        assert!((circular_distance(0.2, 0.7) - 0.5).abs() < 1e-12);
        assert_eq!(circular_distance(0.3, 0.3), 0.0);
    }

    #[test]
    fn same_phases_have_no_spread() {
        let sets = vec![vec![0.1, 0.6], vec![0.6, 0.1, 0.1], vec![0.1, 0.6]];
        assert_eq!(spread(&sets), Some((0.0, 0.0)));
        assert_eq!(spread(&[vec![0.5]]), None);
        assert_eq!(spread(&[vec![0.5], vec![]]), None);
    }

    #[test]
    fn chance_matches_a_simulation() {
        // Mean distance from a uniform phase to the nearest of a fixed set.
        let set = [0.1, 0.15, 0.5, 0.8];
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let trials = 200_000;
        let mut total = 0.0;
        for _ in 0..trials {
            let u = rng.next_u64() as f64 / u64::MAX as f64;
            total += set
                .iter()
                .map(|&q| circular_distance(u, q))
                .fold(f64::INFINITY, f64::min);
        }
        let mean = total / trials as f64;
        assert!((mean - chance_distance(&set)).abs() < 1e-3, "{mean}");
        // Gaps 0.05, 0.35, 0.3, 0.3.
        let by_hand = (0.05f64.powi(2) + 0.35f64.powi(2) + 2.0 * 0.3f64.powi(2)) / 4.0;
        assert!((chance_distance(&set) - by_hand).abs() < 1e-12);
        // One phase: a quarter of a cycle on average; evenly spread m: 1 / (4m).
        assert!((chance_distance(&[0.7]) - 0.25).abs() < 1e-12);
        assert!((chance_distance(&[0.0, 0.25, 0.5, 0.75]) - 1.0 / 16.0).abs() < 1e-12);
    }

    #[test]
    fn random_keys_hold_the_ends_and_the_count() {
        let keys = random_keys(10, 60, 8, 3);
        assert_eq!(keys.len(), 8);
        assert_eq!((keys[0], keys[7]), (10, 60));
        assert!(keys.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(keys, random_keys(10, 60, 8, 3));
        assert_eq!(random_keys(0, 3, 9, 0), vec![0, 1, 2, 3]);
    }
}
