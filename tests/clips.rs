//! Clips as they come (issue 8): unwrapping, T-pose lead-ins, ranges, locks,
//! count/ratio/tolerance targets and `--levels`, checked against naive
//! implementations and brute force. Real-clip tests skip without ../shared.

mod common;

use common::{all_key_sets, fixture, naive_error, naive_fitness, rel_diff, rows_of, shared_mocap};
use gwo_keys::clip::Clip;
use gwo_keys::clip::kinematics;
use gwo_keys::clip::motion::Motion;
use gwo_keys::clip::prepare::{self, FileFrame, Preparation};
use gwo_keys::clip::skeleton::Skeleton;
use gwo_keys::cost::objective::Objective;
use gwo_keys::io::bvh;
use gwo_keys::method::search::SearchSettings;
use gwo_keys::method::{MethodKind, MethodSettings};
use gwo_keys::pipeline::ExtractConfig;
use gwo_keys::report::extract;
use gwo_keys::solve::optimal;
use gwo_keys::solve::tolerance::fewest_keys_within;
use gwo_keys::vocabulary::Target;
use proptest::prelude::*;

/// The exact optimum's report (channel metric), with continuous or raw angles.
fn exact_optimum(clip: &Clip, continuous: bool) -> gwo_keys::report::Report {
    let config = ExtractConfig {
        prepare: Preparation {
            raw_angles: !continuous,
            ..Preparation::default()
        },
        ..ExtractConfig::paper(optimal_method())
    };
    extract(clip, &config).unwrap()
}

/// `--method optimal`.
fn optimal_method() -> MethodKind {
    MethodKind::Optimal
}

/// A two-joint clip whose root Y rotation turns steadily through +-180
/// degrees, written as a file would have it (wrapped into -180..180).
fn turning_clip() -> Clip {
    let skeleton = common::two_joint_skeleton("Spine", [0.0, 10.0, 2.0], [0.0, 5.0, 0.0]);
    let frames = 60;
    let mut values = Vec::new();
    for n in 0..frames {
        let yaw = 150.0 + 2.0 * n as f64; // 150 .. 268 degrees
        let wrapped = (yaw + 180.0).rem_euclid(360.0) - 180.0;
        values.extend([
            0.1 * n as f64,
            90.0,
            0.0,
            5.0,
            (0.1 * n as f64).sin() * 3.0,
            wrapped,
            10.0 * (0.2 * n as f64).sin(),
            0.0,
            0.0,
        ]);
    }
    let text = bvh::to_bvh_string(&skeleton, &Motion::from_rows(frames, 9, values), 1.0 / 30.0);
    bvh::parse(text.as_bytes(), std::path::Path::new("turning.bvh")).unwrap()
}

#[test]
fn continuous_angles_remove_the_sweep_and_keep_every_pose() {
    let clip = turning_clip();
    let n = clip.motion.frames();
    assert_eq!(
        gwo_keys::clip::euler::count_wraps(&clip.motion, &clip.skeleton, 0, n - 1),
        1
    );
    let (smooth, changed) = gwo_keys::clip::euler::continuous(&clip.motion, &clip.skeleton);
    let smooth = smooth.expect("the wrap is repaired");
    assert_eq!(
        gwo_keys::clip::euler::count_wraps(&smooth, &clip.skeleton, 0, n - 1),
        0
    );
    assert_eq!(changed.iter().filter(|&&c| c).count(), 1);
    // Same poses, frame by frame.
    for k in 0..n {
        let a = kinematics::pose(&clip.skeleton, clip.motion.frame(k));
        let b = kinematics::pose(&clip.skeleton, smooth.frame(k));
        for (p, q) in a.iter().zip(&b) {
            assert!(p.distance(*q) < 1e-9, "frame {k}: {p} vs {q}");
        }
    }
    // The same keys interpolate far better once continuous.
    let keys = [0, 20, 40, 59];
    let (raw, clean) = (
        naive_error(&rows_of(&clip.motion), &keys),
        naive_error(&rows_of(&smooth), &keys),
    );
    assert!(clean * 100.0 < raw, "continuous {clean} vs raw {raw}");
    // Through extract: the wrap is counted either way, the fix by default only.
    let (raw, clean) = (exact_optimum(&clip, false), exact_optimum(&clip, true));
    assert_eq!((raw.wraps, clean.wraps), (1, 1));
    assert_eq!((raw.euler_fixes, clean.euler_fixes), (0, 1));
    assert_eq!(
        (raw.angles.as_str(), clean.angles.as_str()),
        ("raw", "continuous")
    );
    assert!(raw.warnings.iter().any(|w| w.contains("--raw-angles")));
    // At any fixed count the exact least error is lower once continuous.
    let (a, b) = (
        Objective::new(&clip.motion, 0.3),
        Objective::new(&smooth, 0.3),
    );
    for k in [2, 3, 4, 6] {
        let (ea, eb) = (
            a.error(&optimal::minimum_error_keys(&a, k).unwrap()),
            b.error(&optimal::minimum_error_keys(&b, k).unwrap()),
        );
        assert!(eb < 0.75 * ea, "{k} keys: {eb} vs {ea}");
    }
}

#[test]
fn ranges_keep_file_indices_and_match_a_cut_clip() {
    let clip = bvh::load(&fixture("wave.bvh")).unwrap();
    let (start, end) = (40, 180);
    let config = |range| ExtractConfig {
        prepare: Preparation {
            range,
            ..Preparation::default()
        },
        ..ExtractConfig::paper(optimal_method())
    };
    let ranged = extract(&clip, &config((Some(start), Some(end)))).unwrap();
    assert_eq!(ranged.range, Some([FileFrame(start), FileFrame(end)]));
    assert_eq!(ranged.key_indices().first(), Some(&start));
    assert_eq!(ranged.key_indices().last(), Some(&end));
    let cut = clip.with_motion(clip.motion.between(start, end));
    let whole = extract(&cut, &config((None, None))).unwrap();
    let shifted: Vec<usize> = whole.key_indices().iter().map(|k| k + start).collect();
    assert_eq!(ranged.key_indices(), shifted);
    assert_eq!(ranged.fitness, whole.fitness);
}

#[test]
fn counts_and_ratios_reach_every_method() {
    let clip = bvh::load(&fixture("wave.bvh")).unwrap();
    let methods = [MethodKind::Gwo, MethodKind::Uniform, optimal_method()];
    for method in methods {
        for (target, want) in [(Target::Count(9), 9), (Target::Ratio(0.05), 15)] {
            let config = ExtractConfig {
                target,
                locks: vec![100, 101],
                ..ExtractConfig::paper(method)
            };
            let r = extract(&clip, &config).unwrap();
            assert_eq!(r.count, want, "{} {target:?}", r.method);
            assert!(r.key_indices().contains(&100) && r.key_indices().contains(&101));
            if r.method == "uniform" {
                // Evenly spaced keys miss the locks: adding them is reported.
                assert!(
                    r.warnings
                        .iter()
                        .any(|w| w.starts_with("added 2 locked frames")),
                    "{:?}",
                    r.warnings
                );
            }
        }
    }
}

fn motion_strategy() -> impl Strategy<Value = Motion> {
    (4usize..=11, 1usize..=3).prop_flat_map(|(frames, channels)| {
        prop::collection::vec(-50.0f64..50.0, frames * channels)
            .prop_map(move |values| Motion::from_rows(frames, channels, values))
    })
}

/// The largest per-frame channel error of `keys`, computed naively.
fn naive_largest(rows: &[Vec<f64>], keys: &[usize]) -> f64 {
    let mut largest: f64 = 0.0;
    for w in keys.windows(2) {
        let (i, j) = (w[0], w[1]);
        for n in i + 1..j {
            let t = (n - i) as f64 / (j - i) as f64;
            let e: f64 = rows[n]
                .iter()
                .zip(&rows[i])
                .zip(&rows[j])
                .map(|((f, a), b)| (f - (a + t * (b - a))).powi(2))
                .sum();
            largest = largest.max(e.sqrt());
        }
    }
    largest
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn exact_solver_with_locks_equals_brute_force(
        m in motion_strategy(),
        picks in prop::collection::vec(0usize..100, 0..3),
        weight in 0.1f64..0.9,
    ) {
        let rows = rows_of(&m);
        let n = rows.len();
        let locks: Vec<usize> = picks.iter().map(|p| p % n).collect();
        let obj = Objective::new(&m, weight).with_locks(&locks);
        let keys = optimal::minimum_fitness_keys(&obj);
        for l in &locks {
            prop_assert!(keys.contains(l), "lock {} missing from {:?}", l, keys);
        }
        let best = all_key_sets(n)
            .iter()
            .filter(|k| locks.iter().all(|l| k.contains(l)))
            .map(|k| naive_fitness(&rows, k, weight))
            .fold(f64::INFINITY, f64::min);
        prop_assert!(rel_diff(naive_fitness(&rows, &keys, weight), best) <= 1e-9);
    }

    #[test]
    fn every_method_keeps_the_locked_frames(
        m in motion_strategy(),
        picks in prop::collection::vec(0usize..100, 1..3),
        seed in 0u64..100,
    ) {
        let n = m.frames();
        let locks: Vec<usize> = picks.iter().map(|p| p % n).collect();
        let clip = Clip {
            path: "p.bvh".into(),
            skeleton: Skeleton::default(),
            motion: m,
            frame_time: 0.1,
            header_frames: n as u64,
            warnings: Vec::new(),
            unit: None,
        };
        let settings = MethodSettings {
            search: SearchSettings { population: 6, iterations: 10, seed, ..SearchSettings::default() },
            ..MethodSettings::default()
        };
        for method in [
            MethodKind::Gwo,
            MethodKind::Pso,
            MethodKind::Ga,
            MethodKind::Uniform,
            MethodKind::Simplify,
        ] {
            let config = ExtractConfig {
                locks: locks.clone(),
                settings: settings.clone(),
                ..ExtractConfig::new(method)
            };
            let r = extract(&clip, &config).unwrap();
            for l in &locks {
                prop_assert!(r.key_indices().contains(l), "{}: lock {} missing", r.method, l);
            }
        }
    }

    #[test]
    fn tolerance_keys_are_within_and_fewest(m in motion_strategy(), scale in 0.05f64..1.5) {
        let rows = rows_of(&m);
        let n = rows.len();
        let obj = Objective::new(&m, 0.3);
        let t = scale * naive_largest(&rows, &[0, n - 1]);
        let keys = fewest_keys_within(&obj, t);
        prop_assert!(naive_largest(&rows, &keys) <= t * (1.0 + 1e-12));
        let fewest = all_key_sets(n)
            .iter()
            .filter(|k| naive_largest(&rows, k) <= t * (1.0 + 1e-12))
            .map(Vec::len)
            .min()
            .unwrap();
        prop_assert_eq!(keys.len(), fewest);
    }
}

#[test]
fn levels_match_the_fixed_count_solver_and_suggest_a_knee() {
    let clip = bvh::load(&fixture("wave.bvh")).unwrap();
    let config = ExtractConfig {
        levels: Some(20),
        ..ExtractConfig::paper(optimal_method())
    };
    let r = extract(&clip, &config).unwrap();
    let levels = r.levels.unwrap();
    assert_eq!(levels.len(), 19);
    let obj = Objective::new(&clip.motion, 0.3);
    let rows = rows_of(&clip.motion);
    for level in &levels {
        let keys = optimal::minimum_error_keys(&obj, level.count).unwrap();
        let e = naive_error(&rows, &keys);
        assert!(
            rel_diff(level.error, e) < 1e-9,
            "{}: {} vs {e}",
            level.count,
            level.error
        );
    }
    assert!(levels.windows(2).all(|w| w[1].error <= w[0].error));
    // The knee, by its definition: the first count after which one more key
    // gains less than 1% of the two-key error.
    let knee = r.knee.unwrap();
    let at = levels.iter().position(|l| l.count == knee).unwrap();
    let gain = |k: usize| levels[k].error - levels[k + 1].error;
    assert!(gain(at) < 0.01 * levels[0].error);
    assert!((0..at).all(|k| gain(k) >= 0.01 * levels[0].error));
}

#[test]
fn the_knee_does_not_move_with_the_largest_count_asked_for() {
    let clip = bvh::load(&fixture("wave.bvh")).unwrap();
    let knee = |max: usize| {
        let config = ExtractConfig {
            levels: Some(max),
            ..ExtractConfig::paper(optimal_method())
        };
        extract(&clip, &config).unwrap()
    };
    let knees: Vec<Option<usize>> = [20, 50, 100, 200].iter().map(|&m| knee(m).knee).collect();
    assert!(knees[0].is_some());
    assert!(knees.iter().all(|k| *k == knees[0]), "{knees:?}");
    // A table that stops before the knee says so instead of guessing one.
    let short = knee(8);
    assert_eq!(short.knee, None);
    assert!(
        short
            .warnings
            .iter()
            .any(|w| w.contains("give a larger MAX"))
    );
}

#[test]
fn elapsed_time_counts_the_search_objective_build() {
    let clip = bvh::load(&fixture("wave.bvh")).unwrap();
    let config = ExtractConfig {
        metric: gwo_keys::vocabulary::Metric::Positions,
        ..ExtractConfig::new(MethodKind::Gwo)
    };
    let plan = gwo_keys::pipeline::plan::Plan::resolve(&clip, &config).unwrap();
    let outcome = gwo_keys::pipeline::select::select(&plan).unwrap();
    assert!(plan.build_ms > 0.0);
    assert!(outcome.elapsed_ms >= plan.build_ms);
    let report =
        gwo_keys::report::Report::new(&gwo_keys::pipeline::measure::measure(&plan, &outcome));
    assert!(report.elapsed_ms.unwrap() >= plan.build_ms - 1e-3);
}

#[test]
fn real_clips_wraps_and_tpose_lead_ins() {
    let Some(dir) = shared_mocap("real_clips_wraps_and_tpose_lead_ins") else {
        return;
    };
    println!(
        "| clip | wraps | euler_fixes | optimal keys raw | continuous | least E at the raw count, raw | continuous |\n|---|---:|---:|---:|---:|---:|---:|"
    );
    for path in common::bvh_files(&dir) {
        let clip = bvh::load(&path).unwrap();
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        // Independent count: every rotation column, every pair of neighbours.
        let mut wraps = 0;
        for joint in &clip.skeleton.joints {
            for (k, c) in joint.channels.iter().enumerate() {
                if !c.name().ends_with("rotation") {
                    continue;
                }
                let col = joint.first_column + k;
                for n in 1..clip.motion.frames() {
                    let step = clip.motion.frame(n)[col] - clip.motion.frame(n - 1)[col];
                    wraps += usize::from(step.abs() > 180.0);
                }
            }
        }
        // Counted on the whole clip, as written: keep its T-pose frame.
        let run = |continuous: bool| {
            let config = ExtractConfig {
                prepare: Preparation {
                    raw_angles: !continuous,
                    keep_tpose: true,
                    ..Preparation::default()
                },
                ..ExtractConfig::paper(optimal_method())
            };
            extract(&clip, &config).unwrap()
        };
        let (raw, clean) = (run(false), run(true));
        assert_eq!(raw.wraps, wraps, "{name}");
        let smooth = gwo_keys::clip::euler::continuous(&clip.motion, &clip.skeleton).0;
        let smooth = smooth.unwrap_or_else(|| clip.motion.clone());
        if wraps > 0 {
            // With as many keys as the raw optimum, the unwrapped clip's
            // least error is lower where wraps abound (a lone wrap may be a
            // real fast turn, which unwrapping does not help).
            let k = raw.count;
            let (a, b) = (
                Objective::new(&clip.motion, 0.3),
                Objective::new(&smooth, 0.3),
            );
            let (ea, eb) = (
                a.error(&optimal::minimum_error_keys(&a, k).unwrap()),
                b.error(&optimal::minimum_error_keys(&b, k).unwrap()),
            );
            if wraps >= 10 {
                assert!(eb < 0.6 * ea, "{name}: {eb} vs {ea}");
            }
            println!(
                "| {name} | {wraps} | {} | {} | {} | {ea:.4e} | {eb:.4e} |",
                clean.euler_fixes, raw.count, clean.count
            );
        }
        // Every cgspeed CMU conversion starts with a T-pose; no other clip here does.
        let cgspeed = name.starts_with("cmu_")
            && !["altconv", "daz", "3dsmax"]
                .iter()
                .any(|s| name.contains(s));
        let tpose = prepare::tpose_lead_in(&clip.motion, &clip.skeleton);
        assert_eq!(tpose.is_some(), cgspeed, "{name}: {tpose:?}");
        // Left out by default, kept with --keep-tpose.
        let config = |keep_tpose| ExtractConfig {
            prepare: Preparation {
                keep_tpose,
                ..Preparation::default()
            },
            target: Target::Count(5),
            ..ExtractConfig::paper(MethodKind::Uniform)
        };
        let r = extract(&clip, &config(false)).unwrap();
        let last = clip.motion.frames() - 1;
        if cgspeed {
            assert_eq!(r.key_indices()[0], 1, "{name}");
            assert_eq!(r.range, Some([FileFrame(1), FileFrame(last)]));
            assert_eq!((r.frames, r.range_frames), (last + 1, last));
            assert_eq!(r.compression, 5.0 / last as f64);
            assert!(
                r.warnings
                    .iter()
                    .any(|w| w.contains("--keep-tpose keeps it"))
            );
            let kept = extract(&clip, &config(true)).unwrap();
            assert_eq!((kept.key_indices()[0], kept.range), (0, None));
        } else {
            assert_eq!(r.range, None, "{name}");
        }
    }
}

#[test]
fn degenerate_clips_and_static_positions_answer_at_once() {
    let one = bvh::load(&fixture("single_frame.bvh")).unwrap();
    let two = bvh::load(&fixture("two_frames.bvh")).unwrap();
    let uniform = || MethodKind::Uniform;
    let cases = [
        (&one, Target::Count(1), vec![], (None, None)),
        (&one, Target::Ratio(1.0), vec![], (None, None)),
        (
            &one,
            Target::Tolerance(gwo_keys::clip::units::Length::File(1.0)),
            vec![0],
            (None, None),
        ),
        (&two, Target::Count(1), vec![1], (Some(1), Some(1))),
    ];
    for (clip, target, locks, range) in cases {
        let config = ExtractConfig {
            target,
            locks,
            prepare: Preparation {
                range,
                ..Preparation::default()
            },
            ..ExtractConfig::new(uniform())
        };
        let r = extract(clip, &config).unwrap();
        assert_eq!(r.count, 1, "{target:?}");
    }
    // A clip that never moves: the exact positions solver computes no segment.
    let wave = bvh::load(&fixture("wave.bvh")).unwrap();
    let row = wave.motion.frame(10).to_vec();
    let still = Clip {
        motion: Motion::from_rows(
            40,
            row.len(),
            row.iter().copied().cycle().take(40 * row.len()).collect(),
        ),
        ..wave
    };
    let obj = Objective::build(
        &still.motion,
        &still.skeleton,
        0.3,
        gwo_keys::vocabulary::Metric::Positions,
        gwo_keys::vocabulary::Interpolation::Slerp,
        None,
    );
    let n = still.motion.frames();
    assert_eq!(optimal::minimum_fitness_keys(&obj), vec![0, n - 1]);
    let locked = obj.with_locks(&[7]);
    assert_eq!(optimal::minimum_fitness_keys(&locked), vec![0, 7, n - 1]);
    // Rounding is not error: a tolerance of 0 needs only the ends.
    assert_eq!(fewest_keys_within(&locked, 0.0), vec![0, 7, n - 1]);
}

/// `--method optimal --tolerance` with joint positions against a naive
/// min-# shortest path on 150 frames of the wave: a segment is feasible when
/// every interior frame, rebuilt and run through forward kinematics, has
/// every point within the tolerance; the fewest keys, and among those the
/// least summed squared displacement. Long segments are refuted by a chord
/// bound before any frame is rebuilt, so this holds that bound to never
/// refute a feasible one.
#[test]
fn positions_tolerance_is_the_naive_fewest() {
    use gwo_keys::clip::kinematics::pose;
    let file = bvh::load(&fixture("wave.bvh")).unwrap();
    let c = file.motion.channels();
    let n = 150;
    let motion = Motion::from_rows(n, c, file.motion.values()[..n * c].to_vec());
    let clip = file.with_motion(motion);
    let rows: Vec<Vec<f64>> = clip.motion.rows().map(|r| r.to_vec()).collect();
    let original: Vec<_> = rows.iter().map(|r| pose(&clip.skeleton, r)).collect();
    // (largest displacement, summed squared displacement) of segment i..j.
    let segment = |i: usize, j: usize| -> (f64, f64) {
        let (mut largest, mut sum) = (0.0f64, 0.0);
        for (f, points) in original.iter().enumerate().take(j).skip(i + 1) {
            let t = (f - i) as f64 / (j - i) as f64;
            let row: Vec<f64> = (0..c)
                .map(|k| rows[i][k] + t * (rows[j][k] - rows[i][k]))
                .collect();
            for (p, q) in points.iter().zip(&pose(&clip.skeleton, &row)) {
                let d = p.distance(*q);
                largest = largest.max(d);
                sum += d * d;
            }
        }
        (largest, sum)
    };
    let table: Vec<Vec<(f64, f64)>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| if j > i { segment(i, j) } else { (0.0, 0.0) })
                .collect()
        })
        .collect();
    let mut longest_used = 0;
    for tolerance in [0.3, 1.0, 2.5, 6.0, 15.0] {
        let mut best = vec![(usize::MAX, f64::INFINITY); n];
        best[0] = (1, 0.0);
        for j in 1..n {
            for i in 0..j {
                let (largest, sum) = table[i][j];
                if largest <= tolerance && best[i].0 != usize::MAX {
                    let candidate = (best[i].0 + 1, best[i].1 + sum);
                    if candidate.0 < best[j].0
                        || (candidate.0 == best[j].0 && candidate.1 < best[j].1)
                    {
                        best[j] = candidate;
                    }
                }
            }
        }
        let mut config = ExtractConfig::new(MethodKind::Optimal);
        config.metric = gwo_keys::vocabulary::Metric::Positions;
        config.prepare.raw_angles = true;
        config.prepare.keep_tpose = true;
        config.target = Target::Tolerance(gwo_keys::clip::units::Length::File(tolerance));
        let report = extract(&clip, &config).unwrap();
        let (fewest, least) = best[n - 1];
        assert_eq!(report.count, fewest, "tolerance {tolerance}");
        let sum = report.error * n as f64;
        assert!(
            (sum - least).abs() <= 1e-9 * least.max(1e-9),
            "tolerance {tolerance}: {sum} vs {least}"
        );
        let keys = report.key_indices();
        longest_used = longest_used.max(keys.windows(2).map(|w| w[1] - w[0]).max().unwrap());
    }
    // Segments long enough for the chord bound (over 8 frames) were used.
    assert!(longest_used > 20, "longest segment {longest_used}");
}

/// An optimizer's `--count` with joint positions is brought to the count on
/// the chord surrogate within a band of twice the count's spacing: unlimited,
/// 275 keys on the 2752-frame CMU jump-and-turn kept 9 cm of joint RMSE where
/// evenly spaced keys keep 0.67 cm. It must beat even spacing there.
#[test]
fn an_optimizers_count_beats_even_spacing_on_a_long_turning_clip() {
    let Some(dir) = shared_mocap("an_optimizers_count_beats_even_spacing_on_a_long_turning_clip")
    else {
        return;
    };
    let clip = bvh::load(&dir.join("cmu_01_01_forward_jumps_turn.bvh")).unwrap();
    for count in [138, 275] {
        let run = |method| {
            let mut config = ExtractConfig::new(method);
            config.target = Target::Count(count);
            extract(&clip, &config).unwrap()
        };
        let (gwo, uniform) = (run(MethodKind::Gwo), run(MethodKind::Uniform));
        assert_eq!(gwo.count, count);
        assert!(
            gwo.position_rmse < uniform.position_rmse,
            "{count} keys: gwo {} cm, uniform {} cm",
            gwo.position_rmse_cm,
            uniform.position_rmse_cm
        );
    }
}
