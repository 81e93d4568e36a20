//! Splitting a BVH file into numbered lines and whitespace-separated tokens.
//!
//! Works on bytes so that a stray non-UTF-8 byte in a data row is reported
//! as a bad value on its line instead of failing the whole file up front.

/// A cursor over the lines of a file, numbered from 1.
pub(crate) struct Lines<'a> {
    rest: &'a [u8],
    number: usize,
}

impl<'a> Lines<'a> {
    pub(crate) fn new(bytes: &'a [u8]) -> Self {
        Lines {
            rest: bytes,
            number: 0,
        }
    }

    /// Number of the line most recently returned (0 before the first).
    pub(crate) fn number(&self) -> usize {
        self.number
    }

    /// The next line without its terminator: `\n`, `\r\n`, or a lone `\r`
    /// (old Mac exports).
    pub(crate) fn next_line(&mut self) -> Option<&'a [u8]> {
        if self.rest.is_empty() {
            return None;
        }
        let (line, rest) = match self.rest.iter().position(|&b| b == b'\n' || b == b'\r') {
            Some(end) => {
                let skip = if self.rest[end..].starts_with(b"\r\n") {
                    2
                } else {
                    1
                };
                (&self.rest[..end], &self.rest[end + skip..])
            }
            None => (self.rest, &[][..]),
        };
        self.rest = rest;
        self.number += 1;
        Some(line)
    }

    /// The next line holding at least one token, with its tokens.
    pub(crate) fn next_tokens(&mut self) -> Option<Vec<&'a [u8]>> {
        while let Some(line) = self.next_line() {
            let tokens: Vec<&[u8]> = tokens(line).collect();
            if !tokens.is_empty() {
                return Some(tokens);
            }
        }
        None
    }

    /// True when nothing but whitespace is left.
    pub(crate) fn rest_is_blank(&self) -> bool {
        self.rest.iter().all(u8::is_ascii_whitespace)
    }

    /// Bytes not yet consumed.
    pub(crate) fn remaining_len(&self) -> usize {
        self.rest.len()
    }
}

/// Whitespace-separated tokens of one line (spaces, tabs, stray `\r`).
pub(crate) fn tokens(line: &[u8]) -> impl Iterator<Item = &[u8]> {
    line.split(u8::is_ascii_whitespace)
        .filter(|t| !t.is_empty())
}

/// Renders a token for a one-line error message: invalid UTF-8 replaced,
/// control characters escaped (so binary garbage cannot break the line or
/// the terminal), at most 40 characters.
pub(crate) fn show(token: &[u8]) -> String {
    let text = String::from_utf8_lossy(token);
    let mut out = String::new();
    for (k, c) in text.chars().enumerate() {
        if k == 40 {
            out.push_str("...");
            break;
        }
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mixed_line_endings_and_final_line_without_newline() {
        let mut lines = Lines::new(b"a\r\nb\n\rc");
        assert_eq!(lines.next_line(), Some(&b"a"[..]));
        assert_eq!(lines.next_line(), Some(&b"b"[..]));
        assert_eq!(lines.next_tokens(), Some(vec![&b"c"[..]]));
        assert_eq!(lines.number(), 4);
        assert_eq!(lines.next_line(), None);
        assert!(lines.rest_is_blank());
    }

    #[test]
    fn lone_carriage_returns_end_lines() {
        let mut lines = Lines::new(b"a\rb\r\rc\r");
        let all: Vec<&[u8]> = std::iter::from_fn(|| lines.next_line()).collect();
        assert_eq!(all, vec![&b"a"[..], b"b", b"", b"c"]);
    }

    #[test]
    fn shown_tokens_stay_on_one_line() {
        assert_eq!(show(b"a\x1b[2Jb\x07"), "a\\u{1b}[2Jb\\u{7}");
        assert_eq!(show(&[b'x'; 50]), format!("{}...", "x".repeat(40)));
        assert_eq!(show(b"\xff1"), "\u{fffd}1");
    }

    #[test]
    fn tokens_split_on_tabs_and_runs_of_spaces() {
        let t: Vec<&[u8]> = tokens(b"\t1.5   -2\t\t.5 ").collect();
        assert_eq!(t, vec![&b"1.5"[..], &b"-2"[..], &b".5"[..]]);
    }
}
