//! A small picture of a clip's key poses, for a gallery card: up to
//! [`MOST`] key poses side by side as stick figures, in the plane that holds
//! the most motion, as a compact SVG (a few kilobytes, so thousands load).

use std::fmt::Write;

use crate::clip::Clip;
use crate::clip::figure::Figure;
use crate::clip::kinematics;

/// Key poses drawn at the most (evenly chosen among the keys).
pub const MOST: usize = 8;

const CELL_W: f64 = 56.0;
const CELL_H: f64 = 80.0;

/// At most `max` of `keys`: all of them when they are that few, otherwise
/// the first, the last and the rest evenly spread in key order (key number
/// `i (len - 1) / (max - 1)` for `i` in `0..max`).
pub fn evenly(keys: &[usize], max: usize) -> Vec<usize> {
    if keys.len() <= max {
        return keys.to_vec();
    }
    if max < 2 {
        return keys[..max].to_vec();
    }
    (0..max)
        .map(|i| keys[i * (keys.len() - 1) / (max - 1)])
        .collect()
}

/// The thumbnail of `keys` of `clip` (at most [`MOST`] of them, [`evenly`]).
pub fn svg(clip: &Clip, keys: &[usize]) -> String {
    let shown = evenly(keys, MOST);
    let poses: Vec<kinematics::Pose> = shown
        .iter()
        .map(|&k| kinematics::pose(&clip.skeleton, clip.motion.frame(k)))
        .collect();
    let figure = Figure::of(clip);
    let (bones, r) = (&figure.bones, figure.root);
    let points: Vec<usize> = figure.points().collect();
    // Up is Y; across, whichever of Z and X the poses spread along more.
    let spread = |axis: usize| {
        let v: Vec<f64> = poses
            .iter()
            .flat_map(|p| points.iter().map(move |&q| p[q][axis] - p[r][axis]))
            .collect();
        let mean = v.iter().sum::<f64>() / v.len().max(1) as f64;
        v.iter().map(|x| (x - mean).powi(2)).sum::<f64>()
    };
    let across = if spread(2) >= spread(0) { 2 } else { 0 };
    let (mut lo, mut hi, mut half) = (f64::INFINITY, f64::NEG_INFINITY, 1e-9f64);
    for p in &poses {
        for q in points.iter().map(|&q| p[q]) {
            lo = lo.min(q[1]);
            hi = hi.max(q[1]);
            half = half.max((q[across] - p[r][across]).abs());
        }
    }
    let s = ((CELL_H - 8.0) / (hi - lo).max(1e-9)).min((CELL_W - 6.0) / (2.0 * half));
    let width = CELL_W * shown.len().max(1) as f64;
    let mut out = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width:.0}\" height=\"{CELL_H:.0}\" viewBox=\"0 0 {width:.0} {CELL_H:.0}\">\
         <rect width=\"100%\" height=\"100%\" fill=\"#fff\"/><g stroke=\"#28408c\" stroke-width=\"1.4\" fill=\"none\" stroke-linecap=\"round\">"
    );
    for (c, p) in poses.iter().enumerate() {
        let cx = CELL_W * (c as f64 + 0.5);
        let x = |v: &glam::DVec3| cx + (v[across] - p[r][across]) * s;
        let y = |v: &glam::DVec3| CELL_H - 4.0 - (v[1] - lo) * s;
        let _ = write!(out, "<path d=\"");
        for &(a, b) in bones {
            let _ = write!(
                out,
                "M{:.1} {:.1}L{:.1} {:.1}",
                x(&p[a]),
                y(&p[a]),
                x(&p[b]),
                y(&p[b])
            );
        }
        let _ = write!(out, "\"/>");
    }
    out.push_str("</g></svg>\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_thumbnail_draws_one_figure_per_key_up_to_the_most() {
        let path = format!("{}/../../fixtures/wave.bvh", env!("CARGO_MANIFEST_DIR"));
        let clip = crate::io::bvh::load(std::path::Path::new(&path)).unwrap();
        let few = svg(&clip, &[0, 100, 299]);
        assert_eq!(few.matches("<path").count(), 3);
        let many: Vec<usize> = (0..300).step_by(10).collect();
        let s = svg(&clip, &many);
        assert_eq!(s.matches("<path").count(), MOST);
        assert!(s.len() < 8000, "{} bytes", s.len());
    }
}
