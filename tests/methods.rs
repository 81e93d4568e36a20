//! Every selection method against the exact solver: on a fixture with a known
//! answer, on random motions against brute force, and on the real clips; the
//! minimax of `salient` and the greedy removal of `decimate` against naive
//! re-implementations, and the newer methods on 1 and 2 threads.

mod common;

use common::{all_key_sets, fixture, naive_error, rows_of, shared_mocap};
use gwo_keys::clip::motion::Motion;
use gwo_keys::clip::skeleton::{Channel, Joint, Skeleton};
use gwo_keys::cost::objective::Objective;
use gwo_keys::io::bvh;
use gwo_keys::method::cluster::Cluster;
use gwo_keys::method::decimate::{Decimate, decimate_to_count};
use gwo_keys::method::distance_curve::DistanceCurve;
use gwo_keys::method::ga::Ga;
use gwo_keys::method::gwo::Gwo;
use gwo_keys::method::motion_saliency::Saliency;
use gwo_keys::method::optimal::Optimal;
use gwo_keys::method::pso::Pso;
use gwo_keys::method::qpso::Qpso;
use gwo_keys::method::quaternion::Quaternion;
use gwo_keys::method::salient_poses::{Salient, minimax_levels};
use gwo_keys::method::simplify::Simplify;
use gwo_keys::method::uniform::Uniform;
use gwo_keys::method::{Problem, Selector};
use gwo_keys::solve::optimal;
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The count-driven methods, each asked for `k` keys.
fn counted(k: usize) -> Vec<Box<dyn Selector>> {
    let count = Some(k);
    vec![
        Box::new(Uniform { count }),
        Box::new(Saliency { count }),
        Box::new(Quaternion { count }),
        Box::new(DistanceCurve { count }),
        Box::new(Simplify { count }),
        Box::new(Cluster { count }),
        Box::new(Decimate { count }),
        Box::new(Salient { count }),
        Box::new(Optimal { count }),
    ]
}

fn check_keys(name: &str, keys: &[usize], n: usize) {
    assert_eq!(keys.first(), Some(&0), "{name}");
    assert_eq!(keys.last(), Some(&(n - 1)), "{name}");
    assert!(keys.windows(2).all(|w| w[0] < w[1]), "{name}: {keys:?}");
}

#[test]
fn every_count_method_is_scored_on_the_known_answer_and_optimal_finds_it() {
    let clip = bvh::load(&fixture("piecewise_linear.bvh")).unwrap();
    let obj = Objective::new(&clip.motion, 0.3);
    let problem = Problem::with_skeleton(&clip.motion, &clip.skeleton, &obj);
    let rows = rows_of(&clip.motion);
    let corners = [0, 17, 40, 41, 77, 103, 119];
    for method in counted(7) {
        let sel = method.select(&problem).unwrap();
        check_keys(method.name(), &sel.keys, rows.len());
        if sel.keys.len() != 7 {
            assert!(
                !sel.notes.is_empty(),
                "{}: missed the count silently",
                method.name()
            );
        }
        let e = naive_error(&rows, &sel.keys);
        assert!(e >= 0.0 && e.is_finite(), "{}", method.name());
        if method.name() == "optimal" {
            assert_eq!(sel.keys, corners);
            assert!(e < 1e-20);
        }
    }
    // Simplify splits at the farthest corner first and finds all of them here;
    // removing the cheapest frame never removes a corner before a frame on a
    // straight piece; and the corners are the one 7-key set with no frame off its chord.
    for method in [
        Box::new(Simplify { count: Some(7) }) as Box<dyn Selector>,
        Box::new(Decimate { count: Some(7) }),
        Box::new(Salient { count: Some(7) }),
    ] {
        let sel = method.select(&problem).unwrap();
        assert_eq!(sel.keys, corners, "{}", method.name());
    }
    let levels = minimax_levels(&problem, 8).unwrap();
    assert!(levels[7] < 1e-9 && levels[8] < 1e-9, "{levels:?}");
    assert!(levels[6] > 1.0, "{levels:?}");
    // Seven clusters of poses: seven distinct keys, but not the corners.
    let clustered = Cluster { count: Some(7) }.select(&problem).unwrap();
    assert_eq!(clustered.keys.len(), 7);
    assert!(naive_error(&rows, &clustered.keys) > 1.0);
    // The optimizers reach the fitness optimum on this clip.
    let best = obj.fitness(&optimal::minimum_fitness_keys(&obj));
    for method in [
        Box::new(Gwo::default()) as Box<dyn Selector>,
        Box::new(Pso::default()),
        Box::new(Ga::default()),
        Box::new(Qpso::default()),
    ] {
        let sel = method.select(&problem).unwrap();
        check_keys(method.name(), &sel.keys, rows.len());
        assert!(
            obj.fitness(&sel.keys) <= best * (1.0 + 1e-9),
            "{}",
            method.name()
        );
    }
}

/// A skeleton of `joints` chained joints with three rotation channels each (ZXY).
fn rotation_skeleton(joints: usize) -> Skeleton {
    Skeleton {
        joints: (0..joints)
            .map(|j| Joint {
                name: format!("j{j}"),
                parent: j.checked_sub(1),
                offset: [0.0, 1.0, 0.0],
                channels: vec![Channel::Zrotation, Channel::Xrotation, Channel::Yrotation],
                first_column: 3 * j,
                end_site: None,
                line: 0,
            })
            .collect(),
    }
}

fn rotation_motion() -> impl Strategy<Value = (Motion, usize)> {
    (3usize..=12, 1usize..=2).prop_flat_map(|(frames, joints)| {
        prop::collection::vec(-170.0f64..170.0, frames * joints * 3)
            .prop_map(move |v| (Motion::from_rows(frames, joints * 3, v), joints))
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn no_method_beats_the_exact_minimum_error_at_its_count((m, joints) in rotation_motion(), pick in 0usize..100) {
        let n = m.frames();
        let k = 2 + pick % (n - 1);
        let skeleton = rotation_skeleton(joints);
        let obj = Objective::new(&m, 0.3);
        let problem = Problem::with_skeleton(&m, &skeleton, &obj);
        let rows = rows_of(&m);
        let sets = all_key_sets(n);
        for method in counted(k) {
            let sel = method.select(&problem).unwrap();
            check_keys(method.name(), &sel.keys, n);
            let floor = sets
                .iter()
                .filter(|s| s.len() == sel.keys.len())
                .map(|s| naive_error(&rows, s))
                .fold(f64::INFINITY, f64::min);
            let e = naive_error(&rows, &sel.keys);
            prop_assert!(e >= floor - 1e-9 * floor.max(1e-9), "{}: {} < {}", method.name(), e, floor);
            if method.name() == "optimal" {
                prop_assert!(e <= floor + 1e-9 * floor.max(1e-9));
            }
            if method.name() != "quaternion" && method.name() != "distance-curve" {
                prop_assert_eq!(sel.keys.len(), k, "{}", method.name());
            }
        }
    }
}

#[test]
fn real_clips_no_method_beats_the_exact_minimum_at_its_count() {
    let Some(dir) = shared_mocap("real_clips_no_method_beats_the_exact_minimum_at_its_count")
    else {
        return;
    };
    for path in common::bvh_files(&dir) {
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let clip = bvh::load(&path).unwrap();
        let obj = Objective::new(&clip.motion, 0.3);
        let problem = Problem::with_skeleton(&clip.motion, &clip.skeleton, &obj);
        let rows = rows_of(&clip.motion);
        let k = optimal::minimum_fitness_keys(&obj).len();
        let floors = optimal::minimum_errors_up_to(&obj, k + 5);
        for method in counted(k) {
            let sel = method.select(&problem).unwrap();
            check_keys(method.name(), &sel.keys, rows.len());
            let c = sel.keys.len();
            assert!(
                c.abs_diff(k) <= 5,
                "{name} {}: {c} keys for {k}",
                method.name()
            );
            let e = naive_error(&rows, &sel.keys);
            assert!(
                e >= floors[c] * (1.0 - 1e-9),
                "{name} {}: {e} below the minimum {}",
                method.name(),
                floors[c]
            );
        }
    }
}

/// A motion of `frames` x `channels` random-walk values from `seed`.
fn random_walk(seed: u64, frames: usize, channels: usize) -> Motion {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut values = Vec::with_capacity(frames * channels);
    let mut at = vec![0.0f64; channels];
    for _ in 0..frames {
        for a in &mut at {
            *a += rng.random_range(-10.0..10.0);
            values.push(*a);
        }
    }
    Motion::from_rows(frames, channels, values)
}

/// The largest squared distance of a frame from the chord of its keys, naively.
fn naive_largest(rows: &[Vec<f64>], keys: &[usize]) -> f64 {
    let mut largest = 0.0f64;
    for w in keys.windows(2) {
        for n in w[0] + 1..w[1] {
            let t = (n - w[0]) as f64 / (w[1] - w[0]) as f64;
            let d: f64 = rows[n]
                .iter()
                .zip(rows[w[0]].iter().zip(&rows[w[1]]))
                .map(|(&f, (&a, &b))| (f - (a + t * (b - a))).powi(2))
                .sum();
            largest = largest.max(d);
        }
    }
    largest
}

#[test]
fn salient_reaches_the_brute_force_minimax_at_every_count() {
    let n = 12;
    let sets = all_key_sets(n);
    for seed in 0..6 {
        let m = random_walk(seed, n, 1 + seed as usize % 3);
        let rows = rows_of(&m);
        // Without locks, and with frame 5 locked (only sets keying it count).
        for locks in [vec![], vec![5]] {
            let obj = Objective::new(&m, 0.3).with_locks(&locks);
            let problem = Problem::new(&m, &obj);
            let levels = minimax_levels(&problem, n).unwrap();
            let lowest = 2 + locks.len();
            for (k, level) in levels.iter().enumerate().skip(lowest) {
                let floor = sets
                    .iter()
                    .filter(|s| s.len() == k && locks.iter().all(|l| s.contains(l)))
                    .map(|s| naive_largest(&rows, s))
                    .fold(f64::INFINITY, f64::min);
                let keys = Salient { count: Some(k) }.select(&problem).unwrap().keys;
                check_keys("salient", &keys, n);
                assert_eq!(keys.len(), k);
                assert!(locks.iter().all(|l| keys.contains(l)), "{keys:?}");
                let got = naive_largest(&rows, &keys);
                let tolerance = 1e-9 * floor.max(1e-9);
                assert!(
                    (got - floor).abs() <= tolerance,
                    "seed {seed} locks {locks:?} k {k}: {got} against {floor}"
                );
                let level = level * level;
                assert!(
                    (level - floor).abs() <= tolerance,
                    "level {k}: {level} against {floor}"
                );
            }
        }
    }
}

/// Greedy removal written out: every candidate removal scored by the naive
/// error of the whole key set, the least (earliest among equals) taken.
fn naive_decimate(rows: &[Vec<f64>], count: usize) -> Vec<usize> {
    let mut keys: Vec<usize> = (0..rows.len()).collect();
    while keys.len() > count {
        let mut best: Option<(f64, usize)> = None;
        for at in 1..keys.len() - 1 {
            let mut fewer = keys.clone();
            fewer.remove(at);
            let e = naive_error(rows, &fewer);
            if best.is_none_or(|(b, _)| e < b) {
                best = Some((e, at));
            }
        }
        keys.remove(best.expect("an interior key").1);
    }
    keys
}

#[test]
fn decimate_matches_a_naive_greedy_removal() {
    for seed in 0..5 {
        let n = 14 + seed as usize * 3;
        let m = random_walk(100 + seed, n, 1 + seed as usize % 3);
        let rows = rows_of(&m);
        let obj = Objective::new(&m, 0.3);
        for k in 2..=n {
            assert_eq!(
                decimate_to_count(obj.costs(), k),
                naive_decimate(&rows, k),
                "seed {seed}, {k} of {n} keys"
            );
        }
    }
}

#[test]
fn decimate_keeps_locked_frames_and_the_gap_limit() {
    let m = random_walk(7, 40, 2);
    let obj = Objective::new(&m, 0.3).with_locks(&[3, 20]).with_max_gap(9);
    let problem = Problem::new(&m, &obj);
    let keys = Decimate { count: Some(6) }.select(&problem).unwrap().keys;
    check_keys("decimate", &keys, 40);
    assert!(keys.contains(&3) && keys.contains(&20), "{keys:?}");
    assert!(keys.windows(2).all(|w| w[1] - w[0] <= 9), "{keys:?}");
}

#[test]
fn the_newer_methods_give_the_same_keys_on_1_and_2_threads() {
    let clip = bvh::load(&fixture("wave.bvh")).unwrap();
    let obj = Objective::new(&clip.motion, 0.3);
    let problem = Problem::with_skeleton(&clip.motion, &clip.skeleton, &obj);
    let methods: Vec<Box<dyn Selector>> = vec![
        Box::new(Cluster { count: Some(14) }),
        Box::new(Decimate { count: Some(14) }),
        Box::new(Salient { count: Some(14) }),
        Box::new(Qpso::default().with_search(|s| s.seed = 3)),
    ];
    for method in methods {
        let on = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| method.select(&problem).unwrap().keys)
        };
        let one = on(1);
        check_keys(method.name(), &one, clip.motion.frames());
        assert_eq!(one, on(2), "{}", method.name());
    }
}
