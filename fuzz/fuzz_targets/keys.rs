//! A keys file (what `reconstruct`, `score`, `plot`, `export` and `view
//! --keys` read) on arbitrary bytes, against each of a few fixtures: refuse
//! or answer, never panic; keys that are accepted rebuild every frame with
//! finite values, score, draw, export and make a page.
#![no_main]

use std::path::Path;

use gwo_keys::clip::units::{UnitChoice, Units};
use gwo_keys::cost::per_channel::rebuild_stored;
use gwo_keys::export::plot::{Sheet, View};
use gwo_keys::method::MethodKind;
use gwo_keys::pipeline::ExtractConfig;
use gwo_keys::report::stored::StoredKeys;
use gwo_keys::vocabulary::Interpolation;
use gwo_keys::vocabulary::Metric;
use libfuzzer_sys::fuzz_target;

/// Small fixtures of every shape the readers meet: one frame, two, six
/// channels on every joint, repeated rotation axes.
const CLIPS: [(&str, &[u8]); 4] = [
    (
        "single_frame.bvh",
        include_bytes!("../../fixtures/single_frame.bvh"),
    ),
    (
        "two_frames.bvh",
        include_bytes!("../../fixtures/two_frames.bvh"),
    ),
    (
        "six_channels.bvh",
        include_bytes!("../../fixtures/six_channels.bvh"),
    ),
    (
        "repeated_axes.bvh",
        include_bytes!("../../fixtures/repeated_axes.bvh"),
    ),
];

fuzz_target!(|data: &[u8]| {
    let path = Path::new("fuzz.keys.json");
    for (name, bytes) in CLIPS {
        let file = gwo_keys::io::bvh::parse(bytes, Path::new(name)).expect("fixtures load");
        let clip = gwo_keys::clip::euler::continuous_clip(&file);
        let (n, c) = (clip.motion.frames(), clip.motion.channels());
        let Ok(stored) = StoredKeys::parse(data, path, n) else {
            continue;
        };
        if stored.check(path, &clip).is_err() {
            continue;
        }
        assert!(
            stored.keys.windows(2).all(|w| w[0] < w[1]) && stored.keys[stored.keys.len() - 1] < n
        );
        // reconstruct
        for interp in [
            Interpolation::Linear,
            Interpolation::Slerp,
            Interpolation::Cubic,
        ] {
            let rebuilt = rebuild_stored(
                &clip.motion,
                &clip.skeleton,
                &stored.keys,
                stored.channels.as_ref(),
                interp,
            );
            assert_eq!((rebuilt.frames(), rebuilt.channels()), (n, c));
            assert!(rebuilt.values().iter().all(|v| v.is_finite()));
        }
        // score, and view --keys on its report
        let interp = stored.interp.unwrap_or(Interpolation::Linear);
        let config = ExtractConfig {
            metric: Metric::Positions,
            interp,
            stable: true,
            ..ExtractConfig::new(MethodKind::Optimal)
        };
        if let Ok(report) = gwo_keys::report::score::score(&file, &stored, &config) {
            assert!(report.error.is_finite() && report.error >= 0.0);
            let _ = gwo_keys::export::view::page(
                &file,
                &report,
                &gwo_keys::export::view::Assets::Shared("v.js".into()),
            );
        }
        // plot (of keys that span the clip, as the command draws them)
        if stored.spans_clip() {
            let how = Sheet {
                interp,
                view: View::Front,
                units: Units::resolve(UnitChoice::Auto, &clip.skeleton, clip.unit),
                first_frame: 0,
            };
            let _ = gwo_keys::export::plot::keyframe_sheet(&clip, &stored.keys, &how);
        }
        // export
        let played =
            gwo_keys::export::gltf::playback(&clip, &stored.keys, stored.channels.as_ref(), interp);
        if let Ok(doc) = gwo_keys::export::gltf::build_playback(&played, 0.01) {
            assert!(!gwo_keys::export::gltf::glb(&doc).is_empty());
        }
    }
});
