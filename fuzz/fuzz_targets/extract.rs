//! Loader plus `extract` (GWO and the exact solver, small budgets) on
//! arbitrary bytes, with preparation, locks and targets chosen from the
//! input's last byte: refuse or answer, never panic; answers are sorted,
//! stay within the range, hold its ends and every locked frame.
#![no_main]

use gwo_keys::clip::prepare::Preparation;
use gwo_keys::method::search::SearchSettings;
use gwo_keys::method::{MethodKind, MethodSettings};
use gwo_keys::pipeline::ExtractConfig;
use gwo_keys::report::extract;
use gwo_keys::vocabulary::Interpolation;
use gwo_keys::vocabulary::Metric;
use gwo_keys::vocabulary::Target;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(clip) = gwo_keys::io::bvh::parse(data, std::path::Path::new("fuzz.bvh")) else {
        return;
    };
    if clip.motion.frames() > 400 || clip.motion.channels() > 64 || clip.skeleton.joints.len() > 64
    {
        return;
    }
    let n = clip.motion.frames();
    let b = *data.last().unwrap_or(&0);
    let range = if b & 4 != 0 {
        (Some(n / 4), Some(n - 1 - n / 4))
    } else {
        (None, None)
    };
    let locks = if b & 8 != 0 { vec![n / 2] } else { Vec::new() };
    let target = match (b >> 4) & 3 {
        0 => Target::Fitness,
        1 => Target::Count(3),
        2 => Target::Ratio(0.3),
        _ => Target::Tolerance(gwo_keys::clip::units::Length::File(1.0)),
    };
    let settings = MethodSettings {
        search: SearchSettings {
            population: 5,
            iterations: 5,
            ..SearchSettings::default()
        },
        ..MethodSettings::default()
    };
    for method in [MethodKind::Gwo, MethodKind::Optimal] {
        // The library validates what the command line validates.
        let config = ExtractConfig {
            settings: settings.clone(),
            interp: Interpolation::Slerp,
            metric: Metric::Channels,
            prepare: Preparation {
                range,
                keep_tpose: b & 2 != 0,
                raw_angles: b & 1 != 0,
            },
            locks: locks.clone(),
            target,
            levels: (b & 64 != 0).then_some(5),
            ..ExtractConfig::new(method)
        };
        if let Ok(report) = extract(&clip, &config) {
            let [start, end] = report.range.map(|r| [r[0].0, r[1].0]).unwrap_or([0, n - 1]);
            let keys = report.key_indices();
            assert_eq!(keys.first(), Some(&start));
            assert_eq!(keys.last(), Some(&end));
            assert!(keys.windows(2).all(|w| w[0] < w[1]));
            assert!(locks.iter().all(|l| keys.contains(l)));
            assert!(report.fitness.is_finite() && report.error >= 0.0);
        }
    }
});
