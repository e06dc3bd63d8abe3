//! What a figure holds, independent of how it is drawn.

use plotters::style::RGBColor;

/// Colour of estimates (the paper's blue).
pub const ESTIMATE: RGBColor = RGBColor(31, 90, 200);
/// Colour of ground truth (the paper's red).
pub const TRUTH: RGBColor = RGBColor(210, 40, 40);
/// Colour of references and set-points.
pub const REFERENCE: RGBColor = RGBColor(20, 20, 20);
/// Colour of measurements.
pub const MEASUREMENT: RGBColor = RGBColor(40, 150, 60);

/// One line of a panel.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend text; an empty label is left out of the legend.
    pub label: String,
    /// Line colour.
    pub color: RGBColor,
    /// (t, value) points in time order.
    pub points: Vec<(f64, f64)>,
}

/// One panel: a y axis over the figure's time axis.
#[derive(Debug, Clone)]
pub struct Panel {
    /// Panel caption, e.g. "(a) height".
    pub caption: String,
    /// y-axis label with unit.
    pub y_label: String,
    /// The lines.
    pub series: Vec<Series>,
    /// Values that set the y range; `None`: all the lines' values. Lines
    /// beyond the range are cut at its edge, each crossing marked with a
    /// triangle pointing off the scale, and the caption says how far they
    /// went.
    pub y_fit: Option<Vec<f64>>,
}

/// Panels stacked vertically, sharing the time axis.
#[derive(Debug, Clone)]
pub struct Figure {
    /// Title above the panels.
    pub title: String,
    /// Label of the shared x axis, with unit.
    pub x_label: String,
    /// The panels, top to bottom.
    pub panels: Vec<Panel>,
}
