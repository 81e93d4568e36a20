//! Gait cycles and the consistency of key phases (`compare --consistency`):
//! a synthetic walk with known heel strikes, the measure recomputed naively,
//! the flag end to end, and the gait of a real CMU walk.

mod common;

use std::path::Path;

use assert_cmd::Command;
use gwo_keys::clip::Clip;
use gwo_keys::clip::prepare::{Preparation, Prepared};
use gwo_keys::io::bvh;
use gwo_keys::study::compare::{self, CompareConfig};
use gwo_keys::study::consistency;
use gwo_keys::study::gait::Gait;

/// Frames per gait cycle of the synthetic walk (one second at 60 fps).
const CYCLE: usize = 60;
/// Frames of each foot's stance, from its heel strike.
const STANCE: usize = 30;
/// Stride length, file units.
const STRIDE: f64 = 60.0;
const FRAMES: usize = 250;

/// A foot's world point at cycle time `t` (frames since some strike of it):
/// still on the ground in stance, then a constant-speed swing in an arc.
fn foot(t: usize, side: f64) -> [f64; 3] {
    let (cycle, phase) = (t / CYCLE, t % CYCLE);
    let base = cycle as f64 * STRIDE;
    if phase < STANCE {
        [side, 0.0, base]
    } else {
        let j = (phase - STANCE) as f64;
        let swing = (CYCLE - STANCE) as f64;
        let lift = 10.0 * (std::f64::consts::PI * (j + 1.0) / (swing + 1.0)).sin();
        [side, lift, base + STRIDE * j / swing]
    }
}

/// A two-footed walker as BVH text, starting `shift` frames into the left
/// foot's cycle: the left foot strikes at every frame f > 0 with
/// (f + shift) % CYCLE == 0, the right foot half a cycle later.
fn walker(shift: usize) -> String {
    let mut text = String::from(
        "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 3 Xposition Yposition Zposition\n",
    );
    for name in ["LeftFoot", "RightFoot"] {
        text.push_str(&format!(
            "  JOINT {name}\n  {{\n    OFFSET 0 -90 0\n    CHANNELS 3 Xposition Yposition Zposition\n    \
             End Site\n    {{\n      OFFSET 0 0 8\n    }}\n  }}\n"
        ));
    }
    text.push_str(&format!(
        "}}\nMOTION\nFrames: {FRAMES}\nFrame Time: 0.0166667\n"
    ));
    for f in 0..FRAMES {
        let t = f + shift;
        let hips = [0.0, 90.0, STRIDE * t as f64 / CYCLE as f64];
        let left = foot(t + CYCLE, 10.0);
        let right = foot(t + CYCLE / 2, -10.0);
        let mut row: Vec<f64> = hips.to_vec();
        for p in [left, right] {
            // Position channels are the joint's place relative to the root.
            row.extend((0..3).map(|a| p[a] - hips[a]));
        }
        let line: Vec<String> = row.iter().map(|v| format!("{v:.6}")).collect();
        text.push_str(&line.join(" "));
        text.push('\n');
    }
    text
}

fn walker_clip(shift: usize) -> Clip {
    let name = format!("walker_{shift}.bvh");
    bvh::parse(walker(shift).as_bytes(), Path::new(&name)).unwrap()
}

/// Left heel strikes of `walker(shift)`.
fn known_strikes(shift: usize) -> Vec<usize> {
    (1..FRAMES)
        .filter(|f| (f + shift).is_multiple_of(CYCLE))
        .collect()
}

#[test]
fn contacts_and_strikes_fall_on_the_known_frames() {
    for shift in [0, 20] {
        let gait = Gait::of(&walker_clip(shift)).unwrap();
        assert_eq!(gait.foot, "LeftFoot End Site");
        assert!(gait.named_left);
        assert_eq!(gait.strikes, known_strikes(shift), "shift {shift}");
        for f in 0..FRAMES {
            let stance = (f + shift) % CYCLE < STANCE;
            assert_eq!(gait.contact[f], stance, "shift {shift}, frame {f}");
        }
        let s = &gait.strikes;
        assert_eq!(
            gait.cycles,
            s.windows(2).map(|w| (w[0], w[1])).collect::<Vec<_>>()
        );
        assert_eq!(gait.mean_cycle(), CYCLE as f64);
        assert_eq!(gait.phase(s[0] + 15), Some(0.25));
        assert_eq!(gait.phase(s[0] - 1), None);
    }
}

#[test]
fn a_clip_without_steps_has_no_gait_and_says_why() {
    let clip = bvh::load(&common::fixture("wave.bvh")).unwrap();
    match Gait::of(&clip) {
        Ok(g) => panic!("a gait in wave.bvh: {:?}", g.strikes),
        Err(why) => assert!(why.to_string().starts_with("no gait"), "{why}"),
    }
}

/// Brute force: the mean distance from a phase on a fine grid to the nearest of `set`.
fn naive_chance(set: &[f64]) -> f64 {
    let steps = 100_000;
    (0..steps)
        .map(|i| {
            let u = (i as f64 + 0.5) / steps as f64;
            set.iter()
                .map(|&q| {
                    let d = (u - q).abs();
                    d.min(1.0 - d)
                })
                .fold(f64::INFINITY, f64::min)
        })
        .sum::<f64>()
        / steps as f64
}

/// The measure written out directly from its definition, phases from the known strikes.
fn naive_spread(keys: &[Vec<usize>], strikes: &[Vec<usize>]) -> (f64, f64) {
    let phases: Vec<Vec<f64>> = keys
        .iter()
        .zip(strikes)
        .map(|(k, s)| {
            k.iter()
                .filter(|&&f| f > 0 && f < FRAMES - 1)
                .filter_map(|&f| {
                    let i = s.windows(2).position(|w| w[0] <= f && f < w[1])?;
                    Some((f - s[i]) as f64 / (s[i + 1] - s[i]) as f64)
                })
                .collect()
        })
        .collect();
    let (mut raw, mut ratio, mut pairs) = (0.0, 0.0, 0.0);
    for a in 0..phases.len() {
        for b in 0..phases.len() {
            if a == b || phases[a].is_empty() || phases[b].is_empty() {
                continue;
            }
            let mut total = 0.0;
            for &p in &phases[a] {
                let mut best = 1.0f64;
                for &q in &phases[b] {
                    let d = (p - q).abs();
                    best = best.min(d.min(1.0 - d));
                }
                total += best;
            }
            let d = total / phases[a].len() as f64;
            raw += d;
            ratio += d / naive_chance(&phases[b]);
            pairs += 1.0;
        }
    }
    (raw / pairs, ratio / pairs)
}

#[test]
fn keys_at_the_same_phases_have_no_spread_and_every_method_matches_the_naive_measure() {
    let clips = [walker_clip(0), walker_clip(20), walker_clip(45)];
    let config = CompareConfig {
        seeds: 1,
        ..CompareConfig::new()
    };
    let mut comparison = compare::compare(&clips, &config).unwrap();
    // One method keyed a quarter and three quarters into every cycle (and once
    // before the first strike, which has no phase).
    let strikes: Vec<Vec<usize>> = [0, 20, 45].iter().map(|&s| known_strikes(s)).collect();
    for (file, s) in comparison.files.iter_mut().zip(&strikes) {
        let mut keys = vec![0, 5, FRAMES - 1];
        for w in s.windows(2) {
            keys.extend([w[0] + 15, w[0] + 45]);
        }
        keys.sort_unstable();
        file.methods[0].runs[0].keyframes = keys;
    }
    let measured =
        consistency::across_cycles(&clips, &comparison, &Preparation::default()).unwrap();
    assert!(measured.clips.iter().all(|g| g.no_gait.is_none()));
    assert_eq!(
        measured.clips.iter().map(|g| g.strikes).collect::<Vec<_>>(),
        strikes.iter().map(Vec::len).collect::<Vec<_>>()
    );
    let names: Vec<&str> = measured.methods.iter().map(|m| m.method.as_str()).collect();
    let mut expected: Vec<&str> = comparison.methods.iter().map(String::as_str).collect();
    expected.push(consistency::RANDOM);
    assert_eq!(names, expected);
    let first = &measured.methods[0];
    assert_eq!((first.spread, first.vs_chance), (0.0, 0.0));
    // Three cycles in each clip, two keys in each.
    assert_eq!(first.phased_keys, 18.0);
    for (m, row) in comparison.methods.iter().zip(&measured.methods) {
        let keys: Vec<Vec<usize>> = comparison
            .files
            .iter()
            .map(|f| {
                let method = f.methods.iter().find(|r| &r.method == m).unwrap();
                method.runs[0].keyframes.clone()
            })
            .collect();
        let (raw, ratio) = naive_spread(&keys, &strikes);
        assert!(
            (raw - row.spread).abs() < 1e-12,
            "{m}: {raw} vs {}",
            row.spread
        );
        assert!(
            (ratio - row.vs_chance).abs() < 1e-4,
            "{m}: {ratio} vs {}",
            row.vs_chance
        );
    }
}

#[test]
fn the_flag_prints_the_gait_and_the_spread_of_every_method() {
    let dir = tempfile::tempdir().unwrap();
    let mut inputs = Vec::new();
    for shift in [0, 20] {
        let path = dir.path().join(format!("walker_{shift}.bvh"));
        std::fs::write(&path, walker(shift)).unwrap();
        inputs.push(path);
    }
    inputs.push(common::fixture("wave.bvh"));
    let run = |extra: &[&str]| {
        Command::cargo_bin("gwo-keys")
            .unwrap()
            .arg("compare")
            .args(&inputs)
            .args(["--seeds", "1", "--stable", "--consistency"])
            .args(extra)
            .output()
            .unwrap()
    };
    let out = run(&[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("## Consistency: gait cycles found"), "{text}");
    assert!(
        text.contains("| walker_0.bvh | LeftFoot End Site | 4 | 3 | 60.0 |"),
        "{text}"
    );
    assert!(
        text.contains("| walker_20.bvh | LeftFoot End Site | 4 | 3 | 60.0 |"),
        "{text}"
    );
    assert!(text.contains("| wave.bvh | - | - | 0 | no gait"), "{text}");
    let section = &text[text
        .find("## Consistency of key phases")
        .expect("the spread table")..];
    for method in ["gwo", "pso", "ga", "uniform", "optimal", "random keys"] {
        assert!(
            section.contains(&format!("\n| {method} | ")),
            "{method}: {section}"
        );
    }
    let json = run(&["--format", "json"]);
    let value: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    assert_eq!(value["consistency"]["clips"][1]["cycles"], 3);
    assert!(value["consistency"]["clips"][2]["no_gait"].is_string());
    let csv = run(&["--format", "csv"]);
    assert_eq!(csv.status.code(), Some(2));
    assert_eq!(
        String::from_utf8_lossy(&csv.stderr),
        "error: compare --consistency is shown in Markdown and JSON, not CSV\n"
    );
    // One clip with a gait: no pair to compare, said so.
    let single = Command::cargo_bin("gwo-keys")
        .unwrap()
        .args(["compare", "--seeds", "1", "--consistency"])
        .arg(&inputs[0])
        .output()
        .unwrap();
    assert!(single.status.success());
    assert!(
        String::from_utf8_lossy(&single.stdout)
            .contains("No consistency measured: it needs at least two clips with a gait cycle.")
    );
}

#[test]
fn a_real_cmu_walk_has_strides_of_about_a_second() {
    let Some(dir) = common::shared_mocap("a_real_cmu_walk_has_strides_of_about_a_second") else {
        return;
    };
    let clip = bvh::load(&dir.join("cmu_02_01_walk.bvh")).unwrap();
    // Without its T-pose lead-in, whose jump would read as a step.
    let prepared = Prepared::new(&clip, &Preparation::default()).unwrap();
    let gait = Gait::of(&prepared.clip).unwrap();
    assert_eq!(gait.foot, "LeftToeBase End Site");
    assert_eq!(gait.cycles.len(), 2, "{:?}", gait.strikes);
    for &(a, b) in &gait.cycles {
        let seconds = (b - a) as f64 * clip.frame_time;
        assert!((0.9..1.4).contains(&seconds), "a stride of {seconds} s");
    }
}
