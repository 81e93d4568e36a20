//! Names from whoever wrote the files, end to end: a clip named like markup
//! keeps the gallery's index whole, control characters in a joint or file
//! name reach the terminal escaped, a `|` or newline in a file name keeps
//! the compare table's columns, and clips whose names are not UTF-8 are
//! recorded apart, resumed and merged (src/escape.rs).

mod common;

use std::ffi::OsStr;
use std::os::unix::ffi::OsStrExt;
use std::path::Path;
use std::process::{Command, Output};

use common::fixture;
use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_gwo-keys");

fn gwo(args: &[&OsStr]) -> Output {
    Command::new(BIN)
        .args(args)
        .output()
        .expect("the binary runs")
}

fn os(text: &str) -> &OsStr {
    OsStr::new(text)
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// The text of the one inline `<script>` of an index, between its tags.
fn inline_script(index: &str) -> &str {
    let start = index.find("<script>").expect("an inline script") + "<script>".len();
    let end = start + index[start..].find("</script>").expect("its end");
    &index[start..end]
}

/// The JSON text after `const NAME = ` in an inline script.
fn script_data<'a>(script: &'a str, name: &str) -> &'a str {
    let lead = format!("const {name} = ");
    let start = script.find(&lead).expect("the value") + lead.len();
    let end = start + script[start..].find(";\n").expect("its end");
    &script[start..end]
}

/// The JSON value after `const NAME = ` in an inline script.
fn script_value(script: &str, name: &str) -> Value {
    serde_json::from_str(script_data(script, name)).expect("the inline data is JSON")
}

#[test]
fn a_clip_named_like_markup_keeps_the_gallery_index_whole() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in");
    std::fs::create_dir(&input).unwrap();
    let name = "take<!--<script>.bvh";
    std::fs::copy(fixture("wave.bvh"), input.join(name)).unwrap();
    std::fs::copy(fixture("static.bvh"), input.join("static.bvh")).unwrap();
    let site = dir.path().join("site");
    let out = gwo(&[
        os("gallery"),
        input.as_os_str(),
        os("-r"),
        os("-o"),
        site.as_os_str(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let index = std::fs::read_to_string(site.join("index.html")).unwrap();
    // One script element, opened and closed once, and nothing that starts
    // a comment or a second script inside it.
    assert_eq!(index.matches("<script").count(), 1);
    assert_eq!(index.matches("</script").count(), 1);
    let script = inline_script(&index);
    for data in ["cards", "failures"] {
        assert!(
            !script_data(script, data).contains('<'),
            "raw '<' in {data}"
        );
    }
    assert!(!index.contains("<!--"));
    let cards = script_value(script, "cards");
    let names: Vec<&str> = cards
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["static.bvh", name]);
    assert_eq!(cards[1]["page"], "clips/take%3C%21--%3Cscript%3E.html");
    assert_eq!(script_value(script, "failures"), serde_json::json!([]));
    // The clip's own page names it as text, not markup.
    let page = std::fs::read_to_string(site.join("clips/take<!--<script>.html")).unwrap();
    assert!(page.contains("<title>take&lt;!--&lt;script&gt;.bvh · gwo-keys</title>"));
    assert!(!page.contains(name));
}

/// `wave.bvh` with its root and one joint renamed to `root` and `joint`.
fn renamed_wave(path: &Path, root: &str, joint: &str) {
    let text = std::fs::read_to_string(fixture("wave.bvh")).unwrap();
    let text = text
        .replacen("ROOT Hips", &format!("ROOT {root}"), 1)
        .replacen("JOINT Spine", &format!("JOINT {joint}"), 1);
    std::fs::write(path, text).unwrap();
}

#[test]
fn info_shows_control_characters_in_names_escaped() {
    let dir = tempfile::tempdir().unwrap();
    let clip = dir.path().join("odd\x07.bvh");
    renamed_wave(&clip, "Hi\x1b[2Jps", "Spi\u{9b}31mne\x7f");
    let out = gwo(&[os("info"), clip.as_os_str(), os("--frame"), os("0")]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        !text.contains(|c: char| c.is_control() && c != '\n'),
        "raw control characters in {text:?}"
    );
    assert!(text.contains("odd\\x07.bvh\n"), "{text}");
    assert!(text.contains("root Hi\\x1b[2Jps\n"), "{text}");
    assert!(text.contains("  Spi\\u{9b}31mne\\x7f "), "{text}");
    // JSON keeps the names as they are (its own escapes are safe).
    let out = gwo(&[os("info"), clip.as_os_str(), os("--json")]);
    let info: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(info["joint_list"][0]["name"], "Hi\x1b[2Jps");
    // The error line escapes the name it quotes.
    let missing = dir.path().join("no\x1b]0;pwned\x07.bvh");
    let out = gwo(&[os("info"), missing.as_os_str()]);
    assert_eq!(out.status.code(), Some(2));
    let line = stderr(&out);
    assert_eq!(
        line,
        format!(
            "error: {}/no\\x1b]0;pwned\\x07.bvh: no such file\n",
            dir.path().display()
        )
    );
}

/// The cell delimiters of a Markdown table row: `|` not behind a backslash
/// (a backslash escapes the character after it).
fn delimiters(row: &str) -> usize {
    let (mut count, mut escaped) = (0, false);
    for c in row.chars() {
        match (c, escaped) {
            (_, true) => escaped = false,
            ('\\', false) => escaped = true,
            ('|', false) => count += 1,
            _ => {}
        }
    }
    count
}

#[test]
fn a_pipe_or_newline_in_a_file_name_keeps_the_table_columns() {
    let dir = tempfile::tempdir().unwrap();
    let clip = dir.path().join("a|b\nc,\"d\".bvh");
    std::fs::copy(fixture("wave.bvh"), &clip).unwrap();
    let compare = |format: &str| {
        let out = gwo(&[
            os("compare"),
            clip.as_os_str(),
            os("--methods"),
            os("uniform,optimal"),
            os("--seeds"),
            os("1"),
            os("--stable"),
            os("--format"),
            os(format),
        ]);
        assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
        String::from_utf8(out.stdout).unwrap()
    };
    let markdown = compare("markdown");
    let mut rows = 0;
    let mut columns = None;
    for line in markdown.lines() {
        if !line.starts_with('|') {
            columns = None;
            continue;
        }
        // The first row of a table (its header) sets the count.
        let expected = *columns.get_or_insert(delimiters(line));
        assert_eq!(delimiters(line), expected, "{line}");
        if line.contains("a\\|b") {
            assert!(line.starts_with("| a\\|b\\\\x0ac,\"d\".bvh |"), "{line}");
            rows += 1;
        }
    }
    assert!(rows >= 3, "the file's rows: {rows}\n{markdown}");
    // CSV: one line per method, the name one quoted field.
    let csv = compare("csv");
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 3, "{csv}");
    for line in &lines[1..] {
        let field = format!("\"{}/a|b\\x0ac,\"\"d\"\".bvh\",", dir.path().display());
        assert!(line.starts_with(&field), "{line}");
    }
}

/// A folder of two clips whose names are not UTF-8 (and differ only in the
/// byte that is not), one whose name holds a `%`, and one that fails.
fn not_utf8_folder() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    for name in [&b"take\xff.bvh"[..], b"take\xfe.bvh", b"100%.bvh"] {
        std::fs::copy(
            fixture("wave.bvh"),
            dir.path().join(OsStr::from_bytes(name)),
        )
        .unwrap();
    }
    std::fs::copy(fixture("bad/empty.bvh"), dir.path().join("broken.bvh")).unwrap();
    dir
}

fn records(path: &Path) -> Vec<Value> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

#[test]
fn names_that_are_not_utf8_are_recorded_apart_resumed_and_merged() {
    let src = not_utf8_folder();
    let work = tempfile::tempdir().unwrap();
    let out = work.path().join("all.jsonl");
    let extract = |more: &[&OsStr]| {
        let mut args = vec![
            os("extract"),
            os("-r"),
            src.path().as_os_str(),
            os("--stable"),
        ];
        args.extend_from_slice(more);
        gwo(&args)
    };
    let run = extract(&[os("-o"), out.as_os_str()]);
    assert_eq!(run.status.code(), Some(3), "{}", stderr(&run));
    let all = records(&out);
    let files: Vec<(&str, Option<bool>)> = all
        .iter()
        .map(|r| (r["file"].as_str().unwrap(), r["file_escaped"].as_bool()))
        .collect();
    let at = |name: &str| format!("{}/{name}", src.path().display());
    assert_eq!(
        files,
        [
            (at("100%.bvh").as_str(), None),
            (at("broken.bvh").as_str(), None),
            (at("take%FE.bvh").as_str(), Some(true)),
            (at("take%FF.bvh").as_str(), Some(true)),
        ]
    );
    assert_eq!(all[2]["keyframes"], all[3]["keyframes"]);

    // A resumed run skips both (and the third), retrying only the failure:
    // the clips are broken now, so any one extracted again would fail.
    for name in [&b"take\xff.bvh"[..], b"take\xfe.bvh", b"100%.bvh"] {
        std::fs::write(src.path().join(OsStr::from_bytes(name)), "not BVH").unwrap();
    }
    let before = std::fs::read(&out).unwrap();
    let rerun = extract(&[os("-o"), out.as_os_str(), os("--resume")]);
    assert_eq!(rerun.status.code(), Some(3));
    assert!(
        stderr(&rerun).contains("0 clips ok, 1 failed, 3 skipped"),
        "{}",
        stderr(&rerun)
    );
    assert_eq!(std::fs::read(&out).unwrap(), before);

    // The shards' parts merge, checked against the inputs, into the file
    // of the one run.
    let parts: Vec<_> = (1..=2)
        .map(|i| {
            let part = work.path().join(format!("part{i}.jsonl"));
            let shard = format!("{i}/2");
            // The shard's clips are read again: give them back their motion.
            for name in [&b"take\xff.bvh"[..], b"take\xfe.bvh", b"100%.bvh"] {
                std::fs::copy(
                    fixture("wave.bvh"),
                    src.path().join(OsStr::from_bytes(name)),
                )
                .unwrap();
            }
            extract(&[os("--shard"), os(&shard), os("-o"), part.as_os_str()]);
            part
        })
        .collect();
    let merged = work.path().join("merged.jsonl");
    let out = gwo(&[
        os("merge"),
        parts[0].as_os_str(),
        parts[1].as_os_str(),
        os("--inputs"),
        src.path().as_os_str(),
        os("-r"),
        os("-o"),
        merged.as_os_str(),
    ]);
    // Exit 3: the parts hold a failure record, as the run did.
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("merged 4 records from 2 parts, every one of the 4 input clips once"),
        "{}",
        stderr(&out)
    );
    assert_eq!(std::fs::read(&merged).unwrap(), before);

    // With --out-dir each gets a record file of its own, bytes kept.
    let keys = work.path().join("keys");
    let run = extract(&[os("--out-dir"), keys.as_os_str(), os("-q")]);
    assert_eq!(run.status.code(), Some(3), "{}", stderr(&run));
    for name in [&b"take\xff.keys.json"[..], b"take\xfe.keys.json"] {
        let record = &records(&keys.join(OsStr::from_bytes(name)))[0];
        assert_eq!(record["file_escaped"], true);
    }
}

#[test]
fn gallery_pages_of_names_that_are_not_utf8_are_distinct_and_linked() {
    let src = not_utf8_folder();
    let site = tempfile::tempdir().unwrap();
    let out = gwo(&[
        os("gallery"),
        src.path().as_os_str(),
        os("-r"),
        os("-o"),
        site.path().as_os_str(),
    ]);
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
    let index = std::fs::read_to_string(site.path().join("index.html")).unwrap();
    let cards = script_value(inline_script(&index), "cards");
    let cards: Vec<(&str, &str)> = cards
        .as_array()
        .unwrap()
        .iter()
        .map(|c| (c["name"].as_str().unwrap(), c["page"].as_str().unwrap()))
        .collect();
    assert_eq!(
        cards,
        [
            ("100%.bvh", "clips/100%25.html"),
            ("take%FE.bvh", "clips/take%25FE.html"),
            ("take%FF.bvh", "clips/take%25FF.html"),
        ]
    );
    for page in ["100%.html", "take%FE.html", "take%FF.html"] {
        assert!(site.path().join("clips").join(page).is_file(), "{page}");
    }
}
