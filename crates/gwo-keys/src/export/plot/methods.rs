//! `compare --plot`: every method's keys on one timeline (the paper's
//! Figure 2), over the pose speed with the fastest stretch shaded.

use plotters::prelude::*;

use super::figures::BONE;
use super::plot_error;
use crate::error::Result;
use crate::study::speed::FastStretch;

/// The 98th percentile of `v`, so one jump does not flatten the rest.
fn percentile98(v: &[f64]) -> f64 {
    let mut sorted = v.to_vec();
    sorted.sort_by(f64::total_cmp);
    sorted
        .get((sorted.len() * 98) / 100)
        .copied()
        .unwrap_or(0.0)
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
                        ShapeStyle::from(&BONE).stroke_width(2),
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
