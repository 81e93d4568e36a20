//! The numbers every report carries, recomputed by the naive evaluator in
//! `common`, on every fixture and on random motions; and the invariants of
//! the methods (exact = brute force, GWO >= exact, ends always keys).

mod common;

use common::{all_key_sets, fixture, naive_error, naive_fitness, rel_diff, rows_of};
use gwo_keys::clip::motion::Motion;
use gwo_keys::cost::objective::Objective;
use gwo_keys::io::bvh;
use gwo_keys::method::MethodKind;
use gwo_keys::method::gwo::{Gwo, Variant};
use gwo_keys::method::search::{InitDensity, Refine, SearchSettings};
use gwo_keys::method::{Problem, Selector};
use gwo_keys::pipeline::ExtractConfig;
use gwo_keys::report::extract;
use gwo_keys::solve::optimal;
use proptest::prelude::*;

/// Key sets to score on a clip of n frames: ends only, every frame, strides, the optimum.
fn probe_key_sets(n: usize, optimum: &[usize]) -> Vec<Vec<usize>> {
    let mut sets = vec![optimum.to_vec(), (0..n).collect()];
    if n >= 2 {
        sets.push(vec![0, n - 1]);
        for stride in [2, 3, 7, 31] {
            let mut k: Vec<usize> = (0..n - 1).step_by(stride).collect();
            k.push(n - 1);
            sets.push(k);
        }
    }
    sets
}

#[test]
fn prefix_sums_agree_with_the_naive_evaluator_on_every_fixture() {
    for name in common::VALID_FIXTURES {
        let clip = bvh::load(&fixture(name)).unwrap();
        let rows = rows_of(&clip.motion);
        let n = rows.len();
        let obj = Objective::new(&clip.motion, 0.3);
        let optimum = optimal::minimum_fitness_keys(&obj);
        for keys in probe_key_sets(n, &optimum) {
            let naive = naive_error(&rows, &keys);
            let fast = obj.error(&keys);
            assert!(
                (fast - naive).abs() <= 1e-9 * naive.max(1e-9 * obj.error_max().max(1.0)),
                "{name} {} keys: {fast} vs {naive}",
                keys.len()
            );
            let f = naive_fitness(&rows, &keys, 0.3);
            assert!(
                rel_diff(obj.score(&keys).fitness, f) <= 1e-9,
                "{name}: fitness"
            );
            assert!(
                rel_diff(obj.fitness(&keys), f) <= 1e-9,
                "{name}: fast fitness"
            );
        }
        assert!(
            rel_diff(
                obj.error_max(),
                if n >= 2 {
                    naive_error(&rows, &[0, n - 1])
                } else {
                    0.0
                }
            ) <= 1e-9
                || obj.error_max() == 0.0
        );
    }
}

#[test]
fn every_reported_number_is_recomputable_from_the_keys() {
    for name in common::VALID_FIXTURES {
        let clip = bvh::load(&fixture(name)).unwrap();
        let rows = rows_of(&clip.motion);
        let n = rows.len();
        for method in [MethodKind::Gwo, MethodKind::Optimal] {
            let config = ExtractConfig {
                gap: true,
                ..ExtractConfig::paper(method)
            };
            let r = extract(&clip, &config).unwrap();
            assert_eq!(r.frames, n);
            assert_eq!(r.count, r.keyframes.len());
            let keys = r.key_indices();
            assert_eq!(r.compression, r.count as f64 / n as f64);
            let e = naive_error(&rows, &keys);
            assert!(
                (r.error - e).abs() <= 1e-9 * e + 1e-20,
                "{name}: E {} vs {e}",
                r.error
            );
            let emax = if n >= 2 {
                naive_error(&rows, &[0, n - 1])
            } else {
                0.0
            };
            assert!(
                (r.error_max - emax).abs() <= 1e-9 * emax + 1e-20,
                "{name}: Emax {} vs {emax}",
                r.error_max
            );
            let f = naive_fitness(&rows, &keys, 0.3);
            assert!(
                rel_diff(r.fitness, f) <= 1e-9,
                "{name}: f {} vs {f}",
                r.fitness
            );
            let of = r.optimal_fitness.unwrap();
            assert!(r.fitness >= of * (1.0 - 1e-12), "{name}: below the optimum");
            assert!(
                rel_diff(r.optimality_gap.unwrap(), r.fitness / of - 1.0) <= 1e-9
                    || r.optimality_gap == Some(0.0)
            );
        }
    }
}

#[test]
fn optimal_recovers_exact_keys_with_zero_error() {
    let clip = bvh::load(&fixture("piecewise_linear.bvh")).unwrap();
    let obj = Objective::new(&clip.motion, 0.3);
    let keys = optimal::minimum_error_keys(&obj, 7).unwrap();
    assert_eq!(keys, vec![0, 17, 40, 41, 77, 103, 119]);
    assert!(naive_error(&rows_of(&clip.motion), &keys) < 1e-20);
    // With fewer keys some corner must go, and the error becomes positive.
    let six = optimal::minimum_error_keys(&obj, 6).unwrap();
    assert!(naive_error(&rows_of(&clip.motion), &six) > 1e-3);
}

fn motion_strategy() -> impl Strategy<Value = Motion> {
    (3usize..=13, 1usize..=4).prop_flat_map(|(frames, channels)| {
        prop::collection::vec(-50.0f64..50.0, frames * channels)
            .prop_map(move |values| Motion::from_rows(frames, channels, values))
    })
}

fn brute_force_min(rows: &[Vec<f64>], weight: f64) -> f64 {
    all_key_sets(rows.len())
        .iter()
        .map(|k| naive_fitness(rows, k, weight))
        .fold(f64::INFINITY, f64::min)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn exact_solver_equals_brute_force(m in motion_strategy(), weight in 0.05f64..0.95) {
        let rows = rows_of(&m);
        let obj = Objective::new(&m, weight);
        let keys = optimal::minimum_fitness_keys(&obj);
        let best = brute_force_min(&rows, weight);
        prop_assert!(rel_diff(naive_fitness(&rows, &keys, weight), best) <= 1e-9);
    }

    #[test]
    fn exact_count_solver_equals_brute_force(m in motion_strategy(), pick in 0usize..100) {
        let rows = rows_of(&m);
        let n = rows.len();
        let count = 2 + pick % (n - 1);
        let obj = Objective::new(&m, 0.3);
        let keys = optimal::minimum_error_keys(&obj, count).unwrap();
        prop_assert_eq!(keys.len(), count);
        let best = all_key_sets(n)
            .iter()
            .filter(|k| k.len() == count)
            .map(|k| naive_error(&rows, k))
            .fold(f64::INFINITY, f64::min);
        let got = naive_error(&rows, &keys);
        prop_assert!(got <= best + 1e-9 * best.max(1e-9), "{} vs {}", got, best);
    }

    #[test]
    fn gwo_never_beats_the_optimum_and_keeps_the_ends(
        m in motion_strategy(),
        seed in 0u64..1000,
        bgwo1 in any::<bool>(),
        refine in 0usize..3,
    ) {
        let rows = rows_of(&m);
        let n = rows.len();
        let obj = Objective::new(&m, 0.3);
        let gwo = Gwo {
            search: SearchSettings {
                population: 6,
                iterations: 15,
                seed,
                init_density: if refine == 0 { InitDensity::Fixed(0.5) } else { InitDensity::Auto },
                refine: [Refine::None, Refine::Final, Refine::Alpha][refine],
                ..SearchSettings::default()
            },
            variant: if bgwo1 { Variant::Bgwo1 } else { Variant::Bgwo2 },
        };
        let sel = gwo.select(&Problem::new(&m, &obj)).unwrap();
        prop_assert_eq!(sel.keys[0], 0);
        prop_assert_eq!(*sel.keys.last().unwrap(), n - 1);
        prop_assert!(sel.keys.windows(2).all(|w| w[0] < w[1]));
        let f = naive_fitness(&rows, &sel.keys, 0.3);
        prop_assert!(f >= brute_force_min(&rows, 0.3) * (1.0 - 1e-9));
    }

    #[test]
    fn same_seed_same_keys_on_one_and_two_threads(m in motion_strategy(), seed in 0u64..1000, bgwo1 in any::<bool>()) {
        let obj = Objective::new(&m, 0.3);
        let gwo = Gwo {
            search: SearchSettings { population: 8, iterations: 20, seed, ..SearchSettings::default() },
            variant: if bgwo1 { Variant::Bgwo1 } else { Variant::Bgwo2 },
        };
        let on = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| gwo.select(&Problem::new(&m, &obj)).unwrap())
        };
        prop_assert_eq!(on(1), on(2));
    }

    #[test]
    fn exact_solver_with_a_gap_limit_equals_brute_force_within_it(m in motion_strategy(), gap in 2usize..6) {
        let rows = rows_of(&m);
        let obj = Objective::new(&m, 0.3).with_max_gap(gap);
        let keys = optimal::minimum_fitness_keys(&obj);
        prop_assert!(keys.windows(2).all(|w| w[1] - w[0] <= gap));
        let best = all_key_sets(rows.len())
            .iter()
            .filter(|k| k.windows(2).all(|w| w[1] - w[0] <= gap))
            .map(|k| naive_fitness(&rows, k, 0.3))
            .fold(f64::INFINITY, f64::min);
        prop_assert!(rel_diff(naive_fitness(&rows, &keys, 0.3), best) <= 1e-9);
    }

    #[test]
    fn fast_fitness_equals_naive_on_random_key_sets(m in motion_strategy(), mask in any::<u64>()) {
        let rows = rows_of(&m);
        let n = rows.len();
        let mut keys = vec![0];
        keys.extend((1..n - 1).filter(|b| mask >> b & 1 == 1));
        keys.push(n - 1);
        let obj = Objective::new(&m, 0.3);
        let naive = naive_fitness(&rows, &keys, 0.3);
        prop_assert!(rel_diff(obj.fitness(&keys), naive) <= 1e-9 || (obj.fitness(&keys) - naive).abs() < 1e-12);
    }
}

#[test]
fn refined_gwo_reaches_the_optimum_on_the_wave_fixture() {
    let clip = bvh::load(&fixture("wave.bvh")).unwrap();
    let obj = Objective::new(&clip.motion, 0.3);
    let best = obj.fitness(&optimal::minimum_fitness_keys(&obj));
    for seed in 0..3 {
        let sel = Gwo::default()
            .with_search(|s| s.seed = seed)
            .select(&Problem::new(&clip.motion, &obj))
            .unwrap();
        let gap = obj.fitness(&sel.keys) / best - 1.0;
        assert!(gap < 0.01, "seed {seed}: gap {gap}");
    }
}
