//! `reduce` on arbitrary bytes taken as a GLB: it may refuse, never panic;
//! what it writes has as many animations as it was given, and lists them
//! whenever the input does (an animation it keeps as it was keeps its faults).
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let input = Path::new("fuzz.glb");
    let options = gwo_keys::reduce::Options::default();
    let Ok(reduced) = gwo_keys::reduce::reduce(data, input, Path::new("out.glb"), &options) else {
        return;
    };
    if gwo_keys::io::gltf::animations(data, input).is_ok() {
        let listed = gwo_keys::io::gltf::animations(&reduced.document, Path::new("out.glb"))
            .expect("the reduced file lists its animations");
        assert_eq!(listed.len(), reduced.animations.len());
    }
    for figures in &reduced.animations {
        assert!(figures.rmse_cm.is_finite() && figures.worst_cm.is_finite());
        assert!(figures.bytes_after <= figures.bytes_before || !figures.reduced);
    }
});
