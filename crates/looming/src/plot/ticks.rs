//! Tick labels: as many decimals as the axis' span needs, trailing zeros
//! dropped, and never a "-0" (a tick at −1e-17 is zero).

/// Ticks per axis at most that the decimals are chosen for (plotters puts
/// about ten on an axis; twenty leaves a digit to spare).
const TICKS_FOR_DECIMALS: f64 = 20.0;

/// The label of the tick at `value` on an axis spanning `span` (same unit).
pub fn tick_label(value: f64, span: f64) -> String {
    let step = span.abs() / TICKS_FOR_DECIMALS;
    let decimals = if step.is_finite() && step > 0.0 {
        (-step.log10().floor()).clamp(0.0, 12.0) as usize
    } else {
        3
    };
    let mut text = format!("{value:.decimals$}");
    if text.contains('.') {
        let trimmed = text.trim_end_matches('0').trim_end_matches('.').len();
        text.truncate(trimmed);
    }
    if text == "-0" {
        text = "0".to_owned();
    }
    text
}

#[cfg(test)]
mod tests {
    use super::tick_label;

    #[test]
    fn zero_has_no_sign() {
        assert_eq!(tick_label(-1e-17, 0.5), "0");
        assert_eq!(tick_label(-0.0, 10.0), "0");
        assert_eq!(tick_label(-0.00001, 0.02), "0");
    }

    #[test]
    fn decimals_follow_the_span() {
        assert_eq!(tick_label(0.15, 0.5), "0.15");
        assert_eq!(tick_label(0.30000000000000004, 0.6), "0.3");
        assert_eq!(tick_label(-0.004, 0.016), "-0.004");
        assert_eq!(tick_label(20.0, 150.0), "20");
        assert_eq!(tick_label(2.5, 6.0), "2.5");
        assert_eq!(tick_label(-109.0, 110.0), "-109");
    }
}
