//! The motion matrix: one row of f64 channel values per frame, in file order.
//!
//! Frame `n` of the paper is row `n` here (0 = first data row); a row is the
//! vector F(n) of eq. (12).

use std::sync::Arc;

/// N frames by C channels, stored row-major. The values are shared, so a
/// clone (held by the segment cost tables, say) costs nothing.
#[derive(Debug, Clone, PartialEq)]
pub struct Motion {
    frames: usize,
    channels: usize,
    values: Arc<Vec<f64>>,
}

impl Motion {
    /// Builds a motion from row-major values; `values.len()` must be `frames * channels`.
    ///
    /// # Panics
    /// If the length does not match (a programming error, not an input error).
    pub fn from_rows(frames: usize, channels: usize, values: Vec<f64>) -> Self {
        assert_eq!(
            values.len(),
            frames * channels,
            "motion matrix has the wrong number of values"
        );
        Motion {
            frames,
            channels,
            values: Arc::new(values),
        }
    }

    /// Number of frames N.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Number of channels C (values per frame).
    pub fn channels(&self) -> usize {
        self.channels
    }

    /// The channel values of frame `n`.
    pub fn frame(&self, n: usize) -> &[f64] {
        &self.values[n * self.channels..(n + 1) * self.channels]
    }

    /// All values, row-major.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Frames `first..=last` as a motion of their own.
    pub fn between(&self, first: usize, last: usize) -> Motion {
        let c = self.channels;
        Motion::from_rows(
            last + 1 - first,
            c,
            self.values[first * c..(last + 1) * c].to_vec(),
        )
    }

    /// Iterates over frames in order.
    pub fn rows(&self) -> impl ExactSizeIterator<Item = &[f64]> {
        // chunks_exact on an empty row width would panic; a zero-channel motion
        // is rejected by the loader, but keep this total anyway.
        let width = self.channels.max(1);
        self.values
            .chunks_exact(width)
            .take(if self.channels == 0 { 0 } else { self.frames })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_are_frames_in_order() {
        let m = Motion::from_rows(2, 3, vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        assert_eq!(m.frame(1), &[4.0, 5.0, 6.0]);
        let rows: Vec<&[f64]> = m.rows().collect();
        assert_eq!(rows, vec![&[1.0, 2.0, 3.0][..], &[4.0, 5.0, 6.0][..]]);
        assert_eq!(
            m.between(1, 1),
            Motion::from_rows(1, 3, vec![4.0, 5.0, 6.0])
        );
    }
}
