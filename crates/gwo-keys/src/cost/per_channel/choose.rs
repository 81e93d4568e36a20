//! Choosing every group's keys for one budget: a shortest path per group
//! under one price per key point, the price bisected to a count of points,
//! and the points left over filled where they lower the error most.

use rayon::prelude::*;

use super::{ChannelKeys, Group, LineCosts, Spans, groups};
use crate::clip::motion::Motion;
use crate::clip::skeleton::Skeleton;
use crate::cost::locks::Locks;
use crate::vocabulary::Interpolation;

/// One group's least `cost + price x keys` over its own key frames: a
/// shortest path with frames as nodes. Locked frames are never jumped over,
/// and no segment is longer than `max_gap`.
///
/// The scan back from each frame `j` stops, exactly, once no earlier key can
/// win. What makes that early is a second array, `low[i]`: a lower bound on
/// what any path has spent by frame `i` if its last key `k` is at or before
/// `i` (and within reach of the frames after `i`), the open segment counted
/// at the residual of the best line through the key at `k`. The chord from
/// `k` to `j` passes through both keys, and the residual is superadditive,
/// so that path costs at least `best[k]`, plus the residual over `k+1..=i`
/// of the lines through the key at `k`, plus the residual over `i+1..j` of
/// the lines through the key at `j` (`to_j` of [`LineCosts::segment`]),
/// plus `price`: at least `low[i] + to_j + price`.
///
/// `low[j - 1]` comes free from the scan for `j`, which computes the
/// residual over `i+1..=j-1` of the lines through the key at `i` (`from_i`)
/// for every key `i` it visits: the least `best[i] + from_i` among them, and
/// where the scan stopped early at `i`, `low[i]` plus the free residual over
/// `i+1..=j-1` (`bound(i, j)`) for the keys below.
///
/// Also returns whether a scan ran out at `max_gap` rather than stopping at
/// its bound (then a longer reach might have found a better key).
fn shortest(
    lines: &LineCosts,
    spans: &Spans,
    price: f64,
    locks: Option<&Locks>,
    max_gap: usize,
) -> (Vec<usize>, f64, bool) {
    // The inner loop compiled for the usual group widths.
    match lines.width() {
        1 => shortest_of::<1>(lines, spans, price, locks, max_gap),
        3 => shortest_of::<3>(lines, spans, price, locks, max_gap),
        _ => shortest_of::<0>(lines, spans, price, locks, max_gap),
    }
}

/// [`shortest`], its segment costs for groups of `W` channels (0: any).
fn shortest_of<const W: usize>(
    lines: &LineCosts,
    spans: &Spans,
    price: f64,
    locks: Option<&Locks>,
    max_gap: usize,
) -> (Vec<usize>, f64, bool) {
    let n = lines.frames();
    if n <= 1 {
        return ((0..n).collect(), price * n as f64, false);
    }
    let free = locks.is_none_or(|l| l.frames().is_empty()) && n - 1 <= max_gap;
    if free {
        let ends = lines.cost(0, n - 1);
        // A group its two end keys rebuild exactly (constant or straight)
        // needs no other.
        if ends <= 0.0 {
            return (vec![0, n - 1], 2.0 * price, false);
        }
        // A key anywhere lowers the error by at most the ends' error: above
        // that price the two ends are the answer.
        if price > ends {
            return (vec![0, n - 1], price + ends + price, false);
        }
    }
    let locked = locks.map_or(&[][..], |l| l.frames());
    let mut best = vec![f64::INFINITY; n];
    let mut low = vec![0.0; n];
    let mut from = vec![0usize; n];
    best[0] = price;
    low[0] = price;
    let (mut floor, mut next_lock) = (0, 0);
    // Whether some scan stopped at the gap limit rather than by its bound.
    let mut cut = false;
    for j in 1..n {
        // The last locked frame before `j`.
        while next_lock < locked.len() && locked[next_lock] < j {
            floor = locked[next_lock];
            next_lock += 1;
        }
        let lowest = j.saturating_sub(max_gap).max(floor);
        // The key just before `j` first: it needs no bound.
        let mut b = best[j - 1] + lines.cost(j - 1, j) + price;
        let mut at = j - 1;
        let mut least = best[j - 1];
        let mut stopped = false;
        for i in (lowest..j - 1).rev() {
            let s = lines.segment(spans, i, j, if W == 0 { lines.width() } else { W });
            if low[i] + s.to_j + price >= b {
                least = least.min(low[i] + lines.bound(i, j));
                stopped = true;
                break;
            }
            least = least.min(best[i] + s.from_i);
            let v = best[i] + s.cost + price;
            if v < b {
                (b, at) = (v, i);
            }
        }
        // A scan that ran out at the gap limit, not at its bound, may have
        // missed a key a longer reach would have taken.
        cut |= !stopped && lowest > floor;
        best[j] = b;
        from[j] = at;
        low[j - 1] = least;
    }
    let mut keys = vec![n - 1];
    while let Some(&k) = keys.last() {
        if k == 0 {
            break;
        }
        keys.push(from[k]);
    }
    keys.reverse();
    (keys, best[n - 1], cut)
}

/// The weighted error of every group keyed at its two ends alone (no
/// locks): the Emax of per-channel keys, and the scale of their prices.
pub fn ends_error(
    motion: &Motion,
    skeleton: &Skeleton,
    interp: Interpolation,
    weights: &[f64],
) -> f64 {
    let n = motion.frames();
    if n < 2 {
        return 0.0;
    }
    groups(skeleton, interp)
        .iter()
        .map(|g| {
            let w: Vec<f64> = g.columns.iter().map(|&c| weights[c]).collect();
            LineCosts::new(motion, &g.columns, &w).cost(0, n - 1)
        })
        .sum()
}

/// What [`choose`] is asked for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Budget {
    /// A price per key point, in units of the weighted squared error.
    Price(f64),
    /// A total of key points.
    Points(usize),
}

/// What [`choose`] found.
#[derive(Debug, Clone)]
pub struct Chosen {
    /// The keys, per group.
    pub keys: ChannelKeys,
    /// The price per key point of the last shortest paths.
    pub price: f64,
    /// The weighted straight-line error of the keys (before any cubic polish).
    pub error: f64,
    /// With a points budget: a lower bound on the least weighted error of any
    /// key set within it (the Lagrangian bound); equal to `error` when exact.
    pub error_bound: Option<f64>,
}

/// Chooses every group's keys for `budget`: see the module comment.
pub fn choose(
    motion: &Motion,
    skeleton: &Skeleton,
    interp: Interpolation,
    weights: &[f64],
    budget: Budget,
    locks: Option<&Locks>,
    max_gap: usize,
) -> Chosen {
    let mut groups = groups(skeleton, interp);
    let lines: Vec<LineCosts> = groups
        .iter()
        .map(|g| {
            let w: Vec<f64> = g.columns.iter().map(|&c| weights[c]).collect();
            LineCosts::new(motion, &g.columns, &w)
        })
        .collect();
    let spans = Spans::new(motion.frames());
    // Every group's path at one price per point, each scan reaching back at
    // most its group's window; also whether every path is the one the full
    // reach would give (no scan ran out at a window shorter than the gap
    // limit).
    let solve_within = |price: f64, windows: &[usize]| -> (Vec<(Vec<usize>, f64)>, bool) {
        let paths: Vec<(Vec<usize>, f64, bool)> = lines
            .par_iter()
            .zip(windows)
            .map(|(l, &w)| shortest(l, &spans, price * l.columns().len() as f64, locks, w))
            .collect();
        let full_reach = paths
            .iter()
            .zip(windows)
            .all(|(p, &w)| !p.2 || w >= max_gap);
        let paths = paths.into_iter().map(|(k, v, _)| (k, v)).collect();
        (paths, full_reach)
    };
    let full = vec![max_gap; lines.len()];
    let solve = |price: f64| solve_within(price, &full).0;
    // While the price is bisected, each group's scan reaches four times its
    // longest segment at the last price (and 32 frames), within the gap limit.
    let windows_after = |paths: &[(Vec<usize>, f64)]| -> Vec<usize> {
        paths
            .iter()
            .map(|(k, _)| {
                let longest = k.windows(2).map(|w| w[1] - w[0]).max().unwrap_or(1);
                (4 * longest + 32).min(max_gap)
            })
            .collect()
    };
    let points = |paths: &[(Vec<usize>, f64)]| -> usize {
        paths
            .iter()
            .zip(&lines)
            .map(|((k, _), l)| k.len() * l.columns().len())
            .sum()
    };
    let finish = |groups: &mut Vec<Group>, paths: Vec<(Vec<usize>, f64)>| {
        for (g, (k, _)) in groups.iter_mut().zip(paths) {
            g.keys = k;
        }
    };
    let error_of = |groups: &[Group]| -> f64 {
        groups
            .iter()
            .zip(&lines)
            .map(|(g, l)| l.total(&g.keys))
            .sum()
    };
    match budget {
        Budget::Price(price) => {
            let paths = solve(price);
            finish(&mut groups, paths);
            let error = error_of(&groups);
            Chosen {
                keys: ChannelKeys { groups },
                price,
                error,
                error_bound: None,
            }
        }
        Budget::Points(target) => {
            // Bisect the price (on a log scale) for the most points within the target.
            let scale: f64 = lines
                .iter()
                .map(|l| l.cost(0, l.frames().saturating_sub(1)))
                .sum::<f64>()
                .max(1e-300);
            let (mut lo, mut hi) = (scale * 1e-16, scale * 10.0);
            // The full-reach paths at `hi`, when known (a re-solve otherwise).
            let first = solve(hi);
            let (mut lo_points, mut hi_points) = (usize::MAX, points(&first));
            let mut windows = windows_after(&first);
            let mut below = Some(first);
            let widest = lines.iter().map(|l| l.columns().len()).max().unwrap_or(1);
            let slack = target / 1000 + 2 * widest;
            if hi_points < target {
                // Secant steps on log price against log points, kept inside the
                // middle of the bracket so that it always shrinks.
                for step in 0..60 {
                    let t = if lo_points == usize::MAX || step % 3 == 2 {
                        0.5
                    } else {
                        let (a, b) = ((lo_points as f64).ln(), (hi_points as f64).ln());
                        ((a - (target as f64).ln()) / (a - b)).clamp(0.1, 0.9)
                    };
                    let mid = (lo.ln() + t * (hi.ln() - lo.ln())).exp();
                    let (paths, full_reach) = solve_within(mid, &windows);
                    let p = points(&paths);
                    windows = windows_after(&paths);
                    if p <= target {
                        (hi, hi_points) = (mid, p);
                        // The windowed paths are the full reach's when no
                        // window cut a scan short.
                        below = full_reach.then_some(paths);
                    } else {
                        (lo, lo_points) = (mid, p);
                    }
                    // Close enough when the bracket's two answers differ by a few
                    // groups' keys: the fill below places the rest.
                    let close = lo_points != usize::MAX && lo_points - hi_points <= slack;
                    if hi_points == target || close || hi / lo < 1.0 + 1e-9 {
                        break;
                    }
                }
            }
            // The answer's own paths, with the full reach.
            let below = below.unwrap_or_else(|| solve(hi));
            let dual: f64 = below.iter().map(|(_, v)| v).sum::<f64>() - hi * target as f64;
            let exact = points(&below) == target;
            finish(&mut groups, below);
            fill(&mut groups, &lines, target);
            let error = error_of(&groups);
            Chosen {
                keys: ChannelKeys { groups },
                price: hi,
                error,
                error_bound: Some(if exact {
                    error
                } else {
                    dual.max(0.0).min(error)
                }),
            }
        }
    }
}

/// Adds keys, the largest error drop per key point first, until the groups
/// hold `target` points (or no key can be added without passing it).
fn fill(groups: &mut [Group], lines: &[LineCosts], target: usize) {
    use std::collections::BinaryHeap;
    /// A candidate split: gain per point, then the lower group and frame first.
    #[derive(PartialEq)]
    struct Split {
        per: f64,
        group: usize,
        i: usize,
        m: usize,
        j: usize,
    }
    impl Eq for Split {}
    impl Ord for Split {
        fn cmp(&self, other: &Self) -> std::cmp::Ordering {
            self.per
                .total_cmp(&other.per)
                .then(other.group.cmp(&self.group))
                .then(other.m.cmp(&self.m))
        }
    }
    impl PartialOrd for Split {
        fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
            Some(self.cmp(other))
        }
    }
    let split = |g: usize, i: usize, j: usize| -> Option<Split> {
        let l = &lines[g];
        let whole = l.cost(i, j);
        let (gain, m) = (i + 1..j)
            .map(|m| (whole - l.cost(i, m) - l.cost(m, j), m))
            .max_by(|a, b| a.0.total_cmp(&b.0).then(b.1.cmp(&a.1)))?;
        Some(Split {
            per: gain / l.columns().len() as f64,
            group: g,
            i,
            m,
            j,
        })
    };
    let mut have: usize = groups.iter().map(|g| g.keys.len() * g.columns.len()).sum();
    let mut heap = BinaryHeap::new();
    for (g, group) in groups.iter().enumerate() {
        for w in group.keys.windows(2) {
            heap.extend(split(g, w[0], w[1]));
        }
    }
    while have < target {
        let Some(s) = heap.pop() else { break };
        let width = groups[s.group].columns.len();
        if have + width > target {
            continue;
        }
        let keys = &mut groups[s.group].keys;
        let at = keys.binary_search(&s.m).unwrap_err();
        keys.insert(at, s.m);
        have += width;
        heap.extend(split(s.group, s.i, s.m));
        heap.extend(split(s.group, s.m, s.j));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shortest_path_is_the_brute_force_optimum() {
        let frames = 11;
        let values: Vec<f64> = (0..frames)
            .map(|n| ((n * n) % 7) as f64 + (n as f64 * 0.9).sin())
            .collect();
        let m = Motion::from_rows(frames, 1, values);
        let lines = LineCosts::new(&m, &[0], &[1.0]);
        for price in [0.01, 0.3, 2.0, 40.0] {
            let (keys, value, _) = shortest(&lines, &Spans::new(frames), price, None, usize::MAX);
            // Every key set holding both ends.
            let mut best = f64::INFINITY;
            for mask in 0u32..1 << (frames - 2) {
                let mut k = vec![0];
                k.extend((1..frames - 1).filter(|f| mask & (1 << (f - 1)) != 0));
                k.push(frames - 1);
                best = best.min(lines.total(&k) + price * k.len() as f64);
            }
            assert!(
                (value - best).abs() <= 1e-9 * best,
                "price {price}: {value} vs {best}"
            );
            assert!((lines.total(&keys) + price * keys.len() as f64 - best).abs() <= 1e-9 * best);
        }
    }
}
