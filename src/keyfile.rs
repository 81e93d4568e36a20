//! Reading stored keys: an `extract` report (its `keyframes`) or a bare JSON
//! array of frame indices, checked against the clip they belong to.
//!
//! Keys need not span the clip: a report of `extract --range` holds keys
//! from the range's first frame to its last. [`StoredKeys::spanning`] makes
//! the frames outside the range keys of their own, so a rebuild copies them.
//!
//! A report of `extract --per-channel` also holds `channel_keys`, each group
//! of channels keyed on its own frames; those are read too, and `keyframes`
//! (their union) is what the whole-pose readers use.

use std::path::Path;

use crate::error::{Error, Result};
use crate::per_channel::ChannelKeys;

/// Keys read from a file.
#[derive(Debug, Clone, PartialEq)]
pub struct StoredKeys {
    /// Sorted, distinct file frame indices.
    pub keys: Vec<usize>,
    /// The clip's frame count.
    pub frames: usize,
    /// Per-channel keys (file frames), when the file is a `--per-channel` report.
    pub channels: Option<ChannelKeys>,
    /// The report's `interp`, when the file is a report.
    pub interp: Option<crate::interpolate::Interpolation>,
}

impl StoredKeys {
    /// Reads keys from `path` for a clip of `frames` frames.
    pub fn read(path: &Path, frames: usize) -> Result<StoredKeys> {
        let text = std::fs::read(path).map_err(|e| Error::read(path, &e))?;
        Self::parse(&text, path, frames)
    }

    /// [`Self::read`] on bytes already read (`path` names them in errors).
    pub fn parse(text: &[u8], path: &Path, frames: usize) -> Result<StoredKeys> {
        let bad = |message: String| Error::format(path, None, message);
        let value: serde_json::Value =
            serde_json::from_slice(text).map_err(|e| bad(format!("not JSON: {e}")))?;
        let list = value.get("keyframes").unwrap_or(&value);
        let keys: Vec<usize> = serde_json::from_value(list.clone()).map_err(|_| {
            bad("expected a JSON array of frame indices or an object with 'keyframes'".into())
        })?;
        let sorted = keys.windows(2).all(|w| w[0] < w[1]);
        if keys.is_empty() || keys.last() >= Some(&frames) || !sorted {
            return Err(bad(format!(
                "keyframes must be increasing frame indices from 0 to {} (the clip's last frame)",
                frames.saturating_sub(1)
            )));
        }
        let channels = match value.get("channel_keys") {
            None | Some(serde_json::Value::Null) => None,
            Some(v) => {
                let ck: ChannelKeys = serde_json::from_value(v.clone()).map_err(|e| {
                    bad(format!(
                        "channel_keys: expected groups of joint, channels, columns and keys ({e})"
                    ))
                })?;
                for g in &ck.groups {
                    let increasing = g.keys.windows(2).all(|w| w[0] < w[1]);
                    let inside = g.keys.iter().all(|k| keys.binary_search(k).is_ok());
                    if g.keys.is_empty() || !increasing || !inside || g.columns.is_empty() {
                        return Err(bad(format!(
                            "channel_keys: the keys of {} {} must be increasing frames among 'keyframes'",
                            g.joint,
                            g.channels.join(" ")
                        )));
                    }
                }
                Some(ck)
            }
        };
        let interp = value
            .get("interp")
            .and_then(|v| v.as_str())
            .map(crate::interpolate::Interpolation::from_name);
        Ok(StoredKeys {
            keys,
            frames,
            channels,
            interp,
        })
    }

    /// Refuses per-channel keys that name a column a clip of `channels`
    /// channels does not have (`path` names the key file).
    pub fn check_columns(&self, path: &Path, channels: usize) -> Result<()> {
        let Some(ck) = &self.channels else {
            return Ok(());
        };
        match ck.group_past(channels) {
            Some(g) => Err(Error::format(
                path,
                None,
                format!(
                    "channel_keys: {} {} names column {:?}, but the clip has {channels} channels",
                    g.joint,
                    g.channels.join(" "),
                    g.columns
                ),
            )),
            None => Ok(()),
        }
    }

    /// Whether the keys hold the clip's first and last frame.
    pub fn spans_clip(&self) -> bool {
        self.keys.first() == Some(&0) && self.keys.last() == Some(&(self.frames - 1))
    }

    /// The keys, with every frame before the first and after the last a key
    /// too (so a rebuild keeps them as they are).
    pub fn spanning(&self) -> Vec<usize> {
        crate::interpolate::spanning(&self.keys, self.frames)
    }

    /// The frames outside the keys' span, as `a..=b` ranges, for a warning.
    pub fn outside(&self) -> Vec<(usize, usize)> {
        let (first, last) = (self.keys[0], self.keys[self.keys.len() - 1]);
        let mut out = Vec::new();
        if first > 0 {
            out.push((0, first - 1));
        }
        if last + 1 < self.frames {
            out.push((last + 1, self.frames - 1));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reports_and_arrays_both_read() {
        let p = Path::new("k.json");
        let a = StoredKeys::parse(b"[0, 5, 9]", p, 10).unwrap();
        let b = StoredKeys::parse(br#"{"keyframes": [0, 5, 9], "count": 3}"#, p, 10).unwrap();
        assert_eq!(a, b);
        assert!(a.spans_clip());
        let short = StoredKeys::parse(b"[2, 5]", p, 8).unwrap();
        assert!(!short.spans_clip());
        assert_eq!(short.spanning(), vec![0, 1, 2, 5, 6, 7]);
        assert_eq!(short.outside(), vec![(0, 1), (6, 7)]);
        let err = StoredKeys::parse(b"[0, 9, 5]", p, 10)
            .unwrap_err()
            .to_string();
        assert_eq!(
            err,
            "k.json: keyframes must be increasing frame indices from 0 to 9 (the clip's last frame)"
        );
    }
}
