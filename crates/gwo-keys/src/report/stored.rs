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

use crate::clip::Clip;
use crate::cost::per_channel::ChannelKeys;
use crate::error::{Error, Result};
use crate::vocabulary::Interpolation;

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
    pub interp: Option<crate::vocabulary::Interpolation>,
    /// The report's `frames`: the frame count of the clip it was made from.
    pub clip_frames: Option<usize>,
    /// The report's `channels`: the channel count of that clip.
    pub clip_channels: Option<usize>,
    /// The report's `range`, first and last frame, when it was made over one.
    pub range: Option<(usize, usize)>,
}

impl StoredKeys {
    /// Reads keys from `path` for `clip`: a regular file of at most
    /// [`Self::max_bytes`], keys within the clip, and per-channel groups
    /// that are the clip's own ([`Self::check`]).
    pub fn read(path: &Path, clip: &Clip) -> Result<StoredKeys> {
        let (frames, channels) = (clip.motion.frames(), clip.motion.channels());
        let limit = Self::max_bytes(frames, channels);
        let text = crate::io::input::read(path, crate::io::input::Kind::Keys, Some(limit))?;
        let stored = Self::parse(&text, path, frames)?;
        stored.check(path, clip)?;
        Ok(stored)
    }

    /// The most bytes a keys file of a clip of `frames` frames and
    /// `channels` channels can need: every frame a key of every channel's
    /// group (at most eight characters a key), twice over for the report's
    /// other per-frame lists, plus a megabyte for names and figures.
    pub fn max_bytes(frames: usize, channels: usize) -> u64 {
        let per_frame = 8 * (channels as u64 + 4);
        (1 << 20) + 2 * per_frame * frames as u64
    }

    /// [`Self::read`] on bytes already read (`path` names them in errors).
    pub fn parse(text: &[u8], path: &Path, frames: usize) -> Result<StoredKeys> {
        let bad = |message: String| Error::format(path, None, message);
        let value: serde_json::Value =
            serde_json::from_slice(text).map_err(|e| bad(format!("not JSON: {e}")))?;
        if let Some(schema) = value.get("schema")
            && schema.as_u64().is_none_or(|v| v > u64::from(super::SCHEMA))
        {
            return Err(bad(format!(
                "schema {schema}: written by a newer gwo-keys (this one reads schema {} and older)",
                super::SCHEMA
            )));
        }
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
        let interp = match value.get("interp") {
            None | Some(serde_json::Value::Null) => None,
            Some(v) => Some(
                v.as_str()
                    .and_then(crate::vocabulary::Interpolation::parse)
                    .ok_or_else(|| {
                        bad(format!(
                            "interp: {v} is not an interpolation gwo-keys writes"
                        ))
                    })?,
            ),
        };
        let count = |field: &str| value.get(field).and_then(serde_json::Value::as_u64);
        let range = value
            .get("range")
            .and_then(|r| serde_json::from_value::<[usize; 2]>(r.clone()).ok())
            .map(|[a, b]| (a, b));
        Ok(StoredKeys {
            keys,
            frames,
            channels,
            interp,
            clip_frames: count("frames").map(|f| f as usize),
            clip_channels: count("channels").map(|c| c as usize),
            range,
        })
    }

    /// Refuses keys that are not `clip`'s: a report of a clip of another
    /// frame or channel count, or per-channel groups that are not exactly the
    /// clip's groups (each once, with joints, channels and columns the clip
    /// has, grouped as the report's interpolation groups them).
    pub fn check(&self, path: &Path, clip: &Clip) -> Result<()> {
        let bad = |message: String| Err(Error::format(path, None, message));
        let (frames, channels) = (clip.motion.frames(), clip.motion.channels());
        if let Some(f) = self.clip_frames
            && f != frames
        {
            return bad(format!(
                "the keys are of a clip of {f} frames, but {} has {frames}",
                clip.path.display()
            ));
        }
        if let Some(c) = self.clip_channels
            && c != channels
        {
            return bad(format!(
                "the keys are of a clip of {c} channels, but {} has {channels}",
                clip.path.display()
            ));
        }
        let Some(ck) = &self.channels else {
            return Ok(());
        };
        let interp = self.interp.unwrap_or(Interpolation::Linear);
        let expected = crate::cost::per_channel::groups(&clip.skeleton, interp);
        let name =
            |g: &crate::cost::per_channel::Group| format!("{} {}", g.joint, g.channels.join(" "));
        let mut seen = vec![false; expected.len()];
        for g in &ck.groups {
            let at = expected.iter().position(|e| {
                e.joint == g.joint && e.channels == g.channels && e.columns == g.columns
            });
            match at {
                None => {
                    return bad(format!(
                        "channel_keys: {} (columns {:?}) is not a {} group of {}",
                        name(g),
                        g.columns,
                        interp.name(),
                        clip.path.display()
                    ));
                }
                Some(k) if seen[k] => {
                    return bad(format!("channel_keys: {} is listed twice", name(g)));
                }
                Some(k) => seen[k] = true,
            }
        }
        let missing: Vec<String> = expected
            .iter()
            .zip(&seen)
            .filter(|(_, s)| !**s)
            .map(|(g, _)| name(g))
            .collect();
        if !missing.is_empty() {
            let more = if missing.len() > 3 {
                format!(" and {} more", missing.len() - 3)
            } else {
                String::new()
            };
            return bad(format!(
                "channel_keys: no keys for {}{more}; every group of the clip needs its keys",
                missing[..missing.len().min(3)].join(", ")
            ));
        }
        Ok(())
    }

    /// Refuses keys that do not cover frames `first..=last` (what a gate
    /// must measure), and per-channel groups that do not each run from the
    /// keys' first frame to their last (a group stopping short would leave
    /// frames copied, not rebuilt, and so unmeasured).
    pub fn check_span(&self, path: &Path, first: usize, last: usize) -> Result<()> {
        let (a, b) = (self.keys[0], self.keys[self.keys.len() - 1]);
        if a > first || b < last {
            return Err(Error::format(
                path,
                None,
                format!(
                    "the keys run from frame {a} to {b}, but must cover frames {first} to {last}; \
                     a gate over part of the clip would pass what it never measured"
                ),
            ));
        }
        if let Some(ck) = &self.channels
            && let Some(g) = ck
                .groups
                .iter()
                .find(|g| g.keys.first() != Some(&a) || g.keys.last() != Some(&b))
        {
            return Err(Error::format(
                path,
                None,
                format!(
                    "channel_keys: the keys of {} {} must run from frame {a} to {b}, as 'keyframes' do",
                    g.joint,
                    g.channels.join(" ")
                ),
            ));
        }
        Ok(())
    }

    /// Whether the keys hold the clip's first and last frame.
    pub fn spans_clip(&self) -> bool {
        self.keys.first() == Some(&0) && self.keys.last() == Some(&(self.frames - 1))
    }

    /// The keys, with every frame before the first and after the last a key
    /// too (so a rebuild keeps them as they are).
    pub fn spanning(&self) -> Vec<usize> {
        crate::cost::interpolate::spanning(&self.keys, self.frames)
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
