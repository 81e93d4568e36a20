//! Loading BVH files into a validated [`Clip`].
//!
//! This is our own parser rather than `bvh_anim` 0.4.0, which the tests keep
//! as an independent oracle. `bvh_anim` stores motion values as `f32` (which
//! cannot reproduce f64 reference errors to 1e-9), reserves memory for the
//! header's frame count before reading a row, rejects files with one data row
//! more than `Frames:` says (real exports do this), reports no line numbers for
//! motion errors, checks only the total number of values (so `CHANNELS 7` with
//! three names or a short row in the middle slip through), accepts NaN, and
//! drops a ROOT that has no End Site. Covering those after the fact would mean
//! re-reading the whole file with line numbers anyway, so we read it once here.
//!
//! The reader is line-oriented and iterative (no recursion, so a deeply nested
//! hierarchy cannot overflow the stack). It accepts what real exporters write:
//! CRLF or mixed line endings, tabs and runs of spaces, a UTF-8 byte-order
//! mark, `Frame Time: .0083333`, no final newline, any per-joint rotation order
//! and six channels on every joint.

mod hierarchy;
mod motion_section;
pub(crate) mod tokens;
mod write;

pub use write::to_bvh_string;

use std::path::Path;

use crate::clip::Clip;
use crate::error::Result;

/// Largest magnitude accepted for any value. Motion capture values are
/// degrees and centimetres; beyond this, squared errors summed over a clip
/// could overflow f64, so such a value is reported as out of range.
pub const MAX_ABS_VALUE: f64 = 1e12;

/// Reads and parses the BVH file at `path` (a regular file: see [`crate::io::input`]).
pub fn load(path: &Path) -> Result<Clip> {
    let bytes = crate::io::input::read(path, crate::io::input::Kind::Clip, None)?;
    parse(&bytes, path)
}

/// Parses BVH text already in memory; `path` is used in error messages only.
pub fn parse(bytes: &[u8], path: &Path) -> Result<Clip> {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    let mut lines = tokens::Lines::new(bytes);
    let skeleton = hierarchy::parse(&mut lines, path)?;
    let section = motion_section::parse(&mut lines, &skeleton, path)?;
    Ok(Clip {
        path: path.to_path_buf(),
        skeleton,
        motion: section.motion,
        frame_time: section.frame_time,
        header_frames: section.header_frames,
        warnings: section.warnings,
        unit: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::clip::skeleton::Channel;

    const TWO_JOINTS: &str = "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n  JOINT Chest\n  {\n    OFFSET 0 5 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n    End Site\n    {\n      OFFSET 0 3 0\n    }\n  }\n}\nMOTION\nFrames: 2\nFrame Time: 0.1\n1 2 3 4 5 6 7 8 9\n10 11 12 13 14 15 16 17 18\n";

    fn parse_str(text: &str) -> Result<Clip> {
        parse(text.as_bytes(), Path::new("t.bvh"))
    }

    fn err(text: &str) -> String {
        parse_str(text).unwrap_err().to_string()
    }

    #[test]
    fn parses_hierarchy_and_rows() {
        let clip = parse_str(TWO_JOINTS).unwrap();
        assert_eq!(clip.skeleton.joints.len(), 2);
        assert_eq!(clip.skeleton.joints[1].parent, Some(0));
        assert_eq!(clip.skeleton.joints[1].first_column, 6);
        assert_eq!(clip.skeleton.joints[1].end_site, Some([0.0, 3.0, 0.0]));
        assert_eq!(clip.skeleton.joints[0].channels[3], Channel::Zrotation);
        assert_eq!(clip.motion.frames(), 2);
        assert_eq!(clip.motion.frame(1)[8], 18.0);
        assert_eq!(clip.frame_time, 0.1);
        assert!(clip.warnings.is_empty());
    }

    #[test]
    fn crlf_tabs_bom_and_missing_final_newline_load() {
        let text = format!(
            "\u{feff}{}",
            TWO_JOINTS
                .replace('\n', "\r\n")
                .replace("  ", "\t")
                .replace("Frame Time: 0.1", "Frame Time:   .1")
                .trim_end()
        );
        let clip = parse_str(&text).unwrap();
        assert_eq!(clip.motion.frames(), 2);
        assert_eq!(clip.frame_time, 0.1);
        assert_eq!(clip.motion.frame(1)[8], 18.0);
    }

    #[test]
    fn root_without_end_site_keeps_its_joint() {
        let text = "HIERARCHY\nROOT Only\n{\nOFFSET 0 0 0\nCHANNELS 3 Xposition Yposition Zposition\n}\nMOTION\nFrames: 1\nFrame Time: 0.5\n1 2 3\n";
        let clip = parse_str(text).unwrap();
        assert_eq!(clip.skeleton.joints.len(), 1);
        assert_eq!(clip.motion.channels(), 3);
    }

    #[test]
    fn channel_count_must_match_names() {
        let text = TWO_JOINTS.replace("CHANNELS 3 Zrotation", "CHANNELS 7 Zrotation");
        assert_eq!(
            err(&text),
            "t.bvh:9: CHANNELS declares 7 channels but names 3"
        );
    }

    #[test]
    fn short_row_in_the_middle_names_its_line() {
        let text = TWO_JOINTS.replace("1 2 3 4 5 6 7 8 9", "1 2 3 4 5 6 7 8");
        assert_eq!(err(&text), "t.bvh:19: expected 9 values, found 8");
    }

    #[test]
    fn partial_last_row_is_truncated() {
        let text = TWO_JOINTS.replace("16 17 18", "16");
        assert_eq!(
            err(&text),
            "t.bvh:20: truncated: last row has 7 of 9 values"
        );
    }

    #[test]
    fn fewer_rows_than_header_is_truncated() {
        let text = TWO_JOINTS.replace("Frames: 2", "Frames: 3");
        assert_eq!(
            err(&text),
            "t.bvh:17: truncated: Frames: says 3 but 2 rows follow"
        );
    }

    #[test]
    fn extra_complete_row_is_used_with_a_warning() {
        let text = format!("{TWO_JOINTS}19 20 21 22 23 24 25 26 27\n");
        let clip = parse_str(&text).unwrap();
        assert_eq!(clip.motion.frames(), 3);
        assert_eq!(clip.header_frames, 2);
        assert_eq!(
            clip.warnings,
            vec!["Frames: says 2 but 3 complete rows follow; using all 3".to_string()]
        );
    }

    #[test]
    fn nan_and_infinite_values_are_errors() {
        let text = TWO_JOINTS.replace("13 14", "nan 14");
        assert_eq!(
            err(&text),
            "t.bvh:20: value 'nan' is not a finite number (column 4, Hips Zrotation)"
        );
        let text = TWO_JOINTS.replace("13 14", "1e400 14");
        assert_eq!(
            err(&text),
            "t.bvh:20: value '1e400' is not a finite number (column 4, Hips Zrotation)"
        );
        let text = TWO_JOINTS.replace("13 14", "1x3 14");
        assert_eq!(
            err(&text),
            "t.bvh:20: value '1x3' is not a number (column 4, Hips Zrotation)"
        );
    }

    #[test]
    fn header_values_are_single_tokens() {
        let text = TWO_JOINTS.replace("Frames: 2", "Frames: 1 0");
        assert_eq!(
            err(&text),
            "t.bvh:17: expected one value after 'Frames:', found 2"
        );
        let text = TWO_JOINTS
            .replace("Frames: 2", "Frames :2")
            .replace("Frame Time: 0.1", "Frame Time:0.1");
        assert_eq!(parse_str(&text).unwrap().motion.frames(), 2);
        let text = TWO_JOINTS.replace("Frame Time: 0.1", "Frame Time:");
        assert_eq!(err(&text), "t.bvh:18: no value after 'Frame Time:'");
        let text = TWO_JOINTS.replace("Frame Time: 0.1", "FrameRate: 30");
        assert_eq!(
            err(&text),
            "t.bvh:18: expected 'Frame Time:', found 'FrameRate:'"
        );
    }

    #[test]
    fn huge_finite_values_are_out_of_range() {
        let text = TWO_JOINTS.replace("13 14", "1e200 14");
        assert_eq!(
            err(&text),
            "t.bvh:20: value '1e200' is out of range, above 1e12 in magnitude (column 4, Hips Zrotation)"
        );
        let text = TWO_JOINTS.replace("OFFSET 0 5 0", "OFFSET 0 5e15 0");
        assert_eq!(
            err(&text),
            "t.bvh:8: OFFSET value '5e15' is not a number of magnitude at most 1e12"
        );
    }

    #[test]
    fn offset_may_share_a_line_with_a_brace() {
        let text = TWO_JOINTS.replace("      OFFSET 0 3 0\n    }", "      OFFSET 0 3 0 }");
        assert_eq!(
            parse_str(&text).unwrap().skeleton.joints[1].end_site,
            Some([0.0, 3.0, 0.0])
        );
    }

    #[test]
    fn frame_time_must_be_positive() {
        let text = TWO_JOINTS.replace("Frame Time: 0.1", "Frame Time: 0");
        assert_eq!(
            err(&text),
            "t.bvh:18: frame time must be a positive number of seconds, found '0'"
        );
    }

    #[test]
    fn unclosed_joint_is_reported() {
        let text = TWO_JOINTS.replace("    }\n  }\n}\n", "    }\n  }\n");
        assert_eq!(
            err(&text),
            "t.bvh:15: MOTION inside joint 'Hips' opened at line 2 (missing '}')"
        );
    }

    #[test]
    fn deep_nesting_does_not_overflow_the_stack() {
        let depth = 20_000;
        let mut text = String::from("HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n");
        for i in 0..depth {
            text.push_str(&format!("JOINT j{i}\n{{\nOFFSET 0 1 0\nCHANNELS 0\n"));
        }
        for _ in 0..depth {
            text.push_str("}\n");
        }
        text.push_str("}\nMOTION\nFrames: 1\nFrame Time: 1\n0\n");
        let clip = parse_str(&text).unwrap();
        assert_eq!(clip.skeleton.joints.len(), depth + 1);
    }

    #[test]
    fn huge_frame_header_does_not_allocate_for_the_claim() {
        let text = TWO_JOINTS.replace("Frames: 2", "Frames: 1000000000000");
        assert_eq!(
            err(&text),
            "t.bvh:17: truncated: Frames: says 1000000000000 but 2 rows follow"
        );
    }
}
