//! `--per-channel`: every group of channels keyed on its own frames under
//! one budget of key points. Checked against a brute force over every
//! group's key sets and a knapsack over groups (channels metric), against a
//! naive rebuild of the report's keys (joint positions), against whole-pose
//! keys at equal key points, and through the CLI (score, reconstruct,
//! refusals, thread counts).

mod common;

use common::succeed;

use std::process::Command;

use gwo_keys::clip::Clip;
use gwo_keys::clip::euler::continuous_clip;
use gwo_keys::clip::kinematics;
use gwo_keys::clip::motion::Motion;
use gwo_keys::io::bvh;
use gwo_keys::method::MethodKind;
use gwo_keys::pipeline::ExtractConfig;
use gwo_keys::report::Report;
use gwo_keys::report::extract;
use gwo_keys::vocabulary::Interpolation;
use gwo_keys::vocabulary::Metric;
use gwo_keys::vocabulary::Target;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gwo-keys"))
}

fn config(metric: Metric, target: Target) -> ExtractConfig {
    let mut c = ExtractConfig::new(MethodKind::Gwo);
    c.storage = gwo_keys::vocabulary::Storage::PerChannel;
    c.metric = metric;
    c.target = target;
    c
}

/// The first `frames` frames of a fixture, continuous angles.
fn cut(name: &str, frames: usize) -> Clip {
    let clip = bvh::load(&common::fixture(name)).unwrap();
    let clip = continuous_clip(&clip).into_owned();
    let c = clip.motion.channels();
    let values = clip.motion.values()[..frames * c].to_vec();
    clip.with_motion(Motion::from_rows(frames, c, values))
}

/// Summed squared straight-line error of one column between `keys`, frame by frame.
fn column_error(rows: &[Vec<f64>], cols: &[usize], keys: &[usize]) -> f64 {
    let mut total = 0.0;
    for w in keys.windows(2) {
        let (i, j) = (w[0], w[1]);
        for n in i + 1..j {
            let t = (n - i) as f64 / (j - i) as f64;
            for &c in cols {
                let v = rows[i][c] + t * (rows[j][c] - rows[i][c]);
                total += (rows[n][c] - v).powi(2);
            }
        }
    }
    total
}

/// The least summed error over all groups with at most `budget` key points:
/// every group's least error per key count by brute force, then a knapsack.
fn brute_force(rows: &[Vec<f64>], groups: &[Vec<usize>], budget: usize) -> f64 {
    let n = rows.len();
    let sets = common::all_key_sets(n);
    // cost[p] = least error with exactly p points over the groups so far.
    let mut cost = vec![0.0f64; 1];
    for cols in groups {
        let mut per_count = vec![f64::INFINITY; n + 1];
        for keys in &sets {
            let e = column_error(rows, cols, keys);
            per_count[keys.len()] = per_count[keys.len()].min(e);
        }
        let width = cols.len();
        let mut next = vec![f64::INFINITY; cost.len() + n * width];
        for (p, &c) in cost.iter().enumerate() {
            for (k, &e) in per_count.iter().enumerate() {
                if e.is_finite() && c.is_finite() {
                    let q = p + k * width;
                    next[q] = next[q].min(c + e);
                }
            }
        }
        cost = next;
    }
    cost.iter()
        .take(budget + 1)
        .copied()
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn at_a_count_of_points_the_channel_error_is_the_brute_force_least() {
    // 9 frames of the wave: 2^7 key sets per group, 19 groups.
    let clip = cut("wave.bvh", 9);
    let rows: Vec<Vec<f64>> = clip.motion.rows().map(|r| r.to_vec()).collect();
    let groups: Vec<Vec<usize>> =
        gwo_keys::cost::per_channel::groups(&clip.skeleton, Interpolation::Linear)
            .into_iter()
            .map(|g| g.columns)
            .collect();
    assert_eq!(
        groups.len(),
        1 + 3 * 5,
        "one translation group and 15 rotation channels"
    );
    let fewest = 2 * clip.motion.channels();
    // Budgets where the keys reach the brute-force least (all 7 when written).
    let mut at_least = 0;
    for extra in [1, 3, 6, 10, 17, 30, 55] {
        let budget = fewest + extra;
        let mut c = config(Metric::Channels, Target::Count(budget));
        c.prepare.keep_tpose = true;
        let report = extract(&clip, &c).unwrap();
        assert!(
            report.key_points <= budget,
            "{} > {budget}",
            report.key_points
        );
        let least = brute_force(&rows, &groups, budget) / 9.0;
        let bound = report.error_bound.expect("a points budget gives a bound");
        assert!(
            report.error >= least * (1.0 - 1e-9) - 1e-12,
            "budget {budget}: {} below the least possible {least}",
            report.error
        );
        assert!(
            bound <= least * (1.0 + 1e-9) + 1e-12,
            "budget {budget}: bound {bound} above the least {least}"
        );
        if bound == report.error {
            // Claimed exact: it must be.
            assert!(
                (report.error - least).abs() <= 1e-9 * least.max(1e-12),
                "budget {budget}: claimed exact {} but the least is {least}",
                report.error
            );
        }
        if (report.error - least).abs() <= 1e-9 * least.max(1e-12) {
            at_least += 1;
        }
        // The rebuild the report measures is the naive one of its own keys.
        let ck = report.channel_keys.as_ref().unwrap();
        let naive: f64 = ck
            .groups
            .iter()
            .map(|g| column_error(&rows, &g.columns, &g.keys))
            .sum::<f64>()
            / 9.0;
        assert!((report.error - naive).abs() <= 1e-9 * naive.max(1e-12));
    }
    assert!(
        at_least >= 6,
        "the least error reached at only {at_least} of 7 budgets"
    );
}

/// The naive joint RMSE of a per-channel report: every group's columns lerped
/// between its own keys, then forward kinematics of both poses.
fn naive_rmse(clip: &Clip, report: &Report) -> f64 {
    let clip = continuous_clip(clip);
    let rows: Vec<Vec<f64>> = clip.motion.rows().map(|r| r.to_vec()).collect();
    let mut rebuilt = rows.clone();
    for g in &report.channel_keys.as_ref().unwrap().groups {
        for w in g.keys.windows(2) {
            let (i, j) = (w[0], w[1]);
            for (n, row) in rebuilt.iter_mut().enumerate().take(j).skip(i + 1) {
                let t = (n - i) as f64 / (j - i) as f64;
                for &c in &g.columns {
                    row[c] = rows[i][c] + t * (rows[j][c] - rows[i][c]);
                }
            }
        }
    }
    let (first, last) = report
        .range
        .map_or((0, rows.len() - 1), |r| (r[0].0, r[1].0));
    let (mut sum, mut count) = (0.0, 0usize);
    for n in first..=last {
        let a = kinematics::pose(&clip.skeleton, &rows[n]);
        let b = kinematics::pose(&clip.skeleton, &rebuilt[n]);
        for (p, q) in a.iter().zip(&b) {
            sum += p.distance_squared(*q);
            count += 1;
        }
    }
    (sum / count as f64).sqrt()
}

#[test]
fn the_reported_joint_error_is_the_naive_rebuild_s() {
    let mut clips = vec![common::fixture("wave.bvh")];
    if let Some(dir) = common::shared_mocap("the_reported_joint_error_is_the_naive_rebuild_s") {
        clips.push(dir.join("cmu_02_01_walk.bvh"));
    }
    for path in clips {
        let clip = bvh::load(&path).unwrap();
        for target in [Target::Ratio(0.1), Target::Fitness, Target::Count(500)] {
            let report = extract(&clip, &config(Metric::Positions, target)).unwrap();
            let naive = naive_rmse(&clip, &report);
            assert!(
                (report.position_rmse - naive).abs() <= 1e-9 * naive.max(1e-9),
                "{} {target:?}: {} vs naive {naive}",
                path.display(),
                report.position_rmse
            );
            let ck = report.channel_keys.as_ref().unwrap();
            assert_eq!(report.key_points, ck.key_points());
            assert_eq!(report.keyframes.len(), report.count);
            let frames = report.range_frames * report.channels;
            assert_eq!(report.compression, report.key_points as f64 / frames as f64);
            if let Target::Count(points) = target {
                assert!(report.key_points <= points);
            }
        }
    }
}

#[test]
fn per_channel_keys_beat_whole_pose_keys_at_equal_key_points() {
    let Some(dir) =
        common::shared_mocap("per_channel_keys_beat_whole_pose_keys_at_equal_key_points")
    else {
        return;
    };
    for name in [
        "cmu_02_01_walk",
        "xia_neutral_01_000",
        "bandai_walk_normal_001",
    ] {
        let clip = bvh::load(&dir.join(format!("{name}.bvh"))).unwrap();
        for ratio in [0.05, 0.1, 0.2] {
            let mut whole = ExtractConfig::new(MethodKind::Gwo);
            whole.target = Target::Ratio(ratio);
            let whole = extract(&clip, &whole).unwrap();
            let per = extract(&clip, &config(Metric::Positions, Target::Ratio(ratio))).unwrap();
            assert_eq!(
                per.key_points, whole.key_points,
                "{name} {ratio}: equal key points"
            );
            assert!(
                per.position_rmse < whole.position_rmse,
                "{name} at {ratio}: per-channel {} cm, whole-pose {} cm",
                per.position_rmse_cm,
                whole.position_rmse_cm
            );
        }
    }
}

#[test]
fn score_and_reconstruct_take_a_per_channel_report() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let wave = common::fixture("wave.bvh");
    let keys = dir.join("k.json");
    succeed(
        bin()
            .args([
                "extract",
                "--per-channel",
                "--ratio",
                "0.15",
                "--stable",
                "-o",
            ])
            .arg(&keys)
            .arg(&wave),
    );
    let report: Report = serde_json::from_slice(&std::fs::read(&keys).unwrap()).unwrap();
    assert_eq!(report.method, "per-channel");

    let scored = succeed(bin().arg("score").arg(&wave).arg("--keys").arg(&keys));
    let scored: Report = serde_json::from_slice(&scored).unwrap();
    assert_eq!(scored.method, "stored");
    assert_eq!(scored.key_points, report.key_points);
    assert!((scored.position_rmse - report.position_rmse).abs() <= 1e-12);
    assert!((scored.error - report.error).abs() <= 1e-12 * report.error.max(1e-12));

    let bvh_out = dir.join("r.bvh");
    succeed(
        bin()
            .arg("reconstruct")
            .arg(&wave)
            .arg("--keys")
            .arg(&keys)
            .arg("-o")
            .arg(&bvh_out),
    );
    // The written rebuild, read back, has the report's joint error.
    let clip = bvh::load(&wave).unwrap();
    let back = bvh::load(&bvh_out).unwrap();
    let original = continuous_clip(&clip);
    let err =
        gwo_keys::cost::interpolate::position_error(&original.motion, &back.motion, &clip.skeleton);
    assert!(
        (err.rmse - report.position_rmse).abs() <= 1e-4 * report.position_rmse,
        "{} vs {}",
        err.rmse,
        report.position_rmse
    );
    // Each group's own keys hold the original values (to the file's decimals).
    for g in &report.channel_keys.as_ref().unwrap().groups {
        for &k in &g.keys {
            for &c in &g.columns {
                assert!((back.motion.frame(k)[c] - original.motion.frame(k)[c]).abs() < 1e-4);
            }
        }
    }

    // A key file naming a column the clip does not have is refused by name.
    let bad = dir.join("bad.json");
    let text =
        std::fs::read_to_string(&keys)
            .unwrap()
            .replacen("\"columns\":[0", "\"columns\":[900", 1);
    std::fs::write(&bad, text).unwrap();
    let refused = bin()
        .arg("score")
        .arg(&wave)
        .arg("--keys")
        .arg(&bad)
        .output()
        .unwrap();
    assert_eq!(refused.status.code(), Some(2));
    let line = String::from_utf8_lossy(&refused.stderr);
    assert!(line.contains("bad.json") && line.contains("900"), "{line}");
    assert_eq!(line.trim().lines().count(), 1, "{line}");
}

#[test]
fn per_channel_refuses_what_it_cannot_do_and_is_the_same_on_any_thread_count() {
    let wave = common::fixture("wave.bvh");
    for (flags, says) in [
        (vec!["--method", "pso"], "--per-channel"),
        (vec!["--count", "3"], "key points"),
        (vec!["--levels", "5"], "--per-channel"),
    ] {
        let out = bin()
            .arg("extract")
            .arg(&wave)
            .arg("--per-channel")
            .args(&flags)
            .output()
            .unwrap();
        assert!(!out.status.success(), "{flags:?} was accepted");
        let line = String::from_utf8_lossy(&out.stderr);
        assert!(line.contains(says), "{flags:?}: {line}");
        assert_eq!(line.trim().lines().count(), 1, "{line}");
    }
    let run = |threads: &str| {
        succeed(
            bin()
                .env("RAYON_NUM_THREADS", threads)
                .args([
                    "extract",
                    "--per-channel",
                    "--tolerance",
                    "0.5cm",
                    "--stable",
                ])
                .arg(&wave),
        )
    };
    let one = run("1");
    assert_eq!(one, run("2"));
    let report: Report = serde_json::from_slice(&one).unwrap();
    assert!(
        report.max_error_cm.unwrap() <= 0.5 + 1e-9,
        "{:?}",
        report.max_error_cm
    );
}

/// Regression (found by the `keys` fuzz target): a group keyed on part of
/// the clip, as a key file of a shorter clip gives, panicked in the slerp
/// rebuild, which rebuilt only the group's span. Every interpolation keeps
/// the frames outside a group's keys, and its key frames, as they are.
#[test]
fn groups_that_do_not_span_the_clip_keep_the_frames_outside_them() {
    let clip = bvh::load(&common::fixture("six_channels.bvh")).unwrap();
    let keys = vec![10, 20, 30];
    for interp in [
        Interpolation::Linear,
        Interpolation::Slerp,
        Interpolation::Cubic,
    ] {
        let mut ck = gwo_keys::cost::per_channel::ChannelKeys {
            groups: gwo_keys::cost::per_channel::groups(&clip.skeleton, interp),
        };
        for g in &mut ck.groups {
            g.keys = keys.clone();
        }
        let rebuilt = ck.rebuild(&clip.motion, &clip.skeleton, interp);
        assert_eq!(rebuilt.frames(), clip.motion.frames());
        for n in (0..10).chain(keys.iter().copied()).chain(31..60) {
            assert_eq!(
                rebuilt.frame(n),
                clip.motion.frame(n),
                "{interp:?} frame {n}"
            );
        }
        // Between the keys the frames are rebuilt (the motion is no straight line).
        assert!((11..30).any(|n| rebuilt.frame(n) != clip.motion.frame(n)));
    }
}

/// The per-channel prices start from the error of the end keys alone. An
/// infinite price made the shortest path keep every frame, so `--tolerance`
/// and the default fitness once kept every frame of every channel.
#[test]
fn tolerance_and_fitness_keep_far_fewer_points_than_every_frame() {
    use gwo_keys::clip::units::Length;
    let mut clips = vec![common::fixture("wave.bvh")];
    if let Some(dir) =
        common::shared_mocap("tolerance_and_fitness_keep_far_fewer_points_than_every_frame")
    {
        clips.push(dir.join("cmu_02_01_walk.bvh"));
    }
    for path in clips {
        let clip = bvh::load(&path).unwrap();
        let all = clip.motion.frames() * clip.motion.channels();
        let tolerant = extract(
            &clip,
            &config(Metric::Positions, Target::Tolerance(Length::Metres(0.01))),
        )
        .unwrap();
        let worst_cm = tolerant.position_max.distance_cm;
        assert!(worst_cm <= 1.0 + 1e-9, "{}: {worst_cm} cm", path.display());
        assert!(
            tolerant.key_points * 4 < all,
            "{}: {} of {all}",
            path.display(),
            tolerant.key_points
        );
        let fit = extract(&clip, &config(Metric::Positions, Target::Fitness)).unwrap();
        // f of every frame kept is 1 - l, of the end keys alone l + (1 - l) 2 / N:
        // the price set from the end keys' error is never worse than either.
        let n = clip.motion.frames() as f64;
        let ends = 0.3 + 0.7 * 2.0 / n;
        assert!(
            fit.fitness <= ends + 1e-12,
            "{}: f = {}",
            path.display(),
            fit.fitness
        );
        assert!(
            fit.key_points * 4 < all,
            "{}: {} of {all}",
            path.display(),
            fit.key_points
        );
    }
}

/// The pose strip's rule, worked by hand: the ends, then the most-keyed
/// frames far enough from those taken.
#[test]
fn key_poses_take_the_ends_then_the_most_keyed_frames_spread_out() {
    use gwo_keys::cost::per_channel::{ChannelKeys, Group};
    let group = |keys: &[usize]| Group {
        joint: "j".into(),
        channels: vec!["Xrotation".into()],
        columns: vec![0],
        keys: keys.to_vec(),
    };
    let keys = ChannelKeys {
        groups: vec![
            group(&[0, 40, 41, 70, 100]),
            group(&[0, 41, 70, 100]),
            group(&[0, 20, 41, 100]),
        ],
    };
    // span 100, max 4: spacing 12. Ranked: 0 (3), 41 (3), 100 (3), 70 (2), 20, 40 (1).
    // Ends 0 and 100, then 41, then 70 (29 from 41): four.
    assert_eq!(keys.key_poses(4), vec![0, 41, 70, 100]);
    // max 5: then 20 (20 from 0 and 21 from 41); 40 is 1 from 41.
    assert_eq!(keys.key_poses(5), vec![0, 20, 41, 70, 100]);
    // At least the union's size (six): the whole union, 40 and 41 both.
    assert_eq!(keys.key_poses(6), vec![0, 20, 40, 41, 70, 100]);
    assert_eq!(keys.key_poses(2), vec![0, 100]);
}
