//! The per-channel shortest paths stop their scans early, by bounds. Here
//! they are checked against a plain shortest path that scans every earlier
//! frame: the same keys and the same value for every group, on every shared
//! clip at two prices (about a tenth of the frames as keys, and a thirtieth
//! of that), and on a fixture with locked frames and a gap limit.

mod common;

use gwo_keys::clip::Clip;
use gwo_keys::clip::euler::continuous_clip;
use gwo_keys::cost::locks::Locks;
use gwo_keys::cost::per_channel::{Budget, Chosen, LineCosts, choose, weights};
use gwo_keys::io::bvh;
use gwo_keys::vocabulary::{Interpolation, Metric};
use rayon::prelude::*;

/// The least `error + price x keys` of one group by scanning every segment
/// (ties to the later start, as the solver's scan meets them first).
fn plain(lines: &LineCosts, price: f64, locked: &[usize], max_gap: usize) -> (Vec<usize>, f64) {
    let n = lines.frames();
    let mut best = vec![f64::INFINITY; n];
    let mut from = vec![0; n];
    best[0] = price;
    for j in 1..n {
        let floor = locked.iter().rev().find(|&&f| f < j).copied().unwrap_or(0);
        let lowest = j.saturating_sub(max_gap).max(floor);
        for i in (lowest..j).rev() {
            let v = best[i] + lines.cost(i, j) + price;
            if v < best[j] {
                best[j] = v;
                from[j] = i;
            }
        }
    }
    let mut keys = vec![n - 1];
    while keys[keys.len() - 1] != 0 {
        keys.push(from[keys[keys.len() - 1]]);
    }
    keys.reverse();
    (keys, best[n - 1])
}

/// The solver's per-channel keys of `clip` (linear, joint-position weights).
fn solve(clip: &Clip, budget: Budget, locks: Option<&Locks>, max_gap: usize) -> Chosen {
    let (motion, skeleton) = (&clip.motion, &clip.skeleton);
    let w = weights(motion, skeleton, Metric::Positions);
    choose(
        motion,
        skeleton,
        Interpolation::Linear,
        &w,
        budget,
        locks,
        max_gap,
    )
}

/// Checks every group of `clip` at `price` per point against [`plain`].
fn check(name: &str, clip: &Clip, price: f64, locked: &[usize], max_gap: usize) {
    let motion = &clip.motion;
    let w = weights(motion, &clip.skeleton, Metric::Positions);
    let locks = (!locked.is_empty()).then(|| Locks::new(locked, motion.frames()));
    let chosen = solve(clip, Budget::Price(price), locks.as_ref(), max_gap);
    let mismatches: Vec<String> = chosen
        .keys
        .groups
        .par_iter()
        .filter_map(|g| {
            let gw: Vec<f64> = g.columns.iter().map(|&c| w[c]).collect();
            let lines = LineCosts::new(motion, &g.columns, &gw);
            let p = price * g.columns.len() as f64;
            let (keys, value) = plain(&lines, p, locked, max_gap);
            let ours = lines.total(&g.keys) + p * g.keys.len() as f64;
            let same_value = (ours - value).abs() <= 1e-12 * value.abs();
            (keys != g.keys || !same_value).then(|| {
                format!(
                    "{} {:?}: {} keys (value {ours}), plain {} (value {value})",
                    g.joint,
                    g.channels,
                    g.keys.len(),
                    keys.len()
                )
            })
        })
        .collect();
    assert!(
        mismatches.is_empty(),
        "{name} at price {price:e}: {}",
        mismatches.join("; ")
    );
}

#[test]
fn the_early_stopped_paths_are_the_plain_shortest_paths_on_every_shared_clip() {
    let Some(dir) = common::shared_mocap("the_early_stopped_paths_are_the_plain_shortest_paths")
    else {
        return;
    };
    let mut clips: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "bvh"))
        .collect();
    clips.sort();
    assert_eq!(clips.len(), 20, "the shared clips");
    for path in clips {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let clip = continuous_clip(&bvh::load(&path).unwrap()).into_owned();
        // The price of about a tenth of the frames' points.
        let target = clip.motion.frames() * clip.motion.channels() / 10;
        let tenth = solve(&clip, Budget::Points(target), None, usize::MAX).price;
        for price in [tenth, tenth * 30.0] {
            check(&name, &clip, price, &[], usize::MAX);
        }
    }
}

#[test]
fn locked_frames_and_a_gap_limit_are_kept_as_the_plain_path_keeps_them() {
    let clip = continuous_clip(&bvh::load(&common::fixture("wave.bvh")).unwrap()).into_owned();
    let n = clip.motion.frames();
    let locked = [n / 5, n / 2, n / 2 + 1, n - 3];
    for (price, gap) in [(1e-4, usize::MAX), (1e-2, 12), (1.0, 40), (1e3, 7)] {
        check("wave.bvh", &clip, price, &locked, gap);
        check("wave.bvh", &clip, price, &[], gap);
    }
}
