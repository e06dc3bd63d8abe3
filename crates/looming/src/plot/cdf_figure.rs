//! Empirical CDFs of a sweep's figures, one line per group of runs.

use plotters::style::RGBColor;

use super::{Figure, Panel, Series};

/// Line colours of the groups, in turn.
const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 90, 200),
    RGBColor(210, 40, 40),
    RGBColor(40, 150, 60),
    RGBColor(20, 20, 20),
    RGBColor(230, 140, 20),
    RGBColor(140, 60, 170),
];

/// One panel: the share of runs at or below each value, as steps.
/// `curves` are (label, [(value, share ≤ value)]) in increasing value.
pub fn cdf_figure(title: &str, x_label: &str, curves: Vec<(String, Vec<(f64, f64)>)>) -> Figure {
    let series = curves
        .into_iter()
        .enumerate()
        .map(|(k, (label, points))| {
            let mut steps = Vec::with_capacity(2 * points.len());
            let mut share = 0.0;
            for (value, next) in points {
                steps.push((value, share));
                steps.push((value, next));
                share = next;
            }
            Series {
                label,
                color: PALETTE[k % PALETTE.len()],
                points: steps,
            }
        })
        .collect();
    Figure {
        title: title.to_owned(),
        x_label: x_label.to_owned(),
        panels: vec![Panel {
            caption: "cumulative share of runs".to_owned(),
            y_label: "share ≤ value".to_owned(),
            series,
            y_fit: Some(vec![0.0, 1.0]),
        }],
    }
}
