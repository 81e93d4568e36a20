//! What `extract --resume` reads back from an earlier run's JSON Lines
//! output, on arbitrary bytes: refuse or answer, never panic; what it keeps
//! is whole lines of the input.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let path = std::path::Path::new("fuzz.jsonl");
    if let Ok(rec) = gwo_keys::batch::parse_recorded(data, path) {
        assert!(rec.kept.len() <= data.len() + 1);
        assert!(rec.kept.is_empty() || rec.kept.ends_with(b"\n"));
        for line in rec.kept.split(|&b| b == b'\n').filter(|l| !l.is_empty()) {
            assert!(data.windows(line.len()).any(|w| w == line));
        }
        assert!(rec.done.len() <= rec.kept.split(|&b| b == b'\n').count());
    }
});
