//! The grid of stick figures: one cell per pose drawn, all at one scale,
//! each centred on its own root, with the root's path faint behind it and
//! the frame and time under it.

use glam::DVec3;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::layout::{LABEL_H, Layout};
use super::{View, plot_error};
use crate::clip::Clip;
use crate::clip::figure::Figure;
use crate::clip::kinematics::Pose;
use crate::error::Result;

/// Points of the faint root path at most (the path is thinned to these).
const PATH_POINTS: usize = 150;

/// Blue of the bones (and of the methods timeline's key marks).
pub const BONE: RGBColor = RGBColor(40, 60, 140);

/// Draws `poses` (frames of `clip`, whose every pose is `all`) into `area`
/// as `layout` says; labels give file frames (`first` is frame 0's).
pub fn draw<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    clip: &Clip,
    all: &[Pose],
    poses: &[usize],
    view: View,
    layout: &Layout,
    first: usize,
) -> Result<()> {
    let (right, up) = view.axes(all);
    let figure = Figure::of(clip);
    let r = figure.root;
    let every = all.len().div_ceil(PATH_POINTS).max(1);
    let roots: Vec<DVec3> = all.iter().step_by(every).map(|p| p[r]).collect();
    // One scale for all figures: the widest and tallest extent around each figure's root.
    let (mut half_w, mut lo, mut hi) = (1e-9f64, f64::INFINITY, f64::NEG_INFINITY);
    for &k in poses {
        let p = &all[k];
        for q in figure.points().map(|q| p[q]) {
            half_w = half_w.max((q[right] - p[r][right]).abs());
            lo = lo.min(q[up]);
            hi = hi.max(q[up]);
        }
    }
    let pad = 0.15 * (hi - lo).max(2.0 * half_w).max(1e-9);
    let (lo, hi) = (lo - pad, hi + pad);
    // World units per pixel equal on both axes, whatever the cell's size.
    let (cell_w, cell_h) = (layout.cell_w, layout.cell_h);
    let plot_h = (cell_h - LABEL_H) as f64;
    let span_right = ((hi - lo) * cell_w as f64 / plot_h).max(2.0 * (half_w + pad));
    // plotters writes SVG font sizes at 1/1.24 of these: 12 and 10.5 px.
    let font = if cell_w >= 140 { 15 } else { 13 };
    let bone = ShapeStyle::from(&BONE).stroke_width(if cell_w >= 140 { 2 } else { 1 });
    for (i, &key) in poses.iter().enumerate() {
        let (col, row) = (i as u32 % layout.columns, i as u32 / layout.columns);
        let cell = area
            .clone()
            .shrink((col * cell_w, row * cell_h), (cell_w, cell_h));
        let (figure_area, label_area) = cell.split_vertically(cell_h - LABEL_H);
        let pose = &all[key];
        let cx = pose[r][right];
        let mut chart = ChartBuilder::on(&figure_area)
            .margin(4)
            .build_cartesian_2d((cx - span_right / 2.0)..(cx + span_right / 2.0), lo..hi)
            .map_err(plot_error)?;
        chart
            .draw_series(LineSeries::new(
                roots.iter().map(|p| (p[right], p[up])),
                RGBColor(200, 200, 215),
            ))
            .map_err(plot_error)?;
        for &(a, b) in &figure.bones {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(pose[a][right], pose[a][up]), (pose[b][right], pose[b][up])],
                    bone,
                )))
                .map_err(plot_error)?;
        }
        let frame = first + key;
        let time = frame as f64 * clip.frame_time;
        let style = ("sans-serif", font).into_font().color(&BLACK);
        label_area
            .draw(&Text::new(format!("frame {frame}"), (6, 1), style.clone()))
            .map_err(plot_error)?;
        label_area
            .draw(&Text::new(format!("{time:.2} s"), (6, 14), style))
            .map_err(plot_error)?;
    }
    Ok(())
}
