//! Frames that must be keys (`--lock`): contacts, beats, cuts.
//!
//! A segment between consecutive keys may not jump over a locked frame, so
//! the segment costs treat such segments as forbidden (infinite cost). That
//! one rule makes the exact solver exact with locks (every path through the
//! frames then visits each locked frame) and steers every fitness-driven
//! method; [`Locks::merge`] adds them to any key set as a last step.

/// Sorted locked frames of one clip, with O(1) "does i..j jump a lock".
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Locks {
    frames: Vec<usize>,
    /// next[i]: the first locked frame after i (`u32::MAX` if none).
    next: Vec<u32>,
}

impl Locks {
    /// Locks on `frames` (any order, duplicates allowed) in a clip of `n` frames;
    /// frames at or beyond `n` are ignored by the caller's validation.
    pub fn new(frames: &[usize], n: usize) -> Self {
        let mut sorted: Vec<usize> = frames.iter().copied().filter(|&f| f < n).collect();
        sorted.sort_unstable();
        sorted.dedup();
        let mut next = vec![u32::MAX; n];
        let mut upcoming = u32::MAX;
        for i in (0..n).rev() {
            next[i] = upcoming;
            if sorted.binary_search(&i).is_ok() {
                upcoming = i as u32;
            }
        }
        Locks {
            frames: sorted,
            next,
        }
    }

    /// The locked frames, sorted.
    pub fn frames(&self) -> &[usize] {
        &self.frames
    }

    /// Whether a segment from key i to key j (i < j) jumps over a locked frame.
    #[inline]
    pub fn jumps(&self, i: usize, j: usize) -> bool {
        (self.next[i] as usize) < j
    }

    /// The first locked frame strictly inside i..j, if any.
    pub fn inside(&self, i: usize, j: usize) -> Option<usize> {
        self.jumps(i, j).then(|| self.next[i] as usize)
    }

    /// `keys` (sorted) with every locked frame added; also returns how many were missing.
    pub fn merge(&self, keys: &[usize]) -> (Vec<usize>, usize) {
        let mut out: Vec<usize> = keys.iter().chain(&self.frames).copied().collect();
        out.sort_unstable();
        out.dedup();
        let added = self.frames.iter().filter(|f| !keys.contains(f)).count();
        (out, added)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segments_jumping_a_lock_are_found() {
        let locks = Locks::new(&[7, 3, 7], 10);
        assert_eq!(locks.frames(), &[3, 7]);
        for i in 0..10 {
            for j in i + 1..10 {
                let naive = locks.frames().iter().find(|&&f| i < f && f < j).copied();
                assert_eq!(locks.inside(i, j), naive, "{i}..{j}");
            }
        }
        assert_eq!(locks.merge(&[0, 3, 9]), (vec![0, 3, 7, 9], 1));
        // Keys may repeat (a one-frame clip's ends).
        assert_eq!(Locks::new(&[0], 1).merge(&[0, 0]), (vec![0], 0));
    }
}
