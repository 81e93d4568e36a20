//! Pictures of keyframes as SVG: a contact sheet of the key poses as stick
//! figures (the paper's Figure 1) above a timeline of the per-frame
//! reconstruction error and pose speed with the keys marked, and, for
//! `compare`, every method's keys on one timeline (the paper's Figure 2).
//!
//! Charts are drawn with plotters' SVG backend. Figures use one scale for the
//! whole sheet, each centred on its own root, so similar motions give
//! comparable sheets.

use glam::DVec3;
use plotters::prelude::*;

use crate::clip::Clip;
use crate::clip::figure::Figure;
use crate::clip::kinematics::{self, Pose};
use crate::clip::units::Units;
use crate::cost::interpolate::reconstruct_with;
use crate::error::{Error, Result};
use crate::study::speed::FastStretch;
use crate::vocabulary::Interpolation;

/// The plane the stick figures are drawn in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum View {
    /// Looking along X: Z to the right, Y up.
    Side,
    /// Looking along Z: X to the right, Y up.
    Front,
    /// Looking down Y: X to the right, Z up.
    Top,
    /// The side, front or top plane, whichever holds the most joint motion.
    Auto,
}

impl View {
    /// The two world axes drawn (right, up), as indices; `poses` holds every frame.
    fn axes(self, poses: &[Pose]) -> (usize, usize) {
        match self {
            View::Side => (2, 1),
            View::Front => (0, 1),
            View::Top => (0, 2),
            View::Auto => {
                // The plane holding the most motion of all joints over the clip.
                let mut sum = [0.0f64; 3];
                let mut sq = [0.0f64; 3];
                let mut count = 0.0;
                for pose in poses {
                    for p in pose {
                        for a in 0..3 {
                            sum[a] += p[a];
                            sq[a] += p[a] * p[a];
                        }
                        count += 1.0;
                    }
                }
                let var: Vec<f64> = (0..3)
                    .map(|a| sq[a] / count - (sum[a] / count).powi(2))
                    .collect();
                let planes = [
                    ((2, 1), var[2] + var[1]),
                    ((0, 1), var[0] + var[1]),
                    ((0, 2), var[0] + var[2]),
                ];
                planes
                    .iter()
                    .fold(planes[0], |best, p| if p.1 > best.1 { *p } else { best })
                    .0
            }
        }
    }
}

fn plot_error<E: std::fmt::Debug>(e: E) -> Error {
    Error::Config(format!("could not draw the plot: {e:?}"))
}

const CELL_W: u32 = 170;
const CELL_H: u32 = 210;
const TIMELINE_H: u32 = 260;
const COLUMNS: usize = 6;

/// How a contact sheet is drawn.
#[derive(Debug, Clone)]
pub struct Sheet {
    /// How frames between keys are rebuilt for the error curve.
    pub interp: Interpolation,
    /// The plane of the stick figures.
    pub view: View,
    /// The clip's unit, for the error axis in centimetres.
    pub units: Units,
    /// The file frame of the clip's frame 0 (a range's start), for the labels.
    pub first_frame: usize,
}

/// Contact sheet of `keys` (frames of `clip`) above a timeline, as an SVG document.
pub fn keyframe_sheet(clip: &Clip, keys: &[usize], how: &Sheet) -> Result<String> {
    let (interp, view, units) = (how.interp, how.view, &how.units);
    let rows = keys.len().div_ceil(COLUMNS).max(1);
    let width = CELL_W * COLUMNS as u32;
    let height = CELL_H * rows as u32 + TIMELINE_H;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let (sheet, timeline) = root.split_vertically(CELL_H * rows as u32);
        draw_sheet(&sheet, clip, keys, view, rows, how.first_frame)?;
        draw_timeline(&timeline, clip, keys, interp, units, how.first_frame)?;
        root.present().map_err(plot_error)?;
    }
    Ok(svg)
}

fn draw_sheet<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    clip: &Clip,
    keys: &[usize],
    view: View,
    rows: usize,
    first: usize,
) -> Result<()> {
    let all: Vec<Pose> = clip
        .motion
        .rows()
        .map(|row| kinematics::pose(&clip.skeleton, row))
        .collect();
    let (right, up) = view.axes(&all);
    let poses: Vec<&Pose> = keys.iter().map(|&k| &all[k]).collect();
    let figure = Figure::of(clip);
    let r = figure.root;
    let roots: Vec<DVec3> = all.iter().map(|p| p[r]).collect();
    // One scale for all figures: the widest and tallest extent around each figure's root.
    let (mut half_w, mut lo, mut hi) = (1e-9f64, f64::INFINITY, f64::NEG_INFINITY);
    for p in &poses {
        for q in figure.points().map(|q| p[q]) {
            half_w = half_w.max((q[right] - p[r][right]).abs());
            lo = lo.min(q[up]);
            hi = hi.max(q[up]);
        }
    }
    let pad = 0.15 * (hi - lo).max(2.0 * half_w).max(1e-9);
    let (lo, hi) = (lo - pad, hi + pad);
    // Keep the aspect of the cell: world units per pixel equal on both axes.
    let span_up = hi - lo;
    let plot_h = CELL_H as f64 - 30.0;
    let span_right = (span_up * CELL_W as f64 / plot_h).max(2.0 * (half_w + pad));
    let cells = area.split_evenly((rows, COLUMNS));
    for ((cell, pose), &key) in cells.iter().zip(&poses).zip(keys) {
        let cx = pose[r][right];
        let (label_area, figure_area) = {
            let (f, l) = cell.split_vertically(CELL_H - 30);
            (l, f)
        };
        let mut chart = ChartBuilder::on(&figure_area)
            .margin(4)
            .build_cartesian_2d((cx - span_right / 2.0)..(cx + span_right / 2.0), lo..hi)
            .map_err(plot_error)?;
        // The root's path, faint, behind the figure.
        chart
            .draw_series(LineSeries::new(
                roots.iter().map(|r| (r[right], r[up])),
                RGBColor(200, 200, 215),
            ))
            .map_err(plot_error)?;
        for &(a, b) in &figure.bones {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(pose[a][right], pose[a][up]), (pose[b][right], pose[b][up])],
                    ShapeStyle::from(&RGBColor(40, 60, 140)).stroke_width(2),
                )))
                .map_err(plot_error)?;
        }
        let frame = first + key;
        let time = frame as f64 * clip.frame_time;
        label_area
            .draw(&Text::new(
                format!("frame {frame} \u{b7} {time:.2} s"),
                (8, 6),
                ("sans-serif", 13).into_font().color(&BLACK),
            ))
            .map_err(plot_error)?;
    }
    Ok(())
}

/// Per frame: the largest joint displacement of the reconstruction, and the
/// fastest joint's speed, both in file units (per frame for the speed).
fn curves(clip: &Clip, keys: &[usize], interp: Interpolation) -> (Vec<f64>, Vec<f64>) {
    let rebuilt = reconstruct_with(&clip.motion, &clip.skeleton, keys, interp);
    let poses: Vec<Pose> = clip
        .motion
        .rows()
        .map(|r| kinematics::pose(&clip.skeleton, r))
        .collect();
    let error: Vec<f64> = poses
        .iter()
        .zip(rebuilt.rows())
        .map(|(p, row)| {
            let q = kinematics::pose(&clip.skeleton, row);
            p.iter()
                .zip(&q)
                .map(|(a, b)| a.distance(*b))
                .fold(0.0, f64::max)
        })
        .collect();
    let speed = crate::study::speed::pose_speed(&poses);
    (error, speed)
}

/// The 98th percentile of `v`, so one jump does not flatten the rest.
fn percentile98(v: &[f64]) -> f64 {
    let mut sorted = v.to_vec();
    sorted.sort_by(f64::total_cmp);
    sorted
        .get((sorted.len() * 98) / 100)
        .copied()
        .unwrap_or(0.0)
}

fn draw_timeline<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    clip: &Clip,
    keys: &[usize],
    interp: Interpolation,
    units: &Units,
    first: usize,
) -> Result<()> {
    let n = clip.motion.frames();
    let x = |k: usize| (first + k) as f64;
    let (error, speed) = curves(clip, keys, interp);
    let error: Vec<f64> = error.iter().map(|&e| units.cm(e)).collect();
    // The axis runs to the larger of the worst error and its 98th
    // percentile's double, so the curve fills it and a spike stays visible.
    let top = error
        .iter()
        .copied()
        .fold(0.0, f64::max)
        .min(2.0 * percentile98(&error))
        .max(1e-9)
        * 1.05;
    // Speed is drawn to the same height, scaled: its shape, not its value.
    let s98 = percentile98(&speed);
    let speed: Vec<f64> = speed
        .iter()
        .map(|&v| {
            if s98 > 0.0 {
                (v / s98).min(1.05) * top / 1.05
            } else {
                0.0
            }
        })
        .collect();
    let mut chart = ChartBuilder::on(area)
        .caption(
            format!(
                "{} keys of {n} frames: worst joint error per frame (cm; {} units{}) and pose speed (scaled)",
                keys.len(),
                units.unit.name(),
                if units.guessed { ", guessed" } else { "" }
            ),
            ("sans-serif", 14),
        )
        .margin(12)
        .x_label_area_size(30)
        .y_label_area_size(50)
        .build_cartesian_2d(x(0)..x(n.max(2) - 1), 0f64..top)
        .map_err(plot_error)?;
    chart
        .configure_mesh()
        .x_desc("frame")
        .y_desc("joint error, cm")
        .x_label_formatter(&|x| format!("{x:.0}"))
        .y_label_formatter(&|y| format!("{y:.1}"))
        .disable_y_mesh()
        .draw()
        .map_err(plot_error)?;
    for &k in keys {
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(x(k), 0.0), (x(k), top)],
                RGBColor(230, 160, 60),
            )))
            .map_err(plot_error)?;
    }
    chart
        .draw_series(LineSeries::new(
            speed.iter().enumerate().map(|(f, &v)| (x(f), v)),
            RGBColor(120, 120, 120),
        ))
        .map_err(plot_error)?
        .label("pose speed (scaled)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], RGBColor(120, 120, 120)));
    chart
        .draw_series(LineSeries::new(
            error.iter().enumerate().map(|(f, &v)| (x(f), v.min(top))),
            RED,
        ))
        .map_err(plot_error)?
        .label("worst joint error")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], RED));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(plot_error)?;
    Ok(())
}

/// One timeline row per method: `(method, keys)` for one clip of `frames`
/// frames from file frame `first` on (keys are file frames, as reports
/// give them); with `fast`, its stretch shaded and its pose speed drawn
/// behind the keys.
pub fn methods_timeline(
    title: &str,
    first: usize,
    frames: usize,
    rows: &[(String, Vec<usize>)],
    fast: Option<&FastStretch>,
) -> Result<String> {
    let height = 80 + 34 * rows.len() as u32;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1020, height)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let mut chart = ChartBuilder::on(&root)
            // The title names the clip: no control character may reach the XML.
            .caption(crate::io::escape::svg_label(title), ("sans-serif", 15))
            .margin(12)
            .x_label_area_size(30)
            .y_label_area_size(110)
            .build_cartesian_2d(
                first as f64..(first + frames.max(2) - 1) as f64,
                0f64..rows.len() as f64,
            )
            .map_err(plot_error)?;
        let count = rows.len();
        chart
            .configure_mesh()
            .x_desc("frame")
            .x_label_formatter(&|x| format!("{x:.0}"))
            .disable_y_mesh()
            .y_labels(count * 2 + 1)
            .y_label_formatter(&|y| {
                let slot = (*y - 0.5).round();
                if (*y - 0.5 - slot).abs() < 1e-6 && slot >= 0.0 && (slot as usize) < count {
                    let (name, _) = &rows[count - 1 - slot as usize];
                    name.clone()
                } else {
                    String::new()
                }
            })
            .draw()
            .map_err(plot_error)?;
        if let Some(fast) = fast {
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(fast.first as f64, 0.0), (fast.last as f64, count as f64)],
                    RGBColor(250, 215, 160).filled(),
                )))
                .map_err(plot_error)?;
            // The speed over the whole height, its 98th percentile at the top.
            let top = percentile98(&fast.speed).max(1e-12);
            chart
                .draw_series(LineSeries::new(
                    fast.speed.iter().enumerate().map(|(f, &v)| {
                        ((f + fast.offset) as f64, count as f64 * (v / top).min(1.0))
                    }),
                    RGBColor(150, 150, 150),
                ))
                .map_err(plot_error)?;
        }
        for (r, (_, keys)) in rows.iter().enumerate() {
            let y = (count - 1 - r) as f64;
            for &k in keys {
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![(k as f64, y + 0.15), (k as f64, y + 0.85)],
                        ShapeStyle::from(&RGBColor(40, 60, 140)).stroke_width(2),
                    )))
                    .map_err(plot_error)?;
            }
        }
        root.present().map_err(plot_error)?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The x of every key mark drawn, in drawing order.
    fn key_marks(svg: &str) -> Vec<f64> {
        svg.split("<polyline")
            .filter(|p| p.contains("stroke=\"#283C8C\""))
            .map(|p| {
                let points = p.split("points=\"").nth(1).unwrap();
                points.split(',').next().unwrap().parse().unwrap()
            })
            .collect()
    }

    /// Keys are file frames: on a range that starts at frame 1000 the
    /// range's first and last frames sit at the axis' two ends.
    #[test]
    fn a_ranges_keys_fall_on_its_own_axis() {
        let rows = vec![("a".to_string(), vec![1000, 1100, 1199])];
        let svg = methods_timeline("t", 1000, 200, &rows, None).unwrap();
        let x = key_marks(&svg);
        assert_eq!(x.len(), 3, "{svg}");
        assert!(x[0] < x[1] && x[1] < x[2] && x[2] < 1020.0, "{x:?}");
        let middle = (x[0] + x[2]) / 2.0;
        assert!((x[1] - middle).abs() <= 4.0, "{x:?}");
        let from_zero = methods_timeline("t", 0, 1200, &rows, None).unwrap();
        assert!(key_marks(&from_zero)[0] > x[0] + 500.0);
    }
}
