//! Where a panel's legend goes: the first of the usual places (corners,
//! then the middle of the top and bottom edges) whose box no line crosses.
//! In pixels of the drawing, y down.

/// A rectangle in pixels, `x0 ≤ x1`, `y0 ≤ y1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PixelRect {
    /// Left edge.
    pub x0: i32,
    /// Top edge.
    pub y0: i32,
    /// Right edge.
    pub x1: i32,
    /// Bottom edge.
    pub y1: i32,
}

/// Gap between the legend and the plotting area's edges (pixels).
const INSET_PX: i32 = 6;

/// Clearance kept between the legend and any line (pixels).
const CLEARANCE_PX: i32 = 3;

/// The places tried, in order of preference, for a `width × height` box
/// inside `plot`.
fn candidates(plot: PixelRect, width: i32, height: i32) -> [PixelRect; 6] {
    let left = plot.x0 + INSET_PX;
    let right = plot.x1 - INSET_PX - width;
    let centre = (plot.x0 + plot.x1 - width) / 2;
    let top = plot.y0 + INSET_PX;
    let bottom = plot.y1 - INSET_PX - height;
    let at = |x: i32, y: i32| PixelRect {
        x0: x,
        y0: y,
        x1: x + width,
        y1: y + height,
    };
    [
        at(right, top),
        at(left, top),
        at(right, bottom),
        at(left, bottom),
        at(centre, top),
        at(centre, bottom),
    ]
}

/// The first place for a `width × height` legend inside `plot` that none
/// of `lines` (polylines in pixels) comes near; `None` if every place is
/// crossed.
pub fn free_place(
    plot: PixelRect,
    width: i32,
    height: i32,
    lines: &[Vec<(i32, i32)>],
) -> Option<PixelRect> {
    candidates(plot, width, height).into_iter().find(|place| {
        let guarded = PixelRect {
            x0: place.x0 - CLEARANCE_PX,
            y0: place.y0 - CLEARANCE_PX,
            x1: place.x1 + CLEARANCE_PX,
            y1: place.y1 + CLEARANCE_PX,
        };
        !lines.iter().any(|line| crosses(line, guarded))
    })
}

/// Whether the polyline `line` touches `rect`.
fn crosses(line: &[(i32, i32)], rect: PixelRect) -> bool {
    match line {
        [] => false,
        [only] => inside(*only, rect),
        _ => line
            .windows(2)
            .any(|pair| segment_touches(pair[0], pair[1], rect)),
    }
}

fn inside((x, y): (i32, i32), rect: PixelRect) -> bool {
    (rect.x0..=rect.x1).contains(&x) && (rect.y0..=rect.y1).contains(&y)
}

/// Liang–Barsky: whether the segment a–b has a part inside `rect`.
fn segment_touches(a: (i32, i32), b: (i32, i32), rect: PixelRect) -> bool {
    let (x0, y0) = (f64::from(a.0), f64::from(a.1));
    let (dx, dy) = (f64::from(b.0) - x0, f64::from(b.1) - y0);
    let mut enter = 0.0_f64;
    let mut leave = 1.0_f64;
    for (p, q) in [
        (-dx, x0 - f64::from(rect.x0)),
        (dx, f64::from(rect.x1) - x0),
        (-dy, y0 - f64::from(rect.y0)),
        (dy, f64::from(rect.y1) - y0),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return false;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                enter = enter.max(r);
            } else {
                leave = leave.min(r);
            }
        }
    }
    enter <= leave
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    const PLOT: PixelRect = PixelRect {
        x0: 0,
        y0: 0,
        x1: 400,
        y1: 200,
    };

    #[test]
    fn prefers_the_upper_right_corner_when_free() {
        let low_line = vec![vec![(0, 190), (400, 190)]];
        let place = free_place(PLOT, 100, 40, &low_line).unwrap();
        assert_eq!((place.x1, place.y0), (400 - INSET_PX, INSET_PX));
    }

    #[test]
    fn moves_away_from_a_line_through_the_corner() {
        // A line falling from the upper right to the lower right: the left
        // corners are free, the upper left comes first.
        let line = vec![vec![(0, 100), (300, 100), (390, 10), (395, 195)]];
        let place = free_place(PLOT, 100, 40, &line).unwrap();
        assert_eq!((place.x0, place.y0), (INSET_PX, INSET_PX));
    }

    #[test]
    fn a_segment_crossing_the_box_without_a_vertex_in_it_counts() {
        let rect = PixelRect {
            x0: 10,
            y0: 10,
            x1: 20,
            y1: 20,
        };
        assert!(segment_touches((0, 15), (30, 15), rect));
        assert!(segment_touches((15, 0), (15, 30), rect));
        assert!(!segment_touches((0, 0), (30, 5), rect));
        assert!(!crosses(&[(0, 0), (5, 5)], rect));
    }

    #[test]
    fn none_when_lines_fill_the_plot() {
        let lines: Vec<Vec<(i32, i32)>> =
            (0..=40).map(|i| vec![(0, i * 5), (400, i * 5)]).collect();
        assert_eq!(free_place(PLOT, 100, 40, &lines), None);
    }
}
