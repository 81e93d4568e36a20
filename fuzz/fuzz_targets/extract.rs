//! Loader plus `extract` (GWO and the exact solver, small budgets) on
//! arbitrary bytes: refuse or answer, never panic; answers keep both ends.
#![no_main]

use gwo_keys::extract::{ExtractConfig, Method, extract};
use gwo_keys::interpolate::Interpolation;
use gwo_keys::method::gwo::Gwo;
use gwo_keys::method::optimal::Optimal;
use gwo_keys::objective::Metric;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(clip) = gwo_keys::bvh::parse(data, std::path::Path::new("fuzz.bvh")) else { return };
    if clip.motion.frames() > 400 || clip.motion.channels() > 64 || clip.skeleton.joints.len() > 64 {
        return;
    }
    let gwo = Method::Gwo(Gwo { wolves: 5, iterations: 5, ..Gwo::default() });
    let optimal = Method::Optimal(Optimal { weight: 0.3, count: None });
    for method in [gwo, optimal] {
        let config = ExtractConfig { interp: Interpolation::Slerp, metric: Metric::Channels, ..ExtractConfig::new(method) };
        if let Ok(report) = extract(&clip, &config) {
            let n = clip.motion.frames();
            assert_eq!(report.keyframes.first(), Some(&0));
            assert_eq!(report.keyframes.last(), Some(&(n - 1)));
            assert!(report.keyframes.windows(2).all(|w| w[0] < w[1]));
            assert!(report.fitness.is_finite() && report.error >= 0.0);
        }
    }
});
