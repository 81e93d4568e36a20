//! `merge` on arbitrary parts: the input's bytes up to its first 0xFF are
//! one part and the rest another (0xFF never occurs in UTF-8, so neither
//! part loses a valid record). Refuse or merge, never panic; a merge holds
//! every record of both parts, each on its own line.
#![no_main]

use std::path::PathBuf;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let (a, b) = match data.iter().position(|&x| x == 0xFF) {
        Some(k) => (&data[..k], &data[k + 1..]),
        None => (data, &[][..]),
    };
    let parts = [PathBuf::from("part-a.jsonl"), PathBuf::from("part-b.jsonl")];
    let contents = [a.to_vec(), b.to_vec()];
    if let Ok(merged) = gwo_keys::batch::merge_contents(&parts, &contents, None) {
        let lines = |t: &[u8]| t.split(|&x| x == b'\n').filter(|l| !l.is_empty()).count();
        assert_eq!(merged.records, lines(a) + lines(b));
        assert_eq!(lines(&merged.text), merged.records);
        assert!(merged.failed <= merged.records);
    }
});
