//! Drawing a [`Figure`] to PNG.

use std::path::Path;
use std::sync::Once;

use anyhow::{Context, Result, anyhow};
use plotters::prelude::*;
use plotters::style::FontStyle;

use super::Figure;
use crate::io::atomic::write_atomically;

/// The embedded font (DejaVu Sans, Bitstream Vera licence).
static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
const FONT_FAMILY: &str = "sans-serif";

const PANEL_HEIGHT_PX: u32 = 220;
const WIDTH_PX: u32 = 900;
const TITLE_HEIGHT_PX: u32 = 40;

fn register_font() -> Result<()> {
    static REGISTER: Once = Once::new();
    let mut result = Ok(());
    REGISTER.call_once(|| {
        result = plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, FONT)
            .map_err(|_| anyhow!("the embedded font is invalid"));
    });
    result
}

/// Share of the values left outside the y range at each end, so that a
/// few extreme samples (the divergence as Z → 0 at touchdown) do not
/// flatten the rest of a panel.
const Y_RANGE_OUTLIER_FRACTION: f64 = 0.005;

/// Range of the values without the outermost outliers, with a margin; a
/// flat series gets a unit range.
fn padded_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let mut finite: Vec<f64> = values.filter(|v| v.is_finite()).collect();
    if finite.is_empty() {
        return (-1.0, 1.0);
    }
    finite.sort_by(f64::total_cmp);
    let cut = (finite.len() as f64 * Y_RANGE_OUTLIER_FRACTION) as usize;
    let (low, high) = (finite[cut], finite[finite.len() - 1 - cut]);
    let span = high - low;
    if span < 1e-6 {
        (low - 0.5, high + 0.5)
    } else {
        (low - 0.08 * span, high + 0.08 * span)
    }
}

/// Draws `figure` and writes it to `path` as PNG, whole or not at all.
pub fn write_png(figure: &Figure, path: &Path) -> Result<()> {
    register_font()?;
    let height_px = TITLE_HEIGHT_PX + PANEL_HEIGHT_PX * figure.panels.len().max(1) as u32;
    let mut pixels = vec![255u8; (WIDTH_PX * height_px * 3) as usize];
    draw(figure, &mut pixels, height_px).map_err(|e| anyhow!("cannot draw the plot: {e}"))?;
    let image = image::RgbImage::from_raw(WIDTH_PX, height_px, pixels)
        .ok_or_else(|| anyhow!("plot buffer has the wrong size"))?;
    let mut png = Vec::new();
    image
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .context("cannot encode the plot as PNG")?;
    write_atomically(path, &png)
}

fn draw(
    figure: &Figure,
    pixels: &mut [u8],
    height_px: u32,
) -> Result<(), Box<dyn std::error::Error>> {
    let root = BitMapBackend::with_buffer(pixels, (WIDTH_PX, height_px)).into_drawing_area();
    root.fill(&WHITE)?;
    let (title_area, body) = root.split_vertically(TITLE_HEIGHT_PX);
    title_area.titled(&figure.title, (FONT_FAMILY, 20))?;
    let areas = body.split_evenly((figure.panels.len().max(1), 1));
    let (t_min, t_max) = {
        let times = figure
            .panels
            .iter()
            .flat_map(|p| p.series.iter())
            .flat_map(|s| s.points.iter().map(|&(t, _)| t));
        let (lo, hi) = times.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), t| {
            (lo.min(t), hi.max(t))
        });
        if lo.is_finite() && hi > lo {
            (lo, hi)
        } else {
            (0.0, 1.0)
        }
    };
    let last_panel = figure.panels.len().saturating_sub(1);
    for (index, (panel, area)) in figure.panels.iter().zip(areas.iter()).enumerate() {
        let (y_min, y_max) = match &panel.y_fit {
            Some(values) => padded_range(values.iter().copied()),
            None => padded_range(
                panel
                    .series
                    .iter()
                    .flat_map(|s| s.points.iter().map(|&(_, y)| y)),
            ),
        };
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.caption, (FONT_FAMILY, 14))
            .margin_left(10)
            .margin_right(20)
            .x_label_area_size(if index == last_panel { 35 } else { 20 })
            .y_label_area_size(70)
            .build_cartesian_2d(t_min..t_max, y_min..y_max)?;
        let mut mesh = chart.configure_mesh();
        mesh.y_desc(panel.y_label.as_str())
            .label_style((FONT_FAMILY, 12))
            .light_line_style(RGBColor(235, 235, 235));
        if index == last_panel {
            mesh.x_desc(figure.x_label.as_str());
        }
        mesh.draw()?;
        let mut labelled = false;
        for series in &panel.series {
            let color = series.color;
            let drawn = chart.draw_series(LineSeries::new(
                // Clamped to the panel: plotters does not clip lines.
                series
                    .points
                    .iter()
                    .filter(|(_, y)| y.is_finite())
                    .map(|&(t, y)| (t, y.clamp(y_min, y_max))),
                color.stroke_width(2),
            ))?;
            if !series.label.is_empty() {
                labelled = true;
                drawn.label(series.label.as_str()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
                });
            }
        }
        if labelled {
            chart
                .configure_series_labels()
                .label_font((FONT_FAMILY, 12))
                .background_style(WHITE.mix(0.8))
                .border_style(RGBColor(180, 180, 180))
                .position(SeriesLabelPosition::UpperRight)
                .draw()?;
        }
    }
    root.present()?;
    Ok(())
}
