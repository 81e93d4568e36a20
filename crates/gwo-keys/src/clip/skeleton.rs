//! The joint hierarchy of a BVH clip: names, parents, offsets and the
//! channels each joint contributes to a motion row.
//!
//! Channels are kept in file order, which is also the column order of the
//! motion matrix; a joint's rotation order is the order its rotation channels
//! are written in (e.g. `Zrotation Xrotation Yrotation`).

use std::fmt;

/// One animated degree of freedom of a joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Channel {
    /// Translation along X.
    Xposition,
    /// Translation along Y.
    Yposition,
    /// Translation along Z.
    Zposition,
    /// Rotation about X, in degrees.
    Xrotation,
    /// Rotation about Y, in degrees.
    Yrotation,
    /// Rotation about Z, in degrees.
    Zrotation,
}

impl Channel {
    /// Parses a channel name as written in a `CHANNELS` line (ASCII case-insensitive).
    pub fn parse(name: &str) -> Option<Channel> {
        const NAMES: [(&str, Channel); 6] = [
            ("Xposition", Channel::Xposition),
            ("Yposition", Channel::Yposition),
            ("Zposition", Channel::Zposition),
            ("Xrotation", Channel::Xrotation),
            ("Yrotation", Channel::Yrotation),
            ("Zrotation", Channel::Zrotation),
        ];
        NAMES
            .iter()
            .find(|(n, _)| n.eq_ignore_ascii_case(name))
            .map(|&(_, c)| c)
    }

    /// The canonical BVH spelling.
    pub fn name(self) -> &'static str {
        match self {
            Channel::Xposition => "Xposition",
            Channel::Yposition => "Yposition",
            Channel::Zposition => "Zposition",
            Channel::Xrotation => "Xrotation",
            Channel::Yrotation => "Yrotation",
            Channel::Zrotation => "Zrotation",
        }
    }

    /// True for the three rotation channels.
    pub fn is_rotation(self) -> bool {
        matches!(
            self,
            Channel::Xrotation | Channel::Yrotation | Channel::Zrotation
        )
    }
}

impl fmt::Display for Channel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// One joint (ROOT or JOINT) of the hierarchy.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Name as written after ROOT/JOINT.
    pub name: String,
    /// Index of the parent joint in [`Skeleton::joints`]; `None` for a root.
    pub parent: Option<usize>,
    /// OFFSET from the parent, in file units.
    pub offset: [f64; 3],
    /// Channels in the order written; their values are consecutive columns of a motion row.
    pub channels: Vec<Channel>,
    /// Column of this joint's first channel in a motion row.
    pub first_column: usize,
    /// OFFSET of the joint's End Site, if it has one.
    pub end_site: Option<[f64; 3]>,
    /// 1-based line where the joint is declared.
    pub line: usize,
}

/// The joints of a clip in file order (a parent always precedes its children).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Skeleton {
    /// All joints, depth-first in file order.
    pub joints: Vec<Joint>,
}

impl Skeleton {
    /// The motion columns of every rotation channel, in file order.
    pub fn rotation_columns(&self) -> Vec<usize> {
        self.joints
            .iter()
            .flat_map(|j| {
                j.channels
                    .iter()
                    .enumerate()
                    .filter(|(_, c)| c.is_rotation())
                    .map(move |(k, _)| j.first_column + k)
            })
            .collect()
    }

    /// Total number of channels, i.e. values per motion row.
    pub fn channel_count(&self) -> usize {
        self.joints.iter().map(|j| j.channels.len()).sum()
    }

    /// Number of joints that have an End Site.
    pub fn end_site_count(&self) -> usize {
        self.joints.iter().filter(|j| j.end_site.is_some()).count()
    }

    /// Names of the joints without a parent.
    pub fn roots(&self) -> impl Iterator<Item = &Joint> {
        self.joints.iter().filter(|j| j.parent.is_none())
    }

    /// Rotation order of a joint as written, e.g. `"ZXY"`; empty if it has no rotation channel.
    pub fn rotation_order(&self, joint: usize) -> String {
        self.joints[joint]
            .channels
            .iter()
            .filter(|c| c.is_rotation())
            .map(|c| &c.name()[..1])
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn channel_names_parse_case_insensitively() {
        assert_eq!(Channel::parse("Zrotation"), Some(Channel::Zrotation));
        assert_eq!(Channel::parse("XPOSITION"), Some(Channel::Xposition));
        assert_eq!(Channel::parse("Wrotation"), None);
    }

    #[test]
    fn rotation_order_follows_file_order() {
        let joint = Joint {
            name: "Hips".into(),
            parent: None,
            offset: [0.0; 3],
            channels: vec![
                Channel::Xposition,
                Channel::Yposition,
                Channel::Zposition,
                Channel::Zrotation,
                Channel::Xrotation,
                Channel::Yrotation,
            ],
            first_column: 0,
            end_site: None,
            line: 2,
        };
        let skeleton = Skeleton {
            joints: vec![joint],
        };
        assert_eq!(skeleton.rotation_order(0), "ZXY");
        assert_eq!(skeleton.channel_count(), 6);
    }
}
