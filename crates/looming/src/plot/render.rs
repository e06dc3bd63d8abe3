//! Drawing a [`Figure`] to PNG.

use std::path::Path;
use std::sync::Once;

use anyhow::{Context, Result, anyhow};
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::FontStyle;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::clip::{ClippedLine, Edge, clip};
use super::legend::{PixelRect, free_place};
use super::ticks::tick_label;
use super::{Figure, Panel};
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

/// Margin added above and below a panel's values (share of their span).
const Y_MARGIN_FRACTION: f64 = 0.08;

/// Most times a panel's y range is raised to make room for its legend
/// above the lines, by the legend's height each time.
const LEGEND_HEADROOM_STEPS: u32 = 3;

/// Fewest pixels between two marks of a line's crossing of the same edge.
const CROSSING_MARK_SPACING_PX: i32 = 8;

/// Half width of a crossing mark, a triangle pointing off the scale (px).
const CROSSING_MARK_HALF_WIDTH_PX: i32 = 4;

/// Range of all the finite values, with a margin; a flat series gets a
/// unit range around its value.
fn padded_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (low, high) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if low > high {
        return (-1.0, 1.0);
    }
    let span = high - low;
    if span < 1e-6 * low.abs().max(1.0) {
        (low - 0.5, high + 0.5)
    } else {
        (
            low - Y_MARGIN_FRACTION * span,
            high + Y_MARGIN_FRACTION * span,
        )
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
        let (y_min, fit_max) = match &panel.y_fit {
            Some(values) => padded_range(values.iter().copied()),
            None => padded_range(
                panel
                    .series
                    .iter()
                    .flat_map(|s| s.points.iter().map(|&(_, y)| y)),
            ),
        };
        let legend = Legend::of(panel, &root)?;
        // Raise the top until the legend has a place no line crosses.
        let mut y_max = fit_max;
        let mut clipped = clip_panel(panel, y_min, y_max);
        let caption_font = (FONT_FAMILY, 14);
        let caption_px = 20;
        let (caption_area, chart_area) = area.split_vertically(caption_px);
        let x_label_px = if index == last_panel { 35 } else { 20 };
        let mut layout = None;
        for step in 0..=LEGEND_HEADROOM_STEPS {
            let chart = ChartBuilder::on(&chart_area)
                .margin_left(10)
                .margin_right(20)
                .x_label_area_size(x_label_px)
                .y_label_area_size(70)
                .build_cartesian_2d(t_min..t_max, y_min..y_max)?;
            let (x_range, y_range) = chart.plotting_area().get_pixel_range();
            let plot_rect = PixelRect {
                x0: x_range.start,
                y0: y_range.start,
                x1: x_range.end,
                y1: y_range.end,
            };
            let lines = pixel_lines(&chart, &clipped);
            let place = legend.as_ref().and_then(|legend| {
                free_place(plot_rect, legend.width_px, legend.height_px, &lines)
            });
            let done = legend.is_none() || place.is_some() || step == LEGEND_HEADROOM_STEPS;
            if done {
                layout = Some((chart, place, plot_rect));
                break;
            }
            let height_px = f64::from((y_range.end - y_range.start).max(1));
            let legend_px = f64::from(legend.as_ref().map_or(0, |l| l.height_px) + 12);
            y_max += (y_max - y_min) * legend_px / height_px;
            clipped = clip_panel(panel, y_min, y_max);
        }
        let Some((mut chart, place, plot_rect)) = layout else {
            continue;
        };
        caption_area.draw(&Text::new(
            caption_with_cuts(&panel.caption, &clipped),
            (caption_area.dim_in_pixel().0 as i32 / 2, 3),
            TextStyle::from(caption_font.into_font()).pos(Pos::new(HPos::Center, VPos::Top)),
        ))?;
        let y_span = y_max - y_min;
        let t_span = t_max - t_min;
        let y_formatter = |v: &f64| tick_label(*v, y_span);
        let x_formatter = |v: &f64| tick_label(*v, t_span);
        let mut mesh = chart.configure_mesh();
        mesh.y_desc(panel.y_label.as_str())
            .label_style((FONT_FAMILY, 12))
            .light_line_style(RGBColor(235, 235, 235))
            .y_label_formatter(&y_formatter)
            .x_label_formatter(&x_formatter);
        if index == last_panel {
            mesh.x_desc(figure.x_label.as_str());
        }
        mesh.draw()?;
        // 2 px lines as three 1 px copies: plotters' wide polylines grow
        // long spikes at the sharp turns of a noisy line (their miter joins
        // are capped on the outer side only).
        for (series, clipped_line) in panel.series.iter().zip(&clipped) {
            for run in &clipped_line.runs {
                let run_px: Vec<(i32, i32)> =
                    run.iter().map(|point| chart.backend_coord(point)).collect();
                for (dx, dy) in [(0, 0), (1, 0), (0, 1)] {
                    root.draw(&PathElement::new(
                        run_px
                            .iter()
                            .map(|&(x, y)| (x + dx, y + dy))
                            .collect::<Vec<_>>(),
                        series.color,
                    ))?;
                }
            }
            mark_crossings(&root, &chart, clipped_line, series.color, plot_rect)?;
        }
        if let (Some(legend), Some(place)) = (legend, place) {
            legend.draw(&root, place)?;
        }
    }
    root.present()?;
    Ok(())
}

type Chart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Each of the panel's series clipped to `[y_min, y_max]`.
fn clip_panel(panel: &Panel, y_min: f64, y_max: f64) -> Vec<ClippedLine> {
    panel
        .series
        .iter()
        .map(|series| clip(&series.points, y_min, y_max))
        .collect()
}

/// The clipped lines' pieces in pixels.
fn pixel_lines(chart: &Chart<'_, '_>, clipped: &[ClippedLine]) -> Vec<Vec<(i32, i32)>> {
    clipped
        .iter()
        .flat_map(|line| line.runs.iter())
        .map(|run| run.iter().map(|point| chart.backend_coord(point)).collect())
        .collect()
}

/// The caption, with how far the lines went beyond the axis when they did.
fn caption_with_cuts(caption: &str, clipped: &[ClippedLine]) -> String {
    let lowest = clipped.iter().filter_map(|l| l.lowest_cut).reduce(f64::min);
    let highest = clipped
        .iter()
        .filter_map(|l| l.highest_cut)
        .reduce(f64::max);
    let mut notes = Vec::new();
    if let Some(value) = lowest {
        notes.push(format!("▼ off scale, down to {}", significant(value)));
    }
    if let Some(value) = highest {
        notes.push(format!("▲ off scale, up to {}", significant(value)));
    }
    if notes.is_empty() {
        caption.to_owned()
    } else {
        format!("{caption}   ({})", notes.join("; "))
    }
}

/// `value` with three significant digits.
fn significant(value: f64) -> String {
    let magnitude = value.abs().max(f64::MIN_POSITIVE).log10().floor();
    let decimals = (2.0 - magnitude).clamp(0.0, 12.0) as usize;
    tick_label(value, 20.0 * 10f64.powi(-(decimals as i32)))
}

/// A triangle pointing off the scale at each crossing of an edge, spaced
/// at least [`CROSSING_MARK_SPACING_PX`] apart along each edge.
fn mark_crossings(
    root: &DrawingArea<BitMapBackend<'_>, Shift>,
    chart: &Chart<'_, '_>,
    line: &ClippedLine,
    color: RGBColor,
    plot: PixelRect,
) -> Result<(), Box<dyn std::error::Error>> {
    let mut last_x = [i32::MIN / 2; 2];
    let w = CROSSING_MARK_HALF_WIDTH_PX;
    for crossing in &line.crossings {
        let (x, _) = chart.backend_coord(&(crossing.t_s, 0.0));
        let (slot, tip, base) = match crossing.edge {
            Edge::Low => (0, plot.y1, plot.y1 - 2 * w),
            Edge::High => (1, plot.y0, plot.y0 + 2 * w),
        };
        if x - last_x[slot] < CROSSING_MARK_SPACING_PX {
            continue;
        }
        last_x[slot] = x;
        root.draw(&Polygon::new(
            vec![(x - w, base), (x + w, base), (x, tip)],
            color.filled(),
        ))?;
    }
    Ok(())
}

/// A panel's legend: its entries and its size in pixels.
struct Legend {
    entries: Vec<(String, RGBColor)>,
    width_px: i32,
    height_px: i32,
}

/// Legend text size (px), line sample length and padding.
const LEGEND_FONT_PX: u32 = 12;
const LEGEND_ROW_PX: i32 = 16;
const LEGEND_SAMPLE_PX: i32 = 18;
const LEGEND_PADDING_PX: i32 = 6;

impl Legend {
    /// The legend of the panel's labelled series; `None` if none is.
    fn of(
        panel: &Panel,
        root: &DrawingArea<BitMapBackend<'_>, Shift>,
    ) -> Result<Option<Self>, Box<dyn std::error::Error>> {
        let entries: Vec<(String, RGBColor)> = panel
            .series
            .iter()
            .filter(|s| !s.label.is_empty())
            .map(|s| (s.label.clone(), s.color))
            .collect();
        if entries.is_empty() {
            return Ok(None);
        }
        let font = TextStyle::from((FONT_FAMILY, LEGEND_FONT_PX).into_font());
        let mut text_px = 0;
        for (label, _) in &entries {
            text_px = text_px.max(root.estimate_text_size(label, &font)?.0 as i32);
        }
        Ok(Some(Self {
            width_px: 3 * LEGEND_PADDING_PX + LEGEND_SAMPLE_PX + text_px,
            height_px: 2 * LEGEND_PADDING_PX + LEGEND_ROW_PX * entries.len() as i32,
            entries,
        }))
    }

    fn draw(
        &self,
        root: &DrawingArea<BitMapBackend<'_>, Shift>,
        place: PixelRect,
    ) -> Result<(), Box<dyn std::error::Error>> {
        root.draw(&Rectangle::new(
            [(place.x0, place.y0), (place.x1, place.y1)],
            WHITE.filled(),
        ))?;
        root.draw(&Rectangle::new(
            [(place.x0, place.y0), (place.x1, place.y1)],
            RGBColor(180, 180, 180),
        ))?;
        let style = TextStyle::from((FONT_FAMILY, LEGEND_FONT_PX).into_font())
            .pos(Pos::new(HPos::Left, VPos::Center));
        for (row, (label, color)) in self.entries.iter().enumerate() {
            let y = place.y0 + LEGEND_PADDING_PX + LEGEND_ROW_PX * row as i32 + LEGEND_ROW_PX / 2;
            let x = place.x0 + LEGEND_PADDING_PX;
            root.draw(&PathElement::new(
                vec![(x, y), (x + LEGEND_SAMPLE_PX, y)],
                color.stroke_width(2),
            ))?;
            root.draw(&Text::new(
                label.clone(),
                (x + LEGEND_SAMPLE_PX + LEGEND_PADDING_PX, y),
                style.clone(),
            ))?;
        }
        Ok(())
    }
}
