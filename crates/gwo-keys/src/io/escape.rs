//! Names made safe for where they end up: one escaper per context (HTML,
//! JSON inside a `<script>`, URLs, SVG labels, Markdown tables, CSV,
//! terminals), and a text form for paths that are not UTF-8 that reads
//! back to the same bytes.
//!
//! Clip paths and joint names come from whoever wrote the files, so every
//! place that shows or stores one passes it through the function for its
//! context here; batch records name a clip by [`path_text`], so that
//! `--resume` and `merge` recognise clips whose names are not UTF-8.

use std::borrow::Cow;
use std::ffi::OsStr;
use std::path::PathBuf;

/// `text` safe inside HTML text and in attribute values quoted with `"` or
/// `'`: `&`, `<`, `>`, `"` and `'` as character references, so no tag,
/// comment (`<!--`) or end of a quoted value can start inside it.
pub fn html(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            _ => out.push(c),
        }
    }
    out
}

/// JSON text safe inside an inline `<script>` element: every `<` written
/// `\u003c`. In JSON a `<` can only stand inside a string, where `\u003c` is
/// the same character, so the value is unchanged, while `<!--`, `<script`
/// and `</script` (the only sequences that end or derail a script element's
/// text) can no longer occur.
pub fn script_json(json: &str) -> String {
    json.replace('<', "\\u003c")
}

/// One path component as a segment of a relative URL (a gallery's links):
/// bytes other than letters, digits and `-._~` as `%XX`, so no `/`, `?`,
/// `#`, `%`, quote or space can change what the link leads to.
pub fn url_segment(segment: &str) -> String {
    segment
        .bytes()
        .map(|b| match b {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'-' | b'.' | b'_' | b'~' => {
                (b as char).to_string()
            }
            _ => format!("%{b:02X}"),
        })
        .collect()
}

/// `text` for a terminal: control characters shown escaped instead of
/// sent raw, so a name cannot move the cursor, retitle the window or
/// start an escape sequence. C0 (tab and newline included, since a line
/// is one line) and DEL are written `\x1b`-style, C1 (U+0080 to U+009F,
/// which some terminals obey like ESC) `\u{9b}`-style; everything else,
/// backslashes included, is left as it is.
pub fn terminal(text: &str) -> Cow<'_, str> {
    if !text.chars().any(char::is_control) {
        return Cow::Borrowed(text);
    }
    let mut out = String::with_capacity(text.len() + 8);
    for c in text.chars() {
        match c as u32 {
            0..=0x1f | 0x7f => out.push_str(&format!("\\x{:02x}", c as u32)),
            0x80..=0x9f => out.push_str(&format!("\\u{{{:x}}}", c as u32)),
            _ => out.push(c),
        }
    }
    Cow::Owned(out)
}

/// `text` for a label that plotters draws into an SVG. plotters escapes
/// `<`, `>`, `&`, `"` and `'` itself (escaping them here would show `&amp;`),
/// but passes control characters through, which XML 1.0 forbids in any
/// form, so one would make the picture unreadable: they are shown as
/// [`terminal`] shows them.
pub fn svg_label(text: &str) -> Cow<'_, str> {
    terminal(text)
}

/// `text` as one cell of a Markdown (GitHub) table: control characters as
/// [`terminal`] shows them (a newline would end the row), and `\`, `|`
/// (which would end the cell), `<` (which would open raw HTML or a
/// comment) and `&` (which would start a character reference) behind a
/// backslash. Emphasis characters are left alone: they can only restyle
/// the cell, and `_` stands in many file names.
pub fn markdown_cell(text: &str) -> Cow<'_, str> {
    let visible = terminal(text);
    if !visible.contains(['\\', '|', '<', '&']) {
        return visible;
    }
    let mut out = String::with_capacity(visible.len() + 4);
    for c in visible.chars() {
        if matches!(c, '\\' | '|' | '<' | '&') {
            out.push('\\');
        }
        out.push(c);
    }
    Cow::Owned(out)
}

/// `text` as one CSV field (RFC 4180): control characters as [`terminal`]
/// shows them (a CSV file is read in terminals and spreadsheets as often as
/// by parsers), then the field quoted, with `"` doubled, when it holds a
/// `,` or a `"`.
pub fn csv_field(text: &str) -> Cow<'_, str> {
    let visible = terminal(text);
    if visible.contains([',', '"']) {
        Cow::Owned(format!("\"{}\"", visible.replace('"', "\"\"")))
    } else {
        visible
    }
}

/// A path (or one component of it) as text that keeps every byte: a
/// path that is valid UTF-8 as it is, with `false`; any other path with
/// each byte that is not part of a valid UTF-8 sequence written `%HH`
/// (two upper-case hex digits) and each `%` written `%25`, with `true`.
///
/// Within an escaped text, `%` only ever starts one of those triplets, so
/// [`unescape_path`] gives back the same bytes; the flag says which of the
/// two readings applies, since a valid UTF-8 name may itself look like an
/// escaped one (`take%FF.bvh`). Two different paths thus never give the
/// same text and flag. Off Unix, where paths are not bytes, a path that is
/// not valid Unicode is written lossily (with U+FFFD) and `false`.
pub fn path_text(path: &OsStr) -> (Cow<'_, str>, bool) {
    if let Some(text) = path.to_str() {
        return (Cow::Borrowed(text), false);
    }
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStrExt;
        let mut out = String::with_capacity(path.len() + 8);
        for chunk in path.as_bytes().utf8_chunks() {
            for c in chunk.valid().chars() {
                match c {
                    '%' => out.push_str("%25"),
                    _ => out.push(c),
                }
            }
            for b in chunk.invalid() {
                out.push_str(&format!("%{b:02X}"));
            }
        }
        (Cow::Owned(out), true)
    }
    #[cfg(not(unix))]
    (path.to_string_lossy(), false)
}

/// The path that [`path_text`] wrote as `text`: `text` itself when not
/// `escaped`, else its `%HH` triplets turned back into bytes. `None` when an
/// escaped text has a `%` without two hex digits after it (it was not
/// written by [`path_text`]).
pub fn unescape_path(text: &str, escaped: bool) -> Option<PathBuf> {
    if !escaped {
        return Some(PathBuf::from(text));
    }
    let bytes = text.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut k = 0;
    while k < bytes.len() {
        if bytes[k] == b'%' {
            let hex = text.get(k + 1..k + 3)?;
            if !hex.bytes().all(|b| b.is_ascii_hexdigit()) {
                return None;
            }
            out.push(u8::from_str_radix(hex, 16).ok()?);
            k += 3;
        } else {
            out.push(bytes[k]);
            k += 1;
        }
    }
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStringExt;
        Some(PathBuf::from(std::ffi::OsString::from_vec(out)))
    }
    #[cfg(not(unix))]
    String::from_utf8(out).ok().map(PathBuf::from)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn html_leaves_no_markup() {
        assert_eq!(
            html("take<!--<script>\"'&.bvh"),
            "take&lt;!--&lt;script&gt;&quot;&#39;&amp;.bvh"
        );
    }

    #[test]
    fn script_json_parses_to_the_same_value_and_closes_nothing() {
        let value = serde_json::json!({"name": "a</script><!--<script>b"});
        let text = script_json(&serde_json::to_string(&value).unwrap());
        assert!(!text.contains('<'), "{text}");
        assert_eq!(
            serde_json::from_str::<serde_json::Value>(&text).unwrap(),
            value
        );
    }

    #[test]
    fn url_segments_are_percent_encoded() {
        assert_eq!(url_segment("walk_01.html"), "walk_01.html");
        assert_eq!(url_segment("a b#c%.html"), "a%20b%23c%25.html");
        assert_eq!(url_segment("é"), "%C3%A9");
    }

    #[test]
    fn terminal_shows_control_characters() {
        assert_eq!(terminal("Hips"), Cow::Borrowed("Hips"));
        assert_eq!(
            terminal("a\x1b[31mb\tc\nd\x7fe\u{9b}f\\g"),
            "a\\x1b[31mb\\x09c\\x0ad\\x7fe\\u{9b}f\\g"
        );
        assert_eq!(terminal("café ✓"), "café ✓");
    }

    #[test]
    fn markdown_cells_cannot_split_or_open_html() {
        assert_eq!(markdown_cell("walk_01.bvh"), "walk_01.bvh");
        assert_eq!(markdown_cell("a|b\nc"), "a\\|b\\\\x0ac");
        assert_eq!(markdown_cell("<!--x&y\\"), "\\<!--x\\&y\\\\");
    }

    #[test]
    fn csv_fields_quote_what_needs_it() {
        assert_eq!(csv_field("walk.bvh"), "walk.bvh");
        assert_eq!(csv_field("a,b"), "\"a,b\"");
        assert_eq!(csv_field("say \"hi\""), "\"say \"\"hi\"\"\"");
        assert_eq!(csv_field("a\r\nb"), "a\\x0d\\x0ab");
    }

    #[cfg(unix)]
    #[test]
    fn paths_that_are_not_utf8_round_trip_and_stay_distinct() {
        use std::os::unix::ffi::OsStrExt;
        let plain = OsStr::new("dir/take%FF.bvh");
        assert_eq!(path_text(plain), (Cow::Borrowed("dir/take%FF.bvh"), false));
        let names: [&[u8]; 4] = [
            b"dir/take\xff.bvh",
            b"dir/take\xfe.bvh",
            b"dir/100%\xc3.bvh",
            b"caf\xc3\xa9\xe9.bvh",
        ];
        let texts: Vec<(String, bool)> = names
            .iter()
            .map(|n| {
                let (text, escaped) = path_text(OsStr::from_bytes(n));
                (text.into_owned(), escaped)
            })
            .collect();
        assert_eq!(
            texts,
            [
                ("dir/take%FF.bvh".to_string(), true),
                ("dir/take%FE.bvh".to_string(), true),
                ("dir/100%25%C3.bvh".to_string(), true),
                ("café%E9.bvh".to_string(), true),
            ]
        );
        for (name, (text, escaped)) in names.iter().zip(&texts) {
            let back = unescape_path(text, *escaped).unwrap();
            assert_eq!(back.as_os_str().as_bytes(), *name);
        }
        assert_eq!(
            unescape_path(&texts[0].0, false).unwrap(),
            PathBuf::from(plain)
        );
        assert_eq!(unescape_path("bad%F", true), None);
        assert_eq!(unescape_path("bad%ZZ.bvh", true), None);
    }
}
