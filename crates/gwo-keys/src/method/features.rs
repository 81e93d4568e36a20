//! Poses as points: one feature row per frame, for the methods that measure
//! distances between poses or from a straight line through them (`cluster`,
//! `salient`).
//!
//! With the channel metric a pose is its row of channel values, the space the
//! paper's error is measured in. With `--metric positions` (and a skeleton)
//! it is the world position of every joint and End Site after forward
//! kinematics, flattened to x, y, z per point, so that a distance is the
//! root of the summed squared joint displacements. Columns are centred on
//! their mean to keep sums of squares small.

use super::Problem;
use crate::clip::kinematics;
use crate::vocabulary::Metric;

/// A frames x width matrix of centred pose features.
#[derive(Debug, Clone)]
pub(crate) struct Features {
    frames: usize,
    width: usize,
    values: Vec<f64>,
}

impl Features {
    /// The features `problem`'s metric measures poses in.
    pub(crate) fn of(problem: &Problem<'_>) -> Self {
        let motion = problem.motion;
        let frames = motion.frames();
        let positions = problem.objective.costs().metric() == Metric::Positions;
        let (width, values) = match problem.skeleton {
            Some(skeleton) if positions => {
                let rows: Vec<Vec<f64>> = motion
                    .rows()
                    .map(|row| {
                        kinematics::pose(skeleton, row)
                            .iter()
                            .flat_map(|p| p.to_array())
                            .collect()
                    })
                    .collect();
                let width = rows.first().map_or(0, Vec::len);
                (width, rows.concat())
            }
            _ => (motion.channels(), motion.values().to_vec()),
        };
        Features::centred(frames, width, values)
    }

    /// `values` (frames x width, row by row) centred on each column's mean.
    pub(crate) fn centred(frames: usize, width: usize, mut values: Vec<f64>) -> Self {
        if frames > 0 && width > 0 {
            let mut mean = vec![0.0; width];
            for row in values.chunks_exact(width) {
                for (m, &v) in mean.iter_mut().zip(row) {
                    *m += v;
                }
            }
            for m in &mut mean {
                *m /= frames as f64;
            }
            for row in values.chunks_exact_mut(width) {
                for (v, &m) in row.iter_mut().zip(&mean) {
                    *v -= m;
                }
            }
        }
        Features {
            frames,
            width,
            values,
        }
    }

    /// Number of frames.
    pub(crate) fn frames(&self) -> usize {
        self.frames
    }

    /// Values per frame.
    pub(crate) fn width(&self) -> usize {
        self.width
    }

    /// The features of frame `n`.
    pub(crate) fn row(&self, n: usize) -> &[f64] {
        &self.values[n * self.width..(n + 1) * self.width]
    }

    /// A chord from frame `i` to frame `j`, for many distances from it.
    pub(crate) fn chord(&self, i: usize, j: usize) -> Chord<'_> {
        let (a, b) = (self.row(i), self.row(j));
        Chord {
            features: self,
            from: i,
            len: (j - i) as f64,
            delta: b.iter().zip(a).map(|(&y, &x)| y - x).collect(),
        }
    }
}

/// The line between two frames' features, with its direction kept.
pub(crate) struct Chord<'a> {
    features: &'a Features,
    from: usize,
    len: f64,
    delta: Vec<f64>,
}

impl Chord<'_> {
    /// The squared distance of frame `n` from the line at its moment, with
    /// four partial sums so the compiler can keep them in lanes.
    pub(crate) fn distance(&self, n: usize) -> f64 {
        let t = (n - self.from) as f64 / self.len;
        let a = self.features.row(self.from);
        let f = self.features.row(n);
        let mut lanes = [0.0f64; 4];
        let whole = f.len() / 4 * 4;
        for ((fs, xs), ds) in f[..whole]
            .chunks_exact(4)
            .zip(a[..whole].chunks_exact(4))
            .zip(self.delta[..whole].chunks_exact(4))
        {
            for k in 0..4 {
                let d = fs[k] - xs[k] - t * ds[k];
                lanes[k] += d * d;
            }
        }
        let mut total = (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]);
        for k in whole..f.len() {
            let d = f[k] - a[k] - t * self.delta[k];
            total += d * d;
        }
        total
    }
}

/// Squared Euclidean distance of two rows.
pub(crate) fn squared_distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(&x, &y)| {
            let d = x - y;
            d * d
        })
        .sum()
}
