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

/// Share of the innovations at each end that [`without_lone_spikes`]
/// measures the band from.
const INNOVATION_TAIL_FRACTION: f64 = 0.005;

/// How far beyond that band (in band widths) an innovation still sets the
/// panel's range.
const INNOVATION_BAND_SLACK: f64 = 0.5;

/// The innovations that set the panel's range: all but lone spikes far
/// outside the band of the rest (the start of Fig. 5, where the estimate is
/// 50 % off, gives innovations 20× the noise; scaled to them the noise is
/// a flat line). What is left out is drawn cut at the edge and marked.
fn without_lone_spikes(mut values: Vec<f64>) -> Vec<f64> {
    values.retain(|v| v.is_finite());
    if values.len() < 2 {
        return values;
    }
    let mut sorted = values.clone();
    sorted.sort_by(f64::total_cmp);
    let cut = (sorted.len() as f64 * INNOVATION_TAIL_FRACTION) as usize;
    let (low, high) = (sorted[cut], sorted[sorted.len() - 1 - cut]);
    let slack = INNOVATION_BAND_SLACK * (high - low);
    values.retain(|v| (low - slack..=high + slack).contains(v));
    values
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
    // metric height, as the paper's figures do; what goes beyond is drawn
    // cut at the edge, marked, and its extreme named in the caption.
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
    let innovation_fit = without_lone_spikes(above(|s| s.innovation_per_s));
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

#[cfg(test)]
mod tests {
    use super::without_lone_spikes;

    #[test]
    fn lone_spikes_do_not_set_the_range_but_tails_do() {
        let mut values: Vec<f64> = (0..1000).map(|i| ((i % 21) as f64 - 10.0) * 1e-4).collect();
        values.push(0.065);
        let kept = without_lone_spikes(values.clone());
        assert_eq!(kept.len(), 1000);
        assert!(!kept.contains(&0.065));
        // A tail as wide as the band stays.
        values.push(0.0014);
        assert!(without_lone_spikes(values).contains(&0.0014));
    }
}
