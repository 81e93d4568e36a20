//! `cluster`: keys as representatives of pose clusters: k-means (Lloyd's
//! iterations from a k-means++ start) over the poses of the clip, a key at
//! the frame nearest each cluster's centre, in time order.
//!
//! Poses are the metric's features (`features.rs`): channel rows, or world
//! joint positions with `--metric positions`. The end frames are always keys, so
//! the interior frames form K - 2 clusters; every cluster keeps at least one
//! frame (an emptied one takes the frame farthest from its own centre), and
//! each frame belongs to one cluster, so the K keys are distinct. Time plays
//! no part in the clustering: a pose the clip returns to (a walk's stride)
//! is one cluster, which is what sets this baseline apart from the methods
//! that follow the curve. The start is drawn from a fixed seed
//! (`ChaCha8Rng::seed_from_u64(0)`) and the assignment is computed in
//! parallel but summed in frame order, so the keys do not depend on threads.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde_json::{Map, Value};

use super::features::{Features, squared_distance};
use super::{Problem, Selection, Selector, count_params, resolve_count, trivial_keys, with_ends};
use crate::error::Result;

/// Lloyd iterations at most (they usually settle in a few dozen).
const ROUNDS: usize = 100;

/// k-means of poses, a key per cluster.
#[derive(Debug, Clone, PartialEq)]
pub struct Cluster {
    /// Number of keys; `None` uses the exact optimum's count.
    pub count: Option<usize>,
}

/// The nearest of `centres` to `row`, and its squared distance (the earlier on ties).
fn nearest(centres: &[Vec<f64>], row: &[f64]) -> (usize, f64) {
    centres
        .iter()
        .enumerate()
        .map(|(c, centre)| (c, squared_distance(centre, row)))
        .fold((0, f64::INFINITY), |b, x| if x.1 < b.1 { x } else { b })
}

/// k-means++: the first centre uniformly, each next one with probability
/// proportional to the squared distance to the nearest centre so far.
fn seeds(features: &Features, frames: &[usize], clusters: usize) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let first = frames[rng.random_range(0..frames.len())];
    let mut centres = vec![features.row(first).to_vec()];
    let mut gaps: Vec<f64> = frames
        .iter()
        .map(|&n| squared_distance(features.row(n), &centres[0]))
        .collect();
    while centres.len() < clusters {
        let total: f64 = gaps.iter().sum();
        let pick = if total > 0.0 {
            let mut target = rng.random::<f64>() * total;
            gaps.iter()
                .position(|&g| {
                    target -= g;
                    target < 0.0 && g > 0.0
                })
                .unwrap_or_else(|| gaps.iter().rposition(|&g| g > 0.0).expect("total > 0"))
        } else {
            // Every frame sits on a centre: any frame will do, the fill below keeps clusters apart.
            centres.len() % frames.len()
        };
        let row = features.row(frames[pick]).to_vec();
        for (g, &n) in gaps.iter_mut().zip(frames) {
            *g = g.min(squared_distance(features.row(n), &row));
        }
        centres.push(row);
    }
    centres
}

/// The cluster of each of `frames` after Lloyd's iterations, every cluster non-empty.
fn assign(features: &Features, frames: &[usize], clusters: usize) -> Vec<Vec<f64>> {
    let mut centres = seeds(features, frames, clusters);
    let mut labels: Vec<usize> = vec![usize::MAX; frames.len()];
    for _ in 0..ROUNDS {
        let found: Vec<(usize, f64)> = frames
            .par_iter()
            .map(|&n| nearest(&centres, features.row(n)))
            .collect();
        let mut next: Vec<usize> = found.iter().map(|&(c, _)| c).collect();
        keep_every_cluster(&mut next, &found, clusters);
        let changed = next != labels;
        labels = next;
        centres = means(features, frames, &labels, clusters);
        if !changed {
            break;
        }
    }
    centres
}

/// Gives an emptied cluster the frame farthest from its centre among the
/// clusters with more than one frame.
fn keep_every_cluster(labels: &mut [usize], found: &[(usize, f64)], clusters: usize) {
    let mut sizes = vec![0usize; clusters];
    for &l in labels.iter() {
        sizes[l] += 1;
    }
    let mut taken = vec![false; labels.len()];
    for empty in 0..clusters {
        if sizes[empty] > 0 {
            continue;
        }
        let far = (0..labels.len())
            .filter(|&f| !taken[f] && sizes[labels[f]] > 1)
            .fold(None, |b: Option<usize>, f| match b {
                Some(g) if found[g].1 >= found[f].1 => Some(g),
                _ => Some(f),
            })
            .expect("fewer clusters than frames");
        sizes[labels[far]] -= 1;
        labels[far] = empty;
        sizes[empty] = 1;
        taken[far] = true;
    }
}

/// The mean pose of each cluster, summed in frame order.
fn means(
    features: &Features,
    frames: &[usize],
    labels: &[usize],
    clusters: usize,
) -> Vec<Vec<f64>> {
    let width = features.width();
    let mut sums = vec![vec![0.0; width]; clusters];
    let mut sizes = vec![0usize; clusters];
    for (&n, &l) in frames.iter().zip(labels) {
        for (s, &v) in sums[l].iter_mut().zip(features.row(n)) {
            *s += v;
        }
        sizes[l] += 1;
    }
    for (sum, &size) in sums.iter_mut().zip(&sizes) {
        for s in sum.iter_mut() {
            *s /= size.max(1) as f64;
        }
    }
    sums
}

/// Sorted keys: both ends, and for each of K - 2 clusters of the interior
/// frames the member nearest its centre.
pub(crate) fn cluster_keys(features: &Features, count: usize) -> Vec<usize> {
    let n = features.frames();
    if let Some(keys) = trivial_keys(n) {
        return keys;
    }
    let clusters = count.clamp(2, n) - 2;
    if clusters == 0 {
        return vec![0, n - 1];
    }
    let interior: Vec<usize> = (1..n - 1).collect();
    let centres = assign(features, &interior, clusters);
    // The final assignment, kept non-empty the same way, then each cluster's nearest member.
    let found: Vec<(usize, f64)> = interior
        .par_iter()
        .map(|&f| nearest(&centres, features.row(f)))
        .collect();
    let mut labels: Vec<usize> = found.iter().map(|&(c, _)| c).collect();
    keep_every_cluster(&mut labels, &found, clusters);
    let mut chosen: Vec<Option<(f64, usize)>> = vec![None; clusters];
    for (&f, &l) in interior.iter().zip(&labels) {
        let d = squared_distance(features.row(f), &centres[l]);
        if chosen[l].is_none_or(|(best, _)| d < best) {
            chosen[l] = Some((d, f));
        }
    }
    with_ends(n, chosen.into_iter().flatten().map(|(_, f)| f).collect())
}

impl Selector for Cluster {
    fn name(&self) -> &'static str {
        "cluster"
    }

    fn params(&self) -> Map<String, Value> {
        count_params(self.count)
    }

    fn select(&self, problem: &Problem<'_>) -> Result<Selection> {
        let k = resolve_count(problem, self.count)?;
        Ok(Selection::direct(cluster_keys(&Features::of(problem), k)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn three_separate_poses_give_one_key_each() {
        // Interior frames hold three distinct poses, in blocks.
        let values: Vec<f64> = (0..14)
            .map(|n| match n {
                1..=4 => 10.0,
                5..=8 => 20.0 + (n % 2) as f64 * 0.1,
                9..=12 => 30.0,
                _ => 0.0,
            })
            .collect();
        let f = Features::centred(14, 1, values);
        let keys = cluster_keys(&f, 5);
        assert_eq!(keys.len(), 5);
        assert_eq!(keys[0], 0);
        assert_eq!(keys[4], 13);
        assert!((1..=4).contains(&keys[1]), "{keys:?}");
        assert!((5..=8).contains(&keys[2]), "{keys:?}");
        assert!((9..=12).contains(&keys[3]), "{keys:?}");
    }

    #[test]
    fn identical_poses_still_give_distinct_keys() {
        let f = Features::centred(10, 2, vec![1.0; 20]);
        let keys = cluster_keys(&f, 6);
        assert_eq!(keys.len(), 6);
        assert!(keys.windows(2).all(|w| w[0] < w[1]), "{keys:?}");
    }
}
