//! Forward kinematics against an independent matrix implementation, bone
//! lengths on the real clips, BVH write/read round trips, reconstruction, and
//! the position figures of the report.

mod common;

use common::{VALID_FIXTURES, fixture, naive_pose, shared_mocap};
use gwo_keys::clip::Clip;
use gwo_keys::clip::kinematics::{bones, pose};
use gwo_keys::clip::skeleton::Channel;
use gwo_keys::cost::interpolate::{position_error, reconstruct_with};
use gwo_keys::io::bvh;
use gwo_keys::vocabulary::Interpolation;

fn assert_fk_matches_naive(clip: &Clip, frames: impl Iterator<Item = usize>) {
    for f in frames {
        let ours = pose(&clip.skeleton, clip.motion.frame(f));
        let theirs = naive_pose(clip, f);
        assert_eq!(ours.len(), theirs.len());
        for (k, (a, b)) in ours.iter().zip(&theirs).enumerate() {
            let d = ((a.x - b[0]).powi(2) + (a.y - b[1]).powi(2) + (a.z - b[2]).powi(2)).sqrt();
            let scale = 1.0 + b.iter().map(|v| v.abs()).fold(0.0, f64::max);
            assert!(
                d <= 1e-9 * scale,
                "{} frame {f} point {k}: {a:?} vs {b:?}",
                clip.path.display()
            );
        }
    }
}

#[test]
fn fk_matches_matrices_on_fixtures() {
    for name in VALID_FIXTURES {
        let clip = bvh::load(&fixture(name)).unwrap();
        assert_fk_matches_naive(&clip, 0..clip.motion.frames());
    }
}

/// Writes `clip` and reads it back.
fn round_trip(clip: &Clip, motion: &gwo_keys::clip::motion::Motion) -> Clip {
    let text = bvh::to_bvh_string(&clip.skeleton, motion, clip.frame_time);
    bvh::parse(text.as_bytes(), &clip.path).unwrap()
}

#[test]
fn fixtures_round_trip_and_all_keys_reconstruct_the_input() {
    for name in VALID_FIXTURES {
        let clip = bvh::load(&fixture(name)).unwrap();
        let back = round_trip(&clip, &clip.motion);
        assert_eq!(back.motion, clip.motion, "{name}");
        assert_eq!(back.frame_time, clip.frame_time, "{name}");
        let all: Vec<usize> = (0..clip.motion.frames()).collect();
        for interp in [Interpolation::Linear, Interpolation::Slerp] {
            let rebuilt = reconstruct_with(&clip.motion, &clip.skeleton, &all, interp);
            assert_eq!(rebuilt, clip.motion, "{name} {interp:?}");
            let e = position_error(&clip.motion, &rebuilt, &clip.skeleton);
            assert_eq!((e.rmse, e.max), (0.0, 0.0));
        }
    }
}

#[test]
fn exact_keys_of_the_piecewise_fixture_leave_no_position_error() {
    let clip = bvh::load(&fixture("piecewise_linear.bvh")).unwrap();
    let keys = [0, 17, 40, 41, 77, 103, 119];
    let rebuilt = reconstruct_with(&clip.motion, &clip.skeleton, &keys, Interpolation::Linear);
    let e = position_error(&clip.motion, &rebuilt, &clip.skeleton);
    assert!(e.max < 1e-9, "{e:?}");
    // With two keys the error is real and its maximum is where the naive FK says.
    let rebuilt = reconstruct_with(
        &clip.motion,
        &clip.skeleton,
        &[0, 119],
        Interpolation::Linear,
    );
    let e = position_error(&clip.motion, &rebuilt, &clip.skeleton);
    let rebuilt_clip = Clip {
        motion: rebuilt,
        ..clip.clone()
    };
    let (mut total, mut max, mut count) = (0.0f64, 0.0f64, 0usize);
    for f in 0..clip.motion.frames() {
        for (a, b) in naive_pose(&clip, f)
            .iter()
            .zip(naive_pose(&rebuilt_clip, f))
        {
            let d2: f64 = (0..3).map(|k| (a[k] - b[k]).powi(2)).sum();
            total += d2;
            max = max.max(d2.sqrt());
            count += 1;
        }
    }
    assert!((e.rmse - (total / count as f64).sqrt()).abs() <= 1e-9 * e.rmse);
    assert!((e.max - max).abs() <= 1e-9 * max);
}

#[test]
fn real_clips_fk_bones_round_trip() {
    let Some(dir) = shared_mocap("real_clips_fk_bones_round_trip") else {
        return;
    };
    for path in common::bvh_files(&dir) {
        let clip = bvh::load(&path).unwrap();
        let n = clip.motion.frames();
        assert_fk_matches_naive(&clip, [0, n / 3, n - 1].into_iter());
        // Bone lengths stay constant, except bones whose child joint has position
        // channels: those are the length of the channel translation, frame by frame.
        let joints = &clip.skeleton.joints;
        let first = pose(&clip.skeleton, clip.motion.frame(0));
        for f in 0..n {
            let p = pose(&clip.skeleton, clip.motion.frame(f));
            for &(a, b) in &bones(&clip.skeleton) {
                let len = p[a].distance(p[b]);
                let moving =
                    b < joints.len() && joints[b].channels.iter().any(|c| !c.is_rotation());
                let expected = if moving {
                    let j = &joints[b];
                    let row = clip.motion.frame(f);
                    let mut t = j.offset;
                    for (k, c) in j.channels.iter().enumerate() {
                        match c {
                            Channel::Xposition => t[0] = row[j.first_column + k],
                            Channel::Yposition => t[1] = row[j.first_column + k],
                            Channel::Zposition => t[2] = row[j.first_column + k],
                            _ => {}
                        }
                    }
                    (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt()
                } else {
                    first[a].distance(first[b])
                };
                assert!(
                    (len - expected).abs() <= 1e-9 * expected.max(1e-9),
                    "{} frame {f} bone {a}-{b}: {len} vs {expected}",
                    path.display()
                );
            }
        }
        let back = round_trip(&clip, &clip.motion);
        assert_eq!(back.motion, clip.motion, "{}", path.display());
        let all: Vec<usize> = (0..n).collect();
        assert_eq!(
            reconstruct_with(&clip.motion, &clip.skeleton, &all, Interpolation::Slerp),
            clip.motion
        );
    }
}

mod positions_metric {
    use super::*;
    use gwo_keys::cost::objective::Objective;
    use gwo_keys::method::gwo::Gwo;
    use gwo_keys::method::{Problem, Selector};
    use gwo_keys::solve::optimal;
    use gwo_keys::vocabulary::Metric;

    /// Naive positions E of `keys`: rebuild every frame, then FK with rotation matrices.
    fn naive_positions_error(clip: &Clip, keys: &[usize], interp: Interpolation) -> f64 {
        let rebuilt = Clip {
            motion: reconstruct_with(&clip.motion, &clip.skeleton, keys, interp),
            ..clip.clone()
        };
        let n = clip.motion.frames();
        let mut total = 0.0;
        for f in 0..n {
            for (a, b) in naive_pose(clip, f).iter().zip(naive_pose(&rebuilt, f)) {
                total += (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>();
            }
        }
        total / n as f64
    }

    /// The first `frames` frames of a fixture.
    fn short(name: &str, frames: usize) -> Clip {
        let clip = bvh::load(&fixture(name)).unwrap();
        let c = clip.motion.channels();
        let values = clip.motion.values()[..frames * c].to_vec();
        Clip {
            motion: gwo_keys::clip::motion::Motion::from_rows(frames, c, values),
            ..clip
        }
    }

    #[test]
    fn table_costs_match_the_naive_rebuild() {
        for name in ["six_channels.bvh", "repeated_axes.bvh"] {
            table_costs_match_the_naive_rebuild_on(name);
        }
    }

    fn table_costs_match_the_naive_rebuild_on(name: &str) {
        let clip = short(name, 60);
        for interp in [Interpolation::Linear, Interpolation::Slerp] {
            let obj = Objective::build(
                &clip.motion,
                &clip.skeleton,
                0.3,
                Metric::Positions,
                interp,
                Some(20),
            );
            for keys in [
                vec![0, 7, 20, 33, 40, 59],
                vec![0, 1, 2, 19, 39, 59],
                (0..60).step_by(3).chain([59]).collect(),
            ] {
                let naive = naive_positions_error(&clip, &keys, interp);
                let fast = obj.error(&keys);
                assert!(
                    (fast - naive).abs() <= 1e-9 * naive.max(1e-12),
                    "{name} {interp:?} {keys:?}: {fast} vs {naive}"
                );
            }
            // Gaps beyond the limit are not allowed.
            assert!(obj.error(&[0, 30, 59]).is_infinite());
            let n = clip.motion.frames();
            assert!(
                (obj.error_max() - naive_positions_error(&clip, &[0, n - 1], interp)).abs()
                    <= 1e-9 * obj.error_max()
            );
        }
    }

    #[test]
    fn exact_positions_solver_equals_brute_force_and_gwo_never_beats_it() {
        for (name, frames) in [
            ("six_channels.bvh", 12),
            ("wave.bvh", 13),
            ("repeated_axes.bvh", 12),
        ] {
            let clip = short(name, frames);
            let forms = [Interpolation::Linear, Interpolation::Slerp]
                .into_iter()
                .flat_map(|interp| [(interp, Some(frames)), (interp, None)]);
            for (interp, max_gap) in forms {
                let obj = Objective::build(
                    &clip.motion,
                    &clip.skeleton,
                    0.3,
                    Metric::Positions,
                    interp,
                    max_gap,
                );
                let emax = naive_positions_error(&clip, &[0, frames - 1], interp);
                let fitness = |keys: &[usize]| {
                    0.3 * naive_positions_error(&clip, keys, interp) / emax
                        + 0.7 * keys.len() as f64 / frames as f64
                };
                let best = common::all_key_sets(frames)
                    .iter()
                    .map(|k| fitness(k))
                    .fold(f64::INFINITY, f64::min);
                let exact = optimal::minimum_fitness_keys(&obj);
                assert!(
                    (fitness(&exact) - best).abs() <= 1e-9 * best,
                    "{name} {interp:?} {max_gap:?}"
                );
                let problem = Problem::with_skeleton(&clip.motion, &clip.skeleton, &obj);
                let gwo = Gwo::default()
                    .with_search(|s| s.iterations = 20)
                    .select(&problem)
                    .unwrap();
                assert!(fitness(&gwo.keys) >= best * (1.0 - 1e-9));
            }
        }
    }

    #[test]
    fn unlimited_positions_solver_equals_the_full_table() {
        // 90 frames: long enough that the pruned solver refutes most segments
        // part-way, short enough to tabulate every segment as the reference.
        let clip = short("wave.bvh", 90);
        for interp in [Interpolation::Linear, Interpolation::Slerp] {
            let build = |max_gap| {
                Objective::build(
                    &clip.motion,
                    &clip.skeleton,
                    0.3,
                    Metric::Positions,
                    interp,
                    max_gap,
                )
            };
            let (full, open) = (build(Some(90)), build(None));
            let reference = optimal::minimum_fitness_keys(&full);
            let pruned = optimal::minimum_fitness_keys(&open);
            let (a, b) = (full.fitness(&reference), full.fitness(&pruned));
            assert!((a - b).abs() <= 1e-12 * a, "{interp:?}: {a} vs {b}");
            assert!(reference.len() > 2, "{reference:?}");
            // The same with locked frames.
            let locks = [30, 31, 64];
            let (full, open) = (
                build(Some(90)).with_locks(&locks),
                build(None).with_locks(&locks),
            );
            let reference = optimal::minimum_fitness_keys(&full);
            let pruned = optimal::minimum_fitness_keys(&open);
            assert!(locks.iter().all(|l| pruned.contains(l)), "{pruned:?}");
            let (a, b) = (full.fitness(&reference), full.fitness(&pruned));
            assert!((a - b).abs() <= 1e-12 * a, "{interp:?} locked: {a} vs {b}");
        }
    }
}

mod positions_consistency {
    use super::*;
    use gwo_keys::clip::motion::Motion;
    use gwo_keys::clip::skeleton::{Joint, Skeleton};
    use gwo_keys::cost::objective::Objective;
    use gwo_keys::pipeline::measure::measure_keys as measure;
    use gwo_keys::vocabulary::Metric;

    /// A root and a one-axis "knee" swinging across 180 degrees.
    fn knee() -> Clip {
        let joint = |name: &str, parent, channels: Vec<Channel>, first| Joint {
            name: name.into(),
            parent,
            offset: [0.0, 1.0, 0.0],
            channels,
            first_column: first,
            end_site: Some([0.0, 1.0, 0.0]),
            line: 0,
        };
        let skeleton = Skeleton {
            joints: vec![
                joint(
                    "root",
                    None,
                    vec![
                        Channel::Xposition,
                        Channel::Zrotation,
                        Channel::Xrotation,
                        Channel::Yrotation,
                    ],
                    0,
                ),
                joint("knee", Some(0), vec![Channel::Zrotation], 4),
            ],
        };
        let values: Vec<f64> = (0..9)
            .flat_map(|n| {
                let t = n as f64;
                [t * 0.5, 10.0 * t, 5.0, -3.0 * t, 170.0 + 5.0 * t]
            })
            .collect();
        Clip {
            path: "knee.bvh".into(),
            skeleton,
            motion: Motion::from_rows(9, 5, values),
            frame_time: 0.1,
            header_frames: 9,
            warnings: vec![],
            unit: None,
        }
    }

    #[test]
    fn table_and_report_agree_for_joints_with_fewer_than_three_axes() {
        let clip = knee();
        for interp in [Interpolation::Linear, Interpolation::Slerp] {
            let obj = Objective::build(
                &clip.motion,
                &clip.skeleton,
                0.3,
                Metric::Positions,
                interp,
                Some(8),
            );
            for keys in [vec![0, 8], vec![0, 3, 8], vec![0, 1, 5, 8]] {
                let reported = measure(&clip, &obj, interp, &keys).error;
                let optimized = obj.error(&keys);
                assert!(
                    (reported - optimized).abs() <= 1e-9 * reported.max(1e-12),
                    "{interp:?} {keys:?}: {reported} vs {optimized}"
                );
            }
        }
    }
}

/// A joint may list one rotation axis more than once (a fixed pre-rotation
/// written as three more channels, as the Blender add-on exports bones'
/// rest orientations): the rotations compose in the order written, and the
/// joint-position metric's own model agrees with the matrix FK.
#[test]
fn repeated_rotation_axes_compose_in_order() {
    let text = "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  \
                CHANNELS 9 Xposition Yposition Zposition Zrotation Xrotation Yrotation Zrotation Yrotation Xrotation\n  \
                JOINT Chest\n  {\n    OFFSET 0 10 0\n    CHANNELS 6 Zrotation Xrotation Yrotation Xrotation Yrotation Zrotation\n    \
                End Site\n    {\n      OFFSET 0 5 2\n    }\n  }\n}\nMOTION\nFrames: 5\nFrame Time: 0.1\n\
                0 90 0 10 20 30 1 2 3 -40 25 70 8 9 10\n\
                1 90 0 10 20 30 12 -3 4 -40 25 70 19 10 -11\n\
                2 91 1 10 20 30 30 4 -5 -40 25 70 30 -31 12\n\
                3 90 2 10 20 30 42 25 6 -40 25 70 41 12 13\n\
                4 89 3 10 20 30 50 6 -17 -40 25 70 52 13 -54\n";
    let clip = bvh::parse(text.as_bytes(), std::path::Path::new("repeated.bvh")).unwrap();
    assert_eq!(clip.skeleton.joints[0].channels.len(), 9);
    assert_fk_matches_naive(&clip, 0..5);
    // The report's joint error of keys {0, 4} is the naive one of the linear rebuild.
    let keys = [0usize, 4];
    let rebuilt = reconstruct_with(&clip.motion, &clip.skeleton, &keys, Interpolation::Linear);
    let rebuilt_clip = clip.with_motion(rebuilt);
    let mut naive = 0.0;
    for f in 0..5 {
        for (a, b) in naive_pose(&clip, f)
            .iter()
            .zip(naive_pose(&rebuilt_clip, f))
        {
            naive += (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>();
        }
    }
    let objective = gwo_keys::cost::objective::Objective::build(
        &clip.motion,
        &clip.skeleton,
        0.3,
        gwo_keys::vocabulary::Metric::Positions,
        Interpolation::Linear,
        None,
    );
    let ours = objective.error(&keys) * 5.0;
    assert!((ours - naive).abs() <= 1e-9 * naive, "{ours} vs {naive}");
    // Slerp leaves such joints linear (they have no single Euler order).
    let slerped = reconstruct_with(&clip.motion, &clip.skeleton, &keys, Interpolation::Slerp);
    let linear = reconstruct_with(&clip.motion, &clip.skeleton, &keys, Interpolation::Linear);
    assert_eq!(slerped.values(), linear.values());
}
