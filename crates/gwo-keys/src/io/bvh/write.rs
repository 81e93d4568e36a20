//! Writing a clip back out as BVH text.
//!
//! Values are written in Rust's shortest round-trip form, so reading the
//! output gives back exactly the same f64s. Used to generate the committed
//! fixtures; later, to write reconstructed clips.
//!
//! Each level of the hierarchy is indented one tab more than its parent, up
//! to [`MOST_INDENT`] tabs; deeper joints stay at that indent (the braces
//! carry the nesting, the tabs are for readers). One tab per level would make
//! the text quadratic in a chain's depth: a 1.4 MB clip 10,000 joints deep
//! wrote 251 MB. With the cap the text grows linearly with the joints.

use std::fmt::Write;

use crate::clip::motion::Motion;
use crate::clip::skeleton::Skeleton;

/// Tabs of indentation at the deepest; real skeletons (fingers included)
/// are shallower, so their files are indented in full.
pub const MOST_INDENT: usize = 16;

/// The BVH text for `skeleton` and `motion` (one row per frame), indented
/// one tab per level up to [`MOST_INDENT`].
///
/// # Panics
/// If the motion's width differs from the skeleton's channel count.
pub fn to_bvh_string(skeleton: &Skeleton, motion: &Motion, frame_time: f64) -> String {
    assert_eq!(
        skeleton.channel_count(),
        motion.channels(),
        "motion does not fit the skeleton"
    );
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); skeleton.joints.len()];
    for (j, joint) in skeleton.joints.iter().enumerate() {
        if let Some(p) = joint.parent {
            children[p].push(j);
        }
    }
    let mut out = String::from("HIERARCHY\n");
    // Explicit stack of (joint, depth, opened); no recursion, so any depth works.
    let mut stack: Vec<(usize, usize, bool)> = (0..skeleton.joints.len())
        .rev()
        .filter(|&j| skeleton.joints[j].parent.is_none())
        .map(|r| (r, 0, false))
        .collect();
    while let Some((j, depth, opened)) = stack.pop() {
        let pad = "\t".repeat(depth.min(MOST_INDENT));
        let joint = &skeleton.joints[j];
        if opened {
            if let Some(e) = joint.end_site {
                let _ = writeln!(out, "{pad}\tEnd Site\n{pad}\t{{");
                let _ = writeln!(out, "{pad}\t\tOFFSET {} {} {}", e[0], e[1], e[2]);
                let _ = writeln!(out, "{pad}\t}}");
            }
            let _ = writeln!(out, "{pad}}}");
            continue;
        }
        let keyword = if joint.parent.is_none() {
            "ROOT"
        } else {
            "JOINT"
        };
        let _ = writeln!(out, "{pad}{keyword} {}\n{pad}{{", joint.name);
        let o = joint.offset;
        let _ = writeln!(out, "{pad}\tOFFSET {} {} {}", o[0], o[1], o[2]);
        let names: Vec<&str> = joint.channels.iter().map(|c| c.name()).collect();
        let _ = writeln!(out, "{pad}\tCHANNELS {} {}", names.len(), names.join(" "));
        stack.push((j, depth, true));
        for &c in children[j].iter().rev() {
            stack.push((c, depth + 1, false));
        }
    }
    let _ = writeln!(
        out,
        "MOTION\nFrames: {}\nFrame Time: {}",
        motion.frames(),
        frame_time
    );
    for row in motion.rows() {
        let mut first = true;
        for v in row {
            if !first {
                out.push(' ');
            }
            first = false;
            let _ = write!(out, "{v}");
        }
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::clip::skeleton::{Channel, Joint};
    use std::path::Path;

    #[test]
    fn written_text_reads_back_identically() {
        let joint = |name: &str, parent, channels: Vec<Channel>, first, end| Joint {
            name: name.into(),
            parent,
            offset: [0.5, -1.25, 3.0],
            channels,
            first_column: first,
            end_site: end,
            line: 0,
        };
        let skeleton = Skeleton {
            joints: vec![
                joint(
                    "Hips",
                    None,
                    vec![Channel::Xposition, Channel::Zrotation],
                    0,
                    None,
                ),
                joint(
                    "Chest",
                    Some(0),
                    vec![Channel::Yrotation],
                    2,
                    Some([0.0, 2.0, 0.0]),
                ),
                joint("Leg", Some(0), vec![Channel::Xrotation], 3, None),
            ],
        };
        let values = vec![0.1, -2.0 / 3.0, 1e-7, 5.0, 4.0, 3.0, 2.0, 1.0];
        let motion = Motion::from_rows(2, 4, values);
        let text = to_bvh_string(&skeleton, &motion, 1.0 / 30.0);
        let clip = crate::io::bvh::parse(text.as_bytes(), Path::new("w.bvh")).unwrap();
        assert_eq!(clip.motion, motion);
        assert_eq!(clip.frame_time, 1.0 / 30.0);
        let names: Vec<(&str, Option<usize>)> = clip
            .skeleton
            .joints
            .iter()
            .map(|j| (j.name.as_str(), j.parent))
            .collect();
        assert_eq!(
            names,
            vec![("Hips", None), ("Chest", Some(0)), ("Leg", Some(0))]
        );
        assert_eq!(clip.skeleton.joints[1].end_site, Some([0.0, 2.0, 0.0]));
    }

    /// A chain `depth` joints deep (three rotation channels each, an End
    /// Site at the tip), as unindented BVH text, with three frames.
    fn chain_text(depth: usize) -> String {
        let mut text = String::from("HIERARCHY\n");
        for k in 0..depth {
            let keyword = if k == 0 { "ROOT" } else { "JOINT" };
            let _ = writeln!(
                text,
                "{keyword} j{k}\n{{\nOFFSET 0 1 0.5\nCHANNELS 3 Zrotation Xrotation Yrotation"
            );
        }
        text += "End Site\n{\nOFFSET 0 1 0\n}\n";
        text += &"}\n".repeat(depth);
        let _ = writeln!(text, "MOTION\nFrames: 3\nFrame Time: 0.04");
        for f in 0..3 {
            let row: Vec<String> = (0..3 * depth)
                .map(|c| format!("{}", (c % 7 + f) as f64 * 0.5))
                .collect();
            let _ = writeln!(text, "{}", row.join(" "));
        }
        text
    }

    /// Regression: one tab per level made the text quadratic in the depth.
    /// At any depth it reads back as the clip it was written from, and a
    /// 10,000-deep chain writes about as many bytes as it read.
    #[test]
    fn deep_chains_write_in_linear_size_and_read_back_identically() {
        let path = Path::new("deep.bvh");
        for depth in [1, MOST_INDENT, MOST_INDENT + 1, MOST_INDENT + 5, 10_000] {
            let input = chain_text(depth);
            let clip = crate::io::bvh::parse(input.as_bytes(), path).unwrap();
            assert_eq!(clip.skeleton.joints.len(), depth);
            let text = to_bvh_string(&clip.skeleton, &clip.motion, clip.frame_time);
            let back = crate::io::bvh::parse(text.as_bytes(), path).unwrap();
            assert_eq!(back.motion, clip.motion, "depth {depth}");
            assert_eq!(back.frame_time, clip.frame_time);
            // Everything but the line each joint was declared at.
            let lineless = |s: &Skeleton| -> Vec<Joint> {
                s.joints
                    .iter()
                    .map(|j| Joint {
                        line: 0,
                        ..j.clone()
                    })
                    .collect()
            };
            assert_eq!(
                lineless(&back.skeleton),
                lineless(&clip.skeleton),
                "depth {depth}"
            );
            let deepest = text
                .lines()
                .map(|l| l.len() - l.trim_start_matches('\t').len())
                .max();
            assert_eq!(
                deepest,
                Some((depth - 1).min(MOST_INDENT) + 2),
                "depth {depth}"
            );
            if depth == 10_000 {
                // Unindented, the input is 0.98 MB and its text 1.8 MB; a
                // tab per level wrote about 250 MB.
                assert!(input.len() > 900_000);
                assert!(
                    text.len() < 2 * input.len(),
                    "{} from {}",
                    text.len(),
                    input.len()
                );
            }
        }
    }
}
