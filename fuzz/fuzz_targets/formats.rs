//! The ASF/AMC and glTF readers on arbitrary bytes: they may refuse, never
//! panic. The first byte picks the reader; for ASF/AMC the rest is split at
//! its first NUL into the skeleton and the motion.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&which, rest)) = data.split_first() else {
        return;
    };
    let clip = if which % 2 == 0 {
        gwo_keys::io::gltf::parse(rest, Path::new("fuzz.glb"), None, None)
    } else {
        let cut = rest.iter().position(|&b| b == 0).unwrap_or(rest.len());
        let (asf, amc) = rest.split_at(cut);
        let amc = amc.get(1..).unwrap_or_default();
        gwo_keys::io::asfamc::parse(asf, Path::new("f.asf"), amc, Path::new("f.amc"), 120.0)
    };
    if let Ok(clip) = clip {
        // What loads is consistent: rows match the skeleton's channels.
        assert_eq!(clip.motion.channels(), clip.skeleton.channel_count());
        assert!(clip.frame_time > 0.0);
        assert!(clip.motion.values().iter().all(|v| v.is_finite()));
    }
});
