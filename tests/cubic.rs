//! `--interp cubic`: the report's figures against a naive Catmull-Rom rebuild
//! written here from the curve's definition, the polish never worse than the
//! straight-line keys it starts from, and every method with it, GWO at
//! least as good as the best other method.

mod common;

use gwo_keys::clip::Clip;
use gwo_keys::clip::euler::continuous_clip;
use gwo_keys::io::bvh;
use gwo_keys::method::MethodKind;
use gwo_keys::pipeline::ExtractConfig;
use gwo_keys::report::Report;
use gwo_keys::report::extract;
use gwo_keys::vocabulary::Interpolation;
use gwo_keys::vocabulary::Metric;

/// Frame `n` of channel `c` rebuilt from `keys` by the textbook Catmull-Rom:
/// Hermite basis, slopes from the neighbouring keys' chord (one-sided at the ends).
fn naive_value(rows: &[Vec<f64>], keys: &[usize], n: usize, c: usize) -> f64 {
    if keys.binary_search(&n).is_ok() {
        return rows[n][c];
    }
    let s = keys.iter().position(|&k| k > n).unwrap() - 1;
    let (a, b) = (keys[s], keys[s + 1]);
    let x = |f: usize| rows[f][c];
    let slope_at = |i: usize| -> f64 {
        let k = keys[i];
        match (i.checked_sub(1).map(|p| keys[p]), keys.get(i + 1).copied()) {
            (Some(p), Some(q)) => (x(q) - x(p)) / (q - p) as f64,
            (Some(p), None) => (x(k) - x(p)) / (k - p) as f64,
            (None, Some(q)) => (x(q) - x(k)) / (q - k) as f64,
            (None, None) => 0.0,
        }
    };
    let h = (b - a) as f64;
    let t = (n - a) as f64 / h;
    let h00 = 2.0 * t.powi(3) - 3.0 * t.powi(2) + 1.0;
    let h10 = t.powi(3) - 2.0 * t.powi(2) + t;
    let h01 = -2.0 * t.powi(3) + 3.0 * t.powi(2);
    let h11 = t.powi(3) - t.powi(2);
    h00 * x(a) + h10 * h * slope_at(s) + h01 * x(b) + h11 * h * slope_at(s + 1)
}

fn rows(clip: &Clip) -> Vec<Vec<f64>> {
    clip.motion.rows().map(|r| r.to_vec()).collect()
}

fn config(method: MethodKind, metric: Metric) -> ExtractConfig {
    let mut c = ExtractConfig::new(method);
    c.interp = Interpolation::Cubic;
    c.metric = metric;
    c
}

/// The naive channel E of a whole-clip report's keys (continuous angles, as the default).
fn naive_channel_error(clip: &Clip, report: &Report) -> f64 {
    let continuous = continuous_clip(clip);
    let rows = rows(&continuous);
    let keys = report.key_indices();
    let mut total = 0.0;
    for n in 0..rows.len() {
        for c in 0..rows[0].len() {
            total += (rows[n][c] - naive_value(&rows, &keys, n, c)).powi(2);
        }
    }
    total / rows.len() as f64
}

#[test]
fn the_reported_cubic_error_is_the_naive_rebuild_s() {
    for name in ["wave.bvh", "piecewise_linear.bvh", "six_channels.bvh"] {
        let clip = bvh::load(&common::fixture(name)).unwrap();
        let report = extract(&clip, &config(MethodKind::Gwo, Metric::Channels)).unwrap();
        assert_eq!(report.interp, "cubic");
        let naive = naive_channel_error(&clip, &report);
        assert!(
            (report.error - naive).abs() <= 1e-9 * naive.max(1e-12),
            "{name}: {} vs {naive}",
            report.error
        );
    }
}

#[test]
fn polishing_for_the_cubic_never_loses_to_the_straight_line_keys() {
    for name in ["wave.bvh", "piecewise_linear.bvh"] {
        let clip = bvh::load(&common::fixture(name)).unwrap();
        for metric in [Metric::Channels, Metric::Positions] {
            let cubic = extract(&clip, &config(MethodKind::Optimal, metric)).unwrap();
            // The straight-line optimum, scored under the cubic as stored keys.
            let mut linear = ExtractConfig::new(MethodKind::Optimal);
            linear.metric = metric;
            let straight = extract(&clip, &linear).unwrap();
            let stored = gwo_keys::report::stored::StoredKeys {
                keys: straight.key_indices(),
                frames: clip.motion.frames(),
                channels: None,
                interp: None,
                clip_frames: None,
                clip_channels: None,
                range: None,
            };
            let rescored = gwo_keys::report::score::score(
                &clip,
                &stored,
                &config(MethodKind::Optimal, metric),
            )
            .unwrap();
            assert!(
                cubic.fitness <= rescored.fitness + 1e-12,
                "{name} {metric:?}: polished {} > straight keys {}",
                cubic.fitness,
                rescored.fitness
            );
        }
    }
}

#[test]
fn gwo_is_at_least_as_good_as_every_other_method_under_the_cubic() {
    let mut clips = vec![common::fixture("wave.bvh")];
    if let Some(dir) =
        common::shared_mocap("gwo_is_at_least_as_good_as_every_other_method_under_the_cubic")
    {
        clips.push(dir.join("cmu_02_01_walk.bvh"));
        clips.push(dir.join("xia_neutral_01_000.bvh"));
    }
    for path in clips {
        let clip = bvh::load(&path).unwrap();
        let gwo = extract(&clip, &config(MethodKind::Gwo, Metric::Positions)).unwrap();
        for method in MethodKind::ALL {
            if method == MethodKind::Gwo {
                continue;
            }
            let other = extract(&clip, &config(method, Metric::Positions)).unwrap();
            assert!(
                gwo.fitness <= other.fitness * (1.0 + 1e-9),
                "{}: gwo {} > {} {}",
                path.display(),
                gwo.fitness,
                method.name(),
                other.fitness
            );
        }
    }
}
