//! Axis ticks: round values (1, 2, 2.5 or 5 times a power of ten apart)
//! and the decimals that tell every one of them apart, and a plotters axis
//! that draws exactly those.

use std::ops::Range;

use plotters::coord::ranged1d::{KeyPointHint, NoDefaultFormatting, Ranged, ValueFormatter};
use plotters::coord::types::RangedCoordf64;

/// A linear axis over `range` whose ticks (and grid lines) are `ticks` only.
#[derive(Clone)]
pub struct Axis {
    inner: RangedCoordf64,
    ticks: Vec<f64>,
}

impl Axis {
    /// The axis over `range` ticked at `ticks`.
    pub fn new(range: Range<f64>, ticks: Vec<f64>) -> Axis {
        Axis {
            inner: range.into(),
            ticks,
        }
    }
}

impl Ranged for Axis {
    type FormatOption = NoDefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(value, limit)
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        // Only bold points: no finer grid between the ticks.
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> Range<f64> {
        self.inner.range()
    }
}

impl ValueFormatter<f64> for Axis {
    fn format(value: &f64) -> String {
        format!("{value}")
    }
}

/// Ticks from 0 up to at most `top`, about `count` steps, and the number of
/// decimals to print them with. A `top` that is not a positive number is
/// taken as 1, so an all-zero curve still gets a readable axis.
pub fn ticks(top: f64, count: usize) -> (Vec<f64>, usize) {
    let top = if top.is_finite() && top > 0.0 {
        top
    } else {
        1.0
    };
    let step = round_step(top / count.max(1) as f64, &[1.0, 2.0, 2.5, 5.0]);
    let steps = (top / step * (1.0 + 1e-9)).floor() as usize;
    let values = (0..=steps).map(|i| i as f64 * step).collect();
    (values, decimals(step))
}

/// Frame ticks: whole frames from `first` to `last`, a round number of
/// frames apart (at least one), about `count` of them.
pub fn frame_ticks(first: usize, last: usize, count: usize) -> Vec<f64> {
    let span = last.saturating_sub(first).max(1) as f64;
    let step = round_step(span / count.max(1) as f64, &[1.0, 2.0, 5.0]).max(1.0) as usize;
    let start = first.div_ceil(step) * step;
    (start..=last).step_by(step).map(|f| f as f64).collect()
}

/// The smallest `m * 10^k` (`m` one of `mantissas`, ascending) at least `raw`.
fn round_step(raw: f64, mantissas: &[f64]) -> f64 {
    let power = 10f64.powf(raw.log10().floor());
    mantissas
        .iter()
        .map(|m| m * power)
        .find(|&s| s >= raw * (1.0 - 1e-9))
        .unwrap_or(10.0 * power)
}

/// The fewest decimals that write `step` exactly (at most 9).
fn decimals(step: f64) -> usize {
    (0..=9)
        .find(|&d| {
            let scaled = step * 10f64.powi(d as i32);
            (scaled - scaled.round()).abs() < 1e-6 * scaled.max(1.0)
        })
        .unwrap_or(9)
}

/// `value` with `decimals` decimals and `unit` after a space.
pub fn label(value: f64, decimals: usize, unit: &str) -> String {
    format!("{value:.decimals$} {unit}")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Over tops from 0.0001 to 100,000 (and none at all), every axis gets
    /// at least three ticks, all written differently, the last not past the top.
    #[test]
    fn every_tick_reads_differently_at_any_scale() {
        let mut tops: Vec<f64> = (-40..=50).map(|e| 10f64.powf(e as f64 / 10.0)).collect();
        tops.extend([0.0, f64::NAN, 0.02, 0.0173, 1.57, 47.3]);
        for top in tops {
            let (values, d) = ticks(top, 5);
            let labels: Vec<String> = values.iter().map(|&v| label(v, d, "cm")).collect();
            assert!(values.len() >= 3, "{top}: {labels:?}");
            let mut distinct = labels.clone();
            distinct.dedup();
            assert_eq!(distinct, labels, "{top}");
            let limit = if top > 0.0 { top } else { 1.0 };
            assert!(*values.last().unwrap() <= limit * (1.0 + 1e-9), "{top}");
        }
    }

    #[test]
    fn ticks_are_round_and_written_as_such() {
        let (values, d) = ticks(1.5, 6);
        let labels: Vec<String> = values.iter().map(|&v| label(v, d, "cm")).collect();
        assert_eq!(
            labels,
            [
                "0.00 cm", "0.25 cm", "0.50 cm", "0.75 cm", "1.00 cm", "1.25 cm", "1.50 cm"
            ]
        );
        let (values, d) = ticks(0.0173, 5);
        assert_eq!((values[1], d), (0.005, 3));
        let (values, d) = ticks(51.0, 5);
        assert_eq!((values[1], values.len(), d), (20.0, 3, 0));
    }

    #[test]
    fn frame_ticks_are_whole_round_frames_within_the_span() {
        assert_eq!(
            frame_ticks(0, 1123, 10),
            (0..=1000)
                .step_by(200)
                .map(|f| f as f64)
                .collect::<Vec<_>>()
        );
        assert_eq!(frame_ticks(1000, 1199, 8), [1000.0, 1050.0, 1100.0, 1150.0]);
        assert_eq!(frame_ticks(3, 5, 10), [3.0, 4.0, 5.0]);
    }
}
