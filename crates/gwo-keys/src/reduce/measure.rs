//! How far a reduced animation moves the joints from the original: both
//! sampled at the same frames by the one glTF reader, and every joint and
//! end point compared in the skeleton's space (metres).

use crate::clip::Clip;
use crate::clip::kinematics;
use crate::error::{Error, Result};

/// The joint-position error of one animation against another.
#[derive(Debug, Clone, PartialEq)]
pub struct PointError {
    /// sqrt of the mean over frames and points of the squared displacement, metres.
    pub rmse: f64,
    /// The largest displacement, metres.
    pub worst: f64,
    /// The point (joint, or `<joint> End Site`) of the largest displacement.
    pub worst_point: String,
    /// Its frame.
    pub worst_frame: usize,
}

/// The error of `other` against `original`: each point of the original
/// (joint or End Site) matched by name, at the original's frames (a shorter
/// `other` holds its last pose, as a player does).
pub(crate) fn point_error(original: &Clip, other: &Clip) -> Result<PointError> {
    let names = kinematics::point_names(&original.skeleton);
    let theirs = kinematics::point_names(&other.skeleton);
    let index: std::collections::HashMap<&str, usize> = theirs
        .iter()
        .enumerate()
        .map(|(i, n)| (n.as_str(), i))
        .collect();
    let matched: Vec<usize> = names
        .iter()
        .map(|n| {
            index.get(n.as_str()).copied().ok_or_else(|| {
                Error::Config(format!(
                    "{}: the other file has no joint '{n}' (its skeleton is not the original's)",
                    other.path.display()
                ))
            })
        })
        .collect::<Result<_>>()?;
    let (n, m) = (original.motion.frames(), other.motion.frames());
    if m == 0 {
        return Err(Error::Config(format!(
            "{}: the other animation has no frame",
            other.path.display()
        )));
    }
    let mut sum = 0.0;
    let mut count = 0usize;
    let mut worst = (0.0f64, 0usize, 0usize);
    for f in 0..n {
        let a = kinematics::pose(&original.skeleton, original.motion.frame(f));
        let b = kinematics::pose(&other.skeleton, other.motion.frame(f.min(m - 1)));
        for (p, x) in a.iter().enumerate() {
            let d = x.distance(b[matched[p]]);
            sum += d * d;
            count += 1;
            if d > worst.0 {
                worst = (d, f, p);
            }
        }
    }
    Ok(PointError {
        rmse: (sum / count.max(1) as f64).sqrt(),
        worst: worst.0,
        worst_point: names.get(worst.2).cloned().unwrap_or_default(),
        worst_frame: worst.1,
    })
}
