//! The BVH loader on arbitrary bytes: it may refuse, never panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(clip) = gwo_keys::io::bvh::parse(data, std::path::Path::new("fuzz.bvh")) {
        // What loads is consistent: rows match the skeleton's channels.
        assert_eq!(clip.motion.channels(), clip.skeleton.channel_count());
        assert!(clip.motion.frames() >= 1 && clip.frame_time > 0.0);
        assert!(clip.motion.values().iter().all(|v| v.is_finite()));
    }
});
