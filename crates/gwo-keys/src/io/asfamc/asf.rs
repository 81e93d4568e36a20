//! The ASF skeleton file: its units, the root, every bone's direction,
//! length, `axis` frame and dof, and the `:hierarchy` that joins them.
//!
//! Sections other than `:units`, `:root`, `:bonedata` and `:hierarchy`
//! (`:version`, `:name`, `:documentation`, ...) and keywords the conversion
//! does not need (`id`, `limits` and their continuation lines, `bodymass`,
//! `cofmass`, `mass`) are skipped. Keywords, section names and axis orders
//! are read in any case; bone names are kept as written.

use std::collections::HashMap;
use std::path::Path;

use super::rotation::Axis;
use super::text::Text;
use crate::error::Result;
use crate::io::bvh::tokens::show;

/// One degree of freedom of the root or a bone, as the AMC lists its values.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Dof {
    Tx,
    Ty,
    Tz,
    Rx,
    Ry,
    Rz,
}

impl Dof {
    fn parse(token: &[u8]) -> Option<Dof> {
        Some(match token.to_ascii_lowercase().as_slice() {
            b"tx" => Dof::Tx,
            b"ty" => Dof::Ty,
            b"tz" => Dof::Tz,
            b"rx" => Dof::Rx,
            b"ry" => Dof::Ry,
            b"rz" => Dof::Rz,
            _ => return None,
        })
    }

    /// The axis it moves along or about: 0, 1 or 2 for X, Y or Z.
    pub(crate) fn axis(self) -> usize {
        match self {
            Dof::Tx | Dof::Rx => 0,
            Dof::Ty | Dof::Ry => 1,
            Dof::Tz | Dof::Rz => 2,
        }
    }

    pub(crate) fn is_rotation(self) -> bool {
        matches!(self, Dof::Rx | Dof::Ry | Dof::Rz)
    }
}

/// A bone of `:bonedata`, or the root (no direction, no length).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Bone {
    /// `name` (`root` for the root).
    pub name: String,
    /// `direction * length`: where the bone ends relative to its start, in
    /// the rest pose (world axes).
    pub vector: [f64; 3],
    /// The `axis` (root: `orientation`) angles about X, Y and Z, degrees.
    pub axis: [f64; 3],
    /// The order the `axis` angles are applied in.
    pub axis_order: [Axis; 3],
    /// The dof in the order the AMC lists their values.
    pub dof: Vec<Dof>,
    /// The root's `position`; zero for bones.
    pub position: [f64; 3],
    /// The line of `name` (the root: of `:root`).
    pub line: usize,
    /// Index of the parent in [`Asf::bones`]; `None` for the root.
    pub parent: Option<usize>,
    /// Indices of the children, in `:hierarchy` order.
    pub children: Vec<usize>,
}

/// A parsed skeleton file. `bones[0]` is the root.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Asf {
    /// `:units length`, with its line, when given.
    pub length: Option<(f64, usize)>,
    /// `:units angle rad`: ASF angles and (unless the AMC says otherwise)
    /// AMC angles are radians.
    pub radians: bool,
    pub bones: Vec<Bone>,
}

impl Asf {
    /// Bone indices, parents before children, depth first from the root.
    pub(crate) fn depth_first(&self) -> Vec<usize> {
        let mut order = Vec::with_capacity(self.bones.len());
        let mut stack = vec![0];
        while let Some(b) = stack.pop() {
            order.push(b);
            stack.extend(self.bones[b].children.iter().rev());
        }
        order
    }
}

#[derive(Clone, Copy, PartialEq)]
enum Section {
    Preamble,
    Units,
    Root,
    Bonedata,
    Hierarchy,
    Skipped,
}

/// A bone being read between `begin` and `end`.
#[derive(Default)]
struct Partial {
    begin: usize,
    name: Option<(String, usize)>,
    direction: Option<[f64; 3]>,
    length: Option<f64>,
    axis: Option<([f64; 3], [Axis; 3])>,
    dof: Vec<Dof>,
}

/// Parses ASF text; `path` names the file in errors.
pub(crate) fn parse(bytes: &[u8], path: &Path) -> Result<Asf> {
    let mut text = Text::new(bytes, path);
    let mut section = Section::Preamble;
    let mut length = None;
    let mut radians = false;
    let mut root: Option<Bone> = None;
    let mut bonedata_line: Option<usize> = None;
    let mut bones: Vec<Bone> = Vec::new();
    let mut names: HashMap<String, usize> = HashMap::new();
    let mut partial: Option<Partial> = None;
    let mut hierarchy_open = false;
    let mut hierarchy_seen = false;

    while let Some((line, all)) = text.next() {
        let mut tokens = &all[..];
        if tokens[0].first() == Some(&b':') {
            if let Some(p) = &partial {
                return Err(text.error(
                    line,
                    format!(
                        "'{}' inside the bone opened at line {} (missing 'end')",
                        show(tokens[0]),
                        p.begin
                    ),
                ));
            }
            section = match tokens[0].to_ascii_lowercase().as_slice() {
                b":units" => Section::Units,
                b":root" => {
                    if root.is_some() {
                        return Err(text.error(line, "a second ':root' section"));
                    }
                    root = Some(Bone {
                        name: "root".into(),
                        vector: [0.0; 3],
                        axis: [0.0; 3],
                        axis_order: [Axis::X, Axis::Y, Axis::Z],
                        dof: Vec::new(),
                        position: [0.0; 3],
                        line,
                        parent: None,
                        children: Vec::new(),
                    });
                    Section::Root
                }
                b":bonedata" => {
                    if bonedata_line.is_some() {
                        return Err(text.error(line, "a second ':bonedata' section"));
                    }
                    bonedata_line = Some(line);
                    Section::Bonedata
                }
                b":hierarchy" => {
                    if hierarchy_seen {
                        return Err(text.error(line, "a second ':hierarchy' section"));
                    }
                    hierarchy_seen = true;
                    Section::Hierarchy
                }
                _ => Section::Skipped,
            };
            if section == Section::Skipped {
                continue;
            }
            // A section may start on its keyword's line (`:units length 0.45`).
            tokens = &tokens[1..];
            if tokens.is_empty() {
                continue;
            }
        }
        let keyword = tokens[0].to_ascii_lowercase();
        match section {
            Section::Preamble => {
                return Err(text.error(
                    line,
                    format!(
                        "expected a ':' section keyword, found '{}'",
                        show(tokens[0])
                    ),
                ));
            }
            Section::Skipped => {}
            Section::Units => match keyword.as_slice() {
                b"length" => {
                    let [v] = text.numbers::<1>(line, tokens)?;
                    if v <= 0.0 {
                        return Err(text.error(line, "length unit must be positive"));
                    }
                    length = Some((v, line));
                }
                b"angle" => {
                    radians = match tokens.get(1).map(|t| t.to_ascii_lowercase()) {
                        Some(t) if tokens.len() == 2 && t == b"deg" => false,
                        Some(t) if tokens.len() == 2 && t == b"rad" => true,
                        _ => {
                            return Err(text.error(line, "expected 'angle deg' or 'angle rad'"));
                        }
                    }
                }
                _ => {}
            },
            Section::Root => {
                let root = root.as_mut().expect("the :root section made the root");
                match keyword.as_slice() {
                    b"order" => root.dof = dof_list(&text, line, tokens, true)?,
                    b"axis" => {
                        if tokens.len() != 2 {
                            return Err(
                                text.error(line, "expected one rotation order after 'axis'")
                            );
                        }
                        root.axis_order = axis_order(&text, line, tokens[1])?;
                    }
                    b"position" => root.position = text.numbers::<3>(line, tokens)?,
                    b"orientation" => root.axis = text.numbers::<3>(line, tokens)?,
                    _ => {}
                }
            }
            Section::Bonedata => match (&mut partial, keyword.as_slice()) {
                (None, b"begin") => {
                    partial = Some(Partial {
                        begin: line,
                        ..Partial::default()
                    })
                }
                (None, _) => {
                    return Err(text.error(
                        line,
                        format!("expected 'begin' of a bone, found '{}'", show(tokens[0])),
                    ));
                }
                (Some(p), b"begin") => {
                    return Err(text.error(
                        line,
                        format!(
                            "'begin' inside the bone opened at line {} (missing 'end')",
                            p.begin
                        ),
                    ));
                }
                (Some(_), b"end") => {
                    let p = partial.take().expect("matched Some");
                    let bone = finish(&text, line, p)?;
                    if bone.name.eq_ignore_ascii_case("root") {
                        return Err(text.error(bone.line, "a bone may not be named 'root'"));
                    }
                    if let Some(&b) = names.get(&bone.name) {
                        return Err(text.error(
                            bone.line,
                            format!(
                                "bone '{}' is defined twice (first at line {})",
                                show(bone.name.as_bytes()),
                                bones[b].line
                            ),
                        ));
                    }
                    names.insert(bone.name.clone(), bones.len());
                    bones.push(bone);
                }
                (Some(p), b"name") => {
                    if tokens.len() != 2 {
                        return Err(text.error(line, "expected one name after 'name'"));
                    }
                    p.name = Some((String::from_utf8_lossy(tokens[1]).into_owned(), line));
                }
                (Some(p), b"direction") => p.direction = Some(text.numbers::<3>(line, tokens)?),
                (Some(p), b"length") => {
                    let [v] = text.numbers::<1>(line, tokens)?;
                    if v < 0.0 {
                        return Err(text.error(line, "bone length must not be negative"));
                    }
                    p.length = Some(v);
                }
                (Some(p), b"axis") => {
                    if tokens.len() != 5 {
                        return Err(text.error(
                            line,
                            "expected three angles and a rotation order after 'axis'",
                        ));
                    }
                    let angles = text.numbers::<3>(line, &tokens[..4])?;
                    p.axis = Some((angles, axis_order(&text, line, tokens[4])?));
                }
                (Some(p), b"dof") => p.dof = dof_list(&text, line, tokens, false)?,
                // id, limits and their `(lo hi)` lines, bodymass, cofmass, ...
                (Some(_), _) => {}
            },
            Section::Hierarchy => match keyword.as_slice() {
                b"begin" if !hierarchy_open => hierarchy_open = true,
                b"end" if hierarchy_open => {
                    hierarchy_open = false;
                    section = Section::Skipped;
                }
                _ => {
                    let index = |token: &[u8]| -> Result<usize> {
                        if token.eq_ignore_ascii_case(b"root") {
                            return Ok(usize::MAX);
                        }
                        let name = String::from_utf8_lossy(token);
                        let missing = if bonedata_line.is_none() {
                            " (there is no ':bonedata' section)"
                        } else {
                            ""
                        };
                        names.get(name.as_ref()).copied().ok_or_else(|| {
                            text.error(
                                line,
                                format!("unknown bone '{}' in :hierarchy{missing}", show(token)),
                            )
                        })
                    };
                    let parent = index(tokens[0])?;
                    for &child in &tokens[1..] {
                        let c = index(child)?;
                        if c == usize::MAX {
                            return Err(text.error(line, "'root' cannot be a child"));
                        }
                        if c == parent {
                            return Err(text
                                .error(line, format!("bone '{}' is its own parent", show(child))));
                        }
                        if bones[c].parent.is_some() {
                            return Err(text.error(
                                line,
                                format!("bone '{}' is given a second parent", show(child)),
                            ));
                        }
                        // usize::MAX stands for the root until the root is bone 0.
                        bones[c].parent = Some(parent);
                    }
                }
            },
        }
    }

    let end = text.number().max(1);
    if let Some(p) = partial {
        return Err(text.error(
            p.begin,
            "truncated: the file ends inside this bone (no 'end')",
        ));
    }
    let Some(root) = root else {
        return Err(text.error(end, "no ':root' section before the end of the file"));
    };
    if bonedata_line.is_none() {
        return Err(text.error(end, "no ':bonedata' section before the end of the file"));
    }
    if hierarchy_open {
        return Err(text.error(
            end,
            "truncated: the file ends inside ':hierarchy' (no 'end')",
        ));
    }
    link(&text, root, bones, radians, length)
}

/// Puts the root first, turns parents into children lists, checks every
/// bone hangs from the root, and converts radians to degrees.
fn link(
    text: &Text<'_>,
    root: Bone,
    bones: Vec<Bone>,
    radians: bool,
    length: Option<(f64, usize)>,
) -> Result<Asf> {
    let mut all = Vec::with_capacity(bones.len() + 1);
    all.push(root);
    for mut bone in bones {
        bone.parent = bone.parent.map(|p| if p == usize::MAX { 0 } else { p + 1 });
        all.push(bone);
    }
    for b in 1..all.len() {
        match all[b].parent {
            Some(p) => all[p].children.push(b),
            None => {
                return Err(text.error(
                    all[b].line,
                    format!(
                        "bone '{}' has no parent in :hierarchy",
                        show(all[b].name.as_bytes())
                    ),
                ));
            }
        }
    }
    let mut asf = Asf {
        length,
        radians,
        bones: all,
    };
    let reached = asf.depth_first();
    if reached.len() != asf.bones.len() {
        let mut seen = vec![false; asf.bones.len()];
        for &b in &reached {
            seen[b] = true;
        }
        let lost = seen
            .iter()
            .position(|s| !s)
            .expect("a bone was not reached");
        return Err(text.error(
            asf.bones[lost].line,
            format!(
                "bone '{}' does not hang from the root (its :hierarchy parents form a loop)",
                show(asf.bones[lost].name.as_bytes())
            ),
        ));
    }
    if radians {
        for bone in &mut asf.bones {
            for a in &mut bone.axis {
                *a = a.to_degrees();
            }
        }
    }
    Ok(asf)
}

/// A bone at its `end` line.
fn finish(text: &Text<'_>, end: usize, p: Partial) -> Result<Bone> {
    let Some((name, line)) = p.name else {
        return Err(text.error(
            p.begin,
            format!("bone has no 'name' (block ends at line {end})"),
        ));
    };
    let missing = |what: &str| {
        text.error(
            line,
            format!("bone '{}' has no '{what}'", show(name.as_bytes())),
        )
    };
    let direction = p.direction.ok_or_else(|| missing("direction"))?;
    let length = p.length.ok_or_else(|| missing("length"))?;
    let (axis, axis_order) = p.axis.unwrap_or(([0.0; 3], [Axis::X, Axis::Y, Axis::Z]));
    Ok(Bone {
        name,
        vector: direction.map(|d| d * length),
        axis,
        axis_order,
        dof: p.dof,
        position: [0.0; 3],
        line,
        parent: None,
        children: Vec::new(),
    })
}

/// The dof named after `tokens[0]` (`dof` or the root's `order`), each once.
fn dof_list(text: &Text<'_>, line: usize, tokens: &[&[u8]], root: bool) -> Result<Vec<Dof>> {
    let mut dof = Vec::new();
    for &token in &tokens[1..] {
        let d = Dof::parse(token).ok_or_else(|| {
            text.error(
                line,
                if token.eq_ignore_ascii_case(b"l") {
                    "dof 'l' (a bone that stretches) is not supported".to_string()
                } else {
                    format!("unknown dof '{}' (expected tx ty tz rx ry rz)", show(token))
                },
            )
        })?;
        if dof.contains(&d) {
            return Err(text.error(line, format!("dof '{}' is listed twice", show(token))));
        }
        dof.push(d);
    }
    if root && dof.is_empty() {
        return Err(text.error(line, "'order' names no dof"));
    }
    Ok(dof)
}

fn axis_order(text: &Text<'_>, line: usize, token: &[u8]) -> Result<[Axis; 3]> {
    Axis::order(token).ok_or_else(|| {
        text.error(
            line,
            format!(
                "rotation order '{}' is not three distinct axes such as XYZ",
                show(token)
            ),
        )
    })
}
