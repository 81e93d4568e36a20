//! Every selection method against the exact solver: on a fixture with a known
//! answer, on random motions against brute force, and on the real clips.

mod common;

use common::{all_key_sets, fixture, naive_error, rows_of, shared_mocap};
use gwo_keys::bvh;
use gwo_keys::method::distance_curve::DistanceCurve;
use gwo_keys::method::ga::Ga;
use gwo_keys::method::gwo::Gwo;
use gwo_keys::method::optimal::{self, Optimal};
use gwo_keys::method::pso::Pso;
use gwo_keys::method::quaternion::Quaternion;
use gwo_keys::method::saliency::Saliency;
use gwo_keys::method::simplify::Simplify;
use gwo_keys::method::uniform::Uniform;
use gwo_keys::method::{Problem, Selector};
use gwo_keys::motion::Motion;
use gwo_keys::objective::Objective;
use gwo_keys::skeleton::{Channel, Joint, Skeleton};
use proptest::prelude::*;

/// The count-driven methods, each asked for `k` keys.
fn counted(k: usize) -> Vec<Box<dyn Selector>> {
    let count = Some(k);
    vec![
        Box::new(Uniform { count }),
        Box::new(Saliency { count }),
        Box::new(Quaternion { count }),
        Box::new(DistanceCurve { count }),
        Box::new(Simplify { count }),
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
    // Simplify splits at the farthest corner first and finds all of them here.
    let simplified = Simplify { count: Some(7) }.select(&problem).unwrap();
    assert_eq!(simplified.keys, corners);
    // The optimizers reach the fitness optimum on this clip.
    let best = obj.fitness(&optimal::minimum_fitness_keys(&obj));
    for method in [
        Box::new(Gwo::default()) as Box<dyn Selector>,
        Box::new(Pso::default()),
        Box::new(Ga::default()),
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
