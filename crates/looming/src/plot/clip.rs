//! Clipping a line to a panel's y range, keeping track of what was cut.
//!
//! A line that leaves the range is cut where it crosses the edge (the
//! crossing point is interpolated), not flattened onto it: a clamped line
//! would read as a saturated signal. The crossings are returned so that
//! the plot can mark them, and the most extreme values cut away so that
//! it can say how far off scale the line went.

/// Which edge of the range a line crossed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Edge {
    /// Below the range.
    Low,
    /// Above the range.
    High,
}

/// Where a line crosses an edge of the range: time and edge.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crossing {
    /// Time of the crossing (s).
    pub t_s: f64,
    /// The edge crossed.
    pub edge: Edge,
}

/// A line clipped to `[low, high]`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ClippedLine {
    /// The pieces inside the range, each a polyline of (t, value).
    pub runs: Vec<Vec<(f64, f64)>>,
    /// Every crossing of an edge, leaving or entering the range.
    pub crossings: Vec<Crossing>,
    /// The lowest value below the range, if any.
    pub lowest_cut: Option<f64>,
    /// The highest value above the range, if any.
    pub highest_cut: Option<f64>,
}

/// Clips the polyline `points` (time order; non-finite values skipped) to
/// values in `[low, high]`.
pub fn clip(points: &[(f64, f64)], low: f64, high: f64) -> ClippedLine {
    let mut clipped = ClippedLine::default();
    let mut run: Vec<(f64, f64)> = Vec::new();
    let mut finite = points
        .iter()
        .copied()
        .filter(|(t, y)| t.is_finite() && y.is_finite());
    let Some(first) = finite.next() else {
        return clipped;
    };
    note_cut(&mut clipped, first.1, low, high);
    if (low..=high).contains(&first.1) {
        run.push(first);
    }
    let mut previous = first;
    for point in finite {
        note_cut(&mut clipped, point.1, low, high);
        let (t0, y0) = previous;
        let (t1, y1) = point;
        previous = point;
        let dy = y1 - y0;
        // The part s ∈ [enter, leave] of the segment p0 + s·(p1 − p0) inside.
        let (enter, leave) = if dy == 0.0 {
            if (low..=high).contains(&y0) {
                (0.0, 1.0)
            } else {
                continue;
            }
        } else {
            let (s_low, s_high) = ((low - y0) / dy, (high - y0) / dy);
            (s_low.min(s_high).max(0.0), s_low.max(s_high).min(1.0))
        };
        if enter > leave {
            continue;
        }
        // A crossing lies on the bound on the side of the point outside
        // (decided from that point, not from the rounded crossing value).
        let side = |y: f64| if y < low { Edge::Low } else { Edge::High };
        let at = |s: f64, edge: Edge| {
            let bound = if edge == Edge::Low { low } else { high };
            (t0 + s * (t1 - t0), bound)
        };
        if enter > 0.0 {
            // Entering from outside: a new piece starts on the edge.
            flush(&mut clipped, &mut run);
            let edge = side(y0);
            let start = at(enter, edge);
            clipped.crossings.push(Crossing { t_s: start.0, edge });
            run.push(start);
        } else if run.is_empty() {
            run.push((t0, y0));
        }
        if leave < 1.0 {
            let edge = side(y1);
            let end = at(leave, edge);
            run.push(end);
            clipped.crossings.push(Crossing { t_s: end.0, edge });
            flush(&mut clipped, &mut run);
        } else {
            run.push((t1, y1));
        }
    }
    flush(&mut clipped, &mut run);
    clipped
}

fn flush(clipped: &mut ClippedLine, run: &mut Vec<(f64, f64)>) {
    if !run.is_empty() {
        clipped.runs.push(std::mem::take(run));
    }
}

fn note_cut(clipped: &mut ClippedLine, value: f64, low: f64, high: f64) {
    if value < low {
        clipped.lowest_cut = Some(clipped.lowest_cut.map_or(value, |v: f64| v.min(value)));
    } else if value > high {
        clipped.highest_cut = Some(clipped.highest_cut.map_or(value, |v: f64| v.max(value)));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_inside_is_one_piece() {
        let points = [(0.0, 0.0), (1.0, 0.5), (2.0, -0.5)];
        let clipped = clip(&points, -1.0, 1.0);
        assert_eq!(clipped.runs, vec![points.to_vec()]);
        assert!(clipped.crossings.is_empty());
        assert_eq!((clipped.lowest_cut, clipped.highest_cut), (None, None));
    }

    #[test]
    fn a_line_leaving_is_cut_at_the_edge_and_marked() {
        // Down through the low edge at t = 1.5, back up at t = 3.5.
        let points = [
            (0.0, 0.0),
            (1.0, -0.5),
            (2.0, -1.5),
            (3.0, -3.0),
            (4.0, 0.0),
        ];
        let clipped = clip(&points, -1.0, 1.0);
        assert_eq!(clipped.runs.len(), 2);
        assert_eq!(clipped.runs[0], vec![(0.0, 0.0), (1.0, -0.5), (1.5, -1.0)]);
        let back = &clipped.runs[1];
        assert!((back[0].0 - (3.0 + 2.0 / 3.0)).abs() < 1e-12);
        assert_eq!(back[0].1, -1.0);
        assert_eq!(back[1], (4.0, 0.0));
        assert_eq!(clipped.crossings.len(), 2);
        assert!(clipped.crossings.iter().all(|c| c.edge == Edge::Low));
        assert_eq!(clipped.lowest_cut, Some(-3.0));
        assert_eq!(clipped.highest_cut, None);
    }

    #[test]
    fn a_segment_across_the_whole_range_keeps_its_middle() {
        let clipped = clip(&[(0.0, -2.0), (4.0, 2.0)], -1.0, 1.0);
        assert_eq!(clipped.runs, vec![vec![(1.0, -1.0), (3.0, 1.0)]]);
        let edges: Vec<Edge> = clipped.crossings.iter().map(|c| c.edge).collect();
        assert_eq!(edges, [Edge::Low, Edge::High]);
        assert_eq!(
            (clipped.lowest_cut, clipped.highest_cut),
            (Some(-2.0), Some(2.0))
        );
    }

    #[test]
    fn a_steep_entry_is_marked_on_the_side_it_came_from() {
        // From far below to just inside the top and back: two crossings of
        // the low edge, whatever the rounding of the crossing points.
        let clipped = clip(&[(8.5, -80.0), (8.53, 0.2519), (8.56, -50.0)], -0.67, 0.26);
        let edges: Vec<Edge> = clipped.crossings.iter().map(|c| c.edge).collect();
        assert_eq!(edges, [Edge::Low, Edge::Low]);
        assert_eq!(clipped.runs[0][0].1, -0.67);
        assert_eq!(clipped.highest_cut, None);
    }

    #[test]
    fn a_line_outside_draws_nothing_but_says_how_far() {
        let clipped = clip(&[(0.0, 5.0), (1.0, 7.0), (2.0, f64::NAN)], -1.0, 1.0);
        assert!(clipped.runs.is_empty());
        assert_eq!(clipped.highest_cut, Some(7.0));
    }
}
