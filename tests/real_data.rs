//! Real clips from ../shared/mocap: every file loads as MANIFEST.tsv says,
//! agrees value for value with the `bvh_anim` crate, reproduces the
//! independent OPTIMA.tsv with the exact solver, and extracts within the
//! quality bounds. Each test skips, saying so, when ../shared is absent.

mod common;

use std::collections::BTreeMap;
use std::path::Path;

use common::{bvh_files, naive_error, naive_fitness, rel_diff, rows_of, shared_mocap};
use gwo_keys::cost::objective::Objective;
use gwo_keys::io::bvh;
use gwo_keys::method::gwo::Gwo;
use gwo_keys::method::{Problem, Selector};
use gwo_keys::solve::optimal;

/// Rows of a TSV file keyed by its first column.
fn tsv(path: &Path) -> BTreeMap<String, BTreeMap<String, String>> {
    let text = std::fs::read_to_string(path).expect("readable tsv");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split('\t').collect();
    lines
        .map(|l| {
            let row: BTreeMap<String, String> = header
                .iter()
                .zip(l.split('\t'))
                .map(|(h, v)| (h.to_string(), v.to_string()))
                .collect();
            (row["file"].clone(), row)
        })
        .collect()
}

#[test]
fn every_clip_loads_as_the_manifest_says() {
    let Some(dir) = shared_mocap("every_clip_loads_as_the_manifest_says") else {
        return;
    };
    let manifest = tsv(&dir.join("MANIFEST.tsv"));
    let files = bvh_files(&dir);
    assert_eq!(files.len(), manifest.len());
    for path in files {
        let name = path.file_name().unwrap().to_str().unwrap();
        let row = &manifest[name];
        let clip = bvh::load(&path).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            clip.skeleton.joints.len().to_string(),
            row["joints"],
            "{name} joints"
        );
        assert_eq!(
            clip.motion.channels().to_string(),
            row["channels_total"],
            "{name} channels"
        );
        assert_eq!(
            clip.header_frames.to_string(),
            row["frames"],
            "{name} frames"
        );
        let ft: f64 = row["frame_time"].parse().unwrap();
        assert_eq!(clip.frame_time, ft, "{name} frame time");
        if name == "assimp_boxing_toes.bvh" {
            assert_eq!(clip.motion.frames(), 3070);
            assert_eq!(
                clip.warnings,
                vec!["Frames: says 3069 but 3070 complete rows follow; using all 3070".to_string()]
            );
        } else {
            assert_eq!(clip.motion.frames() as u64, clip.header_frames, "{name}");
            assert!(clip.warnings.is_empty(), "{name}: {:?}", clip.warnings);
        }
    }
}

#[test]
fn values_agree_with_bvh_anim() {
    let Some(dir) = shared_mocap("values_agree_with_bvh_anim") else {
        return;
    };
    for path in bvh_files(&dir) {
        let name = path.file_name().unwrap().to_str().unwrap().to_string();
        let ours = bvh::load(&path).unwrap();
        let mut bytes = std::fs::read(&path).unwrap();
        if ours.motion.frames() as u64 != ours.header_frames {
            // bvh_anim 0.4 rejects more rows than the header; show it, then compare on a fixed header.
            assert!(
                bvh_anim::from_bytes(&bytes[..]).is_err(),
                "{name}: bvh_anim now accepts extra rows"
            );
            let text = String::from_utf8(bytes).unwrap();
            let fixed = text.replacen(
                &format!("Frames:    {}", ours.header_frames),
                &format!("Frames: {}", ours.motion.frames()),
                1,
            );
            assert_ne!(fixed, text, "{name}: header not found");
            bytes = fixed.into_bytes();
        }
        let theirs = bvh_anim::from_bytes(&bytes[..]).unwrap_or_else(|e| panic!("{name}: {e}"));
        let their_joints: Vec<(String, usize)> = theirs
            .joints()
            .map(|j| (j.data().name().to_string(), j.data().channels().len()))
            .collect();
        let our_joints: Vec<(String, usize)> = ours
            .skeleton
            .joints
            .iter()
            .map(|j| (j.name.clone(), j.channels.len()))
            .collect();
        assert_eq!(our_joints, their_joints, "{name}");
        assert_eq!(theirs.num_frames(), ours.motion.frames(), "{name}");
        for (n, (frame, row)) in theirs.frames().zip(ours.motion.rows()).enumerate() {
            for (c, (&t, &o)) in frame.as_slice().iter().zip(row).enumerate() {
                // bvh_anim keeps f32: agree to f32 rounding.
                assert!(
                    (f64::from(t) - o).abs() <= o.abs() * 6e-8 + 1e-30,
                    "{name} frame {n} channel {c}: {t} vs {o}"
                );
            }
        }
    }
}

#[test]
fn exact_solver_reproduces_the_reference_optima() {
    let Some(dir) = shared_mocap("exact_solver_reproduces_the_reference_optima") else {
        return;
    };
    let optima = tsv(&dir.join("OPTIMA.tsv"));
    for (name, row) in &optima {
        let clip = bvh::load(&dir.join(name)).unwrap();
        let rows = rows_of(&clip.motion);
        let weight: f64 = row["weight"].parse().unwrap();
        let obj = Objective::new(&clip.motion, weight);
        let keys = optimal::minimum_fitness_keys(&obj);
        let expect = |k: &str| row[k].parse::<f64>().unwrap();
        assert_eq!(keys.len().to_string(), row["optimal_count"], "{name}");
        assert!(
            rel_diff(
                naive_fitness(&rows, &keys, weight),
                expect("optimal_fitness")
            ) < 1e-9,
            "{name} fitness"
        );
        assert!(
            rel_diff(naive_error(&rows, &keys), expect("error")) < 1e-9,
            "{name} error"
        );
        assert!(
            rel_diff(obj.error_max(), expect("error_max")) < 1e-9,
            "{name} error_max"
        );
        let ten = optimal::minimum_error_keys(&obj, 10).unwrap();
        assert!(
            rel_diff(naive_error(&rows, &ten), expect("min_error_at_10_keys")) < 1e-9,
            "{name} 10 keys"
        );
    }
}

#[test]
fn default_gwo_is_within_bounds_of_the_optimum_on_every_clip() {
    let Some(dir) = shared_mocap("default_gwo_is_within_bounds_of_the_optimum_on_every_clip")
    else {
        return;
    };
    let optima = tsv(&dir.join("OPTIMA.tsv"));
    for (name, row) in &optima {
        let clip = bvh::load(&dir.join(name)).unwrap();
        let rows = rows_of(&clip.motion);
        let obj = Objective::new(&clip.motion, 0.3);
        let best: f64 = row["optimal_fitness"].parse().unwrap();
        let mut gaps = Vec::new();
        for seed in 0..3 {
            let sel = Gwo::default()
                .with_search(|s| s.seed = seed)
                .select(&Problem::new(&clip.motion, &obj))
                .unwrap();
            assert_eq!(
                (sel.keys[0], *sel.keys.last().unwrap()),
                (0, rows.len() - 1)
            );
            let f = naive_fitness(&rows, &sel.keys, 0.3);
            assert!(
                rel_diff(obj.fitness(&sel.keys), f) < 1e-9,
                "{name}: fast vs naive fitness"
            );
            assert!(f >= best * (1.0 - 1e-9), "{name}: below the optimum");
            gaps.push(f / best - 1.0);
        }
        gaps.sort_by(f64::total_cmp);
        assert!(gaps[1] < 0.01, "{name}: median gap {}", gaps[1]);
        assert!(gaps[2] < 0.03, "{name}: worst gap {}", gaps[2]);
    }
}

#[test]
fn unlimited_positions_optimum_is_not_beaten_by_the_banded_solver() {
    use gwo_keys::vocabulary::Interpolation;
    use gwo_keys::vocabulary::Metric;
    let Some(dir) = shared_mocap("unlimited_positions_optimum_is_not_beaten_by_the_banded_solver")
    else {
        return;
    };
    let clip = bvh::load(&dir.join("cmu_02_01_walk.bvh")).unwrap();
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
        let unlimited = build(None);
        let keys = optimal::minimum_fitness_keys(&unlimited);
        let widest = keys.windows(2).map(|w| w[1] - w[0]).max().unwrap();
        // Within its own widest gap the banded solver sees every segment the
        // answer uses, and with twice that gap many more: neither may do better.
        for gap in [widest, 2 * widest] {
            let banded = build(Some(gap));
            let other = optimal::minimum_fitness_keys(&banded);
            let (f, g) = (banded.fitness(&keys), banded.fitness(&other));
            assert!(f <= g * (1.0 + 1e-12), "{interp:?} gap {gap}: {f} vs {g}");
            if gap == widest {
                assert!(rel_diff(f, g) < 1e-12, "{interp:?}: {f} vs {g}");
            }
        }
    }
}

/// The ablation table of docs/methods.md ("Quality and speed"): run with
/// `cargo test --release --test real_data -- --ignored --nocapture gap_table`.
#[test]
#[ignore = "prints a report; takes about a minute"]
fn gap_table() {
    use gwo_keys::method::gwo::Variant;
    use gwo_keys::method::search::{InitDensity, Refine};
    let Some(dir) = shared_mocap("gap_table") else {
        return;
    };
    let optima = tsv(&dir.join("OPTIMA.tsv"));
    let paper = Gwo::paper();
    let configs: Vec<(&str, Gwo)> = vec![
        ("paper bGWO2, 100 iterations", paper.clone()),
        (
            "paper bGWO2, 500 iterations",
            paper.clone().with_search(|s| s.iterations = 500),
        ),
        (
            "paper bGWO1, 100 iterations",
            Gwo {
                variant: Variant::Bgwo1,
                ..paper.clone()
            },
        ),
        (
            "bGWO2, init auto, no refinement",
            paper
                .clone()
                .with_search(|s| s.init_density = InitDensity::Auto),
        ),
        (
            "+ refine alpha, single-key moves",
            Gwo::default().with_search(|s| s.refine_window = 0),
        ),
        (
            "+ final windows of 2",
            Gwo::default().with_search(|s| s.refine_window = 2),
        ),
        (
            "+ final windows of 3",
            Gwo::default().with_search(|s| s.refine_window = 3),
        ),
        ("default (windows of 4)", Gwo::default()),
        (
            "default, bgwo1",
            Gwo {
                variant: Variant::Bgwo1,
                ..Gwo::default()
            },
        ),
        (
            "default, refine final only",
            Gwo::default().with_search(|s| s.refine = Refine::Final),
        ),
    ];
    let clips: Vec<(String, Objective, f64)> = optima
        .iter()
        .map(|(name, row)| {
            let clip = bvh::load(&dir.join(name)).unwrap();
            (
                name.clone(),
                Objective::new(&clip.motion, 0.3),
                row["optimal_fitness"].parse().unwrap(),
            )
        })
        .collect();
    println!(
        "| configuration | median over clips of the median gap | worst clip's median | worst run | seconds |"
    );
    println!("|---|---|---|---|---|");
    for (label, config) in configs {
        let start = std::time::Instant::now();
        let mut medians = Vec::new();
        let mut worst: f64 = 0.0;
        for (_, obj, best) in &clips {
            let mut gaps: Vec<f64> = (0..5)
                .map(|seed| {
                    let keys = config
                        .clone()
                        .with_search(|s| s.seed = seed)
                        .run(obj, &mut |_, _| {})
                        .keys;
                    obj.fitness(&keys) / best - 1.0
                })
                .collect();
            gaps.sort_by(f64::total_cmp);
            medians.push(gaps[2]);
            worst = worst.max(gaps[4]);
        }
        let worst_median = medians.iter().copied().fold(0.0, f64::max);
        medians.sort_by(f64::total_cmp);
        println!(
            "| {label} | {:.2}% | {:.2}% | {:.2}% | {:.1} |",
            medians[medians.len() / 2] * 100.0,
            worst_median * 100.0,
            worst * 100.0,
            start.elapsed().as_secs_f64()
        );
    }
}

/// The default command's keys against the exact joint-position optimum on
/// `names` (scored by the joint-position fitness): (name, keys, fitness,
/// exact fitness, gap).
fn default_against_exact(
    dir: &std::path::Path,
    names: &[String],
) -> Vec<(String, usize, f64, f64, f64)> {
    use gwo_keys::method::MethodKind;
    use gwo_keys::pipeline::ExtractConfig;
    use gwo_keys::report::extract;
    names
        .iter()
        .map(|name| {
            let clip = bvh::load(&dir.join(name)).unwrap();
            let default = extract(&clip, &ExtractConfig::new(MethodKind::Gwo)).unwrap();
            let exact = extract(&clip, &ExtractConfig::new(MethodKind::Optimal)).unwrap();
            assert!(
                default.fitness >= exact.fitness * (1.0 - 1e-9),
                "{name}: below the optimum"
            );
            let gap = default.fitness / exact.fitness - 1.0;
            (
                name.clone(),
                default.count,
                default.fitness,
                exact.fitness,
                gap,
            )
        })
        .collect()
}

#[test]
fn default_keys_are_near_the_joint_position_optimum_on_walks() {
    let Some(dir) = shared_mocap("default_keys_are_near_the_joint_position_optimum_on_walks")
    else {
        return;
    };
    let names: Vec<String> = [
        "cmu_02_01_walk.bvh",
        "cmu_08_01_walk.bvh",
        "bandai_walk_normal_001.bvh",
        "xia_strutting_01_000.bvh",
        "cmu_09_01_run.bvh",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for (name, _, f, best, gap) in default_against_exact(&dir, &names) {
        assert!(gap < 0.02, "{name}: {f} vs the optimum {best}, gap {gap}");
    }
}

/// The table of docs/methods.md ("Joint positions, the default metric"):
/// `cargo test --release --test real_data -- --ignored --nocapture positions_table`.
#[test]
#[ignore = "prints a report; solves every clip exactly"]
fn positions_table() {
    let Some(dir) = shared_mocap("positions_table") else {
        return;
    };
    let names: Vec<String> = common::bvh_files(&dir)
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    let rows = default_against_exact(&dir, &names);
    println!("| clip | keys | fitness | exact optimum | gap |\n|---|---:|---:|---:|---:|");
    let mut gaps = Vec::new();
    for (name, keys, f, best, gap) in &rows {
        println!(
            "| {name} | {keys} | {f:.5} | {best:.5} | {:.2}% |",
            gap * 100.0
        );
        gaps.push(*gap);
    }
    gaps.sort_by(f64::total_cmp);
    println!(
        "median gap {:.2}%, worst {:.2}%",
        gaps[gaps.len() / 2] * 100.0,
        gaps[gaps.len() - 1] * 100.0
    );
    assert!(gaps[gaps.len() / 2] < 0.02 && gaps[gaps.len() - 1] < 0.05);
}

/// docs/paper.md's Table 1, exact column, with the one flag `--paper`: the
/// exact optimum of the paper's fitness on its four clips has 17, 14, 17
/// and 33 keys, over 343, 439, 802 and 1199 frames (the T-pose left out).
#[test]
fn paper_flag_reproduces_the_exact_column_of_table_1() {
    let Some(mocap) = shared_mocap("paper_flag_reproduces_the_exact_column_of_table_1") else {
        return;
    };
    let paper = mocap.join("../paper");
    for (clip, frames, keys) in [
        (mocap.join("cmu_02_01_walk.bvh"), 343, 17),
        (paper.join("cmu_13_13_forward_jump.bvh"), 439, 14),
        (mocap.join("cmu_10_01_kick_ball_daz.bvh"), 802, 17),
        (paper.join("cmu_05_04_dance_arabesque.bvh"), 1199, 33),
    ] {
        let out = common::succeed(
            std::process::Command::new(env!("CARGO_BIN_EXE_gwo-keys"))
                .arg("extract")
                .arg(&clip)
                .args(["--paper", "--method", "optimal", "--stable"]),
        );
        let report: serde_json::Value = serde_json::from_slice(&out).unwrap();
        assert_eq!(report["range_frames"], frames, "{}", clip.display());
        assert_eq!(report["count"], keys, "{}", clip.display());
        assert_eq!(report["metric"], "channels");
    }
}
