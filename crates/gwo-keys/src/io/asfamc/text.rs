//! What the ASF and AMC readers share: lines split into tokens with `#`
//! comments removed, and numbers checked for range, each failure a one-line
//! error naming the file and line.

use std::path::Path;

use crate::error::{Error, Result};
use crate::io::bvh::MAX_ABS_VALUE;
use crate::io::bvh::tokens::{Lines, show, tokens};

/// Lines of an Acclaim file, numbered from 1, without comments.
pub(crate) struct Text<'a> {
    lines: Lines<'a>,
    pub(crate) path: &'a Path,
}

impl<'a> Text<'a> {
    pub(crate) fn new(bytes: &'a [u8], path: &'a Path) -> Self {
        let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
        Text {
            lines: Lines::new(bytes),
            path,
        }
    }

    /// The next line holding a token outside a comment, with its number.
    pub(crate) fn next(&mut self) -> Option<(usize, Vec<&'a [u8]>)> {
        while let Some(line) = self.lines.next_line() {
            let line = match line.iter().position(|&b| b == b'#') {
                Some(at) => &line[..at],
                None => line,
            };
            let tokens: Vec<&[u8]> = tokens(line).collect();
            if !tokens.is_empty() {
                return Some((self.lines.number(), tokens));
            }
        }
        None
    }

    /// Number of the last line read (the last line of the file at the end).
    pub(crate) fn number(&self) -> usize {
        self.lines.number()
    }

    /// An error at `line` of this file.
    pub(crate) fn error(&self, line: usize, message: impl Into<String>) -> Error {
        Error::format(self.path, Some(line), message)
    }

    /// `token` as a finite number of magnitude at most [`MAX_ABS_VALUE`];
    /// `what` says what it is, for the message.
    pub(crate) fn number_at(&self, line: usize, token: &[u8], what: &str) -> Result<f64> {
        let value = std::str::from_utf8(token)
            .ok()
            .and_then(|s| s.parse::<f64>().ok())
            .ok_or_else(|| {
                self.error(
                    line,
                    format!("value '{}' is not a number ({what})", show(token)),
                )
            })?;
        if !value.is_finite() {
            return Err(self.error(
                line,
                format!("value '{}' is not a finite number ({what})", show(token)),
            ));
        }
        if value.abs() > MAX_ABS_VALUE {
            return Err(self.error(
                line,
                format!(
                    "value '{}' is out of range, above 1e12 in magnitude ({what})",
                    show(token)
                ),
            ));
        }
        Ok(value)
    }

    /// Exactly `N` numbers after the keyword `tokens[0]`.
    pub(crate) fn numbers<const N: usize>(
        &self,
        line: usize,
        tokens: &[&[u8]],
    ) -> Result<[f64; N]> {
        let keyword = show(tokens[0]);
        if tokens.len() != N + 1 {
            return Err(self.error(
                line,
                format!(
                    "expected {N} value{} after '{keyword}', found {}",
                    if N == 1 { "" } else { "s" },
                    tokens.len() - 1
                ),
            ));
        }
        let mut out = [0.0; N];
        for (value, token) in out.iter_mut().zip(&tokens[1..]) {
            *value = self.number_at(line, token, &keyword)?;
        }
        Ok(out)
    }
}
