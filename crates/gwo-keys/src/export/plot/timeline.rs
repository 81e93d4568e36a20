//! The timeline under the figures, top to bottom: a legend (off the
//! curves), a strip of how many key sets key each frame, and a chart of the
//! per-frame joint error (cm, left axis) and the pose speed (cm/s, right
//! axis) with the frames drawn above marked and the worst frame circled.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::curves::Curves;
use super::plot_error;
use super::ticks::{Axis, frame_ticks, label, ticks};
use crate::error::Result;

const LEGEND_H: u32 = 44;
const STRIP_H: u32 = 26;
const MARGIN: u32 = 12;
const LEFT_LABELS: u32 = 96;
const RIGHT_LABELS: u32 = 96;

/// Red of the error curve and the worst frame.
pub const ERROR: RGBColor = RGBColor(200, 30, 30);
/// Grey of the speed curve.
pub const SPEED: RGBColor = RGBColor(140, 140, 140);
/// Orange of the lines at the frames drawn above.
pub const DRAWN: RGBColor = RGBColor(235, 165, 70);
/// Blue of the densest frames of the key strip.
pub const STRIP: RGBColor = RGBColor(30, 50, 130);

/// What the timeline needs beside the curves.
pub struct Marks<'a> {
    /// File frame of the clip's frame 0.
    pub first: usize,
    /// Frames drawn as figures above.
    pub drawn: &'a [usize],
    /// Key sets (1 for whole-pose keys).
    pub sets: usize,
}

/// Draws the timeline of `curves` into `area`.
pub fn draw<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    curves: &Curves,
    marks: &Marks<'_>,
) -> Result<()> {
    let n = curves.error_cm.len();
    let first = marks.first;
    let x = |k: usize| (first + k) as f64;
    let (x0, x1) = (x(0), x(n.max(2) - 1));
    let (legend, rest) = area.split_vertically(LEGEND_H);
    let (strip, chart_area) = rest.split_vertically(STRIP_H);
    draw_legend(&legend, curves, marks)?;
    draw_strip(&strip, curves, marks, x0..x1)?;

    let peak = curves.error_cm.iter().copied().fold(0.0, f64::max);
    let (error_ticks, error_decimals) = ticks(peak * 1.08, 5);
    let error_top = if peak > 0.0 { peak * 1.08 } else { 1.0 };
    let fastest = curves.speed_cm_s.iter().copied().fold(0.0, f64::max);
    let (speed_ticks, speed_decimals) = ticks(fastest * 1.08, 5);
    let speed_top = if fastest > 0.0 { fastest * 1.08 } else { 1.0 };
    let x_ticks = frame_ticks(first, first + n.saturating_sub(1), 10);
    let mut chart = ChartBuilder::on(&chart_area)
        .margin_left(MARGIN)
        .margin_right(MARGIN)
        .margin_top(4)
        .margin_bottom(6)
        .x_label_area_size(36)
        .y_label_area_size(LEFT_LABELS)
        .right_y_label_area_size(RIGHT_LABELS)
        .build_cartesian_2d(
            Axis::new(x0..x1, x_ticks.clone()),
            Axis::new(0f64..error_top, error_ticks),
        )
        .map_err(plot_error)?
        .set_secondary_coord(
            Axis::new(x0..x1, x_ticks),
            Axis::new(0f64..speed_top, speed_ticks),
        );
    let label_font = ("sans-serif", 15);
    chart
        .configure_mesh()
        .disable_x_mesh()
        .bold_line_style(RGBColor(232, 232, 232))
        .x_desc("frame")
        .y_desc("worst joint error")
        .label_style(label_font)
        .axis_desc_style(label_font)
        .x_label_formatter(&|f| format!("{f:.0}"))
        .y_label_formatter(&|v| label(*v, error_decimals, "cm"))
        .draw()
        .map_err(plot_error)?;
    chart
        .configure_secondary_axes()
        .y_desc("pose speed")
        .label_style(label_font)
        .axis_desc_style(label_font)
        .y_label_formatter(&|v| label(*v, speed_decimals, "cm/s"))
        .draw()
        .map_err(plot_error)?;
    for &k in marks.drawn {
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(x(k), 0.0), (x(k), error_top)],
                DRAWN,
            )))
            .map_err(plot_error)?;
    }
    chart
        .draw_secondary_series(LineSeries::new(
            curves
                .speed_cm_s
                .iter()
                .enumerate()
                .map(|(f, &v)| (x(f), v)),
            SPEED,
        ))
        .map_err(plot_error)?;
    chart
        .draw_series(LineSeries::new(
            curves.error_cm.iter().enumerate().map(|(f, &v)| (x(f), v)),
            ShapeStyle::from(&ERROR).stroke_width(2),
        ))
        .map_err(plot_error)?;
    let worst = &curves.worst;
    if worst.cm > 0.0 {
        chart
            .draw_series(std::iter::once(Circle::new(
                (x(worst.frame), worst.cm),
                5,
                ShapeStyle::from(&ERROR).stroke_width(2),
            )))
            .map_err(plot_error)?;
    }
    Ok(())
}

/// The legend's two lines: what each mark is, and the worst frame.
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    curves: &Curves,
    marks: &Marks<'_>,
) -> Result<()> {
    let font = ("sans-serif", 15).into_font().color(&BLACK);
    let left = (MARGIN + LEFT_LABELS) as i32;
    let line = |area: &DrawingArea<DB, Shift>, at: (i32, i32), colour: RGBColor, width: u32| {
        area.draw(&PathElement::new(
            vec![(at.0, at.1), (at.0 + 22, at.1)],
            ShapeStyle::from(&colour).stroke_width(width),
        ))
        .map_err(plot_error)
    };
    let items: [(RGBColor, u32, &str, i32); 3] = [
        (ERROR, 2, "worst joint error per frame (left axis)", 0),
        (SPEED, 1, "pose speed (right axis)", 320),
        (DRAWN, 1, "frames drawn above", 540),
    ];
    for (colour, width, text, dx) in items {
        line(area, (left + dx, 12), colour, width)?;
        area.draw(&Text::new(text, (left + dx + 28, 5), font.clone()))
            .map_err(plot_error)?;
    }
    let worst = &curves.worst;
    area.draw(&Circle::new(
        (left + 11, 32),
        5,
        ShapeStyle::from(&ERROR).stroke_width(2),
    ))
    .map_err(plot_error)?;
    let text = format!(
        "worst: {:.2} cm at frame {} ({})",
        worst.cm,
        marks.first + worst.frame,
        crate::io::escape::svg_label(&worst.point)
    );
    area.draw(&Text::new(text, (left + 28, 25), font.clone()))
        .map_err(plot_error)?;
    let strip = if marks.sets > 1 {
        format!(
            "strip: groups keying each frame (full height: {} of {})",
            strip_scale(&curves.keyed),
            marks.sets
        )
    } else {
        "strip: every key".to_string()
    };
    let right = (super::layout::WIDTH - MARGIN - RIGHT_LABELS) as i32;
    let anchored = font.pos(Pos::new(HPos::Right, VPos::Top));
    area.draw(&Text::new(strip, (right, 25), anchored))
        .map_err(plot_error)?;
    Ok(())
}

/// The key strip: a bar per pixel column, as tall as the most key sets
/// keying a frame it covers, against the densest frame between the clip's
/// ends (which every set keys); whole-pose keys are full-height bars.
fn draw_strip<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    curves: &Curves,
    marks: &Marks<'_>,
    range: std::ops::Range<f64>,
) -> Result<()> {
    let strip = ChartBuilder::on(area)
        .margin_left(MARGIN)
        .margin_right(MARGIN)
        .margin_top(3)
        .margin_bottom(3)
        .y_label_area_size(LEFT_LABELS)
        .right_y_label_area_size(RIGHT_LABELS)
        .build_cartesian_2d(range.clone(), 0f64..1f64)
        .map_err(plot_error)?;
    let plot = strip.plotting_area().strip_coord_spec();
    let (w, h) = plot.dim_in_pixel();
    let columns = strip_columns(&curves.keyed, marks.first, range, w as usize);
    let full = strip_scale(&curves.keyed);
    let mut c = 0;
    while c < columns.len() {
        let count = columns[c];
        let end = (c..columns.len())
            .find(|&e| columns[e] != count)
            .unwrap_or(columns.len());
        if count > 0 {
            let top = h as f64 * (1.0 - (count as f64 / full as f64).min(1.0));
            plot.draw(&Rectangle::new(
                [(c as i32, top.round() as i32), (end as i32, h as i32)],
                STRIP.filled(),
            ))
            .map_err(plot_error)?;
        }
        c = end;
    }
    plot.draw(&Rectangle::new(
        [(0, 0), (w as i32, h as i32)],
        RGBColor(150, 150, 150).stroke_width(1),
    ))
    .map_err(plot_error)?;
    area.draw(&Text::new(
        "keys",
        (MARGIN as i32 + LEFT_LABELS as i32 - 38, 6),
        ("sans-serif", 15).into_font().color(&BLACK),
    ))
    .map_err(plot_error)?;
    Ok(())
}

/// Per pixel column of a strip `width` pixels wide over the file frames
/// `range`: the most key sets keying a frame drawn there or in the column
/// before (so a lone key is two pixels wide).
fn strip_columns(
    keyed: &[usize],
    first: usize,
    range: std::ops::Range<f64>,
    width: usize,
) -> Vec<usize> {
    let mut columns = vec![0usize; width.max(1)];
    let span = (range.end - range.start).max(1e-9);
    let last = columns.len() - 1;
    for (f, &count) in keyed.iter().enumerate() {
        let at = ((first + f) as f64 - range.start) / span * last as f64;
        let c = (at.round().max(0.0) as usize).min(last);
        for slot in &mut columns[c..(c + 2).min(last + 1)] {
            *slot = (*slot).max(count);
        }
    }
    columns
}

/// The count a full-height bar stands for: the most key sets keying one
/// frame between the clip's first and last (at least 1).
fn strip_scale(keyed: &[usize]) -> usize {
    let inner = if keyed.len() > 2 {
        &keyed[1..keyed.len() - 1]
    } else {
        keyed
    };
    inner.iter().copied().max().unwrap_or(0).max(1)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Ten frames over ten columns: each key fills its column and the next;
    /// over five columns, two frames share one and the larger count shows.
    #[test]
    fn strip_columns_hold_the_most_keyed_frame_they_cover() {
        let keyed = [5, 0, 0, 2, 0, 0, 0, 1, 0, 5];
        assert_eq!(
            strip_columns(&keyed, 100, 100.0..109.0, 10),
            [5, 5, 0, 2, 2, 0, 0, 1, 1, 5]
        );
        // Frame f sits at column round(f * 4 / 9): 0, 1, 3 and 4.
        assert_eq!(strip_columns(&keyed, 100, 100.0..109.0, 5), [5, 5, 2, 1, 5]);
        // The ends (every set keys them) do not set the scale.
        assert_eq!(strip_scale(&keyed), 2);
        assert_eq!(strip_scale(&[0, 0, 0]), 1);
    }
}
