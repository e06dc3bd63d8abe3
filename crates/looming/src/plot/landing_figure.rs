//! The paper's panel layout for a simulation (Figs. 3, 5–9): (a) height
//! estimated vs true, (b) velocity estimated vs true, (c) EKF innovation,
//! (d) divergence measured vs true, (e) control input. Several runs (Fig. 7)
//! are overlaid, estimates in blue and truth in red.

use looming_sim::metrics::METRIC_MIN_HEIGHT_M;
use looming_sim::trace::RunTrace;

use super::figure::{ESTIMATE, MEASUREMENT, REFERENCE, TRUTH};
use super::{Figure, Panel, Series};

fn series(
    label: &str,
    color: plotters::style::RGBColor,
    run: &RunTrace,
    value: impl Fn(&looming_sim::trace::Sample) -> Option<f64>,
) -> Series {
    Series {
        label: label.to_owned(),
        color,
        points: run
            .samples
            .iter()
            .filter_map(|s| value(s).map(|v| (s.t_s, v)))
            .collect(),
    }
}

/// The figure of `runs` with `title`.
pub fn landing_figure(title: &str, runs: &[RunTrace]) -> Figure {
    let mut height = Vec::new();
    let mut velocity = Vec::new();
    let mut innovation = Vec::new();
    let mut divergence = Vec::new();
    let mut accel = Vec::new();
    for (index, run) in runs.iter().enumerate() {
        // Label only the first run's lines: the legend names roles.
        let label = |text: &'static str| if index == 0 { text } else { "" };
        // Truth first, so that the estimate is drawn over it.
        height.push(series(label("true"), TRUTH, run, |s| Some(s.height_m)));
        height.push(series(label("estimate"), ESTIMATE, run, |s| {
            Some(s.height_est_m)
        }));
        if run.samples.iter().any(|s| s.height_ref_m.is_some()) {
            height.push(series(label("reference"), REFERENCE, run, |s| {
                s.height_ref_m
            }));
        }
        velocity.push(series(label("true"), TRUTH, run, |s| Some(s.velocity_mps)));
        velocity.push(series(label("estimate"), ESTIMATE, run, |s| {
            Some(s.velocity_est_mps)
        }));
        innovation.push(series("", ESTIMATE, run, |s| s.innovation_per_s));
        divergence.push(series(label("measured"), MEASUREMENT, run, |s| {
            s.divergence_measured_per_s
        }));
        divergence.push(series(label("true"), TRUTH, run, |s| {
            Some(s.divergence_per_s)
        }));
        accel.push(series("", REFERENCE, run, |s| Some(s.accel_cmd_mps2)));
    }
    // Close to the ground D = Vz/Z grows without bound and vision fails:
    // scale the divergence and innovation panels to the flight above the
    // metric height, as the paper's figures do.
    let above = |value: fn(&looming_sim::trace::Sample) -> Option<f64>| -> Vec<f64> {
        runs.iter()
            .flat_map(|run| run.samples.iter())
            .filter(|s| s.height_m > METRIC_MIN_HEIGHT_M)
            .filter_map(value)
            .collect()
    };
    let divergence_fit: Vec<f64> = above(|s| s.divergence_measured_per_s)
        .into_iter()
        .chain(above(|s| Some(s.divergence_per_s)))
        .collect();
    let innovation_fit = above(|s| s.innovation_per_s);
    let panel = |caption: &str, y_label: &str, series: Vec<Series>| Panel {
        caption: caption.to_owned(),
        y_label: y_label.to_owned(),
        series,
        y_fit: None,
    };
    Figure {
        x_label: "time t (s)".to_owned(),
        title: title.to_owned(),
        panels: vec![
            panel("(a) height", "Z (m)", height),
            panel("(b) vertical velocity", "Vz (m/s)", velocity),
            Panel {
                y_fit: Some(innovation_fit),
                ..panel("(c) EKF innovation", "innovation (1/s)", innovation)
            },
            Panel {
                y_fit: Some(divergence_fit),
                ..panel("(d) flow divergence", "D (1/s)", divergence)
            },
            panel("(e) control input", "μ (m/s²)", accel),
        ],
    }
}
