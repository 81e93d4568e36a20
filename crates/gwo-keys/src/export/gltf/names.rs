//! Node names for the glTF export: the BVH joint names, kept where they are
//! safe and made unique and safe where clients would otherwise change them.
//!
//! Clients rewrite some names on import, and then a joint can no longer be
//! found by the name the BVH gave it. three.js (`PropertyBinding`) drops
//! `[ ] . : /` and turns whitespace into `_`, and adds `_1` to a repeated
//! name; Blender reads a trailing `.001` as its own duplicate marker and cuts
//! names at 63 bytes. So every name is rewritten once, here, to a form no
//! client changes: those characters become `_`, an empty name becomes
//! `joint<N>` (N its index in the file), a name is cut to 63 bytes, and a
//! name already taken gets `_2`, `_3`, ... An End Site is named after its
//! joint, `<joint>_end`.

use std::collections::BTreeSet;

/// Longest name kept (Blender's limit for object and bone names, in bytes).
const MOST_BYTES: usize = 63;

/// Hands out names no other node has.
#[derive(Debug, Default)]
pub(crate) struct Names {
    taken: BTreeSet<String>,
}

impl Names {
    /// A safe, unique name for `wanted`; `fallback` stands in for an empty one.
    pub(crate) fn claim(&mut self, wanted: &str, fallback: &str) -> String {
        let mut base = safe(wanted);
        if base.is_empty() {
            base = fallback.to_string();
        }
        let base = cut(&base, MOST_BYTES).to_string();
        if self.taken.insert(base.clone()) {
            return base;
        }
        for n in 2usize.. {
            let suffix = format!("_{n}");
            let name = format!("{}{suffix}", cut(&base, MOST_BYTES - suffix.len()));
            if self.taken.insert(name.clone()) {
                return name;
            }
        }
        unreachable!("some suffix is free")
    }
}

/// `name` with every character a client rewrites turned into `_`.
fn safe(name: &str) -> String {
    name.chars()
        .map(|c| match c {
            '[' | ']' | '.' | ':' | '/' | '\\' => '_',
            c if c.is_whitespace() || c.is_control() => '_',
            c => c,
        })
        .collect()
}

/// The longest prefix of `s` of at most `bytes` bytes that ends on a character boundary.
fn cut(s: &str, bytes: usize) -> &str {
    if s.len() <= bytes {
        return s;
    }
    let mut end = bytes;
    while !s.is_char_boundary(end) {
        end -= 1;
    }
    &s[..end]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_that_clients_would_change_are_made_safe_and_unique() {
        let mut names = Names::default();
        assert_eq!(names.claim("Hips", "joint0"), "Hips");
        assert_eq!(names.claim("Hips", "joint1"), "Hips_2");
        assert_eq!(names.claim("Hips", "joint2"), "Hips_3");
        assert_eq!(names.claim("", "joint3"), "joint3");
        assert_eq!(names.claim("l.hand 01", "joint4"), "l_hand_01");
        assert_eq!(names.claim("a:b/c[0]", "joint5"), "a_b_c_0_");
        assert_eq!(names.claim("Spine.001", "joint6"), "Spine_001");
        // Safe forms can collide with names given as they are.
        assert_eq!(names.claim("l_hand_01", "joint7"), "l_hand_01_2");
    }

    #[test]
    fn long_names_are_cut_on_a_character_boundary() {
        let mut names = Names::default();
        let long = "é".repeat(40); // 80 bytes
        let first = names.claim(&long, "j");
        assert_eq!(first, "é".repeat(31));
        let second = names.claim(&long, "j");
        assert!(
            second.len() <= MOST_BYTES && second.ends_with("_2"),
            "{second}"
        );
        assert_ne!(first, second);
    }
}
