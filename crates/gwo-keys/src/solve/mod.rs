//! Solvers over a cost model: the exact optimum (a shortest path over
//! frames), the fewest keys within a tolerance, greedy refinement to a
//! count, the polish of a surrogate's keys on the true costs, and the
//! polish of keys for the cubic rebuild. Methods call them; none of them
//! knows a method.

pub mod cubic;
pub mod optimal;
pub(crate) mod polish;
pub(crate) mod refine;
pub mod tolerance;

/// The trivial answers every method and solver shares: N = 1 gives [0], N = 2 gives [0, 1].
pub(crate) fn trivial_keys(frames: usize) -> Option<Vec<usize>> {
    match frames {
        0 => Some(Vec::new()),
        1 => Some(vec![0]),
        2 => Some(vec![0, 1]),
        _ => None,
    }
}
