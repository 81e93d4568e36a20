//! The prefix sums a segment's chord bounds read ([`super::chord`]): the
//! original world points, stacked (roots apart from limbs) and point by
//! point, built once per clip with the model.

use glam::DVec3;

use super::line_distance::Lines;
use crate::clip::motion::Motion;
use crate::cost::segment::SegmentCosts;

/// Prefix sums of the original world points: all of them stacked, for the
/// estimate, and point by point, for the bounds.
#[derive(Debug)]
pub(super) struct Chord {
    /// The roots' and the other points' stacked sums (the surrogate's estimate).
    pub(super) roots: SegmentCosts,
    pub(super) limbs: SegmentCosts,
    /// Every point's own sums.
    pub(super) lines: Lines,
    /// The roots' indices in a pose.
    pub(super) root_points: Vec<usize>,
}

impl Chord {
    /// The chord tables of `poses` (`points` per frame); `roots` are the root joints' indices.
    pub(super) fn new(poses: &[DVec3], points: usize, frames: usize, roots: &[usize]) -> Self {
        let limb_points: Vec<usize> = (0..points).filter(|p| !roots.contains(p)).collect();
        let table = |which: &[usize]| {
            let values: Vec<f64> = (0..frames)
                .flat_map(|n| {
                    which
                        .iter()
                        .flat_map(move |&p| poses[n * points + p].to_array())
                })
                .collect();
            SegmentCosts::new(&Motion::from_rows(frames, 3 * which.len(), values))
        };
        Chord {
            roots: table(roots),
            limbs: table(&limb_points),
            lines: Lines::new(poses, points, frames),
            root_points: roots.to_vec(),
        }
    }
}
